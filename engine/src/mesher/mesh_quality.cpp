#include "engine/mesher/mesh_quality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "detail/bvh.h"
#include "detail/by_position.h"
#include "engine/core/edges.h"
#include "intersect/arrangement.h"

namespace engine {

namespace {
constexpr double rad_to_deg = 57.29577951308232;
}

MeshQuality evaluate_quality(const IndexedSoup& mesh, const IndexedSoup& background,
                             const QualityOptions& options, Progress& progress)
{
    MeshQuality q;
    q.report.stage = "mesh_quality";
    const auto& P = mesh.positions;
    const std::size_t nt = mesh.facet_count();
    q.triangles = nt;
    ElementSet below15{"min_angle_below_15", ElementType::Facet, "triangles with an angle below 15°", {}, {}};
    ElementSet below30{"min_angle_below_30", ElementType::Facet, "triangles with an angle below 30°", {}, {}};
    double mn_all = 180.0, mx_all = 0.0, rr_sum = 0.0, rr_min = 1.0;
    for (std::uint32_t t = 0; t < nt; ++t)
    {
        const Tri& tri = mesh.triangles[t];
        const Vec3 &A = P[tri[0]], &B = P[tri[1]], &C = P[tri[2]];
        const double a = glm::length(B - C), b = glm::length(C - A), c = glm::length(A - B);
        double angA = 0, angB = 0, angC = 0, rr = 0;
        if (a > 0 && b > 0 && c > 0)
        {
            angA = std::acos(std::clamp((b * b + c * c - a * a) / (2 * b * c), -1.0, 1.0)) * rad_to_deg;
            angB = std::acos(std::clamp((c * c + a * a - b * b) / (2 * c * a), -1.0, 1.0)) * rad_to_deg;
            angC = 180.0 - angA - angB;
            rr = std::clamp((b + c - a) * (c + a - b) * (a + b - c) / (a * b * c), 0.0, 1.0);
        }
        const double mn = std::min({angA, angB, angC}), mx = std::max({angA, angB, angC});
        mn_all = std::min(mn_all, mn);
        mx_all = std::max(mx_all, mx);
        rr_sum += rr;
        rr_min = std::min(rr_min, rr);
        if (mn < 30.0)
        {
            ++q.min_angle_below_30;
            below30.ids.push_back(t);
        }
        if (mn < 15.0)
        {
            ++q.min_angle_below_15;
            below15.ids.push_back(t);
        }
        ++q.min_angle_histogram[std::min<std::size_t>(11, static_cast<std::size_t>(mn / 5.0))];
        ++q.max_angle_histogram[std::min<std::size_t>(
            11, static_cast<std::size_t>(std::max(0.0, mx - 60.0) / 10.0))];
        ++q.radius_ratio_histogram[std::min<std::size_t>(9, static_cast<std::size_t>(rr * 10.0))];
    }
    q.min_angle = nt ? mn_all : 0.0;
    q.max_angle = mx_all;
    q.radius_ratio_mean = nt ? rr_sum / static_cast<double>(nt) : 0.0;
    q.radius_ratio_min = nt ? rr_min : 0.0;
    progress.throw_if_stopped();

    // Topology and edge length / h.
    const EdgeTable et = build_edge_table(mesh.triangles, mesh.vertex_count());
    double ratio_sum = 0.0;
    std::size_t in_range = 0, measured = 0;
    for (std::uint32_t e = 0; e < et.size(); ++e)
    {
        const std::uint32_t n = et.use_count(e);
        if (n == 1)
            ++q.boundary_edges;
        else if (n > 2)
            ++q.nonmanifold_edges;
        else if (traverses_forward(mesh.triangles, et.uses[et.offsets[e]]) ==
                 traverses_forward(mesh.triangles, et.uses[et.offsets[e] + 1]))
            ++q.inconsistent_edges;
        const auto [v0, v1] = et.edges[e];
        double h = options.h;
        if (options.vertex_h && options.vertex_h->size() == mesh.vertex_count())
            h = 0.5 * ((*options.vertex_h)[v0] + (*options.vertex_h)[v1]);
        if (h > 0.0)
        {
            const double r = glm::length(P[v0] - P[v1]) / h;
            ratio_sum += r;
            in_range += (r >= 0.7 && r <= 1.4) ? 1 : 0;
            ++measured;
        }
    }
    q.edge_ratio_mean = measured ? ratio_sum / static_cast<double>(measured) : 0.0;
    q.edge_ratio_in_range = measured ? static_cast<double>(in_range) / static_cast<double>(measured) : 0.0;
    progress.throw_if_stopped();

    ElementSet selfx{"self_intersecting", ElementType::Facet,
                     "triangles that intersect another triangle (not in a shared vertex or edge)", {}, {}};
    if (options.self_intersections && nt > 0)
    {
        // By position, as a written file is read: the fans of a pinch (vertices at one point)
        // only touch there.
        const auto pairs = options.known_self_intersections ? *options.known_self_intersections
                                                            : detail::crossings_by_position(P, mesh.triangles);
        q.self_intersecting_pairs = pairs.size();
        for (const auto& [f, g] : pairs)
        {
            selfx.ids.push_back(f);
            selfx.ids.push_back(g);
        }
        std::sort(selfx.ids.begin(), selfx.ids.end());
        selfx.ids.erase(std::unique(selfx.ids.begin(), selfx.ids.end()), selfx.ids.end());
        progress.throw_if_stopped();
    }

    // Two-sided sampled distance: vertices and centroids of each side to the other surface.
    const Box3 box = bounding_box(background.positions);
    const double diag = box.empty() ? 1.0 : std::max(box.diagonal(), 1e-300);
    if (options.hausdorff && nt > 0 && background.facet_count() > 0)
    {
        // SURFMEND_HAUSDORFF_DEBUG: where each side's maximum lies (the sample, the facet of
        // the other side it is closest to).
        const bool debug = std::getenv("SURFMEND_HAUSDORFF_DEBUG") != nullptr;
        auto one_side = [&](const IndexedSoup& from, const IndexedSoup& to, const char* name)
        {
            detail::TriangleBvh bvh;
            bvh.build(to.positions, to.triangles);
            double worst = 0.0;
            Vec3 at(0.0);
            std::uint32_t hint = invalid_id;
            auto sample = [&](const Vec3& x)
            {
                if (bvh.any_within(x, worst, &hint)) // else it cannot raise the maximum
                    return;
                const double d2 = bvh.closest(x).distance2;
                if (d2 > worst)
                {
                    worst = d2;
                    at = x;
                }
            };
            std::vector<std::uint8_t> used(from.vertex_count(), 0);
            for (const Tri& t : from.triangles)
                for (const std::uint32_t v : t)
                    used[v] = 1;
            for (std::size_t v = 0; v < from.vertex_count(); ++v)
            {
                if (!used[v])
                    continue;
                sample(from.positions[v]);
                if ((v & 1023u) == 0)
                    progress.throw_if_stopped();
            }
            for (std::size_t f = 0; f < from.facet_count(); ++f)
            {
                const Tri& t = from.triangles[f];
                const Vec3 g = (from.positions[t[0]] + from.positions[t[1]] + from.positions[t[2]]) / 3.0;
                sample(g);
                if ((f & 1023u) == 0)
                    progress.throw_if_stopped();
            }
            if (debug)
            {
                const detail::ClosestHit hit = bvh.closest(at);
                std::fprintf(stderr, "hausdorff %s %.6g (%.4g %%) at (%.6g %.6g %.6g) -> facet %u (%.6g %.6g %.6g)\n",
                             name, std::sqrt(worst), 100.0 * std::sqrt(worst) / diag, at.x, at.y, at.z, hit.facet,
                             hit.point.x, hit.point.y, hit.point.z);
            }
            return std::sqrt(worst);
        };
        q.mesh_to_surface = one_side(mesh, background, "mesh->surface");
        q.surface_to_mesh = one_side(background, mesh, "surface->mesh");
        q.hausdorff = std::max(q.mesh_to_surface, q.surface_to_mesh);
        q.hausdorff_relative = q.hausdorff / diag;
    }

    StageReport& r = q.report;
    r.set_count("triangles", static_cast<double>(nt));
    r.set_count("min_angle", q.min_angle);
    r.set_count("max_angle", q.max_angle);
    r.set_count("min_angle_below_30", static_cast<double>(q.min_angle_below_30));
    r.set_count("min_angle_below_15", static_cast<double>(q.min_angle_below_15));
    r.set_count("fraction_min_angle_ge_30",
                nt ? 1.0 - static_cast<double>(q.min_angle_below_30) / static_cast<double>(nt) : 0.0);
    r.set_count("radius_ratio_mean", q.radius_ratio_mean);
    r.set_count("radius_ratio_min", q.radius_ratio_min);
    r.set_count("edge_ratio_mean", q.edge_ratio_mean);
    r.set_count("edge_ratio_in_0.7_1.4", q.edge_ratio_in_range);
    r.set_count("hausdorff", q.hausdorff);
    r.set_count("hausdorff_relative", q.hausdorff_relative);
    r.set_count("mesh_to_surface", q.mesh_to_surface);
    r.set_count("surface_to_mesh", q.surface_to_mesh);
    r.set_count("boundary_edges", static_cast<double>(q.boundary_edges));
    r.set_count("nonmanifold_edges", static_cast<double>(q.nonmanifold_edges));
    r.set_count("inconsistent_edges", static_cast<double>(q.inconsistent_edges));
    r.set_count("self_intersecting_pairs", static_cast<double>(q.self_intersecting_pairs));
    for (std::size_t i = 0; i < q.min_angle_histogram.size(); ++i)
        r.set_count("hist_min_angle_" + std::to_string(5 * i), static_cast<double>(q.min_angle_histogram[i]));
    for (std::size_t i = 0; i < q.max_angle_histogram.size(); ++i)
        r.set_count("hist_max_angle_" + std::to_string(60 + 10 * i), static_cast<double>(q.max_angle_histogram[i]));
    for (std::size_t i = 0; i < q.radius_ratio_histogram.size(); ++i)
        r.set_count("hist_radius_ratio_0." + std::to_string(i), static_cast<double>(q.radius_ratio_histogram[i]));
    r.flagged.push_back(std::move(below15));
    r.flagged.push_back(std::move(below30));
    r.flagged.push_back(std::move(selfx));
    return q;
}

} // namespace engine
