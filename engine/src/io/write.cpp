// Writers. Text formats print every coordinate as the shortest decimal that reads back as the
// same double (std::to_chars without precision): exact round trips like %.17g, but "0.1" instead
// of "0.10000000000000001". Binary STL is float32 by definition; its normals are computed from
// the float32 corners, so a reader recomputing the winding normal agrees with the stored one.
#include "engine/io/write.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include <glm/geometric.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "engine/core/error.h"
#include "detail/read_common.h"

namespace engine {

namespace {

namespace fs = std::filesystem;
using io_detail::lower;

//! Buffered writes to a file descriptor (1 MB at a time); throws IoError naming the target.
class Output
{
public:
    Output(int fd, const std::string& target) : fd_(fd), target_(target), buf_(1u << 20) {}

    char* reserve(std::size_t n)
    {
        if (used_ + n > buf_.size())
            flush();
        if (n > buf_.size())
            buf_.resize(n);
        return buf_.data() + used_;
    }
    void commit(std::size_t n) { used_ += n; }
    void put(std::string_view s)
    {
        std::memcpy(reserve(s.size()), s.data(), s.size());
        commit(s.size());
    }
    void put(char c)
    {
        *reserve(1) = c;
        commit(1);
    }
    void put_double(double v)
    {
        char* p = reserve(32);
        const auto r = std::to_chars(p, p + 32, v);
        commit(static_cast<std::size_t>(r.ptr - p));
    }
    void put_uint(std::uint64_t v)
    {
        char* p = reserve(24);
        const auto r = std::to_chars(p, p + 24, v);
        commit(static_cast<std::size_t>(r.ptr - p));
    }
    void put_vec(const Vec3& v)
    {
        put_double(v.x);
        put(' ');
        put_double(v.y);
        put(' ');
        put_double(v.z);
    }
    template <class T>
    void put_le(T v)
    {
        if constexpr (std::endian::native == std::endian::big)
        {
            if constexpr (sizeof(T) == 4)
                v = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<std::uint32_t>(v)));
            else if constexpr (sizeof(T) == 8)
                v = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<std::uint64_t>(v)));
            else if constexpr (sizeof(T) == 2)
                v = std::bit_cast<T>(__builtin_bswap16(std::bit_cast<std::uint16_t>(v)));
        }
        std::memcpy(reserve(sizeof v), &v, sizeof v);
        commit(sizeof v);
    }
    void flush()
    {
        std::size_t done = 0;
        while (done < used_)
        {
            const ssize_t w = ::write(fd_, buf_.data() + done, used_ - done);
            if (w < 0 && errno == EINTR)
                continue;
            if (w <= 0)
                throw IoError(target_ + ": write error: " + std::strerror(w < 0 ? errno : EIO));
            done += static_cast<std::size_t>(w);
        }
        used_ = 0;
    }

private:
    int fd_;
    const std::string& target_;
    std::vector<char> buf_;
    std::size_t used_ = 0;
};

//! The process umask, read without changing it (umask() would race with other threads).
mode_t current_umask()
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
    {
        if (line.rfind("Umask:", 0) == 0)
            return static_cast<mode_t>(std::strtoul(line.c_str() + 6, nullptr, 8));
    }
    return 022;
}

//! A temporary file beside the target, renamed over it by commit(); removed on any failure.
class TempFile
{
public:
    explicit TempFile(const std::string& target) : target_(target), path_(target + ".tmp-XXXXXX")
    {
        fd_ = ::mkstemp(path_.data());
        if (fd_ < 0)
            throw IoError(target + ": cannot create a temporary file beside it: " + std::strerror(errno));
        // mkstemp makes 0600; give the result the mode a plain create (or the old file) would have.
        struct stat sb{};
        const mode_t mode = ::stat(target.c_str(), &sb) == 0 ? (sb.st_mode & 07777) : (0666 & ~current_umask());
        (void)::fchmod(fd_, mode);
    }
    ~TempFile()
    {
        if (fd_ >= 0)
            ::close(fd_);
        if (!committed_)
            ::unlink(path_.c_str());
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;

    int fd() const { return fd_; }
    void commit()
    {
        const int fd = fd_;
        fd_ = -1;
        if (::close(fd) != 0)
            throw IoError(target_ + ": write error: " + std::strerror(errno));
        if (std::rename(path_.c_str(), target_.c_str()) != 0)
            throw IoError(target_ + ": cannot replace the file: " + std::strerror(errno));
        committed_ = true;
    }

private:
    std::string target_;
    std::string path_;
    int fd_ = -1;
    bool committed_ = false;
};

fs::path normalized(const std::string& p)
{
    std::error_code ec;
    const fs::path abs = fs::absolute(p, ec);
    if (ec)
        return fs::path(p).lexically_normal();
    const fs::path canon = fs::weakly_canonical(abs, ec);
    return ec ? abs.lexically_normal() : canon.lexically_normal();
}

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ea, eb;
    if (fs::exists(a, ea) && fs::exists(b, eb))
    {
        std::error_code ec;
        const bool eq = fs::equivalent(a, b, ec);
        if (!ec)
            return eq;
    }
    return normalized(a) == normalized(b);
}

