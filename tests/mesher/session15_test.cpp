// Session 15: background vertices that the mesh cuts off and no node can snap to are inserted
// as new nodes (MeshOptions::insert_background_vertices).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/size_field.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

namespace {

//! A 10 × 10 × 4 box whose top face carries a shallow square pyramid (base 2 × 2 at the centre,
//! apex \p bump above the face): its creases (14° for bump 0.25) are far below the feature angle,
//! so the top face is one patch and the apex a plain background vertex.
IndexedSoup box_with_bump(double bump)
{
    IndexedSoup s;
    const double W = 10.0, H = 4.0;
    // 0-3 bottom, 4-7 top corners, 8-11 the pyramid's base, 12 its apex.
    for (const double z : {0.0, H})
    {
        s.positions.push_back({0, 0, z});
        s.positions.push_back({W, 0, z});
        s.positions.push_back({W, W, z});
        s.positions.push_back({0, W, z});
    }
    s.positions.push_back({4, 4, H});
    s.positions.push_back({6, 4, H});
    s.positions.push_back({6, 6, H});
    s.positions.push_back({4, 6, H});
    s.positions.push_back({5, 5, H + bump});
    auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { s.triangles.push_back({a, b, c}); };
    tri(0, 2, 1), tri(0, 3, 2); // bottom (facing -z)
    for (std::uint32_t i = 0; i < 4; ++i)
    {
        const std::uint32_t j = (i + 1) % 4;
        tri(i, j, 4 + j), tri(i, 4 + j, 4 + i); // sides
        // The top face: the ring between the outer square and the pyramid's base, the pyramid.
        tri(4 + i, 4 + j, 8 + j), tri(4 + i, 8 + j, 8 + i);
        tri(8 + i, 8 + j, 12);
    }
    return s;
}

MeshOptions coarse()
{
    MeshOptions o;
    o.size.h = 2.5;
    // Uniform sizing: no curvature or crease refinement around the bump, so the triangles of
    // the top face span it and the snap is off: the insertion alone.
    o.size.chord_tolerance = 0.0;
    o.size.curve_curvature = false;
    o.snap_reach = 0.0;
    return o;
}

} // namespace

TEST_CASE("mesher: a bump's apex that the mesh cuts off is inserted as a node (generated box)", "[mesher]")
{
    const IndexedSoup in = box_with_bump(0.25);
    const Vec3 apex = in.positions[12];
    MeshOptions o = coarse();
    o.insert_background_vertices = false;
    const MeshResult without = mesh_surface(in, o);
    o.insert_background_vertices = true;
    const MeshResult with = mesh_surface(in, o);
    auto nearest_node = [&](const MeshResult& r)
    {
        double d = 1e300;
        for (const Vec3& p : r.surface.positions)
            d = std::min(d, glm::length(p - apex));
        return d;
    };
    CAPTURE(without.quality.hausdorff, with.quality.hausdorff, without.quality.triangles, with.quality.triangles,
            nearest_node(without), nearest_node(with), with.report.count("inserted_background_vertices"));
    // Without: no node at the apex, the mesh passes under it.
    CHECK(without.report.count("inserted_background_vertices") == 0);
    CHECK(nearest_node(without) > 0.1);
    CHECK(without.quality.hausdorff > 0.1);
    // With: a node exactly there, the surface-to-mesh distance a fraction of it.
    CHECK(with.report.count("inserted_background_vertices") >= 1);
    CHECK(nearest_node(with) == 0.0);
    CHECK(with.quality.hausdorff < 0.5 * without.quality.hausdorff);
    for (const MeshResult* r : {&without, &with})
    {
        const Diagnosis d = diagnose(r->surface);
        CHECK(d.boundary_edges == 0);
        CHECK(d.nonmanifold_edges == 0);
        CHECK(d.inconsistent_edges == 0);
        CHECK(d.degenerate_facets == 0);
        CHECK(r->quality.self_intersecting_pairs == 0);
    }
    // No new triangle below 30° (the insertion keeps only rings without one).
    CHECK(with.quality.min_angle_below_30 <= without.quality.min_angle_below_30);
    // Deterministic.
    const MeshResult again = mesh_surface(in, o);
    CHECK(again.surface.positions == with.surface.positions);
    CHECK(again.surface.triangles == with.surface.triangles);
}

TEST_CASE("mesher: a flat face gets no insertion (generated box)", "[mesher]")
{
    // Without the bump every background vertex of the top face is flat or on a feature.
    const MeshResult r = mesh_surface(box_with_bump(0.0), coarse());
    CHECK(r.report.count("inserted_background_vertices") == 0);
}

