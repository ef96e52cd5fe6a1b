#include "viewer/files.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace app {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& path)
{
    fs::path p = path;
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".gz")
        return lower_extension(p.replace_extension());
    return ext;
}

} // namespace

const std::vector<std::string>& model_extensions()
{
    static const std::vector<std::string> extensions = {".stl", ".obj", ".off", ".ply", ".dxf", ".3mf", ".msh"};
    return extensions;
}

std::vector<DirEntry> list_directory(const std::string& dir, const std::vector<std::string>& extensions,
                                     std::string& error)
{
    error.clear();
    std::vector<DirEntry> dirs, files;
    std::error_code ec;
    fs::directory_iterator it(dir.empty() ? "." : dir, fs::directory_options::skip_permission_denied, ec);
    if (ec)
    {
        error = dir + ": " + ec.message();
        return {};
    }
    for (const auto& entry : it)
    {
        const std::string name = entry.path().filename().string();
        if (name.empty() || name[0] == '.')
            continue;
        std::error_code type_error;
        if (entry.is_directory(type_error))
            dirs.push_back({name, true});
        else if (extensions.empty() || std::find(extensions.begin(), extensions.end(),
                                                 lower_extension(entry.path())) != extensions.end())
            files.push_back({name, false});
    }
    auto by_name = [](const DirEntry& a, const DirEntry& b) { return a.name < b.name; };
    std::sort(dirs.begin(), dirs.end(), by_name);
    std::sort(files.begin(), files.end(), by_name);
    dirs.insert(dirs.end(), files.begin(), files.end());
    return dirs;
}

void RecentFiles::add(const std::string& path)
{
    std::error_code ec;
    std::string absolute = fs::absolute(path, ec).lexically_normal().string();
    if (ec)
        absolute = path;
    paths_.erase(std::remove(paths_.begin(), paths_.end(), absolute), paths_.end());
    paths_.insert(paths_.begin(), absolute);
    if (paths_.size() > capacity_)
        paths_.resize(capacity_);
}

void RecentFiles::load(const std::string& file)
{
    paths_.clear();
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line) && paths_.size() < capacity_)
        if (!line.empty() && std::find(paths_.begin(), paths_.end(), line) == paths_.end())
            paths_.push_back(line);
}

std::string RecentFiles::save(const std::string& file) const
{
    std::error_code ec;
    fs::create_directories(fs::path(file).parent_path(), ec);
    std::ofstream out(file, std::ios::binary);
    for (const auto& p : paths_)
        out << p << "\n";
    out.close();
    if (!out)
        return "cannot write " + file;
    return {};
}

bool recent_file_from_env()
{
    const char* file = std::getenv("SURFMEND_RECENT_FILE");
    return file && *file;
}

std::string recent_files_path()
{
    if (recent_file_from_env())
        return std::getenv("SURFMEND_RECENT_FILE");
    const char* xdg = std::getenv("XDG_CONFIG_HOME");
    if (xdg && *xdg)
        return (fs::path(xdg) / "surfmend" / "recent.txt").string();
    const char* home = std::getenv("HOME");
    if (home && *home)
        return (fs::path(home) / ".config" / "surfmend" / "recent.txt").string();
    return {};
}

} // namespace app
