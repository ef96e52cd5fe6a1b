#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <map>

#include <glm/geometric.hpp>

#include "engine/repair/diagnose.h"
#include "fixtures.h"
#include "viewer/draw_data.h"

namespace {

engine::IndexedSoup open_box()
{
    engine::IndexedSoup box = fixtures::cube_surface();
    box.triangles.pop_back(); // one facet less: a triangular hole of 3 boundary edges
    return box;
}

} // namespace

TEST_CASE("to_draw_data: a cube gives flat corners, welded line vertices and each edge once",
          "[app][draw_data]")
{
    const engine::IndexedSoup cube = fixtures::cube_surface();
    const app::DrawData data = app::to_draw_data(cube);

    CHECK(data.facet_count() == 12);
    REQUIRE(data.corner_positions.size() == 36);
    REQUIRE(data.corner_normals.size() == 36);
    REQUIRE(data.corner_flags.size() == 36);
    CHECK(data.vertex_positions.size() == 8);
    CHECK(data.edge_count(app::EdgeKind::Wire) == 18); // 12 cube edges + 6 face diagonals
    CHECK(data.edge_count(app::EdgeKind::Boundary) == 0);
    CHECK(data.line_offsets.back() == data.line_indices.size());
    CHECK(data.skipped_ids == 0);

    // Positions are relative to the box centre.
    CHECK(data.origin.x == Approx(0.5));
    CHECK(data.origin.y == Approx(0.5));
    CHECK(data.origin.z == Approx(0.5));
    CHECK(data.bbox_min.x == Approx(-0.5f));
    CHECK(data.bbox_max.z == Approx(0.5f));

    for (std::size_t f = 0; f < 12; ++f)
    {
        const glm::vec3 n = data.corner_normals[3 * f];
        CHECK(glm::length(n) == Approx(1.0f));
        // Flat: the three corners share the facet normal.
        CHECK(data.corner_normals[3 * f + 1] == n);
        CHECK(data.corner_normals[3 * f + 2] == n);
        // Outward cube: the normal points away from the centre (the origin of the draw data).
        const glm::vec3 centroid = (data.corner_positions[3 * f] + data.corner_positions[3 * f + 1] +
                                    data.corner_positions[3 * f + 2]) / 3.0f;
        CHECK(glm::dot(n, centroid) > 0.0f);
        // Corner c of facet f is vertex triangles[f][c].
        for (std::size_t c = 0; c < 3; ++c)
            CHECK(data.corner_positions[3 * f + c] == data.vertex_positions[cube.triangles[f][c]]);
    }
}

TEST_CASE("to_draw_data: the diagnosis of an open box gives its boundary edges as lines",
          "[app][draw_data]")
{
    const engine::IndexedSoup box = open_box();
    const engine::Diagnosis diagnosis = engine::diagnose(box);
    REQUIRE(diagnosis.boundary_edges == 3);

    const app::DrawData data = app::to_draw_data(box, &diagnosis.report);
    CHECK(data.facet_count() == 11);
    CHECK(data.edge_count(app::EdgeKind::Boundary) == 3);
    CHECK(data.edge_count(app::EdgeKind::NonManifold) == 0);
    CHECK(data.skipped_ids == 0);

    // The boundary pairs are exactly the report's, in the report's order.
    const engine::ElementSet* boundary = diagnosis.report.find_flagged("boundary_edge");
    REQUIRE(boundary != nullptr);
    const std::size_t first = data.first_index(app::EdgeKind::Boundary);
    for (std::size_t i = 0; i < boundary->ids.size(); ++i)
        CHECK(data.line_indices[first + i] == boundary->ids[i]);
}

