// Session 13: the intersections stage's last pass flips the long edge of a sliver (a corner
// within a hair of an edge of its own facet: TetGen -p stops there with "very small input
// feature size") where the facet across is coplanar. No point moves; creases and intersection
// curves are left alone.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
#include "intersect/arrangement.h"
#include "fixtures.h"
#include "soup_builder.h"

using namespace engine;

namespace {

using Builder = fixtures::SoupBuilder;
const double e = std::ldexp(1.0, -24); // 6e-8: a float32 step at 0.5

// A unit cube whose top face has a vertex c a hair from one of its own facets' edges, and a box
// through the cube's +x side (below the top: the union cuts there, not on the top face).
// along_crease: c near the top face's edge y = 1 (a 90° crease to the +y face), else near its
// diagonal (the facet across is the other half of the top face: coplanar).
IndexedSoup cube_with_sliver(bool along_crease)
{
    Builder b;
    b.box({0, 0, 0}, {1, 1, 1}, "+z");
    const Vec3 up{0, 0, 1}, p0{0, 0, 1}, p1{1, 0, 1}, p2{1, 1, 1}, p3{0, 1, 1};
    if (along_crease) {
        const Vec3 c{0.5, 1 - e, 1};
        b.tri(p0, p1, c, up);
        b.tri(p1, p2, c, up);
        b.tri(p2, p3, c, up); // the sliver, long edge p2 p3 on the crease
        b.tri(p3, p0, c, up);
    } else {
        const Vec3 c{0.5, 0.5 + e, 1};
        b.tri(p0, p1, p2, up);
        b.tri(p0, p2, c, up); // the sliver, long edge p0 p2
        b.tri(p2, p3, c, up);
        b.tri(p3, p0, c, up);
    }
    b.box({0.7, 0.3, 0.2}, {1.5, 0.7, 0.6}, "");
    return b.s;
}

double min_height(const IndexedSoup& s)
{
    double h = 1e300;
    for (const auto& t : s.triangles) {
        const Vec3 &a = s.positions[t[0]], &b = s.positions[t[1]], &c = s.positions[t[2]];
        const double l = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
        h = std::min(h, glm::length(glm::cross(b - a, c - a)) / l);
    }
    return h;
}

double volume(const IndexedSoup& s)
{
    double v = 0;
    for (const auto& t : s.triangles)
        v += glm::dot(s.positions[t[0]], glm::cross(s.positions[t[1]], s.positions[t[2]])) / 6;
    return v;
}

std::set<std::array<double, 3>> points_of(const IndexedSoup& s)
{
    std::set<std::array<double, 3>> p;
    for (const auto& t : s.triangles)
        for (const auto v : t)
            p.insert({s.positions[v].x, s.positions[v].y, s.positions[v].z});
    return p;
}

} // namespace

TEST_CASE("intersections: a sliver on a planar face beside a cut is flipped away, nothing moves",
          "[intersect][union][slivers]")
{
    const IndexedSoup in = cube_with_sliver(false);
    IntersectionOptions o;
    o.flip_slivers = false;
    const auto before = remove_intersections(in, o);
    REQUIRE(before.report.count("intersecting_pairs") > 0); // a real union
    CHECK(min_height(before.surface) < 1e-7); // the sliver is there without the pass

    o.flip_slivers = true;
    const auto r = remove_intersections(in, o);
    CHECK(r.report.count("sliver_flips") == 1);
    CHECK(r.report.count("sliver_flip_slivers_before") == 1);
    CHECK(r.report.count("sliver_flip_slivers_after") == 0);
    CHECK(r.report.count("sliver_flip_reverted") == 0);
    CHECK(min_height(r.surface) > 1e-3); // the cut makes facets 0.03 high
    const ElementSet* es = r.report.find_changed("sliver_flip");
    REQUIRE(es != nullptr);
    CHECK(es->ids.size() == 2);
    // Same points, same curves, same volume; closed, no crossing pair (exact).
    CHECK(points_of(r.surface) == points_of(before.surface));
    CHECK(r.report.count("curves") == before.report.count("curves"));
    CHECK(volume(r.surface) == Approx(volume(before.surface)).epsilon(1e-12));
    CHECK(volume(r.surface) == Approx(1.0 + 0.5 * 0.4 * 0.4).epsilon(1e-12));
    const Diagnosis d = diagnose_written(r.surface, {false, true});
    CHECK(d.clean());
}

TEST_CASE("intersections: a sliver along a crease is not flipped (the surface would move)",
          "[intersect][union][slivers]")
{
    const IndexedSoup in = cube_with_sliver(true);
    const auto r = remove_intersections(in, {});
    CHECK(r.report.count("sliver_flips") == 0);
    CHECK(r.report.count("sliver_flip_slivers_after") == 1);
    CHECK(r.report.count("sliver_flip_refused_crease") == 1);
    CHECK(min_height(r.surface) < 1e-7);
    CHECK(diagnose_written(r.surface, {false, true}).clean());
}

TEST_CASE("flip_slivers: an exactly collinear corner's facet is replaced, a flip on a curve edge is refused",
          "[intersect][slivers]")
{
    // Square (0,0) (2,0) (2,2) (0,2) in z = 0 with m = (1,1) exactly on the diagonal: the facet
    // (a, b, m) has no area; flipping its edge splits the other half at m.
    const std::vector<Vec3> V{{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {1, 1, 0}};
    std::vector<Tri> T{{0, 1, 2}, {0, 2, 4}, {2, 3, 4}, {3, 0, 4}};
    const std::vector<std::uint32_t> part(4, 0);
    const std::vector<char> frozen(4, 0);
    auto t = T;
    const auto o = intersect::flip_slivers(V, t, part, {}, frozen, 1e-7, 1e-9, 16, no_progress());
    CHECK(o.flips == 1);
    CHECK(o.slivers_after == 0);
    for (const auto& f : t)
        CHECK_FALSE(intersect::degenerate(V, f));
    auto u = T;
    const std::set<std::uint64_t> curve{(std::uint64_t{0} << 32) | 2u};
    const auto q = intersect::flip_slivers(V, u, part, curve, frozen, 1e-7, 1e-9, 16, no_progress());
    CHECK(q.flips == 0);
    CHECK(q.refused_curve == 1);
    CHECK(u == T);
}

TEST_CASE("intersections: thingi10k/96582 as the CLI writes STL loses its sliver, written surface clean",
          "[intersect][union][slivers][corpus]")
{
    const TriangleSoup raw = read_model(fixtures::corpus("thingi10k/96582.stl"));
    RepairOptions o = fixtures::stl_repair_options();
    o.intersections.flip_slivers = false;
    const RepairRun without = run_repair(raw, o);
    o.intersections.flip_slivers = true;
    const RepairRun run = run_repair(raw, o);
    const StageReport& rep = run.reports.back();
    REQUIRE(rep.stage == "intersections");
    CHECK(rep.count("sliver_flips") >= 1);
    CHECK(rep.count("sliver_flip_slivers_after") < rep.count("sliver_flip_slivers_before"));
    Vec3 lo = run.surface.positions[0], hi = lo;
    for (const auto& p : run.surface.positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const double diag = glm::length(hi - lo);
    CHECK(min_height(without.surface) < 1e-7 * diag);
    CHECK(min_height(run.surface) > min_height(without.surface));
    CHECK(points_of(run.surface) == points_of(without.surface));
    CHECK(run.surface.facet_count() == without.surface.facet_count());
    CHECK(volume(run.surface) == Approx(volume(without.surface)).epsilon(1e-9));
    const Diagnosis d = diagnose_written(run.surface, {true, true});
    CHECK(d.clean());
}
