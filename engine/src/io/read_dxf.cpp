// ASCII DXF: only 3DFACE entities are read (corners in groups 10/20/30 .. 13/23/33, layer in
// group 8 -> part). A 4th corner equal to the 3rd makes a triangle, otherwise the quad is split
// into (0,1,2) and (0,2,3) as AutoCAD draws it.
#include <cstring>
#include <unordered_map>

#include "detail/read_common.h"

namespace engine::io_detail {

namespace {

class DxfLines
{
public:
    explicit DxfLines(std::string_view text) : p_(text.data()), end_(text.data() + text.size()), begin_(p_) {}
    bool next(std::string_view& line)
    {
        if (p_ >= end_)
            return false;
        const char* nl = static_cast<const char*>(std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_)));
        const char* e = nl ? nl : end_;
        line = trim(std::string_view(p_, static_cast<std::size_t>(e - p_)));
        p_ = nl ? nl + 1 : end_;
        ++line_;
        return true;
    }
    std::size_t line() const { return line_; }
    std::uint64_t offset() const { return static_cast<std::uint64_t>(p_ - begin_); }

private:
    const char* p_;
    const char* end_;
    const char* begin_;
    std::size_t line_ = 0;
};

//! One 3DFACE being collected: which of the 12 coordinate groups were present.
struct Face
{
    double c[4][3] = {};
    unsigned mask = 0; // bit 3 * corner + axis
    bool malformed = false;
    std::string layer = "0";
    std::size_t line = 0;
};

} // namespace

void read_dxf(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    soup.format = "dxf";
    if (bytes.substr(0, 18) == "AutoCAD Binary DXF")
        fail(ctx, "binary DXF is not supported (save as ASCII DXF)");
    SoupBuilder builder(soup, warnings, ctx);
    Ticker ticker(ctx);
    DxfLines lines(bytes);
    std::unordered_map<std::string, std::uint32_t> layers;
    std::uint64_t faces = 0;
    std::uint64_t other_surfaces = 0;
    bool in_face = false;
    bool saw_eof = false;
    Face face;
    const std::uint64_t limit = ctx.options.max_elements;

    auto close_face = [&]() {
        in_face = false;
        const std::uint64_t index = faces++;
        if (faces > limit)
            fail(ctx, "more than " + num(limit) + " 3DFACE entities (ReadOptions::max_elements)");
        if (face.malformed)
        {
            warnings.count("3DFACE entities with a malformed coordinate skipped", face.line, "line");
            return;
        }
        if ((face.mask & 0x1ffu) != 0x1ffu || ((face.mask >> 9) != 0 && (face.mask >> 9) != 7))
        {
            warnings.count("3DFACE entities with missing coordinate groups skipped", face.line, "line");
            return;
        }
        bool quad = (face.mask >> 9) == 7;
        if (!quad)
            warnings.count("3DFACE entities without a 4th corner read as triangles", face.line, "line");
        else if (face.c[3][0] == face.c[2][0] && face.c[3][1] == face.c[2][1] && face.c[3][2] == face.c[2][2])
            quad = false;
        const auto [it, inserted] = layers.emplace(face.layer, static_cast<std::uint32_t>(soup.part_names.size()));
        if (inserted)
            soup.part_names.push_back(face.layer);
        const auto base = static_cast<std::uint32_t>(soup.points.size());
        if (base > 0xfffffff0u)
            fail(ctx, "too many vertices for 32-bit indices");
        const int n = quad ? 4 : 3;
        std::uint32_t corners[4];
        for (int k = 0; k < n; ++k)
        {
            builder.add_point(Vec3(face.c[k][0], face.c[k][1], face.c[k][2]));
            corners[k] = base + static_cast<std::uint32_t>(k);
        }
        builder.add_polygon(corners, static_cast<std::size_t>(n), it->second, static_cast<std::uint32_t>(index));
    };

    std::string_view code_line, value;
    while (lines.next(code_line))
    {
        ticker.step(lines.offset());
        if (code_line.empty() && lines.offset() >= bytes.size())
            break; // a final newline
        std::int64_t code = 0;
        if (!parse_int(code_line, code))
            fail(ctx, "line " + num(lines.line()) + ": DXF group code expected, found '" +
                          std::string(code_line.substr(0, 40)) + "' (not an ASCII DXF file?)");
        if (!lines.next(value))
        {
            warnings.once("the file ends after group code " + std::to_string(code) + " at line " + num(lines.line()) +
                          " (truncated?)");
            break;
        }
        if (code == 0)
        {
            if (in_face)
                close_face();
            if (value == "3DFACE")
            {
                in_face = true;
                face = Face{};
                face.line = lines.line();
            }
            else if (value == "EOF")
            {
                saw_eof = true;
                break;
            }
            else if (value == "POLYLINE" || value == "MESH" || value == "3DSOLID" || value == "BODY" ||
                     value == "REGION" || value == "SURFACE" || value == "POLYFACE")
            {
                ++other_surfaces;
            }
            continue;
        }
        if (!in_face)
            continue;
        if (code == 8)
        {
            face.layer.assign(value);
            continue;
        }
        if (code >= 10 && code <= 33 && code % 10 <= 3)
        {
            const int axis = static_cast<int>(code / 10) - 1;
            const int corner = static_cast<int>(code % 10);
            double v = 0.0;
            if (!parse_double(value, v))
                face.malformed = true;
            face.c[corner][axis] = v;
            face.mask |= 1u << (3 * corner + axis);
        }
    }
    if (in_face)
        close_face();
    if (!saw_eof)
        warnings.once("no EOF marker at the end of the DXF file (truncated?)");
    if (other_surfaces > 0)
        warnings.once(num(other_surfaces) +
                      " POLYLINE/MESH/3DSOLID/... entities ignored (only 3DFACE entities are read)");
    soup.source_facets = faces;
    if (faces == 0)
        fail(ctx, "no 3DFACE entities" +
                      (other_surfaces > 0 ? " (" + num(other_surfaces) + " unsupported surface entities)" : std::string()));
    builder.finish();
}

} // namespace engine::io_detail
