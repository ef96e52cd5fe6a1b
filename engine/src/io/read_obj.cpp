// Wavefront OBJ: `v` and `f` records (a, a/b, a/b/c, a//c, negative = relative), `o`/`g` -> parts,
// `\` line continuations. Everything else (vt, vn, l, usemtl, ...) is ignored.
#include <algorithm>
#include <cstring>
#include <limits>
#include <unordered_map>

#include "detail/read_common.h"

namespace engine::io_detail {

void read_obj(std::string_view bytes, const ReadContext& ctx, TriangleSoup& soup, Warnings& warnings)
{
    soup.format = "obj";
    SoupBuilder builder(soup, warnings, ctx);
    Ticker ticker(ctx);

    // Faces are resolved after the whole file is read: a positive index may name a vertex that
    // comes later in the file (readers such as meshstats accept that).
    std::vector<std::uint32_t> corners;
    std::vector<std::size_t> face_start;
    std::vector<std::uint32_t> face_part;

    {
        // A quick count of "v" and "f" lines sizes every vector once (no regrowth, no copies).
        std::size_t nv = 0, nf = 0;
        for (const char* q = bytes.data(); q < bytes.data() + bytes.size();)
        {
            const char* e = bytes.data() + bytes.size();
            while (q < e && (*q == ' ' || *q == '\t'))
                ++q;
            if (q + 1 < e && (q[1] == ' ' || q[1] == '\t'))
            {
                nv += *q == 'v';
                nf += *q == 'f';
            }
            q = static_cast<const char*>(std::memchr(q, '\n', static_cast<std::size_t>(e - q)));
            q = q ? q + 1 : e;
        }
        const std::size_t limit_hint = static_cast<std::size_t>(std::min<std::uint64_t>(ctx.options.max_elements, 1u << 30));
        nv = std::min(nv, limit_hint);
        nf = std::min(nf, limit_hint);
        builder.reserve(nv, nf);
        reserve_huge(corners, 3 * nf);
        reserve_huge(face_start, nf + 1);
        reserve_huge(face_part, nf);
    }

    std::unordered_map<std::string, std::uint32_t> part_ids;
    std::string object, group;
    bool part_dirty = true;
    std::uint32_t current_part = 0;
    const std::uint64_t limit = ctx.options.max_elements;

    std::string joined;
    LineCursor lines(bytes);
    std::string_view line;
    while (lines.next_raw(line))
    {
        ticker.step(lines.offset());
        while (!line.empty() && line.back() == '\r')
            line.remove_suffix(1);
        if (!line.empty() && line.back() == '\\')
        {
            // A continued line: join with the following ones (rare, so a copy is fine).
            joined.assign(line.substr(0, line.size() - 1));
            std::string_view next;
            while (lines.next_raw(next))
            {
                while (!next.empty() && next.back() == '\r')
                    next.remove_suffix(1);
                joined += ' ';
                if (!next.empty() && next.back() == '\\')
                {
                    joined.append(next.substr(0, next.size() - 1));
                    continue;
                }
                joined.append(next);
                break;
            }
            line = joined;
        }

        std::string_view rest = line;
        const std::string_view key = next_word(rest);
        if (key.empty() || key[0] == '#')
            continue;
        if (key == "v")
        {
            double x[3];
            bool ok = true;
            for (double& c : x)
                ok = ok && parse_double(next_word(rest), c);
            if (!ok)
            {
                // Kept as a NaN point so that later indices still line up; faces using it are dropped.
                warnings.count("malformed vertex lines (read as NaN)", lines.line(), "line");
                x[0] = x[1] = x[2] = std::numeric_limits<double>::quiet_NaN();
            }
            if (soup.points.size() >= limit || soup.points.size() >= 0xfffffff0u)
                fail(ctx, "more than " + num(std::min<std::uint64_t>(limit, 0xfffffff0u)) +
                              " vertices (ReadOptions::max_elements)");
            builder.add_point(Vec3(x[0], x[1], x[2]));
        }
        else if (key == "f")
        {
            if (face_start.size() >= limit)
                fail(ctx, "more than " + num(limit) + " faces (ReadOptions::max_elements)");
            if (part_dirty)
            {
                std::string name = object.empty() ? group : group.empty() ? object : object + "/" + group;
                if (name.empty())
                    name = stem_of(ctx.name);
                const auto [it, inserted] = part_ids.emplace(name, static_cast<std::uint32_t>(soup.part_names.size()));
                if (inserted)
                    soup.part_names.push_back(name);
                current_part = it->second;
                part_dirty = false;
            }
            face_start.push_back(corners.size());
            face_part.push_back(current_part);
            const auto nv = static_cast<std::int64_t>(soup.points.size());
            for (std::string_view w = next_word(rest); !w.empty(); w = next_word(rest))
            {
                std::int64_t i = 0;
                const std::string_view first = w.substr(0, w.find('/'));
                std::uint32_t id = invalid_id;
                if (parse_int(first, i))
                {
                    if (i > 0 && i <= 0xfffffff0)
                        id = static_cast<std::uint32_t>(i - 1);
                    else if (i < 0 && nv + i >= 0)
                        id = static_cast<std::uint32_t>(nv + i);
                }
                corners.push_back(id); // invalid ids make add_polygon drop the face, with a warning
            }
        }
        else if (key == "o")
        {
            object.assign(trim(rest));
            group.clear();
            part_dirty = true;
        }
        else if (key == "g")
        {
            group.assign(trim(rest));
            part_dirty = true;
        }
    }

    ticker.update(bytes.size());
    soup.source_facets = face_start.size();
    face_start.push_back(corners.size());
    for (std::size_t f = 0; f + 1 < face_start.size(); ++f)
        builder.add_polygon(corners.data() + face_start[f], face_start[f + 1] - face_start[f], face_part[f],
                            static_cast<std::uint32_t>(f));
    if (face_part.empty() && soup.points.empty())
        fail(ctx, "not an OBJ file: no 'v' or 'f' records");
    builder.finish();
}

} // namespace engine::io_detail
