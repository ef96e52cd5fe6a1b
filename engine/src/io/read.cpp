// read_model(): file access, format dispatch and decompression. The format parsers live in
// read_<format>.cpp and share detail/read_common.h.
#include "engine/io/read.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <new>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "detail/read_common.h"

namespace engine {

namespace {

using namespace io_detail;
namespace fs = std::filesystem;

bool has_gz_suffix(const std::string& name)
{
    return name.size() > 3 && lower(name.substr(name.size() - 3)) == ".gz";
}

std::string extension_of(const std::string& name)
{
    std::string p = lower(name);
    if (has_gz_suffix(p))
        p.resize(p.size() - 3);
    const auto slash = p.find_last_of('/');
    const auto dot = p.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
        return {};
    return p.substr(dot);
}

FileFormat resolve_format(const std::string& name, const ReadContext& ctx)
{
    if (ctx.options.format != FileFormat::Auto)
        return ctx.options.format;
    const FileFormat f = format_from_extension(name);
    if (f == FileFormat::Auto)
    {
        const std::string ext = extension_of(name);
        fail(ctx, (ext.empty() ? std::string("no file extension") : "unknown file extension '" + ext + "'") +
                      " (expected .stl, .obj, .off, .ply, .dxf, .3mf or .msh, optionally followed by .gz)");
    }
    return f;
}

class FileHandle
{
public:
    explicit FileHandle(int fd) : fd_(fd) {}
    ~FileHandle()
    {
        if (fd_ >= 0)
            ::close(fd_);
    }
    FileHandle(const FileHandle&) = delete;
    FileHandle& operator=(const FileHandle&) = delete;
    int get() const { return fd_; }

private:
    int fd_;
};

//! Reads up to \p n bytes at \p offset; fewer only at the end of the file.
std::size_t pread_fully(int fd, char* buffer, std::size_t n, std::uint64_t offset, const ReadContext& ctx)
{
    std::size_t done = 0;
    while (done < n)
    {
        const ssize_t r = ::pread(fd, buffer + done, n - done, static_cast<off_t>(offset + done));
        if (r < 0)
        {
            if (errno == EINTR)
                continue;
            fail(ctx, std::string("read error: ") + std::strerror(errno));
        }
        if (r == 0)
            break;
        done += static_cast<std::size_t>(r);
    }
    return done;
}

//! The whole file, \p size bytes (from stat); a file that grows or shrinks meanwhile is being
//! written by someone else, and reading half of it would only hide that.
ByteBuffer read_all(int fd, std::uint64_t size, const ReadContext& ctx)
{
    ByteBuffer data(static_cast<std::size_t>(size));
    const std::size_t got = pread_fully(fd, data.data(), data.size(), 0, ctx);
    char probe[1];
    if (got != size || pread_fully(fd, probe, 1, size, ctx) > 0)
        fail(ctx, "the file changed size while being read");
    return data;
}

void parse_memory(std::string_view bytes, FileFormat format, const ReadContext& ctx, TriangleSoup& soup,
                  Warnings& warnings)
{
    switch (format)
    {
    case FileFormat::Stl:
        read_stl_memory(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Obj:
        read_obj(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Off:
        read_off(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Ply:
        read_ply(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Dxf:
        read_dxf(bytes, ctx, soup, warnings);
        break;
    case FileFormat::ThreeMf:
        read_3mf(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Msh:
        read_msh(bytes, ctx, soup, warnings);
        break;
    case FileFormat::Auto:
        fail(ctx, "unknown format");
    }
}

void finalize(TriangleSoup& soup, const Warnings& warnings, const ReadContext& ctx)
{
    warnings.flush_into(soup.warnings);
    if (soup.part_names.empty())
        soup.part_names.push_back(stem_of(ctx.name));
}

TriangleSoup read_bytes(std::string_view bytes, bool gz, const ReadContext& ctx)
{
    const FileFormat format = resolve_format(ctx.name, ctx);
    TriangleSoup soup;
    Warnings warnings;
    ByteBuffer inflated;
    if (gz)
    {
        ctx.progress.begin_phase("decompress", 0);
        inflated = gunzip(bytes, decompressed_cap(ctx.options), ctx, warnings);
        bytes = inflated.view();
        if (bytes.empty())
            fail(ctx, "empty file (0 bytes after decompression)");
    }
    ctx.progress.begin_phase("read", bytes.size());
    parse_memory(bytes, format, ctx, soup, warnings);
    finalize(soup, warnings, ctx);
    return soup;
}

TriangleSoup read_file(const std::string& path, const ReadContext& ctx)
{
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st))
        fail(ctx, ec && ec != std::errc::no_such_file_or_directory ? "cannot access: " + ec.message()
                                                                     : std::string("no such file"));
    if (fs::is_directory(st))
        fail(ctx, "is a directory, not a model file");
    const FileFormat format = resolve_format(path, ctx);

    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        fail(ctx, std::string("cannot open: ") + std::strerror(errno));
    FileHandle file(fd);
    struct stat sb{};
    if (::fstat(fd, &sb) != 0)
        fail(ctx, std::string("cannot stat: ") + std::strerror(errno));
    if (!S_ISREG(sb.st_mode))
        fail(ctx, "not a regular file");
    const auto size = static_cast<std::uint64_t>(sb.st_size);
    if (size == 0)
        fail(ctx, "empty file (0 bytes)");

    const bool gz = has_gz_suffix(path);
    if (format == FileFormat::Stl && !gz)
    {
        // Binary STL streams from the file in chunks; only ASCII needs the whole text.
        std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(size, 1024)), '\0');
        if (pread_fully(fd, head.data(), head.size(), 0, ctx) != head.size())
            fail(ctx, "the file shrank while being read");
        if (classify_stl(head, size, ctx) == StlKind::Binary)
        {
            TriangleSoup soup;
            Warnings warnings;
            ctx.progress.begin_phase("read", size);
            read_stl_binary_fd(fd, size, head, ctx, soup, warnings);
            finalize(soup, warnings, ctx);
            return soup;
        }
    }
    const ByteBuffer data = read_all(fd, size, ctx);
    if (data.size() == 0)
        fail(ctx, "empty file (0 bytes)");
    return read_bytes(data.view(), gz, ctx);
}

} // namespace

FileFormat format_from_extension(const std::string& path)
{
    const std::string ext = extension_of(path);
    if (ext == ".stl")
        return FileFormat::Stl;
    if (ext == ".obj")
        return FileFormat::Obj;
    if (ext == ".off")
        return FileFormat::Off;
    if (ext == ".ply")
        return FileFormat::Ply;
    if (ext == ".dxf")
        return FileFormat::Dxf;
    if (ext == ".3mf")
        return FileFormat::ThreeMf;
    if (ext == ".msh")
        return FileFormat::Msh;
    return FileFormat::Auto;
}

TriangleSoup read_model(const std::string& path, const ReadOptions& options, Progress& progress)
{
    const ReadContext ctx{path, options, progress};
    progress.throw_if_stopped();
    try
    {
        return read_file(path, ctx);
    }
    catch (const std::bad_alloc&)
    {
        fail(ctx, "out of memory while reading");
    }
    catch (const std::length_error&)
    {
        fail(ctx, "out of memory while reading");
    }
}

TriangleSoup read_model_from_memory(std::string_view bytes, const std::string& name, const ReadOptions& options,
                                    Progress& progress)
{
    const ReadContext ctx{name, options, progress};
    progress.throw_if_stopped();
    if (bytes.empty())
        fail(ctx, "empty file (0 bytes)");
    try
    {
        // "Already decompressed" is the contract, but gzip bytes under a .gz name are unambiguous.
        const bool gz = has_gz_suffix(name) && bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
                        static_cast<unsigned char>(bytes[1]) == 0x8b;
        return read_bytes(bytes, gz, ctx);
    }
    catch (const std::bad_alloc&)
    {
        fail(ctx, "out of memory while reading");
    }
    catch (const std::length_error&)
    {
        fail(ctx, "out of memory while reading");
    }
}

} // namespace engine
