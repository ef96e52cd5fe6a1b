#pragma once
//! \file files.h
//! \brief GL-free parts of the file dialogs: directory listings for the ImGui file browser
//! (Debian 12 has no native dialog package) and the recent-files list with its file.
#include <cstddef>
#include <string>
#include <vector>

namespace app {

struct DirEntry
{
    std::string name;
    bool directory = false;
};

//! \brief The entries of \p dir: folders first, then files whose extension (lower case, ".gz"
//! stripped) is in \p extensions (all files if empty), each group sorted by name; hidden ones
//! (leading '.') left out. Unreadable folders give an empty list and set \p error.
std::vector<DirEntry> list_directory(const std::string& dir, const std::vector<std::string>& extensions,
                                     std::string& error);

//! The extensions the readers accept (".stl", ".obj"...).
const std::vector<std::string>& model_extensions();

class RecentFiles
{
public:
    explicit RecentFiles(std::size_t capacity = 10) : capacity_(capacity) {}
    //! Moves \p path to the front (absolute path), dropping the oldest beyond the capacity.
    void add(const std::string& path);
    const std::vector<std::string>& paths() const { return paths_; }
    //! One path a line; a missing file is an empty list.
    void load(const std::string& file);
    //! Creates the folder if needed. Returns "" or a one-line error.
    std::string save(const std::string& file) const;

private:
    std::size_t capacity_;
    std::vector<std::string> paths_;
};

//! $SURFMEND_RECENT_FILE, else $XDG_CONFIG_HOME/surfmend/recent.txt, else
//! $HOME/.config/surfmend/recent.txt, else "".
std::string recent_files_path();
//! True when SURFMEND_RECENT_FILE names the file (then scripts persist the list too).
bool recent_file_from_env();

} // namespace app
