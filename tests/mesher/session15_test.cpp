// Session 15: background vertices that the mesh cuts off and no node can snap to are inserted
// as new nodes (MeshOptions::insert_background_vertices).
#include <catch2/catch.hpp>

#include <cmath>

#include "engine/mesher/advancing_front.h"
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
