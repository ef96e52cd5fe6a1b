#include "engine/analysis/clearance.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "engine/core/error.h"
#include "mesher/detail/bvh.h"

namespace engine {

namespace {

// Through a volatile float: GCC 12 at -O3 can fold a plain double(float(x)) into x (see
// intersect::float_value).
double to_float(double x)
{
    volatile float f = static_cast<float>(x);
    return static_cast<double>(f);
}

} // namespace

ClearanceResult find_near_contacts(const IndexedSoup& input, const ClearanceOptions& options, Progress& progress)
{
    IndexedSoup rounded;
    if (options.float32) {
        rounded.positions = input.positions;
        rounded.triangles = input.triangles;
        for (Vec3& p : rounded.positions)
            p = Vec3(to_float(p.x), to_float(p.y), to_float(p.z));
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

    detail::TriangleBvh bvh;
    if (!surface.triangles.empty())
        bvh.build(surface.positions, surface.triangles);
    progress.begin_phase("clearance", n);
    const double r2 = out.tolerance * out.tolerance;
    std::vector<std::uint32_t> near;
    for (std::size_t v = 0; v < n; ++v) {
        if ((v + 1) % 4096 == 0) {
            progress.throw_if_stopped();
            progress.advance(4096);
        }
        const Vec3& p = surface.positions[v];
        if (!used[v] || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            continue;
        near.clear();
        bvh.all_within(p, r2, near);
        NearContact best;
        best.distance = 1e300;
        for (const std::uint32_t f : near) {
            const Tri& t = surface.triangles[f];
            const Vec3 &a = surface.positions[t[0]], &b = surface.positions[t[1]], &c = surface.positions[t[2]];
            if (a == p || b == p || c == p)
                continue; // the vertex's own facets, and those of its copies at one point
            double u, w, x;
            const Vec3 d = detail::closest_on_triangle(p, a, b, c, u, w, x) - p;
            const double dist = std::sqrt(glm::dot(d, d));
            if (dist < best.distance)
                best = {static_cast<std::uint32_t>(v), f, dist};
        }
        if (best.facet != invalid_id)
            out.contacts.push_back(best);
    }

    progress.throw_if_stopped();
    progress.advance(n % 4096);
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