namespace {

RepairRun repaired(const char* model)
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + model;
    REQUIRE(std::filesystem::exists(path));
    return run_repair(read_model(path));
}

} // namespace

TEST_CASE("size field: a corner between two curves next to a fillet gets the fillet's size (gearwheel.bin)",
          "[mesher][size][corpus]")
{
    // The aspect stage collapses one fillet vertex of each lightening hole's top rim, so the rim
    // turns by 45° at the next vertex: a corner (corner_angle 40°) where two curves end. Its size
    // was the crease rule's 0.3 h, while the same vertex on the bottom rim, inside a curve, had
    // 0.13; the wall's triangles cut the fillet (CLI at h = 1: 0.136 % of the diagonal).
    const RepairRun rr = repaired("stl-models/objects/gearwheel.bin.stl");
    MeshOptions o;
    o.size.h = 1.0; // the peer table's coarser size (diagonal 59.5)
    const Features f = detect_features(rr.surface, o.features);
    const Vec3 top_corner{11.8655, 14.507, 8.0};
    std::uint32_t v = invalid_id;
    for (std::uint32_t i = 0; i < rr.surface.vertex_count(); ++i)
        if (glm::length(rr.surface.positions[i] - top_corner) < 1e-3)
            v = i;
    REQUIRE(v != invalid_id);
    CHECK(f.corner[v] == 1);
    SizeOptions without = o.size;
    without.corner_curvature = false;
    CHECK(compute_size_field(rr.surface, f, without).vertex_h[v] > 0.25);
    CHECK(compute_size_field(rr.surface, f, o.size).vertex_h[v] < 0.15);
    // End to end: the wall's triangles no longer cut the fillets.
    const MeshResult r = mesh_surface(rr.surface, o);
    CAPTURE(r.quality.hausdorff_relative, r.quality.triangles);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(r.quality.hausdorff_relative < 0.001);
    CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
}

TEST_CASE("size field: a corner between straight sides keeps its size (Creality-ender3_bed's letters)",
          "[mesher][size][corpus]")
{
    // The letters' 45° corners join straight sides (no neighbour turns by 5°): a kink, not a
    // curvature. Without the neighbour condition the rule made 197 k -> 279 k triangles here
    // (session 14) for the same Hausdorff distance.
    const RepairRun rr = repaired("prusa-slicer/Creality-ender3_bed.stl");
    MeshOptions o;
    o.size.h = 8.75478441; // diagonal/40
    const Features f = detect_features(rr.surface, o.features);
    SizeOptions without = o.size;
    without.corner_curvature = false;
    const SizeField a = compute_size_field(rr.surface, f, o.size), b = compute_size_field(rr.surface, f, without);
    std::size_t smaller = 0;
    for (std::size_t i = 0; i < a.vertex_h.size(); ++i)
        smaller += a.vertex_h[i] < b.vertex_h[i];
    CHECK(smaller == 0);
}

TEST_CASE("mesher: a size that asks for more than max_triangles is refused before any front work", "[mesher]")
{
    // The 10 × 10 × 4 box (area 360) at h = 0.001 asks for ~8e8 triangles: refused at once with
    // the estimate, instead of hours of fronts (the fuzz campaign's cube with a vertex at 1e11).
    const IndexedSoup in = box_with_bump(0.25);
    MeshOptions o;
    o.size.h = 0.001;
    try
    {
        (void)mesh_surface(in, o);
        FAIL("not refused");
    }
    catch (const InvalidInput& e)
    {
        CHECK(std::string(e.what()).find("max-triangles") != std::string::npos);
    }
    // The estimate is on the low side of the count the mesher then makes (within a factor 4),
    // and a limit just above it lets the run through.
    o.size.h = 1.0;
    const MeshResult r = mesh_surface(in, o);
    const double expected = r.report.count("expected_triangles");
    CAPTURE(expected, r.quality.triangles);
    CHECK(expected > 0.25 * static_cast<double>(r.quality.triangles));
    CHECK(expected < 1.2 * static_cast<double>(r.quality.triangles));
    o.max_triangles = 1.05 * expected;
    CHECK(mesh_surface(in, o).quality.triangles == r.quality.triangles);
    o.max_triangles = 0.5 * expected;
    CHECK_THROWS_AS(mesh_surface(in, o), InvalidInput);
}