std::string part_label(const IndexedSoup& s, std::size_t p)
{
    std::string name = p < s.part_names.size() ? s.part_names[p] : std::string();
    for (char& c : name)
        if (c == '\n' || c == '\r' || c == '\0')
            c = ' ';
    if (name.empty())
        name = s.part_names.empty() && p == 0 ? "surfmend" : "part" + std::to_string(p);
    return name;
}

void validate(const IndexedSoup& s, WriteFormat format, const WriteOptions& options)
{
    const std::size_t nv = s.positions.size();
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        for (const std::uint32_t v : s.triangles[f])
            if (v >= nv)
                throw InvalidInput("write_model: triangle " + std::to_string(f) + " uses vertex id " +
                                   std::to_string(v) + " but the surface has " + std::to_string(nv) + " vertices");
    if (!s.part.empty() && s.part.size() != s.triangles.size())
        throw InvalidInput("write_model: " + std::to_string(s.part.size()) + " part ids for " +
                           std::to_string(s.triangles.size()) + " triangles");
    if (s.triangles.size() > 0xffffffffu)
        throw InvalidInput("write_model: too many triangles for STL/PLY counts");
    if (format == WriteFormat::StlBinary)
    {
        if (options.header.size() > 80)
            throw InvalidInput("write_model: binary STL header longer than 80 bytes");
        std::string_view h = options.header;
        while (!h.empty() && (h.front() == ' ' || h.front() == '\t' || h.front() == '\r' || h.front() == '\n'))
            h.remove_prefix(1);
        if (lower(std::string(h.substr(0, 5))) == "solid")
            throw InvalidInput("write_model: a binary STL header must not start with 'solid'");
    }
}

void write_stl_binary(const IndexedSoup& s, Output& out, const WriteOptions& options)
{
    char header[80];
    std::memset(header, ' ', sizeof header);
    std::memcpy(header, options.header.data(), std::min<std::size_t>(80, options.header.size()));
    out.put(std::string_view(header, sizeof header));
    out.put_le(static_cast<std::uint32_t>(s.triangles.size()));
    for (const Tri& t : s.triangles)
    {
        float v[3][3];
        for (int c = 0; c < 3; ++c)
        {
            const Vec3& p = s.positions[t[static_cast<std::size_t>(c)]];
            v[c][0] = static_cast<float>(p.x);
            v[c][1] = static_cast<float>(p.y);
            v[c][2] = static_cast<float>(p.z);
        }
        const double ax = double(v[1][0]) - v[0][0], ay = double(v[1][1]) - v[0][1], az = double(v[1][2]) - v[0][2];
        const double bx = double(v[2][0]) - v[0][0], by = double(v[2][1]) - v[0][1], bz = double(v[2][2]) - v[0][2];
        const double nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
        const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
        float n[3] = {0.0f, 0.0f, 0.0f};
        if (len > 0.0 && std::isfinite(len))
        {
            n[0] = static_cast<float>(nx / len);
            n[1] = static_cast<float>(ny / len);
            n[2] = static_cast<float>(nz / len);
        }
        for (float x : n)
            out.put_le(x);
        for (auto& c : v)
            for (float x : c)
                out.put_le(x);
        out.put_le(std::uint16_t{0});
    }
}

//! The facets grouped by part, file order kept within a part: part p has order[start[p]] ..
//! order[start[p + 1] - 1]. Parts run to the largest id used or named (empty ones included).
struct FacetsByPart
{
    std::size_t parts = 1;
    std::vector<std::size_t> start;
    std::vector<std::uint32_t> order;
};

