#include <catch2/catch.hpp>

#include <cmath>

#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

TEST_CASE("diagnose: a closed outward cube is clean", "[repair][diagnose]")
{
    const auto d = diagnose(fixtures::cube_surface());
    CHECK(d.facets == 12);
    CHECK(d.vertices == 8);
    CHECK(d.edges == 18);
    CHECK(d.shells == 1);
    CHECK(d.topologically_clean());
    CHECK(d.area == Approx(6.0));
    CHECK(d.signed_volume == Approx(1.0));
    CHECK(d.report.flagged.empty());
}

TEST_CASE("diagnose: an open box has four boundary edges", "[repair][diagnose]")
{
    auto m = fixtures::cube_surface();
    m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4); // drop the top
    const auto d = diagnose(m);
    CHECK(d.boundary_edges == 4);
    REQUIRE(d.report.find_flagged("boundary_edge"));
    CHECK(d.report.find_flagged("boundary_edge")->item_count() == 4);
    CHECK_FALSE(d.topologically_clean());
}

TEST_CASE("diagnose: a flipped facet makes three inconsistent edges", "[repair][diagnose]")
{
    auto m = fixtures::cube_surface();
    std::swap(m.triangles[5][0], m.triangles[5][1]);
    const auto d = diagnose(m);
    CHECK(d.inconsistent_edges == 3);
    CHECK(d.boundary_edges == 0);
}

TEST_CASE("diagnose: duplicate, degenerate and non-manifold facets", "[repair][diagnose]")
{
    auto m = fixtures::cube_surface();
    m.triangles.push_back({1, 0, 2}); // the reverse of facet 0: a duplicate
    m.positions.push_back({0.5, 0, 0});
    m.triangles.push_back({0, 8, 1}); // three collinear points on edge 0-1
    const auto d = diagnose(m);
    CHECK(d.duplicate_facets == 1);
    CHECK(d.report.find_flagged("duplicate_facet")->ids == std::vector<std::uint32_t>{12});
    CHECK(d.degenerate_facets == 1);
    CHECK(d.report.find_flagged("degenerate_facet")->ids == std::vector<std::uint32_t>{13});
    CHECK(d.high_aspect_facets == 1);
    // the duplicate adds a third use to 0-1, 0-2 and 1-2; the collinear facet a fourth to 0-1
    CHECK(d.nonmanifold_edges == 3);
}

TEST_CASE("diagnose: two cubes touching at a vertex are one shell", "[repair][diagnose]")
{
    auto a = fixtures::cube_surface();
    auto b = fixtures::cube_surface({1, 1, 1});
    // b's vertex 0 is a's vertex 7
    const auto base = static_cast<std::uint32_t>(a.positions.size());
    for (auto t : b.triangles) {
        for (auto& v : t)
            v = v == 0 ? 7 : v + base;
        a.triangles.push_back(t);
    }
    for (const auto& p : b.positions)
        a.positions.push_back(p);
    const auto d = diagnose(a);
    CHECK(d.shells == 1);
    CHECK(d.vertices == 15);
    auto c = fixtures::cube_surface({3, 0, 0});
    for (auto t : c.triangles) {
        for (auto& v : t)
            v += static_cast<std::uint32_t>(a.positions.size());
        a.triangles.push_back(t);
    }
    for (const auto& p : c.positions)
        a.positions.push_back(p);
    const auto d2 = diagnose(a);
    CHECK(d2.shells == 2);
    CHECK(d2.shell_of_facet.front() == 0);
    CHECK(d2.shell_of_facet.back() == 1);
}

TEST_CASE("is_high_aspect: the paper's eq. 4 with alpha = 1.5 degrees", "[repair][diagnose]")
{
    const double ca = std::cos(1.5 * 3.14159265358979323846 / 180.0);
    CHECK_FALSE(is_high_aspect({0, 0, 0}, {1, 0, 0}, {0.5, 0.8, 0}, ca)); // well shaped
    CHECK(is_high_aspect({0, 0, 0}, {1, 0, 0}, {0.5, 0.001, 0}, ca));     // apex ~179.8 degrees
    CHECK_FALSE(is_high_aspect({0, 0, 0}, {1, 0, 0}, {0.5, 0.05, 0}, ca)); // apex ~168.6 degrees
    CHECK(is_high_aspect({0, 0, 0}, {1, 0, 0}, {1.0 + 1e-5, 1e-6, 0}, ca)); // needle, l3 << l1
    CHECK(is_high_aspect({0, 0, 0}, {0, 0, 0}, {0, 0, 0}, ca));
}

TEST_CASE("diagnose: a vertex id out of range is refused", "[repair][diagnose]")
{
    auto m = fixtures::cube_surface();
    m.triangles.push_back({0, 1, 99});
    CHECK_THROWS_AS(diagnose(m), InvalidInput);
}