TEST_CASE("to_draw_data: report sets become line sets and facet flags, bad ids are skipped",
          "[app][draw_data]")
{
    const engine::IndexedSoup cube = fixtures::cube_surface();
    engine::StageReport report;
    report.flagged.push_back({"nonmanifold_edge", engine::ElementType::Edge, "", {0, 1, 2, 99}, {}});
    report.flagged.push_back({"inconsistent_edge", engine::ElementType::Edge, "", {4, 5}, {}});
    report.flagged.push_back({"degenerate_facet", engine::ElementType::Facet, "", {3, 500}, {}});
    report.flagged.push_back({"duplicate_facet", engine::ElementType::Facet, "", {3, 7}, {}});

    const app::DrawData data = app::to_draw_data(cube, &report);
    CHECK(data.edge_count(app::EdgeKind::NonManifold) == 1); // (2, 99) names a missing vertex
    CHECK(data.edge_count(app::EdgeKind::Inconsistent) == 1);
    CHECK(data.edge_count(app::EdgeKind::Boundary) == 0);
    CHECK(data.edge_count(app::EdgeKind::Degenerate) == 3); // the sides of facet 3
    CHECK(data.skipped_ids == 2); // the pair (2, 99) and facet 500
    const std::size_t nm = data.first_index(app::EdgeKind::NonManifold);
    CHECK(data.line_indices[nm] == 0);
    CHECK(data.line_indices[nm + 1] == 1);

    for (std::size_t c = 0; c < 3; ++c)
    {
        CHECK(data.corner_flags[3 * 3 + c] == (app::facet_degenerate | app::facet_duplicate));
        CHECK(data.corner_flags[3 * 7 + c] == app::facet_duplicate);
        CHECK(data.corner_flags[3 * 0 + c] == 0u);
    }
}

TEST_CASE("to_draw_data: far-off CAD coordinates keep their precision", "[app][draw_data]")
{
    // In float, 1e7 + 0.001 cannot be told from 1e7; relative to the origin it can.
    const engine::IndexedSoup cube = fixtures::cube_surface({1.0e7, -2.0e7, 3.0e7}, 0.001);
    const app::DrawData data = app::to_draw_data(cube);
    CHECK(data.origin.x == Approx(1.0e7 + 0.0005));
    CHECK(data.bbox_min.x == Approx(-0.0005f).epsilon(1e-4));
    CHECK(data.bbox_max.y == Approx(0.0005f).epsilon(1e-4));
    for (std::size_t f = 0; f < data.facet_count(); ++f)
        CHECK(glm::length(data.corner_normals[3 * f]) == Approx(1.0f));
}

TEST_CASE("to_draw_data: degenerate facets get a zero normal, unused vertices stay out of the box",
          "[app][draw_data]")
{
    engine::IndexedSoup soup;
    soup.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {100, 100, 100}};
    soup.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 1, 2}}; // a good one, a collinear one, a repeated vertex
    const app::DrawData data = app::to_draw_data(soup);
    CHECK(glm::length(data.corner_normals[0]) == Approx(1.0f));
    CHECK(data.corner_normals[3] == glm::vec3(0.0f));
    CHECK(data.corner_normals[6] == glm::vec3(0.0f));
    // Vertex 4 is used by no facet: the box is [0,2]x[0,1]x[0,0].
    CHECK(data.origin.x == Approx(1.0));
    CHECK(data.bbox_max.x == Approx(1.0f));
    CHECK(data.vertex_positions.size() == 5);

    // With the diagnosis, the two degenerate facets are drawn by their sides (no area to shade).
    const engine::Diagnosis diagnosis = engine::diagnose(soup);
    REQUIRE(diagnosis.degenerate_facets == 2);
    const app::DrawData flagged = app::to_draw_data(soup, &diagnosis.report);
    CHECK(flagged.edge_count(app::EdgeKind::Degenerate) == 3 + 2); // (1,1) has no length
    CHECK(flagged.corner_flags[3] == app::facet_degenerate);
    CHECK(flagged.corner_flags[0] == 0u);
}

TEST_CASE("to_draw_data: an empty surface gives empty arrays", "[app][draw_data]")
{
    const app::DrawData data = app::to_draw_data(engine::IndexedSoup{});
    CHECK(data.empty());
    CHECK(data.line_indices.empty());
    CHECK(data.bbox_min.x > data.bbox_max.x);
}

