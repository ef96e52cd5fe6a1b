// Session 9: layers glued without their contact face (stacked CAD bodies). Edges used by an odd
// number of facets are closed before the union: T-junctions split, planar rims on other surface
// capped. Without that the shell is open and passed through as it is.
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

void check_closed_and_free(const IndexedSoup& s)
{
    const Diagnosis d = diagnose_written(s, {false, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.self_intersecting_pairs == 0);
}

// Two unit boxes stacked along z, both contact faces dropped; the upper box's x = 0 side has an
// extra vertex on its lower edge (lifted by `lift`), the lower box's side does not: a T-junction.
IndexedSoup stacked_with_t_junction(double lift)
{
    Builder b;
    b.box({0, 0, 0}, {1, 1, 1}, "+z -x");
    b.box({0, 0, 1}, {1, 1, 2}, "-z -x");
    const Vec3 out{-1, 0, 0};
    b.quad({0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}, out);
    const Vec3 m{0, 0.5, 1 + lift};
    b.tri({0, 0, 1}, m, {0, 0, 2}, out);
    b.tri(m, {0, 1, 2}, {0, 0, 2}, out);
    b.tri(m, {0, 1, 1}, {0, 1, 2}, out);
    return b.s;
}

} // namespace

TEST_CASE("intersections: a T-junction between glued layers is split and the stack united",
          "[intersect][union][layers]")
{
    for (const double lift : {0.0, 1e-7}) {
        INFO("lift " << lift);
        const IndexedSoup in = stacked_with_t_junction(lift);
        REQUIRE(odd_edges(in) == 3); // the long edge below, the two short ones above
        IntersectionOptions o;
        o.round_to_float = false;

        o.close_layers = false;
        const auto before = remove_intersections(in, o);
        CHECK(before.report.count("open_shells_untouched") == 1);
        CHECK(odd_edges(before.surface) == 3);

        o.close_layers = true;
        const auto r = remove_intersections(in, o);
        CHECK(r.report.count("layer_odd_edges_before") == 3);
        CHECK(r.report.count("layer_odd_edges_after") == 0);
        CHECK(r.report.count("layer_tjunction_splits") == 1);
        CHECK(r.report.count("layer_edges_snapped") == (lift == 0.0 ? 0 : 1));
        CHECK(r.report.count("open_shells_untouched") == 0);
        check_closed_and_free(r.surface);
        CHECK(diagnose(r.surface).signed_volume == Approx(2.0).epsilon(1e-6));
        CHECK(diagnose(r.surface).area == Approx(10.0).epsilon(1e-6));
        REQUIRE(r.input_facet.size() == r.surface.triangles.size());
        for (const auto f : r.input_facet)
            CHECK(f < in.triangles.size());
    }
    // A closed model has no odd edge: the step does nothing.
    IntersectionOptions oc;
    oc.round_to_float = false;
    const auto c = remove_intersections(fixtures::cube_surface(), oc);
    CHECK(c.report.count("layer_odd_edges_before") == 0);
    CHECK(c.surface.triangles.size() == 12);
}

TEST_CASE("intersections: a body glued onto a face without its own bottom is capped and united",
          "[intersect][union][layers]")
{
    // A 4 x 4 x 1 slab, closed; on its top a 2 x 2 x 1 box without its bottom face, whose rim
    // runs through the interior of the slab's top facets (four edges of one facet each).
    Builder b;
    b.box({0, 0, 0}, {4, 4, 1}, "");
    b.box({1, 1, 1}, {3, 3, 2}, "-z");
    const IndexedSoup in = b.s;
    REQUIRE(odd_edges(in) == 4);
    IntersectionOptions o;
    o.round_to_float = false;

    o.close_layers = false;
    const auto before = remove_intersections(in, o);
    CHECK(before.report.count("open_shells_untouched") == 1);

    o.close_layers = true;
    const auto r = remove_intersections(in, o);
    CHECK(r.report.count("layer_caps") == 1);
    CHECK(r.report.count("layer_cap_facets") == 2);
    CHECK(r.report.count("layer_odd_edges_after") == 0);
    check_closed_and_free(r.surface);
    // slab + box; the slab's top under the box goes with the cap (a wall of multiplicity 0)
    CHECK(diagnose(r.surface).signed_volume == Approx(20.0).epsilon(1e-12));
    CHECK(diagnose(r.surface).area == Approx(48.0 - 4.0 + 8.0 + 4.0).epsilon(1e-12));
    for (const auto f : r.input_facet)
        CHECK(f < in.triangles.size());

    // A hole that no other surface covers is Repair I's: not capped, the shell stays open.
    IndexedSoup holed = fixtures::cube_surface();
    holed.triangles.pop_back();
    const auto h = remove_intersections(holed, o);
    CHECK(h.report.count("layer_odd_edges_before") == 3);
    CHECK(h.report.count("layer_caps") == 0);
    CHECK(h.report.count("open_shells_untouched") == 1);
    CHECK(h.surface.triangles.size() == holed.triangles.size());

    // Nor the free edge of a flat sheet (no body meets its rim): a lone triangle stays as it is.
    IndexedSoup sheet;
    sheet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    sheet.triangles = {{0, 1, 2}};
    const auto one = remove_intersections(sheet, o);
    CHECK(one.report.count("layer_caps") == 0);
    CHECK(one.surface.triangles.size() == 1);
}

