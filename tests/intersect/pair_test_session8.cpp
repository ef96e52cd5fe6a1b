// Session 8: the facet-pair test's 2D projection certificate and the grid broad phase of
// self_intersections(), each against the plain 3D test over every pair, on configurations made
// to be hard for them: exactly coplanar neighbours (folds, overlaps, touching), facets on tilted
// integer planes, huge facets among small ones, far-apart clusters whose grid keys collide.
#include <catch2/catch.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

#include "engine/io/read.h"
#include "engine/repair/weld.h"
#include "fixtures.h"
#include "intersect/arrangement.h"

using namespace engine;
using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

namespace {

// All crossing pairs by the 3D test alone, over every pair (no broad phase at all).
Pairs brute_force(const std::vector<Vec3>& V, const std::vector<Tri>& T)
{
    Pairs out;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        if (intersect::degenerate(V, T[f]))
            continue;
        for (std::uint32_t g = f + 1; g < T.size(); ++g)
            if (!intersect::degenerate(V, T[g]) && intersect::triangles_cross_3d(V, T[f], T[g]))
                out.emplace_back(f, g);
    }
    return out;
}

// Points on a few planes with small integer coordinates: z = 0, x + y + z = 4 and x = 2y, so
// that many triples are exactly coplanar, collinear or shared.
std::vector<Vec3> plane_points(std::mt19937& rng, int count)
{
    std::uniform_int_distribution<int> c(0, 4), which(0, 3);
    std::vector<Vec3> V;
    while (static_cast<int>(V.size()) < count) {
        const double x = c(rng), y = c(rng);
        switch (which(rng)) {
        case 0: V.emplace_back(x, y, 0.0); break;
        case 1: V.emplace_back(x, y, 4.0 - x - y); break;
        case 2: V.emplace_back(2.0 * y, y, x); break;
        default: V.emplace_back(x, y, c(rng)); break;
        }
    }
    return V;
}

} // namespace

TEST_CASE("triangles_cross: the projection certificate agrees with the 3D test on coplanar-heavy pairs",
          "[intersect][session8]")
{
    std::mt19937 rng(8);
    const std::vector<Vec3> V = plane_points(rng, 60);
    std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(V.size() - 1));
    std::size_t crossing[3] = {0, 0, 0}, tested[3] = {0, 0, 0};
    for (int n = 0; n < 300000; ++n) {
        Tri a{pick(rng), pick(rng), pick(rng)};
        Tri b{pick(rng), pick(rng), pick(rng)};
        // share 0, 1 or 2 corners
        const int share = n % 3;
        if (share >= 1)
            b[0] = a[0];
        if (share == 2)
            b[1] = a[2];
        if (intersect::degenerate(V, a) || intersect::degenerate(V, b))
            continue;
        int common = 0;
        for (auto x : a)
            for (auto y : b)
                common += x == y;
        if (common != share)
            continue;
        const bool ref = intersect::triangles_cross_3d(V, a, b);
        REQUIRE(intersect::triangles_cross(V, a, b) == ref);
        ++tested[share];
        crossing[share] += ref;
    }
    // every kind of pair met both answers many times (so the comparison means something)
    for (int k = 0; k < 3; ++k) {
        CAPTURE(k, tested[k], crossing[k]);
        CHECK(crossing[k] > 1000);
        CHECK(tested[k] - crossing[k] > 1000);
    }
}

TEST_CASE("self_intersections: the grid broad phase finds exactly the pairs of an all-pairs search",
          "[intersect][session8]")
{
    // 4 huge triangles are scanned against all boxes, 80 go through box_intersection_d (the
    // broad phase's two ways for boxes over 64 grid cells).
    for (const int huge : {4, 80}) {
        std::mt19937 rng(81);
        std::vector<Vec3> V;
        std::vector<Tri> T;
        // a folded, jittered planar grid (many exactly coplanar neighbours, some folds)
        const int n = 18;
        std::uniform_real_distribution<double> jitter(-0.6, 0.6);
        std::uniform_int_distribution<int> coin(0, 9);
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i)
                V.emplace_back(i + (coin(rng) == 0 ? jitter(rng) : 0.0), j + (coin(rng) == 0 ? jitter(rng) : 0.0),
                               coin(rng) == 0 ? jitter(rng) : 0.0);
        auto at = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                T.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
                T.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            }
        // random small triangles over it, huge ones through it, and far copies of a patch whose
        // grid keys wrap around onto the first (21 bits per axis; the cell is 2 to 4 times the
        // median extent, 1 here: copies 2^21 and 2^22 cells of size 1 away)
        std::uniform_real_distribution<double> u(0.0, n), d(-1.0, 1.0);
        for (int k = 0; k < 150; ++k) {
            const Vec3 c(u(rng), u(rng), d(rng));
            const auto b = static_cast<std::uint32_t>(V.size());
            V.push_back(c);
            V.push_back(c + Vec3(d(rng), d(rng), d(rng)));
            V.push_back(c + Vec3(d(rng), d(rng), d(rng)));
            T.push_back({b, b + 1, b + 2});
        }
        for (int k = 0; k < huge; ++k) {
            const auto b = static_cast<std::uint32_t>(V.size());
            V.emplace_back(-5.0, u(rng), d(rng));
            V.emplace_back(n + 5.0, u(rng), d(rng));
            V.emplace_back(u(rng), n + 5.0, d(rng));
            T.push_back({b, b + 1, b + 2});
        }
        const std::size_t grid_tris = T.size();
        for (const double far : {2097152.0, 4194304.0, 8388608.0})
            for (std::size_t t = 0; t < 200; ++t) {
                const auto b = static_cast<std::uint32_t>(V.size());
                for (const auto v : T[t])
                    V.push_back(V[v] + Vec3(far, 0.0, 0.0));
                T.push_back({b, b + 1, b + 2});
            }
        REQUIRE(T.size() > grid_tris);
        const Pairs ref = brute_force(V, T);
        const Pairs got = intersect::self_intersections(V, T);
        CAPTURE(huge);
        CHECK(ref.size() > 100);
        CHECK(got == ref);
    }
}

TEST_CASE("self_intersections: a corpus model with crossing facets, against CGAL's box search and the 3D test",
          "[intersect][session8][corpus]")
{
    // trimesh/soup.stl: 100 random triangles (crossing everywhere); thingi10k/96582: a real model.
    for (const char* name : {"trimesh/soup.stl", "thingi10k/96582.stl", "trimesh/plate_holes.STL"}) {
        const auto welded = weld_vertices(read_model(fixtures::corpus(name)), WeldOptions{});
        const auto& V = welded.surface.positions;
        const auto& T = welded.surface.triangles;
        using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
        std::vector<Box> boxes;
        for (std::uint32_t f = 0; f < T.size(); ++f) {
            if (intersect::degenerate(V, T[f]))
                continue;
            CGAL::Bbox_3 b;
            for (const auto v : T[f])
                b += CGAL::Bbox_3(V[v].x, V[v].y, V[v].z, V[v].x, V[v].y, V[v].z);
            boxes.emplace_back(b, f);
        }
        Pairs ref;
        CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& x, const Box& y) {
            if (intersect::triangles_cross_3d(V, T[x.info()], T[y.info()]))
                ref.emplace_back(std::min(x.info(), y.info()), std::max(x.info(), y.info()));
        });
        std::sort(ref.begin(), ref.end());
        ref.erase(std::unique(ref.begin(), ref.end()), ref.end());
        CAPTURE(name, ref.size());
        CHECK(intersect::self_intersections(V, T) == ref);
    }
}