namespace {

//! The cube [-1,1]^3 with each face split into m x m squares (2 m^2 triangles each), welded,
//! every facet facing outwards.
engine::IndexedSoup fine_cube(int m)
{
    engine::IndexedSoup s;
    std::map<std::array<long, 3>, std::uint32_t> ids;
    auto vertex = [&](const engine::Vec3& p) {
        const std::array<long, 3> key{std::lround(p.x * 4 * m), std::lround(p.y * 4 * m), std::lround(p.z * 4 * m)};
        const auto [it, added] = ids.try_emplace(key, static_cast<std::uint32_t>(s.positions.size()));
        if (added)
            s.positions.push_back(p);
        return it->second;
    };
    for (int axis = 0; axis < 3; ++axis)
        for (const double side : {-1.0, 1.0})
            for (int i = 0; i < m; ++i)
                for (int j = 0; j < m; ++j)
                {
                    auto point = [&](int a, int b) {
                        engine::Vec3 p(0.0);
                        p[axis] = side;
                        p[(axis + 1) % 3] = -1.0 + 2.0 * a / m;
                        p[(axis + 2) % 3] = -1.0 + 2.0 * b / m;
                        return p;
                    };
                    const engine::Vec3 q[4] = {point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)};
                    for (const auto& tri : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}})
                    {
                        engine::Tri t{vertex(q[tri[0]]), vertex(q[tri[1]]), vertex(q[tri[2]])};
                        const engine::Vec3& a = s.positions[t[0]];
                        const engine::Vec3 n = glm::cross(s.positions[t[1]] - a, s.positions[t[2]] - a);
                        if (glm::dot(n, a) < 0.0)
                            std::swap(t[1], t[2]);
                        s.triangles.push_back(t);
                    }
                }
    return s;
}

} // namespace

TEST_CASE("cluster_lod: a fine cube becomes a coarse one of about the asked size, same shape and sides",
          "[app][draw_data][lod]")
{
    const engine::IndexedSoup cube = fine_cube(100); // 120 000 facets
    REQUIRE(cube.facet_count() == 120000);
    const glm::dvec3 origin(0.5, 0.0, 0.0);
    const app::LodSurface lod = app::cluster_lod(cube, origin, 5000);
    CHECK(lod.facet_count() > 2500);
    CHECK(lod.facet_count() < 10000);
    REQUIRE(lod.corner_positions.size() == 3 * lod.facet_count());
    REQUIRE(lod.corner_normals.size() == 3 * lod.facet_count());
    double area = 0.0;
    std::size_t outward = 0;
    for (std::size_t f = 0; f < lod.facet_count(); ++f)
    {
        REQUIRE(lod.source_facet[f] < cube.facet_count());
        const glm::dvec3 a = glm::dvec3(lod.corner_positions[3 * f]) + origin;
        const glm::dvec3 b = glm::dvec3(lod.corner_positions[3 * f + 1]) + origin;
        const glm::dvec3 c = glm::dvec3(lod.corner_positions[3 * f + 2]) + origin;
        for (const auto& p : {a, b, c})
            CHECK(glm::length(p) < std::sqrt(3.0) + 1e-4); // cluster means stay inside the hull
        area += 0.5 * glm::length(glm::cross(b - a, c - a));
        // The facet faces the same way as the one it stands for (outwards).
        if (glm::dot(glm::dvec3(lod.corner_normals[3 * f]), (a + b + c) / 3.0) > 0.0)
            ++outward;
    }
    CHECK(area == Approx(24.0).epsilon(0.1));
    CHECK(outward == lod.facet_count());
}

TEST_CASE("add_lod: only surfaces above lod_min_facets get a coarse stand-in", "[app][draw_data][lod]")
{
    const engine::IndexedSoup small = fine_cube(20);
    app::DrawData data = app::to_draw_data(small);
    app::add_lod(data, small);
    CHECK(data.lod == nullptr);
    const engine::IndexedSoup big = fine_cube(260); // 811 200 facets
    REQUIRE(big.facet_count() > app::lod_min_facets);
    app::DrawData big_data;
    big_data.origin = app::draw_origin(big);
    app::add_lod(big_data, big);
    REQUIRE(big_data.lod != nullptr);
    CHECK(big_data.lod->facet_count() > app::lod_target_facets / 2);
    CHECK(big_data.lod->facet_count() < app::lod_target_facets * 2);
}

