// intersect_bench MODEL.stl [OUT.stl] [samples]
// Runs the "intersections" stage on a binary STL (parts = its shells), prints its figures and
// times CGAL's corefine_and_compute_union on the same shells in the same run. Independent
// checks: distance of every output vertex to the input surface, and point membership of random
// samples (inside the output <=> inside some input shell, by CGAL's exact ray test).
#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <random>

#include "engine/repair/diagnose.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/repair/intersections.h"
#include "engine/repair/weld.h"

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

SMesh to_mesh(const engine::IndexedSoup& s, const std::vector<std::uint32_t>* shell = nullptr,
              std::uint32_t which = 0)
{
    std::vector<Point> pts;
    std::vector<std::array<std::size_t, 3>> polys;
    std::map<std::uint32_t, std::size_t> remap;
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        if (shell && (*shell)[f] != which)
            continue;
        std::array<std::size_t, 3> p{};
        for (int c = 0; c < 3; ++c) {
            const auto v = s.triangles[f][static_cast<std::size_t>(c)];
            auto it = remap.try_emplace(v, pts.size()).first;
            if (it->second == pts.size())
                pts.push_back({s.positions[v].x, s.positions[v].y, s.positions[v].z});
            p[static_cast<std::size_t>(c)] = it->second;
        }
        polys.push_back(p);
    }
    SMesh m;
    if (PMP::is_polygon_soup_a_polygon_mesh(polys))
        PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
    return m;
}

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: intersect_bench MODEL.stl [OUT.stl] [samples]\n");
        return 2;
    }
    const std::size_t samples = argc > 3 ? std::stoul(argv[3]) : 100000;
    const auto raw = engine::read_model(argv[1]);
    const auto welded = engine::weld_vertices(raw).surface;
    const auto in_diag = engine::diagnose(welded);
    std::printf("model %s: %zu facets, %zu shells\n", argv[1], welded.facet_count(), in_diag.shells);

    // The stage, timed.
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = engine::remove_intersections(welded);
    const double t_stage = seconds_since(t0);
    std::printf("stage: %.3f s, all_fixed %d\n", t_stage, r.all_fixed ? 1 : 0);
    for (const auto& [name, value] : r.report.counts)
        std::printf("  %-26s %.10g\n", name.c_str(), value);
    for (const auto& w : r.report.warnings)
        std::printf("  warning: %s\n", w.c_str());
    const auto out_diag = engine::diagnose(r.surface);
    std::printf("output: %zu facets, %zu shells, boundary %zu, nonmanifold %zu, inconsistent %zu, "
                "degenerate %zu, volume %.12g\n",
                out_diag.facets, out_diag.shells, out_diag.boundary_edges, out_diag.nonmanifold_edges,
                out_diag.inconsistent_edges, out_diag.degenerate_facets, out_diag.signed_volume);
    if (argc > 2 && std::strlen(argv[2]) > 0) {
        // .off keeps full double precision; binary STL rounds to float32, which moves
        // intersection points.
        engine::write_model(r.surface, argv[2]);
    }

    // CGAL's corefinement union of the same shells, where CGAL accepts them.
    std::vector<SMesh> shells;
    std::size_t refused = 0;
    for (std::uint32_t s = 0; s < in_diag.shells; ++s) {
        SMesh m = to_mesh(welded, &in_diag.shell_of_facet, s);
        if (m.is_empty() || !CGAL::is_closed(m) || PMP::does_self_intersect(m)) {
            ++refused;
            continue;
        }
        shells.push_back(std::move(m));
    }
    const auto t1 = std::chrono::steady_clock::now();
    SMesh acc;
    bool cgal_ok = refused == 0 && !shells.empty();
    std::size_t done = 0;
    if (!shells.empty()) {
        acc = shells[0];
        for (std::size_t i = 1; i < shells.size(); ++i) {
            SMesh next = shells[i];
            try {
                if (!PMP::corefine_and_compute_union(acc, next, acc)) {
                    cgal_ok = false;
                    break;
                }
                ++done;
            } catch (const std::exception& e) {
                std::printf("  CGAL union threw: %s\n", e.what());
                cgal_ok = false;
                break;
            }
        }
    }
    const double t_cgal = seconds_since(t1);
    std::printf("cgal corefine_and_compute_union: %.3f s over %zu unions (%zu shells refused: "
                "open or self-intersecting), %s, volume %.12g\n",
                t_cgal, done, refused, cgal_ok ? "complete" : "INCOMPLETE",
                acc.is_empty() ? 0.0 : PMP::volume(acc));
    if (cgal_ok) {
        const double rel = std::abs(out_diag.signed_volume - PMP::volume(acc)) / PMP::volume(acc);
        std::printf("volume: ours vs CGAL union relative difference %.3g\n", rel);
        std::printf("time ratio ours / CGAL = %.3f\n", t_stage / t_cgal);
    }

    // Every output vertex on the input surface.
    SMesh input_mesh = to_mesh(welded);
    if (!input_mesh.is_empty()) {
        using Primitive = CGAL::AABB_face_graph_triangle_primitive<SMesh>;
        CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>> tree(faces(input_mesh).first,
                                                              faces(input_mesh).second, input_mesh);
        double worst = 0.0;
        for (const auto& p : r.surface.positions)
            worst = std::max(worst, std::sqrt(tree.squared_distance(Point(p.x, p.y, p.z))));
        std::printf("max distance output vertex -> input surface: %.3g (= %.3g of the diagonal)\n",
                    worst, worst / in_diag.bbox.diagonal());
    } else {
        std::printf("input not a polygon mesh: distance check skipped\n");
    }

    // Exact self-intersection test of the output in double precision (before any float32 file).
    {
        SMesh m = to_mesh(r.surface);
        if (!m.is_empty()) {
            std::vector<std::pair<SMesh::Face_index, SMesh::Face_index>> pairs;
            PMP::self_intersections(m, std::back_inserter(pairs));
            std::printf("output self-intersecting facet pairs (double coordinates, exact): %zu\n",
                        pairs.size());
        }
    }

    // Membership sampling: inside the output <=> inside some input shell.
    SMesh out_mesh = to_mesh(r.surface);
    std::vector<SMesh> all_shells;
    for (std::uint32_t s = 0; s < in_diag.shells; ++s)
        all_shells.push_back(to_mesh(welded, &in_diag.shell_of_facet, s));
    if (!out_mesh.is_empty() && CGAL::is_closed(out_mesh)) {
        CGAL::Side_of_triangle_mesh<SMesh, K> inside_out(out_mesh);
        std::vector<std::unique_ptr<CGAL::Side_of_triangle_mesh<SMesh, K>>> inside_in;
        for (auto& m : all_shells)
            inside_in.push_back(!m.is_empty() && CGAL::is_closed(m)
                                    ? std::make_unique<CGAL::Side_of_triangle_mesh<SMesh, K>>(m)
                                    : nullptr);
        std::mt19937_64 rng(1);
        const auto& b = in_diag.bbox;
        std::uniform_real_distribution<double> ux(b.min.x, b.max.x), uy(b.min.y, b.max.y),
            uz(b.min.z, b.max.z);
        std::size_t in_out = 0, mismatch = 0;
        for (std::size_t i = 0; i < samples; ++i) {
            const Point q(ux(rng), uy(rng), uz(rng));
            const bool a = inside_out(q) == CGAL::ON_BOUNDED_SIDE;
            bool bin = false;
            for (auto& side : inside_in)
                if (side && (*side)(q) == CGAL::ON_BOUNDED_SIDE) {
                    bin = true;
                    break;
                }
            in_out += a;
            mismatch += a != bin;
        }
        const double box_volume = (b.max.x - b.min.x) * (b.max.y - b.min.y) * (b.max.z - b.min.z);
        std::printf("sampling: %zu points, %zu disagree (inside output vs inside any input shell); "
                    "Monte Carlo volume %.6g vs output %.6g\n",
                    samples, mismatch, box_volume * static_cast<double>(in_out) / static_cast<double>(samples),
                    out_diag.signed_volume);
    } else {
        std::printf("output not closed: sampling skipped\n");
    }
    return 0;
}
