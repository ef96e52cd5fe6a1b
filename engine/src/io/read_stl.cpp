// STL, binary and ASCII. Binary vs ASCII is decided by size (84 + 50 n) and content, never by
// the header text alone: CAD tools write binary files whose header starts with "solid".
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <numeric>

#include <glm/geometric.hpp>

#include <unistd.h>

#include "detail/read_common.h"

namespace engine::io_detail {

namespace {

constexpr std::uint64_t header_bytes = 84;
constexpr std::uint64_t facet_bytes = 50;
constexpr std::size_t chunk_facets = 20000; // 1 MB of file per read()

std::uint32_t le32(const char* p)
{
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    if constexpr (std::endian::native == std::endian::big)
        v = __builtin_bswap32(v);
    return v;
}

//! Checks the header count against the size and the limits; returns how many facets to read.
std::uint64_t plan_binary(std::string_view head, std::uint64_t size, const ReadContext& ctx, Warnings& warnings)
{
    const std::uint64_t claimed = le32(head.data() + 80);
    const std::uint64_t fit = (size - header_bytes) / facet_bytes;
    const std::uint64_t extra = (size - header_bytes) % facet_bytes;
    const std::uint64_t limit = ctx.options.max_elements;
    if (claimed > limit)
        fail(ctx, "binary STL header claims " + num(claimed) + " facets, more than the limit of " + num(limit) +
                      " (ReadOptions::max_elements); the file holds at most " + num(fit));
    if (fit > limit)
        fail(ctx, "binary STL holds " + num(fit) + " facets, more than the limit of " + num(limit) +
                      " (ReadOptions::max_elements)");
    if (fit == 0)
    {
        if (claimed == 0)
            fail(ctx, "no facets (binary STL header count is 0)");
        fail(ctx, "truncated binary STL: the header claims " + num(claimed) + " facets but only " +
                      num(size - header_bytes) + " bytes follow the 84-byte header (a facet is 50 bytes)");
    }
    if (claimed != fit)
        warnings.once("binary STL header claims " + num(claimed) + " facets but the file size (" + num(size) +
                      " bytes) holds " + num(fit) + "; read " + num(fit));
    else if (extra != 0)
        warnings.once(num(extra) + " bytes after the last binary STL facet ignored");
    return fit;
}

//! Decodes 50-byte records straight into soup.points (reserved beforehand). Facets with a non-finite
//! coordinate are dropped; from the first such facet on, source_facet is kept explicitly.
class BinaryDecoder
{
public:
    BinaryDecoder(TriangleSoup& soup, Warnings& warnings) : soup_(soup), warnings_(warnings) {}

    void decode(const char* data, std::size_t count)
    {
        for (std::size_t i = 0; i < count; ++i, ++seen_)
        {
            const char* r = data + i * facet_bytes;
            float f[12];
            std::memcpy(f, r, sizeof f);
            if constexpr (std::endian::native == std::endian::big)
            {
                for (float& x : f)
                    x = std::bit_cast<float>(__builtin_bswap32(std::bit_cast<std::uint32_t>(x)));
            }
            bool finite = true;
            for (int k = 3; k < 12; ++k)
                finite &= std::isfinite(f[k]);
            if (!finite)
            {
                warnings_.count("facets with NaN/Inf coordinates dropped", seen_);
                if (!explicit_source_)
                {
                    soup_.source_facet.resize(kept_);
                    std::iota(soup_.source_facet.begin(), soup_.source_facet.end(), 0u);
                    explicit_source_ = true;
                }
                continue;
            }
            const Vec3 a(f[3], f[4], f[5]);
            const Vec3 b(f[6], f[7], f[8]);
            const Vec3 c(f[9], f[10], f[11]);
            // Capacity was reserved for every facet: these never reallocate.
            soup_.points.push_back(a);
            soup_.points.push_back(b);
            soup_.points.push_back(c);
            if (f[0] == 0.0f && f[1] == 0.0f && f[2] == 0.0f)
            {
                ++soup_.normals_zero;
            }
            else
            {
                const Vec3 w = glm::cross(b - a, c - a);
                if ((w.x != 0.0 || w.y != 0.0 || w.z != 0.0) &&
                    double(f[0]) * w.x + double(f[1]) * w.y + double(f[2]) * w.z < 0.0)
                    ++soup_.normal_flips;
            }
            if (explicit_source_)
                soup_.source_facet.push_back(static_cast<std::uint32_t>(seen_));
            ++kept_;
        }
    }

