// Session 8 repair fixes, each on the corpus file it was made for (needs ../shared).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

using fixtures::repaired_as_stl;
using fixtures::stage_count;

TEST_CASE("fill_gaps: a rim the directed walk cannot close (one edge the other way) is still a loop",
          "[repair][gaps][corpus]")
{
    // trimesh/bunny.ply.stl: around one hole of its base the fan split cuts a piece off whose
    // propagated parity disagrees with the rest, so one rim edge points against the others and the
    // directed walk ran into a vertex with no outgoing gap edge: 15 edges stayed open chains, the
    // union skipped the open model and 76 non-manifold edges and 7 pairs were left in the file.
    const TriangleSoup raw = read_model(fixtures::corpus("trimesh/bunny.ply.stl"));
    const double area_in = diagnose(weld_vertices(raw).surface).area;
    const RepairRun gaps = repaired_as_stl(raw, "gaps");
    CHECK(stage_count(gaps, "gaps", "boundary_edges_left") == 0.0);
    const RepairRun run = repaired_as_stl(raw);
    const Diagnosis d = diagnose_written(run.surface, {.float32 = true});
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.self_intersecting_pairs == 0);
    CHECK(std::abs(d.area - area_in) < 0.03 * area_in); // the base's holes are small (fills ~2 %)
}

TEST_CASE("fill_gaps: a rim found with an edge against it is covered only by a fill that passes the checks",
          "[repair][gaps][corpus]")
{
    // thingi10k/49220 (coincident layers): the undirected search finds an 8-edge rim with one
    // edge against it whose every cover crosses the layers; kept like an ordinary hole's fill
    // it added 1 068 of area (10 %) and 41 self-intersecting pairs. It stays open instead.
    const TriangleSoup raw = read_model(fixtures::corpus("thingi10k/49220.stl"));
    const RepairRun run = repaired_as_stl(raw, "gaps");
    const double area = stage_count(run, "gaps", "area_before");
    REQUIRE(area > 0.0);
    CHECK(stage_count(run, "gaps", "hole_fill_area") < 0.03 * area);
    CHECK(stage_count(run, "gaps", "boundary_edges_left") == 8.0);
}
