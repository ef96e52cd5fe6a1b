#include "engine/repair/fill_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>
#include <utility>

#include "detail/crossing.h"
#include "detail/surface_ops.h"
#include "engine/core/error.h"
#include "engine/core/predicates.h"
#include "engine/repair/gaps.h"

namespace engine {

namespace {

using detail::edge_key;
using Pair = std::pair<std::uint32_t, std::uint32_t>;

Pair sorted(std::uint32_t a, std::uint32_t b)
{
    return {std::min(a, b), std::max(a, b)};
}

using detail::facets_cross; // detail/crossing.h, the test gaps uses

} // namespace

FillLoopResult fill_loop(const IndexedSoup& surface, std::span<const std::uint32_t> loop,
                         const FillLoopOptions& options)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "fill_loop");
    const std::size_t nv = surface.vertex_count(), nf = surface.facet_count(), m = loop.size();
    if (m < 3)
        throw InvalidInput("fill_loop: a loop needs at least three vertices");
    if (options.rings == 0)
        throw InvalidInput("fill_loop: rings must be at least 1");
    for (std::size_t i = 0; i < m; ++i)
    {
        if (loop[i] >= nv)
            throw InvalidInput("fill_loop: vertex " + std::to_string(loop[i]) + " out of range");
        if (loop[i] == loop[(i + 1) % m])
            throw InvalidInput("fill_loop: vertex " + std::to_string(loop[i]) + " twice in a row");
    }
    // The facet on each loop edge, and its direction along the loop (validated first: pure).
    std::unordered_map<std::uint64_t, std::uint32_t> edge_index; // loop edge -> i
    for (std::size_t i = 0; i < m; ++i)
        edge_index.emplace(edge_key(loop[i], loop[(i + 1) % m]), static_cast<std::uint32_t>(i));
    std::vector<std::uint32_t> beside(m, invalid_id), uses(m, 0);
    std::vector<char> forward(m, 0); // the facet beside edge i runs loop[i] -> loop[i+1]
    for (std::size_t f = 0; f < nf; ++f)
    {
        const Tri& t = surface.triangles[f];
        for (std::size_t c = 0; c < 3; ++c)
        {
            const auto it = edge_index.find(edge_key(t[c], t[(c + 1) % 3]));
            if (it == edge_index.end())
                continue;
            const std::uint32_t i = it->second;
            ++uses[i];
            beside[i] = static_cast<std::uint32_t>(f);
            forward[i] = t[c] == loop[i];
        }
    }
    for (std::size_t i = 0; i < m; ++i)
        if (uses[i] != 1)
            throw InvalidInput("fill_loop: edge " + std::to_string(loop[i]) + "-" + std::to_string(loop[(i + 1) % m]) +
                               " is used by " + std::to_string(uses[i]) + " facets, not a boundary edge");

    FillLoopResult out;
    StageReport& report = out.report;
    report.stage = "fill_loop";
    auto finish = [&]() -> FillLoopResult {
        report.set_count("loop_nodes", static_cast<double>(m));
        report.set_count("facets_added", static_cast<double>(out.facets.size()));
        report.set_count("vertices_added", static_cast<double>(out.new_positions.size()));
        report.set_count("fold_check_passed", out.fold_check_passed ? 1.0 : 0.0);
        report.set_count("crossing_check_passed", out.crossing_check_passed ? 1.0 : 0.0);
        if (!out.filled())
        {
            auto& open = detail::element_set(report.flagged, "hole_left_open", ElementType::Vertex,
                                             "the loop, left open: " + out.why_not);
            open.ids.assign(loop.begin(), loop.end());
            open.offsets = {0, static_cast<std::uint32_t>(m)};
        }
        report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return std::move(out);
    };

    // The rings of facets around the loop's vertices, as a small surface (loop vertices first).
    std::vector<char> near(nv, 0), in_patch(nf, 0);
    for (const auto v : loop)
        near[v] = 1;
    for (std::size_t ring = 0; ring < options.rings; ++ring)
    {
        for (std::size_t f = 0; f < nf; ++f)
            for (const auto v : surface.triangles[f])
                in_patch[f] = in_patch[f] || near[v];
        for (std::size_t f = 0; f < nf; ++f)
            if (in_patch[f])
                for (const auto v : surface.triangles[f])
                    near[v] = 1;
    }
    IndexedSoup patch;
    std::vector<std::uint32_t> local(nv, invalid_id), global, patch_facet;
    auto local_of = [&](std::uint32_t v) {
        if (local[v] == invalid_id)
        {
            local[v] = static_cast<std::uint32_t>(global.size());
            global.push_back(v);
            patch.positions.push_back(surface.positions[v]);
        }
        return local[v];
    };
    for (const auto v : loop)
        local_of(v);
    for (std::size_t f = 0; f < nf; ++f)
        if (in_patch[f])
        {
            const Tri& t = surface.triangles[f];
            patch.triangles.push_back({local_of(t[0]), local_of(t[1]), local_of(t[2])});
            patch_facet.push_back(static_cast<std::uint32_t>(f));
        }
    report.set_count("patch_facets", static_cast<double>(patch.triangles.size()));

    GapOptions gap;
    gap.merge_nodes = false;  // the loop is filled as it is
    gap.close_cracks = false;
    gap.crack_ratio = 0.0;    // every loop a hole
    gap.refine = options.refine;
    gap.max_dp_nodes = options.max_dp_nodes;
    const GapResult filled = fill_gaps(patch, gap);

    // The stage's output keeps the patch's vertices in place (no merging) and appends its own.
    auto patch_vertex = [&](std::uint32_t v) -> std::uint32_t {
        if (v < patch.positions.size() && v < filled.surface.positions.size() &&
            filled.surface.positions[v] == patch.positions[v])
            return v;
        return invalid_id;
    };
    std::vector<Pair> loop_edges;
    for (std::size_t i = 0; i < m; ++i)
        loop_edges.push_back(sorted(local[loop[i]], local[loop[(i + 1) % m]]));
    std::sort(loop_edges.begin(), loop_edges.end());
    // The edges used once by the stage's facets \p ids, in patch ids, sorted.
    auto single_edges = [&](const std::vector<std::uint32_t>& ids) {
        std::vector<Pair> used;
        for (const auto f : ids)
        {
            const Tri& t = filled.surface.triangles[f];
            for (std::size_t c = 0; c < 3; ++c)
            {
                const std::uint32_t a = patch_vertex(t[c]), b = patch_vertex(t[(c + 1) % 3]);
                if (a != invalid_id && b != invalid_id)
                    used.push_back(sorted(a, b));
            }
        }
        std::sort(used.begin(), used.end());
        std::vector<Pair> single;
        for (std::size_t i = 0; i < used.size();)
        {
            std::size_t j = i + 1;
            while (j < used.size() && used[j] == used[i])
                ++j;
            if (j - i == 1)
                single.push_back(used[i]);
            i = j;
        }
        return single;
    };
    // The fills on the loop: those outlined by part of it, together outlined by all of it.
    std::vector<std::uint32_t> chosen;
    if (const ElementSet* fills = filled.report.find_changed("hole_fill"))
        for (std::size_t g = 0; g < fills->item_count(); ++g)
        {
            std::vector<std::uint32_t> ids;
            if (fills->offsets.empty())
                ids = {fills->ids[g]};
            else
                ids.assign(fills->ids.begin() + fills->offsets[g], fills->ids.begin() + fills->offsets[g + 1]);
            const std::vector<Pair> outline = single_edges(ids);
            if (!ids.empty() && std::includes(loop_edges.begin(), loop_edges.end(), outline.begin(), outline.end()))
                chosen.insert(chosen.end(), ids.begin(), ids.end());
        }
    if (chosen.empty() || single_edges(chosen) != loop_edges)
    {
        const double fold = filled.report.count("fills_refused_fold");
        const double cross = filled.report.count("fills_refused_crossing");
        out.fold_check_passed = !(fold > 0.0);
        out.crossing_check_passed = !(cross > 0.0);
        out.why_not = fold > 0.0    ? "every fill folded back onto the facets beside the loop (a sheet's rim)"
                      : cross > 0.0 ? "every fill crossed the surface around the loop"
                                    : "the gap filler gave no fill outlined by the loop";
        return finish();
    }

    // Map back: the patch's vertices to the surface's, the stage's new ones appended.
    std::map<std::uint32_t, std::uint32_t> added;
    for (const auto f : chosen)
    {
        Tri t = filled.surface.triangles[f];
        for (auto& v : t)
        {
            const std::uint32_t p = patch_vertex(v);
            if (p != invalid_id)
            {
                v = global[p];
                continue;
            }
            auto [it, fresh] = added.emplace(v, static_cast<std::uint32_t>(nv + out.new_positions.size()));
            if (fresh)
                out.new_positions.push_back(filled.surface.positions[v]);
            v = it->second;
        }
        out.facets.push_back(t);
    }
    auto P = [&](std::uint32_t v) -> const Vec3& { return v < nv ? surface.positions[v] : out.new_positions[v - nv]; };

    // Orientation: across each loop edge the fill runs opposite to the facet beside it.
    std::size_t agree = 0, disagree = 0;
    std::vector<std::uint32_t> on_edge(out.facets.size(), invalid_id); // a loop edge of facet k
    for (std::size_t k = 0; k < out.facets.size(); ++k)
    {
        const Tri& t = out.facets[k];
        for (std::size_t c = 0; c < 3; ++c)
        {
            const auto it = edge_index.find(edge_key(t[c], t[(c + 1) % 3]));
            if (it == edge_index.end())
                continue;
            const std::uint32_t i = it->second;
            const bool along = t[c] == loop[i]; // the fill runs loop[i] -> loop[i+1]
            (along != static_cast<bool>(forward[i]) ? agree : disagree)++;
            on_edge[k] = i;
        }
    }
    if (disagree > agree)
        for (Tri& t : out.facets)
            std::swap(t[1], t[2]);
    for (std::size_t k = 0; k < out.facets.size(); ++k)
    {
        // Part and provenance from the facet beside the fill (its loop edge's, else the first).
        const std::uint32_t i = on_edge[k] != invalid_id ? on_edge[k] : 0;
        out.like_facet.push_back(beside[i]);
    }

    // The checks, on the whole surface. Fold: the stage's 160° rule across each loop edge.
    const double cos_fold = std::cos(160.0 * std::numbers::pi / 180.0);
    auto normal = [&](const Tri& t) { return glm::cross(P(t[1]) - P(t[0]), P(t[2]) - P(t[0])); };
    std::vector<std::uint32_t> folded, crossing;
    double area = 0.0;
    for (std::size_t k = 0; k < out.facets.size(); ++k)
    {
        const Tri& t = out.facets[k];
        const Vec3 n = normal(t);
        area += 0.5 * glm::length(n);
        bool fold = false;
        for (std::size_t c = 0; c < 3 && !fold; ++c)
        {
            const auto it = edge_index.find(edge_key(t[c], t[(c + 1) % 3]));
            if (it == edge_index.end())
                continue;
            const Vec3 nb = normal(surface.triangles[beside[it->second]]);
            const double ln = glm::length(n) * glm::length(nb);
            fold = ln > 0.0 && glm::dot(n, nb) < cos_fold * ln;
        }
        if (fold)
            folded.push_back(static_cast<std::uint32_t>(k));
    }
    // Crossing: every facet of the surface whose box meets a new facet's, and the new facets
    // among themselves.
    std::vector<Box3> boxes(out.facets.size());
    Box3 all;
    for (std::size_t k = 0; k < out.facets.size(); ++k)
        for (const auto v : out.facets[k])
        {
            boxes[k].add(P(v));
            all.add(P(v));
        }
    auto overlap = [](const Box3& a, const Box3& b) {
        return !(a.min.x > b.max.x || a.max.x < b.min.x || a.min.y > b.max.y || a.max.y < b.min.y ||
                 a.min.z > b.max.z || a.max.z < b.min.z);
    };
    std::vector<char> crosses(out.facets.size(), 0);
    for (std::size_t f = 0; f < nf; ++f)
    {
        const Tri& u = surface.triangles[f];
        Box3 b;
        for (const auto v : u)
            b.add(P(v));
        if (!overlap(b, all))
            continue;
        for (std::size_t k = 0; k < out.facets.size(); ++k)
            if (!crosses[k] && overlap(b, boxes[k]) && facets_cross(P, out.facets[k], u))
                crosses[k] = 1;
    }
    for (std::size_t k = 0; k < out.facets.size(); ++k)
        for (std::size_t l = k + 1; l < out.facets.size(); ++l)
            if (overlap(boxes[k], boxes[l]) && facets_cross(P, out.facets[k], out.facets[l]))
                crosses[k] = crosses[l] = 1;
    for (std::size_t k = 0; k < out.facets.size(); ++k)
        if (crosses[k])
            crossing.push_back(static_cast<std::uint32_t>(k));
    out.fold_check_passed = folded.empty();
    out.crossing_check_passed = crossing.empty();

    auto& fill = detail::element_set(report.changed, "hole_fill", ElementType::Facet,
                                     "new facets over the loop (ids once appended to the surface)");
    for (std::size_t k = 0; k < out.facets.size(); ++k)
        fill.ids.push_back(static_cast<std::uint32_t>(nf + k));
    if (!folded.empty())
    {
        auto& set = detail::element_set(report.flagged, "fill_folded", ElementType::Facet,
                                        "new facets folded back onto the facet across a loop edge (> 160 deg)");
        for (const auto k : folded)
            set.ids.push_back(static_cast<std::uint32_t>(nf + k));
    }
    if (!crossing.empty())
    {
        auto& set = detail::element_set(report.flagged, "fill_crossing", ElementType::Facet,
                                        "new facets crossing a facet of the surface or another new facet");
        for (const auto k : crossing)
            set.ids.push_back(static_cast<std::uint32_t>(nf + k));
    }
    report.set_count("fill_area", area);
    return finish();
}

} // namespace engine
