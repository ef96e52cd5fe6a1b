// Session 9 repair fixes, each on the corpus file it was made for (needs ../shared).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/aspect.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

using fixtures::repaired_as_stl;
using fixtures::stage_count;

TEST_CASE("revise_high_aspect: needle collapses keep Generic_Twin_left's surface and volume",
          "[repair][aspect][corpus]")
{
    // manifold/Generic_Twin_7081.1.t0_left: a thin CAD part (about 1 thick, needles 200+ long).
    // Collapsing every needle whose neighbours kept their facing made 2 858 collapses that took
    // 9.1 % of the area and 29 % of the main shell's volume; with the displacement bound the
    // collapses that would move the surface are refused and the file comes out clean.
    const TriangleSoup raw = read_model(fixtures::corpus("manifold/Generic_Twin_7081.1.t0_left.obj.stl"));
    const Diagnosis in = diagnose(weld_vertices(raw).surface);
    REQUIRE(in.signed_volume > 0.0);

    const RepairRun aspect = repaired_as_stl(raw, "aspect");
    CHECK(stage_count(aspect, "aspect", "collapses_refused_moving") > 0.0);
    const Diagnosis after_aspect = diagnose(aspect.surface);
    CHECK(std::abs(after_aspect.area - in.area) < 0.005 * in.area);
    CHECK(std::abs(after_aspect.signed_volume - in.signed_volume) < 0.005 * in.signed_volume);

    const RepairRun run = repaired_as_stl(raw);
    const Diagnosis d = diagnose_written(run.surface, {.float32 = true});
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.self_intersecting_pairs == 0);
    CHECK(std::abs(d.area - in.area) < 0.01 * in.area);
    CHECK(std::abs(d.signed_volume - in.signed_volume) < 0.005 * in.signed_volume);
}

TEST_CASE("revise_high_aspect: the displacement bound off gives the old collapses back", "[repair][aspect][corpus]")
{
    // The option is the only difference: with the bound lifted the same file loses its volume,
    // which is what the first case guards against.
    const TriangleSoup raw = read_model(fixtures::corpus("manifold/Generic_Twin_7081.1.t0_left.obj.stl"));
    const IndexedSoup welded = weld_vertices(raw).surface;
    const Diagnosis in = diagnose(welded);
    AspectOptions off;
    off.max_displacement = -1.0;
    const auto loose = revise_high_aspect(welded, off);
    const auto bounded = revise_high_aspect(welded);
    CHECK(diagnose(loose.surface).signed_volume < 0.8 * in.signed_volume);
    CHECK(diagnose(bounded.surface).signed_volume > 0.995 * in.signed_volume);
    CHECK(bounded.report.count("collapsed") < loose.report.count("collapsed"));
}

TEST_CASE("revise_high_aspect: a needle on a curved strip is not collapsed across the bend", "[repair][aspect]")
{
    // A strip folded at x = 1 by 60 degrees; the needle (0, 1, 2) has its short edge 1-2 across
    // the bend: collapsing 2 onto 1 drags the bend vertex 2 off the folded half. Collapsing a
    // needle whose short edge lies in a plane is still done (the flat fixture of Fig. 5).
    const double c = std::cos(1.0471975511965976), s = std::sin(1.0471975511965976);
    IndexedSoup strip;
    strip.positions = {{0, 0, 0}, {1, 0, 0}, {1 + 0.02 * c, 0.001, 0.02 * s}, {0, 1, 0}, {1, 1, 0},
                       {1 + c, 1, s}, {1 + c, 0, s}};
    strip.triangles = {{0, 1, 2}, {0, 2, 3}, {2, 4, 3}, {2, 5, 4}, {2, 6, 5}, {1, 6, 2}};
    REQUIRE(diagnose(strip).high_aspect_facets >= 1);
    const auto r = revise_high_aspect(strip);
    CHECK(r.report.count("collapsed") == 0);
    CHECK(r.report.count("collapses_refused_moving") >= 1);
    CHECK(diagnose(r.surface).area == Approx(diagnose(strip).area).epsilon(1e-12));
    AspectOptions off;
    off.max_displacement = -1.0;
    CHECK(revise_high_aspect(strip, off).report.count("collapsed") >= 1);
}

TEST_CASE("revise_sticking: a node move may not grow the area around the node", "[repair][sticking][corpus]")
{
    // manifold/openscad-nonmanifold-crash.obj.stl: two Fig. 6 node moves (to the centroid of
    // the neighbours) spread their stars over new ground: +13.4 of 1 275.8 area in the stage
    // (the yardstick's +1.74 %), and the union's float32 output kept 41 crossing pairs.
    const TriangleSoup raw = read_model(fixtures::corpus("manifold/openscad-nonmanifold-crash.obj.stl"));
    const RepairRun sticking = repaired_as_stl(raw, "sticking");
    const double before = stage_count(sticking, "sticking", "area_before");
    REQUIRE(before > 0.0);
    CHECK(stage_count(sticking, "sticking", "area_after") <= before);
    const RepairRun run = repaired_as_stl(raw);
    const Diagnosis d = diagnose_written(run.surface, {.float32 = true});
    CHECK(d.boundary_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.self_intersecting_pairs == 0);
}