FacetsByPart facets_by_part(const IndexedSoup& s)
{
    FacetsByPart g;
    g.parts = std::max<std::size_t>(1, s.part_names.size());
    for (const std::uint32_t p : s.part)
        g.parts = std::max<std::size_t>(g.parts, std::size_t(p) + 1);
    g.start.assign(g.parts + 1, 0);
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        ++g.start[s.part_of(f) + 1];
    for (std::size_t p = 0; p < g.parts; ++p)
        g.start[p + 1] += g.start[p];
    g.order.resize(s.triangles.size());
    std::vector<std::size_t> fill(g.start.begin(), g.start.end() - 1);
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        g.order[fill[s.part_of(f)]++] = static_cast<std::uint32_t>(f);
    return g;
}

void write_stl_ascii(const IndexedSoup& s, Output& out)
{
    // One solid per part, in part order (facet order kept within a part), so part ids read back
    // unchanged; parts without facets still get their (empty) solid.
    const auto [parts, start, order] = facets_by_part(s);
    for (std::size_t p = 0; p < parts; ++p)
    {
        const std::string name = part_label(s, p);
        out.put("solid ");
        out.put(name);
        out.put('\n');
        for (std::size_t i = start[p]; i < start[p + 1]; ++i)
        {
            const Tri& t = s.triangles[order[i]];
            const Vec3& a = s.positions[t[0]];
            const Vec3& b = s.positions[t[1]];
            const Vec3& c = s.positions[t[2]];
            Vec3 n = glm::cross(b - a, c - a);
            const double len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
            n = len > 0.0 && std::isfinite(len) ? n / len : Vec3(0.0);
            out.put("  facet normal ");
            out.put_vec(n);
            out.put("\n    outer loop\n");
            for (const Vec3* v : {&a, &b, &c})
            {
                out.put("      vertex ");
                out.put_vec(*v);
                out.put('\n');
            }
            out.put("    endloop\n  endfacet\n");
        }
        out.put("endsolid ");
        out.put(name);
        out.put('\n');
    }
}

void write_obj(const IndexedSoup& s, Output& out)
{
    out.put("# written by surfmend\n");
    for (const Vec3& v : s.positions)
    {
        out.put("v ");
        out.put_vec(v);
        out.put('\n');
    }
    // A group line at each change of part: readers map equal names back to one part.
    const bool groups = !s.part_names.empty() || !s.part.empty();
    std::int64_t current = -1;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
    {
        if (groups && static_cast<std::int64_t>(s.part_of(f)) != current)
        {
            current = s.part_of(f);
            out.put("g ");
            out.put(part_label(s, static_cast<std::size_t>(current)));
            out.put('\n');
        }
        out.put('f');
        for (const std::uint32_t v : s.triangles[f])
        {
            out.put(' ');
            out.put_uint(std::uint64_t(v) + 1);
        }
        out.put('\n');
    }
}

// The text body ASCII PLY and OFF share: one "x y z" line per vertex, one "3 a b c" line per facet.
void write_ascii_vertices_and_faces(const IndexedSoup& s, Output& out)
{
    for (const Vec3& v : s.positions)
    {
        out.put_vec(v);
        out.put('\n');
    }
    for (const Tri& t : s.triangles)
    {
        out.put('3');
        for (const std::uint32_t v : t)
        {
            out.put(' ');
            out.put_uint(v);
        }
        out.put('\n');
    }
}

void write_ply(const IndexedSoup& s, Output& out, bool binary)
{
    const bool wide = s.positions.size() > 0x7fffffffu;
    out.put("ply\nformat ");
    out.put(binary ? "binary_little_endian" : "ascii");
    out.put(" 1.0\ncomment written by surfmend\nelement vertex ");
    out.put_uint(s.positions.size());
    out.put("\nproperty double x\nproperty double y\nproperty double z\nelement face ");
    out.put_uint(s.triangles.size());
    out.put(wide ? "\nproperty list uchar uint vertex_indices\nend_header\n"
                 : "\nproperty list uchar int vertex_indices\nend_header\n");
    if (binary)
    {
        for (const Vec3& v : s.positions)
        {
            out.put_le(v.x);
            out.put_le(v.y);
            out.put_le(v.z);
        }
        for (const Tri& t : s.triangles)
        {
            out.put(char(3));
            for (const std::uint32_t v : t)
                out.put_le(v);
        }
        return;
    }
    write_ascii_vertices_and_faces(s, out);
}

