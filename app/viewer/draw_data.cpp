#include "viewer/draw_data.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <glm/geometric.hpp>

#include "engine/core/edges.h"

namespace app {

namespace {

glm::vec3 relative(const engine::Vec3& p, const glm::dvec3& origin)
{
    return glm::vec3(p - origin);
}

//! Appends the vertex pairs of an edge set; pairs naming a missing vertex are skipped.
void append_edges(const engine::ElementSet* set, std::size_t vertex_count, DrawData& out)
{
    if (!set || set->type != engine::ElementType::Edge)
        return;
    const auto& ids = set->ids;
    for (std::size_t i = 0; i + 1 < ids.size(); i += 2)
    {
        if (ids[i] >= vertex_count || ids[i + 1] >= vertex_count)
        {
            ++out.skipped_ids;
            continue;
        }
        out.line_indices.push_back(ids[i]);
        out.line_indices.push_back(ids[i + 1]);
    }
    out.skipped_ids += ids.size() % 2;
}

//! Appends the sides of the listed facets; sides between repeated vertices are left out.
//! Facet ids out of range are skipped here and counted by flag_facets().
void append_facet_sides(const engine::ElementSet* set, const std::vector<engine::Tri>& triangles,
                        DrawData& out)
{
    if (!set || set->type != engine::ElementType::Facet)
        return;
    for (const auto f : set->ids)
    {
        if (f >= triangles.size())
            continue;
        const engine::Tri& t = triangles[f];
        for (std::size_t c = 0; c < 3; ++c)
        {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (a != b)
            {
                out.line_indices.push_back(a);
                out.line_indices.push_back(b);
            }
        }
    }
}

void flag_facets(const engine::ElementSet* set, std::uint32_t flag, DrawData& out)
{
    if (!set || set->type != engine::ElementType::Facet)
        return;
    const std::size_t facets = out.facet_count();
    for (const auto f : set->ids)
    {
        if (f >= facets)
        {
            ++out.skipped_ids;
            continue;
        }
        for (std::size_t c = 0; c < 3; ++c)
            out.corner_flags[3 * std::size_t{f} + c] |= flag;
    }
}

} // namespace

std::size_t DrawData::edge_count(EdgeKind kind) const
{
    const auto k = static_cast<std::size_t>(kind);
    return (line_offsets[k + 1] - line_offsets[k]) / 2;
}

const char* report_kind(EdgeKind kind)
{
    switch (kind)
    {
    case EdgeKind::Wire:
        return nullptr;
    case EdgeKind::Boundary:
        return "boundary_edge";
    case EdgeKind::NonManifold:
        return "nonmanifold_edge";
    case EdgeKind::Inconsistent:
        return "inconsistent_edge";
    case EdgeKind::Degenerate:
        return "degenerate_facet";
    case EdgeKind::Feature:
        return "feature_edge";
    case EdgeKind::Intersection:
        return "intersection_curve";
    case EdgeKind::StageFlagged:
        return "stage_flagged";
    case EdgeKind::StageChanged:
        return "stage_changed";
    }
    return nullptr;
}

glm::dvec3 draw_origin(const engine::IndexedSoup& surface)
{
    engine::Box3 box;
    for (const auto& t : surface.triangles)
        for (const auto v : t)
            box.add(surface.positions[v]);
    return box.empty() ? glm::dvec3(0.0) : 0.5 * (box.min + box.max);
}

void rebase(DrawData& data, const glm::dvec3& origin)
{
    const glm::vec3 shift(data.origin - origin);
    for (auto& p : data.corner_positions)
        p += shift;
    for (auto& p : data.vertex_positions)
        p += shift;
    if (data.bbox_min.x <= data.bbox_max.x)
    {
        data.bbox_min += shift;
        data.bbox_max += shift;
    }
    data.origin = origin;
}

DrawData to_draw_data(const engine::IndexedSoup& surface, const engine::StageReport* diagnosis,
                      const glm::dvec3* origin)
{
    DrawData out;
    const auto& positions = surface.positions;
    const auto& triangles = surface.triangles;

    // Box of the used vertices only: an unreferenced far-away vertex must not spoil the fit.
    engine::Box3 box;
    for (const auto& t : triangles)
        for (const auto v : t)
            box.add(positions[v]);
    if (origin)
        out.origin = *origin;
    else if (!box.empty())
        out.origin = 0.5 * (box.min + box.max);

    out.corner_flags.assign(3 * triangles.size(), 0u);
    out.corner_positions.resize(3 * triangles.size());
    out.corner_normals.resize(3 * triangles.size());
    for (std::size_t f = 0; f < triangles.size(); ++f)
        facet_corners(positions, triangles[f], out.origin, &out.corner_positions[3 * f], &out.corner_normals[3 * f]);
    if (!box.empty())
    {
        out.bbox_min = relative(box.min, out.origin);
        out.bbox_max = relative(box.max, out.origin);
    }

    out.vertex_positions.reserve(positions.size());
    for (const auto& p : positions)
        out.vertex_positions.push_back(relative(p, out.origin));

    // Wireframe: each distinct edge once, in the order of its owner (the highest facet using it,
    // then its corner): drawn after all the facets that share it.
    const engine::EdgeTable table = engine::build_edge_table(triangles, positions.size());
    {
        const std::size_t nf = triangles.size();
        std::vector<std::uint32_t> owner(table.size()); // facet * 4 + corner of the last use
        std::vector<std::uint32_t>& offsets = out.wire_facet_offsets;
        offsets.assign(nf + 1, 0u);
        for (std::size_t e = 0; e < table.size(); ++e)
        {
            std::uint32_t last = 0;
            for (std::uint32_t u = table.offsets[e]; u < table.offsets[e + 1]; ++u)
                last = std::max(last, table.uses[u]);
            owner[e] = last;
            ++offsets[engine::EdgeTable::facet(last) + 1];
        }
        for (std::size_t f = 0; f < nf; ++f)
            offsets[f + 1] += offsets[f];
        std::vector<std::uint32_t> order(table.size());
        {
            std::vector<std::uint32_t> next(offsets.begin(), offsets.end() - 1);
            for (std::uint32_t e = 0; e < table.size(); ++e)
                order[next[engine::EdgeTable::facet(owner[e])]++] = e;
        }
        // Within a facet: by corner (a facet owns at most three edges).
        for (std::size_t f = 0; f < nf; ++f)
            std::sort(order.begin() + offsets[f], order.begin() + offsets[f + 1],
                      [&](std::uint32_t x, std::uint32_t y) { return owner[x] < owner[y]; });
        out.line_indices.reserve(2 * table.size());
        for (const auto e : order)
        {
            out.line_indices.push_back(table.edges[e].v0);
            out.line_indices.push_back(table.edges[e].v1);
        }
        for (auto& o : offsets)
            o *= 2; // pairs -> indices
    }
    out.line_offsets[1] = out.line_indices.size();
    add_diagnosis_draw_data(out, surface, diagnosis);
    return out;
}

void facet_corners(const std::vector<engine::Vec3>& positions, const engine::Tri& t, const glm::dvec3& origin,
                   glm::vec3* corner_positions, glm::vec3* corner_normals)
{
    const engine::Vec3& a = positions[t[0]];
    const engine::Vec3& b = positions[t[1]];
    const engine::Vec3& c = positions[t[2]];
    // Normal in double: slivers of large CAD parts would lose it in float.
    const engine::Vec3 n = glm::cross(b - a, c - a);
    const double length = glm::length(n);
    const glm::vec3 normal = (length > 0.0 && std::isfinite(length)) ? glm::vec3(n / length) : glm::vec3(0.0f);
    for (std::size_t k = 0; k < 3; ++k)
    {
        corner_positions[k] = relative(positions[t[k]], origin);
        corner_normals[k] = normal;
    }
}

void add_diagnosis_draw_data(DrawData& out, const engine::IndexedSoup& surface, const engine::StageReport* diagnosis)
{
    const auto& positions = surface.positions;
    const auto& triangles = surface.triangles;
    out.line_indices.resize(out.line_offsets[1]);
    for (const EdgeKind kind : {EdgeKind::Boundary, EdgeKind::NonManifold, EdgeKind::Inconsistent})
    {
        if (diagnosis)
            append_edges(diagnosis->find_flagged(report_kind(kind)), positions.size(), out);
        out.line_offsets[static_cast<std::size_t>(kind) + 1] = out.line_indices.size();
    }
    if (diagnosis)
        append_facet_sides(diagnosis->find_flagged(report_kind(EdgeKind::Degenerate)), triangles, out);
    out.line_offsets[static_cast<std::size_t>(EdgeKind::Degenerate) + 1] = out.line_indices.size();
    out.line_offsets[static_cast<std::size_t>(EdgeKind::Feature) + 1] = out.line_indices.size();
    for (std::size_t k = static_cast<std::size_t>(EdgeKind::Intersection); k < edge_kind_count; ++k)
        out.line_offsets[k + 1] = out.line_indices.size();

    if (diagnosis)
    {
        flag_facets(diagnosis->find_flagged("degenerate_facet"), facet_degenerate, out);
        flag_facets(diagnosis->find_flagged("duplicate_facet"), facet_duplicate, out);
    }
}

PreviewKept preview_kept(const DrawData& previous, const DrawData& next)
{
    PreviewKept kept;
    if (previous.origin != next.origin)
        return kept;
    auto common = [](const auto& a, const auto& b) {
        const std::size_t n = std::min(a.size(), b.size());
        return static_cast<std::size_t>(std::mismatch(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(n), b.begin()).first -
                                        a.begin());
    };
    std::size_t corners = common(previous.corner_positions, next.corner_positions);
    corners = std::min(corners, common(previous.corner_normals, next.corner_normals));
    corners = std::min(corners, common(previous.corner_flags, next.corner_flags));
    if (!previous.corner_deviation.empty() || !next.corner_deviation.empty())
        corners = 0;
    kept.facets = corners / 3;
    kept.vertices = common(previous.vertex_positions, next.vertex_positions);
    const auto wire_only = [](const DrawData& d) {
        return d.line_offsets.back() == d.line_offsets[1] && d.corner_points.empty();
    };
    if (wire_only(previous) && wire_only(next))
        kept.lines = common(previous.line_indices, next.line_indices) & ~std::size_t{1};
    return kept;
}

namespace {

//! One try of cluster_lod() with \p n cells along the longest side.
LodSurface cluster_with(const engine::IndexedSoup& surface, const engine::Box3& box, const glm::dvec3& origin,
                        std::size_t cells)
{
    LodSurface out;
    out.cells = cells;
    const engine::Vec3 size = box.max - box.min;
    const double longest = std::max({size.x, size.y, size.z});
    const double cell = longest > 0.0 ? longest / static_cast<double>(cells) : 1.0;
    auto axis_cells = [&](double extent) { return static_cast<std::uint64_t>(std::floor(extent / cell)) + 1; };
    const std::uint64_t nx = axis_cells(size.x), ny = axis_cells(size.y);
    // Cell key of each vertex (unused vertices get one too: they are never referenced).
    const std::size_t vertices = surface.positions.size();
    std::vector<std::uint64_t> key(vertices);
    for (std::size_t v = 0; v < vertices; ++v)
    {
        const engine::Vec3 q = (surface.positions[v] - box.min) / cell;
        auto clamp_cell = [](double x, std::uint64_t count) {
            return std::min(static_cast<std::uint64_t>(std::max(x, 0.0)), count - 1);
        };
        const std::uint64_t ix = clamp_cell(q.x, nx), iy = clamp_cell(q.y, ny), iz = clamp_cell(q.z, ~std::uint64_t{0});
        key[v] = (iz * ny + iy) * nx + ix;
    }
    // Dense cluster ids in key order.
    std::vector<std::uint64_t> keys = key;
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::vector<std::uint32_t> cluster(vertices);
    for (std::size_t v = 0; v < vertices; ++v)
        cluster[v] = static_cast<std::uint32_t>(std::lower_bound(keys.begin(), keys.end(), key[v]) - keys.begin());
    // Each cluster's point: the mean of the used vertices in it.
    std::vector<engine::Vec3> sum(keys.size(), engine::Vec3(0.0));
    std::vector<std::uint32_t> count(keys.size(), 0);
    std::vector<char> used(vertices, 0);
    for (const auto& t : surface.triangles)
        for (const auto v : t)
            used[v] = 1;
    for (std::size_t v = 0; v < vertices; ++v)
        if (used[v])
        {
            sum[cluster[v]] += surface.positions[v];
            ++count[cluster[v]];
        }
    // Surviving facets as (rotated so the smallest cluster comes first) triples, kept once.
    struct Coarse
    {
        std::uint32_t a, b, c, facet;
    };
    std::vector<Coarse> coarse;
    for (std::size_t f = 0; f < surface.triangles.size(); ++f)
    {
        const engine::Tri& t = surface.triangles[f];
        std::uint32_t a = cluster[t[0]], b = cluster[t[1]], c = cluster[t[2]];
        if (a == b || b == c || a == c)
            continue;
        while (a > b || a > c) // rotation keeps the orientation
        {
            const std::uint32_t first = a;
            a = b;
            b = c;
            c = first;
        }
        coarse.push_back({a, b, c, static_cast<std::uint32_t>(f)});
    }
    std::sort(coarse.begin(), coarse.end(), [](const Coarse& x, const Coarse& y) {
        return std::tie(x.a, x.b, x.c, x.facet) < std::tie(y.a, y.b, y.c, y.facet);
    });
    coarse.erase(std::unique(coarse.begin(), coarse.end(),
                             [](const Coarse& x, const Coarse& y) { return x.a == y.a && x.b == y.b && x.c == y.c; }),
                 coarse.end());
    out.corner_positions.reserve(3 * coarse.size());
    out.corner_normals.reserve(3 * coarse.size());
    out.source_facet.reserve(coarse.size());
    for (const Coarse& k : coarse)
    {
        const engine::Vec3 p[3] = {sum[k.a] / double(count[k.a]), sum[k.b] / double(count[k.b]),
                                   sum[k.c] / double(count[k.c])};
        const engine::Vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
        const double length = glm::length(n);
        const glm::vec3 normal = length > 0.0 && std::isfinite(length) ? glm::vec3(n / length) : glm::vec3(0.0f);
        for (const auto& q : p)
        {
            out.corner_positions.push_back(relative(q, origin));
            out.corner_normals.push_back(normal);
        }
        out.source_facet.push_back(k.facet);
    }
    return out;
}

} // namespace

LodSurface cluster_lod(const engine::IndexedSoup& surface, const glm::dvec3& origin, std::size_t target_facets)
{
    engine::Box3 box;
    for (const auto& t : surface.triangles)
        for (const auto v : t)
            box.add(surface.positions[v]);
    if (box.empty() || target_facets == 0)
        return {};
    // A closed surface on an n-cell grid keeps roughly 2 facets per occupied cell, and occupies
    // ~ c n^2 cells; start from a guess and correct n by the square root of the miss (twice at most).
    std::size_t n = std::clamp<std::size_t>(static_cast<std::size_t>(std::sqrt(double(target_facets) / 2.0)), 4, 2048);
    LodSurface best = cluster_with(surface, box, origin, n);
    for (int attempt = 0; attempt < 2; ++attempt)
    {
        const double ratio = double(std::max<std::size_t>(best.facet_count(), 1)) / double(target_facets);
        if (ratio > 0.7 && ratio < 1.4)
            break;
        const std::size_t next =
            std::clamp<std::size_t>(static_cast<std::size_t>(double(n) / std::sqrt(ratio)), 4, 2048);
        if (next == n)
            break;
        n = next;
        best = cluster_with(surface, box, origin, n);
    }
    return best;
}

void add_lod(DrawData& data, const engine::IndexedSoup& surface)
{
    if (surface.facet_count() <= lod_min_facets)
        return;
    LodSurface lod = cluster_lod(surface, data.origin, lod_target_facets);
    if (lod.facet_count() > 0 && lod.facet_count() < surface.facet_count() / 2)
        data.lod = std::make_shared<const LodSurface>(std::move(lod));
}

} // namespace app