    std::size_t kept() const { return kept_; }
    std::size_t seen() const { return seen_; }

private:
    TriangleSoup& soup_;
    Warnings& warnings_;
    std::size_t kept_ = 0;
    std::size_t seen_ = 0;
    bool explicit_source_ = false;
};

void start_binary(std::uint64_t n, const ReadContext& ctx, TriangleSoup& soup)
{
    soup.format = "stl-binary";
    soup.source_facets = n;
    const std::size_t points = 3 * static_cast<std::size_t>(n);
    reserve_huge(soup.points, points); // filled by push_back: no zeroing pass over 72 B a facet
    soup.part_names = {stem_of(ctx.name)};
}

void finish_binary(const BinaryDecoder& dec, const ReadContext& ctx, Warnings& warnings)
{
    // No shrink_to_fit: it would copy, doubling the peak, to save only the dropped facets.
    if (dec.kept() == 0)
        fail(ctx, "no facets (" + warnings.first() + ")");
}

// ------------------------------------------------------------------------------------ ASCII

bool parse_vec3(TextCursor& cur, Vec3& v)
{
    // Peek first, so a short vertex line does not swallow the keyword after it.
    double x[3];
    for (int k = 0; k < 3; ++k)
    {
        if (!parse_double(cur.peek(), x[k]))
            return false;
        cur.next();
    }
    v = Vec3(x[0], x[1], x[2]);
    return true;
}

void read_stl_ascii(std::string_view text, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    soup.format = "stl-ascii";
    SoupBuilder builder(soup, warnings, ctx);
    // A facet takes at least ~64 bytes of text: an upper bound, so the points never move.
    builder.reserve(3 * (text.size() / 64 + 1), 0);
    TextCursor cur(text);
    Ticker ticker(ctx);
    const std::string default_name = stem_of(ctx.name);

    bool in_solid = false;
    bool seen_solid = false;
    std::string solid_name;
    std::uint32_t part = 0;
    std::uint64_t facet = 0;
    std::vector<Vec3> loop;
    std::vector<std::uint32_t> corners;

    auto open_solid = [&](std::string_view name) {
        if (seen_solid)
            ++part;
        solid_name.assign(name);
        soup.part_names.push_back(name.empty() ? default_name : std::string(name));
        in_solid = true;
        seen_solid = true;
    };

    for (;;)
    {
        const std::string_view tok = cur.next();
        if (tok.empty())
            break;
        if (iequals(tok, "solid"))
        {
            if (in_solid)
                warnings.count("solids without endsolid", part, "solid");
            open_solid(cur.rest_of_line());
        }
        else if (iequals(tok, "endsolid"))
        {
            const std::string_view name = cur.rest_of_line();
            if (!in_solid)
                warnings.count("endsolid lines without a solid", cur.line() - 1, "line");
            else if (!name.empty() && name != solid_name)
                warnings.count("solids whose endsolid name differs from the solid name", part, "solid");
            in_solid = false;
        }
        else if (iequals(tok, "facet"))
        {
            if (!in_solid)
            {
                warnings.count("facets outside a solid (missing 'solid' line)", facet);
                open_solid({});
            }
            ticker.step(cur.offset());
            Vec3 normal(0.0);
            bool have_normal = false;
            if (iequals(cur.peek(), "normal"))
            {
                cur.next();
                have_normal = parse_vec3(cur, normal);
            }
            if (!have_normal)
                warnings.count("facets without a complete normal", facet);
            if (iequals(cur.peek(), "outer"))
            {
                cur.next();
                if (iequals(cur.peek(), "loop"))
                    cur.next();
            }
            loop.clear();
            bool malformed = false;
            while (iequals(cur.peek(), "vertex"))
            {
                cur.next();
                Vec3 v;
                if (parse_vec3(cur, v))
                    loop.push_back(v);
                else
                    malformed = true;
            }
            bool terminated = true;
            if (iequals(cur.peek(), "endloop"))
                cur.next();
            else
                terminated = false;
            if (iequals(cur.peek(), "endfacet"))
                cur.next();
            else
                terminated = false;
            if (!terminated)
            {
                if (cur.at_end())
                    warnings.once("the file ends inside facet " + num(facet) + " (truncated?)");
                else
                    warnings.count("facets without endloop/endfacet", facet);
            }

            if (malformed)
            {
                warnings.count("facets with a malformed vertex line dropped", facet);
            }
            else if (loop.size() < 3)
            {
                // Their vertices are not kept either: no facet could refer to them.
                warnings.count("facets with fewer than 3 vertices dropped", facet);
            }
            else
            {
                if (loop.size() > 3)
                    warnings.count("facets with more than 3 vertices fan-triangulated", facet);
                if (soup.points.size() + loop.size() > 0xfffffff0u)
                    fail(ctx, "too many vertices for 32-bit indices");
                corners.clear();
                for (const Vec3& v : loop)
                {
                    corners.push_back(static_cast<std::uint32_t>(soup.points.size()));
                    builder.add_point(v);
                }
                builder.add_polygon(corners.data(), corners.size(), part, static_cast<std::uint32_t>(facet));
                if (have_normal && is_finite(loop[0]) && is_finite(loop[1]) && is_finite(loop[2]))
                {
                    if (normal.x == 0.0 && normal.y == 0.0 && normal.z == 0.0)
                    {
                        ++soup.normals_zero;
                    }
                    else
                    {
                        const Vec3 w = glm::cross(loop[1] - loop[0], loop[2] - loop[0]);
                        if ((w.x != 0.0 || w.y != 0.0 || w.z != 0.0) && glm::dot(normal, w) < 0.0)
                            ++soup.normal_flips;
                    }
                }
            }
            ++facet;
            if (facet > ctx.options.max_elements)
                fail(ctx, "more than " + num(ctx.options.max_elements) + " facets (ReadOptions::max_elements)");
        }
        else
        {
            if (!seen_solid)
                fail(ctx, "not an ASCII STL: expected 'solid' at line " + num(cur.line()) + ", found '" +
                              std::string(tok.substr(0, 40)) + "'");
            // A stray keyword or an exporter's extension line ("color ..."): skip the whole line.
            warnings.count("unexpected lines skipped", cur.line(), "line");
            cur.rest_of_line();
        }
    }
    if (!seen_solid)
        fail(ctx, "not an ASCII STL: no 'solid' line");
    if (in_solid)
        warnings.once("missing 'endsolid' at the end of the file");
    soup.source_facets = facet;
    builder.finish();
}

} // namespace

StlKind classify_stl(std::string_view head, std::uint64_t size, const ReadContext& ctx)
{
    if (size >= header_bytes && size == header_bytes + facet_bytes * std::uint64_t(le32(head.data() + 80)))
        return StlKind::Binary;
    const bool solid = istarts_with(trim(head), "solid");
    if (!solid)
    {
        if (size >= header_bytes)
            return StlKind::Binary; // a count that lies, or padding: plan_binary() says which
        fail(ctx, "not an STL file: " + num(size) +
                      " bytes is shorter than a binary STL header (84 bytes) and the text does not start "
                      "with 'solid'");
    }
    // Text STL never holds a NUL byte; binary data nearly always does (counts, small floats).
    if (size >= header_bytes + facet_bytes && head.find('\0') != std::string_view::npos)
        return StlKind::Binary;
    return StlKind::Ascii;
}

void read_stl_memory(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    const std::string_view head = bytes.substr(0, 1024);
    if (classify_stl(head, bytes.size(), ctx) == StlKind::Ascii)
    {
        read_stl_ascii(bytes, ctx, soup, warnings);
        return;
    }
    const std::uint64_t n = plan_binary(head, bytes.size(), ctx, warnings);
    start_binary(n, ctx, soup);
    BinaryDecoder dec(soup, warnings);
    Ticker ticker(ctx);
    for (std::uint64_t done = 0; done < n;)
    {
        const std::size_t take = static_cast<std::size_t>(std::min<std::uint64_t>(chunk_facets, n - done));
        ticker.update(header_bytes + done * facet_bytes);
        dec.decode(bytes.data() + header_bytes + done * facet_bytes, take);
        done += take;
    }
    finish_binary(dec, ctx, warnings);
}

void read_stl_binary_fd(int fd, std::uint64_t file_size, std::string_view head, const ReadContext& ctx,
                        TriangleSoup& soup, Warnings& warnings)
{
    const std::uint64_t n = plan_binary(head, file_size, ctx, warnings);
    start_binary(n, ctx, soup);
    BinaryDecoder dec(soup, warnings);
    Ticker ticker(ctx);
    std::vector<char> buffer(chunk_facets * facet_bytes);
    for (std::uint64_t done = 0; done < n;)
    {
        const std::size_t take = static_cast<std::size_t>(std::min<std::uint64_t>(chunk_facets, n - done));
        const std::uint64_t offset = header_bytes + done * facet_bytes;
        ticker.update(offset);
        std::size_t got = 0;
        while (got < take * facet_bytes)
        {
            const ssize_t r = ::pread(fd, buffer.data() + got, take * facet_bytes - got,
                                      static_cast<off_t>(offset + got));
            if (r < 0 && errno == EINTR)
                continue;
            if (r < 0)
                fail(ctx, std::string("read error: ") + std::strerror(errno));
            if (r == 0)
                break;
            got += static_cast<std::size_t>(r);
        }
        const std::size_t facets = got / facet_bytes;
        dec.decode(buffer.data(), facets);
        done += facets;
        if (facets < take)
        {
            // The file shrank since stat(): keep what was there.
            warnings.once("the file ended after " + num(done) + " of " + num(n) + " facets while reading");
            break;
        }
    }
    finish_binary(dec, ctx, warnings);
}

} // namespace engine::io_detail