void write_off(const IndexedSoup& s, Output& out)
{
    out.put("OFF\n");
    out.put_uint(s.positions.size());
    out.put(' ');
    out.put_uint(s.triangles.size());
    out.put(" 0\n");
    write_ascii_vertices_and_faces(s, out);
}

// Gmsh MSH 4.1, ASCII. One discrete surface entity per part (physical group 2, named after the
// part) and nodes classified on the first entity that uses them (tags = vertex index + 1; vertices
// no triangle uses are left out). No volume entity: Gmsh 4.8 does not mesh a discrete volume read
// from a .msh ("No elements in volume", even on its own files), and one in the file makes the
// usual recipe (Merge, Surface Loop, Volume in a .geo) fail the same way (README, "Export").
void write_msh(const IndexedSoup& s, Output& out)
{
    // Entity tag = part + 1 for every part that has facets.
    const auto [parts, start, order] = facets_by_part(s);
    std::vector<std::size_t> used_parts;
    for (std::size_t p = 0; p < parts; ++p)
        if (start[p + 1] > start[p])
            used_parts.push_back(p);
    // Each used vertex goes to the first entity whose facets use it.
    std::vector<char> placed(s.positions.size(), 0);
    std::vector<std::vector<std::uint32_t>> nodes(parts);
    std::vector<Box3> box(parts);
    std::size_t used_nodes = 0;
    std::uint64_t min_node = std::uint64_t(-1), max_node = 0;
    for (const std::size_t p : used_parts)
        for (std::size_t i = start[p]; i < start[p + 1]; ++i)
            for (const std::uint32_t v : s.triangles[order[i]])
            {
                box[p].add(s.positions[v]);
                if (placed[v])
                    continue;
                placed[v] = 1;
                nodes[p].push_back(v);
                ++used_nodes;
                min_node = std::min<std::uint64_t>(min_node, std::uint64_t(v) + 1);
                max_node = std::max<std::uint64_t>(max_node, std::uint64_t(v) + 1);
            }
    out.put("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n");
    out.put_uint(used_parts.size());
    out.put('\n');
    for (const std::size_t p : used_parts)
    {
        std::string name = part_label(s, p);
        for (char& c : name)
            if (c == '"')
                c = '\'';
        out.put("2 ");
        out.put_uint(p + 1);
        out.put(" \"");
        out.put(name);
        out.put("\"\n");
    }
    out.put("$EndPhysicalNames\n$Entities\n0 0 ");
    out.put_uint(used_parts.size());
    out.put(" 0\n");
    for (const std::size_t p : used_parts)
    {
        out.put_uint(p + 1);
        out.put(' ');
        out.put_vec(box[p].min); // a used part has facets: its box is not empty
        out.put(' ');
        out.put_vec(box[p].max);
        out.put(" 1 ");
        out.put_uint(p + 1);
        out.put(" 0\n");
    }
    out.put("$EndEntities\n$Nodes\n");
    out.put_uint(used_parts.size());
    out.put(' ');
    out.put_uint(used_nodes);
    out.put(' ');
    out.put_uint(used_nodes ? min_node : 0);
    out.put(' ');
    out.put_uint(max_node);
    out.put('\n');
    for (const std::size_t p : used_parts)
    {
        out.put("2 ");
        out.put_uint(p + 1);
        out.put(" 0 ");
        out.put_uint(nodes[p].size());
        out.put('\n');
        for (const std::uint32_t v : nodes[p])
        {
            out.put_uint(std::uint64_t(v) + 1);
            out.put('\n');
        }
        for (const std::uint32_t v : nodes[p])
        {
            out.put_vec(s.positions[v]);
            out.put('\n');
        }
    }
    out.put("$EndNodes\n$Elements\n");
    out.put_uint(used_parts.size());
    out.put(' ');
    out.put_uint(s.triangles.size());
    out.put(s.triangles.empty() ? " 0 0\n" : " 1 ");
    if (!s.triangles.empty())
    {
        out.put_uint(s.triangles.size());
        out.put('\n');
    }
    std::uint64_t tag = 0;
    for (const std::size_t p : used_parts)
    {
        out.put("2 ");
        out.put_uint(p + 1);
        out.put(" 2 ");
        out.put_uint(start[p + 1] - start[p]);
        out.put('\n');
        for (std::size_t i = start[p]; i < start[p + 1]; ++i)
        {
            out.put_uint(++tag);
            for (const std::uint32_t v : s.triangles[order[i]])
            {
                out.put(' ');
                out.put_uint(std::uint64_t(v) + 1);
            }
            out.put('\n');
        }
    }
    out.put("$EndElements\n");
}