namespace {

double stage_area(const RepairRun& run, const std::string& stage)
{
    for (const auto& r : run.reports)
        if (r.stage == stage)
            return r.count("area_after");
    return 0.0;
}

} // namespace

namespace {

// Repairs \p model as the CLI does for STL output, with and without the layer step, and checks
// the result as a float32 STL: clean by the exact check, the union adding no surface, and the
// volume the double-precision union's.
void check_layers_model(const std::string& model, double odd_before)
{
    const TriangleSoup raw = read_model(fixtures::corpus(model));
    RepairOptions o = fixtures::stl_repair_options();

    o.intersections.close_layers = false;
    const RepairRun without = run_repair(raw, o);
    CHECK_FALSE(diagnose_written(without.surface, {true, true}).clean());

    o.intersections.close_layers = true;
    const RepairRun run = run_repair(raw, o);
    const StageReport& rep = run.reports.back();
    CHECK(rep.count("layer_odd_edges_before") == odd_before);
    CHECK(rep.count("layer_odd_edges_after") == 0);
    CHECK(rep.count("layer_caps") >= 1);
    CHECK(rep.count("open_shells_untouched") == 0);
    const Diagnosis d = diagnose_written(run.surface, {true, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.clean());
    // The union removes the walls inside (the cap and the face under it); it adds nothing.
    const double given = stage_area(run, "orient");
    const double kept = diagnose(run.surface).area;
    INFO("area given " << given << " kept " << kept);
    CHECK(kept <= given * (1.0 + 1e-6));
    CHECK(kept >= 0.8 * given);
    // Float32 rounding moves the volume by next to nothing: the double union's to 1e-5.
    RepairOptions od = o;
    od.intersections.round_to_float = false;
    od.intersections.round_inputs_to_float = false;
    const double vd = diagnose(run_repair(raw, od).surface).signed_volume;
    INFO("volume float " << d.signed_volume << " double " << vd);
    CHECK(d.signed_volume > 0.0);
    CHECK(d.signed_volume == Approx(vd).epsilon(1e-5));
}

} // namespace

TEST_CASE("intersections: thingi10k/55581 is clean as float32 once its layers are closed",
          "[intersect][union][layers][corpus]")
{
    // After Repair I one shell with 22 odd edges in the plane y = -0.6209: a chain of vertices
    // 1.5e-7 of the diagonal off the long edge x = -6.7395 of the other layer (T-junctions), and
    // the rim of a body glued onto that face without its own. Passed through open before
    // (7 boundary, 23 non-manifold edges, 7 crossing pairs in the STL).
    check_layers_model("thingi10k/55581.stl", 22);
}

TEST_CASE("intersections: thingi10k/49220 is clean as float32 once its layers are closed",
          "[intersect][union][layers][corpus]")
{
    // 8 odd edges around a plate region at z = 8.37 (one rim vertex 0.0145 below the plane,
    // 1.1e-4 of the diagonal), covered by one layer only: the rim of a body glued there without
    // its contact face. Capped; of the two cap orientations the one that cancels against the
    // plate (less surface) is kept. Before: 21 non-manifold and 18 inconsistent edges.
    check_layers_model("thingi10k/49220.stl", 8);
}
