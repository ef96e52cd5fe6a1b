#include "engine/analysis/clearance.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "engine/core/error.h"
#include "core/detail/cell_index.h"
#include "intersect/arrangement.h"
#include "mesher/detail/bvh.h"

namespace engine {

ClearanceResult find_near_contacts(const IndexedSoup& input, const ClearanceOptions& options, Progress& progress)
{
    IndexedSoup rounded;
    if (options.float32) {
        rounded.positions = input.positions;
        rounded.triangles = input.triangles;
        // Through intersect::float_value (a volatile float): GCC folds a plain double(float(x)).
        for (Vec3& p : rounded.positions)
            p = Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
    }
    const IndexedSoup& surface = options.float32 ? rounded : input;
    const auto t0 = std::chrono::steady_clock::now();
    if (!(options.relative_tolerance >= 0.0))
        throw InvalidInput("find_near_contacts: the relative tolerance must be >= 0");
    const std::size_t n = surface.positions.size();
    for (const Tri& t : surface.triangles)
        if (t[0] >= n || t[1] >= n || t[2] >= n)
            throw InvalidInput("find_near_contacts: a triangle refers to a missing vertex");

    ClearanceResult out;
    out.report.stage = "clearance";
    // Only vertices some facet uses count (an unused point is no part of the surface).
    std::vector<char> used(n, 0);
    for (const Tri& t : surface.triangles)
        for (const std::uint32_t v : t)
            used[v] = 1;
    std::vector<Vec3> points;
    for (std::size_t v = 0; v < n; ++v)
        if (used[v])
            points.push_back(surface.positions[v]);
    out.tolerance = points.empty() ? 0.0 : options.relative_tolerance * bounding_box(points).diagonal();
    if (!std::isfinite(out.tolerance))
        throw InvalidInput("find_near_contacts: the surface's bounding box is not finite");

    // Candidates from a grid of cells two mean edges long (sorted (cell, facet) entries): each
    // facet is listed in every cell its box grown by the tolerance meets, so a facet within the
    // tolerance of a point is listed in the point's cell. Facets over more than 64 cells (CAD
    // needles) go to a BVH of their own. The vertices are walked in cell order along the same
    // sorted list. 157 k-triangle gear wheel mesh: 0.09 s (a BVH over every facet: 0.24 s, its
    // build half of it; cells one edge long: 0.11 s; three: 0.10 s).
    const double tol = out.tolerance;
    double edge_sum = 0.0;
    std::size_t edges = 0;
    for (const Tri& t : surface.triangles)
        for (int k = 0; k < 3; ++k) {
            const double l = glm::length(surface.positions[t[(k + 1) % 3]] - surface.positions[t[k]]);
            if (std::isfinite(l)) {
                edge_sum += l;
                ++edges;
            }
        }
    const double cell = std::max(edges ? 2.0 * edge_sum / static_cast<double>(edges) : 1.0, 8.0 * tol);
    const bool grid_ok = std::isfinite(cell) && cell > 0.0;
    auto index = [cell](double q) { return detail::cell_floor(q / cell); };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
    entries.reserve(2 * surface.triangles.size());
    std::vector<std::uint32_t> big;
    for (std::uint32_t f = 0; grid_ok && f < surface.triangles.size(); ++f) {
        const Tri& t = surface.triangles[f];
        const Vec3 &a = surface.positions[t[0]], &b = surface.positions[t[1]], &c = surface.positions[t[2]];
        const Vec3 lo = glm::min(a, glm::min(b, c)) - Vec3(tol), hi = glm::max(a, glm::max(b, c)) + Vec3(tol);
        if (!std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z))
            continue; // no point is near a facet with a corner at infinity or NaN
        const std::int64_t x0 = index(lo.x), x1 = index(hi.x), y0 = index(lo.y), y1 = index(hi.y), z0 = index(lo.z),
                           z1 = index(hi.z);
        if ((x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > 64) {
            big.push_back(f);
            continue;
        }
        for (std::int64_t x = x0; x <= x1; ++x)
            for (std::int64_t y = y0; y <= y1; ++y)
                for (std::int64_t z = z0; z <= z1; ++z)
                    entries.emplace_back(detail::cell_key(x, y, z), f);
    }
    std::sort(entries.begin(), entries.end());
    detail::TriangleBvh big_bvh;
    if (!big.empty())
        big_bvh.build(surface.positions, surface.triangles, big);

    progress.begin_phase("clearance", n);
    const double r2 = tol * tol;
    // The vertices in cell order too: one walk along both sorted lists.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> cells_of_vertices;
    cells_of_vertices.reserve(n);
    for (std::uint32_t v = 0; v < n; ++v) {
        const Vec3& p = surface.positions[v];
        if (used[v] && grid_ok && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
            cells_of_vertices.emplace_back(detail::cell_key(index(p.x), index(p.y), index(p.z)), v);
    }
    std::sort(cells_of_vertices.begin(), cells_of_vertices.end());
    std::vector<std::uint32_t> near;
    auto it = entries.begin();
    std::size_t done = 0;
    for (const auto& [k, v] : cells_of_vertices) {
        if (++done % 4096 == 0) {
            progress.throw_if_stopped();
            progress.advance(4096);
        }
        const Vec3& p = surface.positions[v];
        while (it != entries.end() && it->first < k)
            ++it;
        near.clear();
        for (auto e = it; e != entries.end() && e->first == k; ++e)
            near.push_back(e->second);
        if (!big.empty())
            big_bvh.all_within(p, r2, near);
        NearContact best;
        best.distance = 1e300;
        for (const std::uint32_t f : near) {
            const Tri& t = surface.triangles[f];
            const Vec3 &a = surface.positions[t[0]], &b = surface.positions[t[1]], &c = surface.positions[t[2]];
            if (a == p || b == p || c == p)
                continue; // the vertex's own facets, and those of its copies at one point
            const Vec3 lo = glm::min(a, glm::min(b, c)) - Vec3(tol), hi = glm::max(a, glm::max(b, c)) + Vec3(tol);
            if (p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z)
                continue;
            double u, w, x;
            const Vec3 d = detail::closest_on_triangle(p, a, b, c, u, w, x) - p;
            const double d2 = glm::dot(d, d);
            if (d2 <= r2 && std::sqrt(d2) < best.distance)
                best = {v, f, std::sqrt(d2)};
        }
        if (best.facet != invalid_id)
            out.contacts.push_back(best);
    }
    // By vertex id, as documented.
    std::sort(out.contacts.begin(), out.contacts.end(),
              [](const NearContact& x, const NearContact& y) { return x.vertex < y.vertex; });
    progress.throw_if_stopped();
    progress.advance(done % 4096);
    ElementSet vertices{"near_contact_vertex", ElementType::Vertex,
                        "vertices closer than the clearance tolerance to a facet not their own", {}, {}};
    ElementSet facets{"near_contact_facet", ElementType::Facet, "facets such a vertex is near", {}, {}};
    double min_distance = 0.0;
    for (const NearContact& c : out.contacts) {
        vertices.ids.push_back(c.vertex);
        facets.ids.push_back(c.facet);
        min_distance = &c == &out.contacts.front() ? c.distance : std::min(min_distance, c.distance);
    }
    std::sort(facets.ids.begin(), facets.ids.end());
    facets.ids.erase(std::unique(facets.ids.begin(), facets.ids.end()), facets.ids.end());
    out.report.set_count("near_contact_vertices", static_cast<double>(out.contacts.size()));
    out.report.set_count("near_contact_min_distance", min_distance);
    out.report.set_count("clearance_tolerance", out.tolerance);
    if (!out.contacts.empty()) {
        out.report.flagged.push_back(std::move(vertices));
        out.report.flagged.push_back(std::move(facets));
    }
    out.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

} // namespace engine