// TetGen .smesh: the node list (0-based, doubles at full precision), the facets with a boundary
// marker each (part + 1: TetGen's 0 means none), no holes, no regions. `tetgen -pq1.4 OUT.smesh`
// keeps the markers on its boundary faces (.face), so the parts come through as patches.
// Only the nodes some facet uses are listed (in their order in the surface): TetGen's -p
// inserts every listed node, so an unused one would become a point inside the volume mesh.
void write_smesh(const IndexedSoup& s, Output& out)
{
    constexpr std::uint32_t unused = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> id(s.positions.size(), unused);
    for (const auto& t : s.triangles)
        for (const std::uint32_t v : t)
            id[v] = 0;
    std::uint32_t used = 0;
    for (auto& i : id)
        if (i != unused)
            i = used++;
    out.put("# written by surfmend: nodes\n");
    out.put_uint(used);
    out.put(" 3 0 0\n");
    for (std::size_t i = 0; i < s.positions.size(); ++i)
    {
        if (id[i] == unused)
            continue;
        out.put_uint(id[i]);
        out.put(' ');
        out.put_vec(s.positions[i]);
        out.put('\n');
    }
    out.put("# facets, boundary marker = part + 1\n");
    out.put_uint(s.triangles.size());
    out.put(" 1\n");
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
    {
        out.put('3');
        for (const std::uint32_t v : s.triangles[f])
        {
            out.put(' ');
            out.put_uint(id[v]);
        }
        out.put(' ');
        out.put_uint(std::uint64_t(s.part_of(f)) + 1);
        out.put('\n');
    }
    out.put("# holes\n0\n# regions\n0\n");
}

} // namespace

WriteFormat write_format_from_path(const std::string& path)
{
    const std::string p = lower(path);
    const auto slash = p.find_last_of('/');
    const auto dot = p.find_last_of('.');
    const std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : p.substr(dot);
    if (ext == ".stl")
        return WriteFormat::StlBinary;
    if (ext == ".obj")
        return WriteFormat::Obj;
    if (ext == ".ply")
        return WriteFormat::PlyBinary;
    if (ext == ".off")
        return WriteFormat::Off;
    if (ext == ".msh")
        return WriteFormat::Msh;
    if (ext == ".smesh")
        return WriteFormat::TetgenSmesh;
    throw InvalidInput("write_model: " + path + ": unknown output extension '" + ext +
                       "' (expected .stl, .obj, .ply, .off, .msh or .smesh)");
}

void write_model(const IndexedSoup& surface, const std::string& path, const WriteOptions& options)
{
    const WriteFormat format = options.format == WriteFormat::Auto ? write_format_from_path(path) : options.format;
    validate(surface, format, options);
    if (!options.force)
    {
        for (const std::string& p : options.protected_paths)
            if (!p.empty() && same_file(p, path))
                throw IoError(path + ": refusing to overwrite a protected input file (use force to override)");
    }
    std::error_code ec;
    if (fs::is_directory(path, ec))
        throw IoError(path + ": is a directory");

    TempFile tmp(path);
    Output out(tmp.fd(), path);
    switch (format)
    {
    case WriteFormat::StlBinary:
        write_stl_binary(surface, out, options);
        break;
    case WriteFormat::StlAscii:
        write_stl_ascii(surface, out);
        break;
    case WriteFormat::Obj:
        write_obj(surface, out);
        break;
    case WriteFormat::PlyBinary:
        write_ply(surface, out, true);
        break;
    case WriteFormat::PlyAscii:
        write_ply(surface, out, false);
        break;
    case WriteFormat::Off:
        write_off(surface, out);
        break;
    case WriteFormat::Msh:
        write_msh(surface, out);
        break;
    case WriteFormat::TetgenSmesh:
        write_smesh(surface, out);
        break;
    case WriteFormat::Auto:
        break;
    }
    out.flush();
    tmp.commit();
}

} // namespace engine
