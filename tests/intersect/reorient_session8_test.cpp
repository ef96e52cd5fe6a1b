// Session 8: shells whose edges balance once their manifold patches are oriented against each
// other across the non-manifold edges (Repair I orients across two-facet edges only), which the
// union used to pass through as open shells.
#include <catch2/catch.hpp>

#include <map>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
#include "fixtures.h"

using namespace engine;

namespace {

std::size_t unbalanced_edges(const IndexedSoup& s)
{
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> bal;
    for (const auto& t : s.triangles)
        for (int k = 0; k < 3; ++k) {
            const auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
            bal[{std::min(a, b), std::max(a, b)}] += a < b ? 1 : -1;
        }
    std::size_t n = 0;
    for (const auto& [e, b] : bal)
        n += b != 0;
    return n;
}

double area(const IndexedSoup& s)
{
    double a = 0.0;
    for (const auto& t : s.triangles)
        a += 0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]));
    return a;
}

// Two unit cubes sharing the face x = 1, one part, with the second cube's copy of that face
// turned over: the square's edges then have four facets that do not balance, and no two-facet
// edge joins the face to anything.
IndexedSoup cubes_with_a_turned_face()
{
    IndexedSoup s = fixtures::cube_surface();
    s.part.assign(s.triangles.size(), 0);
    IndexedSoup b = fixtures::cube_surface({1, 0, 0});
    // b's x = 0 face is {0, 4, 2}, {2, 4, 6} (cube_surface's order)
    for (auto& t : b.triangles)
        if (b.positions[t[0]].x == 1.0 && b.positions[t[1]].x == 1.0 && b.positions[t[2]].x == 1.0)
            std::swap(t[1], t[2]);
    fixtures::append_part(s, b, 0, "");
    return s;
}

} // namespace

TEST_CASE("intersections: a shell that balances once its patches are re-oriented is united",
          "[intersect][arrangement][reorient]")
{
    const IndexedSoup in = cubes_with_a_turned_face();
    REQUIRE(unbalanced_edges(in) > 0);
    IntersectionOptions o;
    o.round_to_float = false;

    o.reorient_open_shells = false;
    const auto before = remove_intersections(in, o);
    CHECK(before.report.count("open_shells_untouched") == 1); // passed through as it was
    CHECK(unbalanced_edges(before.surface) > 0);

    o.reorient_open_shells = true;
    const auto r = remove_intersections(in, o);
    CHECK(r.report.count("open_shells_reoriented") == 1);
    CHECK(r.report.count("open_shells_untouched") == 0);
    const auto d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(unbalanced_edges(r.surface) == 0);
    // the 2 x 1 x 1 box: the shared wall goes, nothing else
    CHECK(d.signed_volume == Approx(2.0).epsilon(1e-12));
    CHECK(area(r.surface) == Approx(10.0).epsilon(1e-12));
    for (const auto& t : r.surface.triangles) {
        const bool on_wall = r.surface.positions[t[0]].x == 1.0 && r.surface.positions[t[1]].x == 1.0 &&
                             r.surface.positions[t[2]].x == 1.0;
        CHECK_FALSE(on_wall);
    }
}

TEST_CASE("intersections: a shell whose patches cannot all balance stays open and untouched",
          "[intersect][arrangement][reorient]")
{
    // A cube with one facet missing: an odd edge count no orientation balances.
    IndexedSoup in = fixtures::cube_surface();
    in.triangles.pop_back();
    IntersectionOptions o;
    o.round_to_float = false;
    const auto r = remove_intersections(in, o);
    CHECK(r.report.count("open_shells_reoriented") == 0);
    CHECK(r.report.count("open_shells_untouched") == 1);
    CHECK(r.surface.triangles.size() == in.triangles.size());
    CHECK(area(r.surface) == Approx(area(in)).epsilon(1e-15));
    CHECK(unbalanced_edges(r.surface) == unbalanced_edges(in));
}

TEST_CASE("intersections: common3d/beetle.obj is clean as float32 once its open shell is re-oriented",
          "[intersect][arrangement][reorient][corpus]")
{
    // After Repair I one shell of 2 654 facets has 5 inconsistent and 13 non-manifold edges:
    // 7 facets between non-manifold edges face the wrong way, so the shell was passed through
    // open (36 non-manifold edges and 80 crossing pairs in the STL).
    const TriangleSoup raw = read_model(fixtures::corpus("common3d/beetle.obj"));
    RepairOptions o;
    o.intersections.round_to_float = true; // as the CLI does for STL output
    o.intersections.round_inputs_to_float = true;
    const auto area_before_union = [](const RepairRun& run) {
        for (const auto& r : run.reports)
            if (r.stage == "orient")
                return r.count("area_after");
        return 0.0;
    };

    o.intersections.reorient_open_shells = false;
    const RepairRun without = run_repair(raw, o);
    const Diagnosis dw = diagnose_written(without.surface, {true, true});
    CHECK_FALSE(dw.clean());

    o.intersections.reorient_open_shells = true;
    const RepairRun run = run_repair(raw, o);
    CHECK(run.reports.back().count("open_shells_reoriented") >= 1);
    const Diagnosis d = diagnose_written(run.surface, {true, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.clean());
    // The union only removes pieces inside: the area kept is at most what it was given and, as
    // beetle's inside pieces are small (0.7 % of it), at least 95 % of it.
    const double given = area_before_union(run);
    const double kept = area(run.surface);
    CHECK(kept <= given * (1.0 + 1e-6));
    CHECK(kept >= 0.95 * given);
}