namespace {

//! A strip of 2n triangles in the plane z = 0, made in order (as a front grows it).
engine::IndexedSoup strip(std::size_t n)
{
    engine::IndexedSoup s;
    for (std::size_t i = 0; i <= n; ++i)
    {
        s.positions.push_back({static_cast<double>(i), 0.0, 0.0});
        s.positions.push_back({static_cast<double>(i), 1.0, 0.0});
    }
    for (std::uint32_t i = 0; i < n; ++i)
    {
        const std::uint32_t a = 2 * i, b = a + 1, c = a + 2, d = a + 3;
        s.triangles.push_back({a, c, d});
        s.triangles.push_back({a, d, b});
    }
    return s;
}

} // namespace

TEST_CASE("to_draw_data: the wire is in owner-facet order; a grown surface keeps its facets as a prefix",
          "[app][draw_data]")
{
    const engine::IndexedSoup small = strip(5), big = strip(9);
    const app::DrawData a = app::to_draw_data(small);
    app::DrawData b = app::to_draw_data(big);
    REQUIRE(a.wire_facet_offsets.size() == a.facet_count() + 1);
    REQUIRE(b.wire_facet_offsets.size() == b.facet_count() + 1);
    CHECK(a.wire_facet_offsets.front() == 0);
    CHECK(a.wire_facet_offsets.back() == 2 * a.edge_count(app::EdgeKind::Wire));
    // Every edge once, owned by the highest facet that uses it.
    for (std::size_t f = 0; f < a.facet_count(); ++f)
        for (std::uint32_t i = a.wire_facet_offsets[f]; i < a.wire_facet_offsets[f + 1]; i += 2)
        {
            const std::uint32_t u = a.line_indices[i], v = a.line_indices[i + 1];
            std::size_t highest = ~std::size_t{0};
            for (std::size_t g = 0; g < small.triangles.size(); ++g)
                for (int c = 0; c < 3; ++c)
                {
                    const auto x = small.triangles[g][static_cast<std::size_t>(c)];
                    const auto y = small.triangles[g][static_cast<std::size_t>((c + 1) % 3)];
                    if ((x == u && y == v) || (x == v && y == u))
                        highest = g;
                }
            CHECK(highest == f);
        }
    // On the small one's origin (as the viewer makes the preview, on the document's), the big
    // strip starts with the small one: facets, vertices, and the wire owned by all but its last
    // facets (whose edges on the last column the big one's next facets share).
    b = app::to_draw_data(big, nullptr, &a.origin);
    CHECK(b.origin == a.origin);
    const app::PreviewKept kept = app::preview_kept(a, b);
    CHECK(kept.facets == a.facet_count());
    CHECK(kept.vertices == a.vertex_positions.size());
    // The last column's edge (vertices 10-11) belongs to a later facet in the big strip.
    CHECK(kept.lines < a.line_indices.size());
    CHECK(kept.lines >= a.wire_facet_offsets[a.facet_count() - 2]);
    CHECK(std::equal(a.line_indices.begin(), a.line_indices.begin() + static_cast<std::ptrdiff_t>(kept.lines),
                     b.line_indices.begin()));

    // A facet changed inside: only the facets before it are kept.
    engine::IndexedSoup moved = big;
    moved.positions[4].z = 0.5; // vertex 4 is first used by facet 2
    const app::DrawData c = app::to_draw_data(moved, nullptr, &a.origin);
    const app::PreviewKept changed = app::preview_kept(a, c);
    CHECK(changed.facets == 2);
    CHECK(changed.vertices == 4);
    // Another origin: nothing is kept.
    CHECK(app::preview_kept(a, app::to_draw_data(big)).facets == 0);
}
