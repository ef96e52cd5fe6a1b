// Session 11: internal walls. Bodies glued together whose export kept a piece of a contact face
// between them (a fin face, a strip of the floor one stood on) while the other body's matching
// face is gone: the rim of that piece has edges of three facets (or one), it is not planar, so
// no cap closes it. Mod 2 the rim bounds the leftover facets themselves, which have solid on
// both sides: they are taken out before the union.
#include <catch2/catch.hpp>

#include <map>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
#include "fixtures.h"
#include "soup_builder.h"

using namespace engine;

namespace {

using fixtures::odd_edges;
using Builder = fixtures::SoupBuilder;

// A 3 x 1 x 1 block L (all faces, split at x = 1.5) with two 1.5 x 1 x 1 blocks U1, U2 on it,
// side by side. Exported as glued bodies: L keeps its top (both halves), U1 keeps its +x face
// (the fin), U2 has no -x face, neither upper block has a bottom. Odd edges: L's top rim, the
// line x = 1.5 on it and the fin's other three edges (three facets each): one rim, not planar.
IndexedSoup glued_blocks_with_fin()
{
    Builder b;
    const Vec3 X{1, 0, 0}, Y{0, 1, 0}, Z{0, 0, 1};
    for (const double x0 : {0.0, 1.5}) {
        const double x1 = x0 + 1.5;
        for (const double z0 : {0.0, 1.0}) {
            const double z1 = z0 + 1.0;
            b.quad({x0, 0, z0}, {x1, 0, z0}, {x1, 0, z1}, {x0, 0, z1}, -Y); // front
            b.quad({x0, 1, z0}, {x1, 1, z0}, {x1, 1, z1}, {x0, 1, z1}, Y);  // back
        }
        b.quad({x0, 0, 0}, {x1, 0, 0}, {x1, 1, 0}, {x0, 1, 0}, -Z); // L's bottom
        b.quad({x0, 0, 1}, {x1, 0, 1}, {x1, 1, 1}, {x0, 1, 1}, Z);  // L's top: kept, inside
        b.quad({x0, 0, 2}, {x1, 0, 2}, {x1, 1, 2}, {x0, 1, 2}, Z);  // U's top
    }
    for (const double z0 : {0.0, 1.0}) {
        b.quad({0, 0, z0}, {0, 1, z0}, {0, 1, z0 + 1}, {0, 0, z0 + 1}, -X);
        b.quad({3, 0, z0}, {3, 1, z0}, {3, 1, z0 + 1}, {3, 0, z0 + 1}, X);
    }
    b.quad({1.5, 0, 1}, {1.5, 1, 1}, {1.5, 1, 2}, {1.5, 0, 2}, X); // U1's +x face: the fin
    return b.s;
}

void check_clean(const IndexedSoup& s)
{
    const Diagnosis d = diagnose_written(s, {false, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.clean());
}

} // namespace

TEST_CASE("intersections: a fin and a floor left between glued blocks are taken out as an internal wall",
          "[intersect][union][layers][walls]")
{
    const IndexedSoup in = glued_blocks_with_fin();
    REQUIRE(odd_edges(in) == 10);
    IntersectionOptions o;
    o.round_to_float = false;

    o.remove_internal_walls = false;
    const auto before = remove_intersections(in, o);
    CHECK(before.report.count("layer_caps") == 0); // the rim is not planar
    CHECK(before.report.count("open_shells_untouched") == 1);
    CHECK(odd_edges(before.surface) == 10);

    o.remove_internal_walls = true;
    const auto r = remove_intersections(in, o);
    CHECK(r.report.count("layer_walls") == 1);
    CHECK(r.report.count("layer_wall_facets") == 6); // L's top (4) and the fin (2)
    CHECK(r.report.count("layer_wall_area") == Approx(4.0).epsilon(1e-12));
    CHECK(r.report.count("layer_odd_edges_after") == 0);
    CHECK(r.report.count("open_shells_untouched") == 0);
    check_clean(r.surface);
    // The 3 x 1 x 2 block: its outside is all that is left.
    CHECK(diagnose(r.surface).signed_volume == Approx(6.0).epsilon(1e-12));
    CHECK(diagnose(r.surface).area == Approx(22.0).epsilon(1e-12));
    // The report names the wall's rim (10 edges, 8 vertices) in output vertex ids.
    const ElementSet* es = r.report.find_changed("internal_wall_removed");
    REQUIRE(es != nullptr);
    CHECK(es->item_count() == 1);
    CHECK(es->ids.size() == 8);
    for (const auto v : es->ids)
        CHECK(v < r.surface.positions.size());
    for (const auto f : r.input_facet)
        CHECK(f < in.triangles.size());
}

TEST_CASE("intersections: what has no solid on both sides is not a wall", "[intersect][union][layers][walls]")
{
    IntersectionOptions o;
    o.round_to_float = false;
    // A cube missing a facet: a hole, not a wall (the rim bounds no set of facets near it).
    IndexedSoup holed = fixtures::cube_surface();
    holed.triangles.pop_back();
    const auto h = remove_intersections(holed, o);
    CHECK(h.report.count("layer_walls") == 0);
    CHECK(h.surface.triangles.size() == holed.triangles.size());

    // A bent flap of two facets hanging off a cube's edge (its rim is not planar, so no cap
    // applies): mod 2 it bounds its own rim, but there is no solid on either side of it.
    IndexedSoup flap = fixtures::cube_surface();
    std::uint32_t a = 0, b = 0;
    for (const auto& t : flap.triangles)
        if (glm::length(flap.positions[t[0]] - flap.positions[t[1]]) == Approx(1.0)) {
            a = t[0];
            b = t[1];
            break;
        }
    const Vec3 mid = 0.5 * (flap.positions[a] + flap.positions[b]), away = mid - Vec3{0.5};
    const Vec3 along = flap.positions[b] - flap.positions[a];
    flap.positions.push_back(mid + 3.0 * away - 0.25 * along);                                 // t1
    flap.positions.push_back(mid + 3.0 * away + 0.75 * along + 0.5 * glm::cross(along, away)); // t2
    const auto t1 = static_cast<std::uint32_t>(flap.positions.size() - 2), t2 = t1 + 1;
    flap.triangles.push_back({a, b, t1});
    flap.triangles.push_back({b, t2, t1});
    REQUIRE(odd_edges(flap) == 4);
    const auto f = remove_intersections(flap, o);
    CHECK(f.report.count("layer_caps") == 0);
    CHECK(f.report.count("layer_walls") == 0);
    CHECK(f.report.count("layer_walls_refused") == 1);
    CHECK(f.surface.triangles.size() == flap.triangles.size());
}

TEST_CASE("intersections: thingi10k/42722 is clean as float32 once its internal walls are out",
          "[intersect][union][layers][walls][corpus]")
{
    // After Repair I one shell with 24 odd edges in two rims (14 and 10 edges) at the end blocks:
    // fin faces (x = +-3.57 at y < -14.29, x = +-3.08 at y > 14.29) and the floor strips at
    // z = 7.54 between the end blocks' lower and upper parts, with the other bodies' matching
    // faces missing. Before: passed through open, 4/20/6/0/0 as written.
    const TriangleSoup raw = read_model(fixtures::corpus("thingi10k/42722.stl"));
    RepairOptions o = fixtures::stl_repair_options();

    o.intersections.remove_internal_walls = false;
    const RepairRun without = run_repair(raw, o);
    CHECK_FALSE(diagnose_written(without.surface, {true, true}).clean());

    o.intersections.remove_internal_walls = true;
    const RepairRun run = run_repair(raw, o);
    const StageReport& rep = run.reports.back();
    CHECK(rep.count("layer_odd_edges_before") == 24);
    CHECK(rep.count("layer_odd_edges_after") == 0);
    CHECK(rep.count("layer_walls") == 2);
    CHECK(rep.count("layer_wall_facets") == 20);
    CHECK(rep.count("open_shells_untouched") == 0);
    const Diagnosis d = diagnose_written(run.surface, {true, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.clean());
    // Only the walls go: the area given to the stage less the walls', to 1e-4.
    double given = 0.0;
    for (const auto& r : run.reports)
        if (r.stage == "orient")
            given = r.count("area_after");
    const double kept = diagnose(run.surface).area;
    INFO("area given " << given << " walls " << rep.count("layer_wall_area") << " kept " << kept);
    CHECK(kept == Approx(given - rep.count("layer_wall_area")).epsilon(1e-4));
    CHECK(d.signed_volume > 0.0);
}
