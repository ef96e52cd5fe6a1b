// OFF (Geomview): "[ST][C][N]OFF", counts, one vertex per line (the first 3 numbers; colours or
// normals after them are ignored), then faces "k i1 .. ik [colour]". Like meshstats, vertices are
// read line by line and a face may continue on the next lines until its k indices are read.
#include <limits>

#include "detail/read_common.h"

namespace engine::io_detail {

void read_off(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    soup.format = "off";
    SoupBuilder builder(soup, warnings, ctx);
    Ticker ticker(ctx);
    LineCursor lines(bytes, '#');

    std::string_view line;
    if (!lines.next(line))
        fail(ctx, "not an OFF file: no header");
    std::string_view rest = line;
    const std::string_view magic = next_word(rest);
    const auto at = magic.find("OFF");
    if (at == std::string_view::npos)
        fail(ctx, "not an OFF file: the first line does not start with OFF");
    const std::string_view prefix = magic.substr(0, at);
    if (prefix.find_first_not_of("STCN") != std::string_view::npos)
        fail(ctx, "unsupported OFF variant '" + std::string(magic) + "' (only [ST][C][N]OFF, 3D)");
    if (iequals(trim(rest).substr(0, 6), "BINARY"))
        fail(ctx, "binary OFF is not supported");

    // The counts may follow on the header line, even glued to "OFF".
    std::string_view counts_text = magic.substr(at + 3);
    std::string counts_buf;
    if (!counts_text.empty() || !trim(rest).empty())
    {
        counts_buf = std::string(counts_text) + " " + std::string(rest);
    }
    else
    {
        if (!lines.next(line))
            fail(ctx, "truncated OFF file: no vertex/face counts");
        counts_buf.assign(line);
    }
    std::string_view counts = counts_buf;
    std::int64_t nv = 0, nf = 0;
    if (!parse_int(next_word(counts), nv) || !parse_int(next_word(counts), nf) || nv < 0 || nf < 0)
        fail(ctx, "OFF header: vertex and face counts expected at line " + num(lines.line()));
    const std::uint64_t limit = ctx.options.max_elements;
    if (std::uint64_t(nv) > limit || std::uint64_t(nf) > limit)
        fail(ctx, "OFF header claims " + num(std::uint64_t(nv)) + " vertices and " + num(std::uint64_t(nf)) +
                      " faces, more than the limit of " + num(limit) + " (ReadOptions::max_elements)");
    if (std::uint64_t(nv) >= 0xfffffff0u)
        fail(ctx, "too many vertices for 32-bit indices");
    // Each vertex line needs at least 6 bytes ("0 0 0\n"): a lying header cannot make us reserve more.
    builder.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(std::uint64_t(nv), lines.left() / 6 + 1)),
                    static_cast<std::size_t>(std::min<std::uint64_t>(std::uint64_t(nf), lines.left() / 8 + 1)));

    for (std::int64_t i = 0; i < nv; ++i)
    {
        if (!lines.next(line))
            fail(ctx, "truncated OFF file: the header declares " + num(std::uint64_t(nv)) +
                          " vertices but the file ends after " + num(std::uint64_t(i)));
        ticker.step(lines.offset());
        double x[3];
        bool ok = true;
        for (double& c : x)
            ok = ok && parse_double(next_word(line), c);
        if (!ok)
        {
            warnings.count("malformed vertex lines (read as NaN)", lines.line(), "line");
            x[0] = x[1] = x[2] = std::numeric_limits<double>::quiet_NaN();
        }
        builder.add_point(Vec3(x[0], x[1], x[2]));
    }

    std::vector<std::uint32_t> poly;
    std::int64_t faces = 0;
    std::int64_t need = -1;
    while (faces < nf && lines.next(line))
    {
        ticker.step(lines.offset());
        std::string_view t = line;
        for (std::string_view w = next_word(t); !w.empty() && faces < nf; w = next_word(t))
        {
            if (need < 0)
            {
                std::int64_t k = 0;
                if (!parse_int(w, k) || k < 0)
                {
                    warnings.count("malformed face lines skipped", lines.line(), "line");
                    break;
                }
                need = k;
                poly.clear();
            }
            else
            {
                std::int64_t i = 0;
                poly.push_back(parse_int(w, i) && i >= 0 && i < nv ? static_cast<std::uint32_t>(i) : invalid_id);
            }
            if (static_cast<std::int64_t>(poly.size()) == need)
            {
                builder.add_polygon(poly.data(), poly.size(), 0, static_cast<std::uint32_t>(faces));
                ++faces;
                need = -1;
                break; // the rest of the line is a colour
            }
        }
    }
    if (need >= 0)
        warnings.once("the file ends inside face " + num(std::uint64_t(faces)) + " (truncated?)");
    if (faces < nf)
        warnings.once("the OFF header declares " + num(std::uint64_t(nf)) + " faces but the file holds " +
                      num(std::uint64_t(faces)));
    soup.source_facets = static_cast<std::uint64_t>(faces);
    builder.finish();
}

} // namespace engine::io_detail
