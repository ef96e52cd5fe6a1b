#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

namespace {
class StopAlways final : public Progress
{
public:
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return true; }
};
} // namespace

TEST_CASE("weld_vertices: a cube soup becomes 8 shared vertices", "[repair][weld]")
{
    const auto soup = fixtures::cube_soup();
    const auto r = weld_vertices(soup);
    CHECK(r.surface.vertex_count() == 8);
    CHECK(r.surface.facet_count() == 12);
    CHECK(r.report.count("merged_points") == 0);
    // every facet keeps its corners' coordinates and order
    for (std::size_t f = 0; f < 12; ++f)
        for (int c = 0; c < 3; ++c)
            CHECK(r.surface.positions[r.surface.triangles[f][static_cast<std::size_t>(c)]] ==
                  soup.points[soup.corner(f, c)]);
}

TEST_CASE("weld_vertices: +0.0 and -0.0 are the same corner", "[repair][weld]")
{
    TriangleSoup soup;
    soup.points = {{0.0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0, -0.0, 0}, {0, 1, 0}, {1, 0, 0}};
    const auto r = weld_vertices(soup);
    CHECK(r.surface.vertex_count() == 3);
    CHECK(std::signbit(r.surface.positions[0].x) == false);
}

TEST_CASE("weld_vertices: tolerance 0 keeps points one ulp apart", "[repair][weld]")
{
    TriangleSoup soup;
    const double x = std::nextafter(1.0, 2.0);
    soup.points = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {x, 0, 0}, {0, 0, 1}, {0, 1, 0}};
    CHECK(weld_vertices(soup).surface.vertex_count() == 4);
    const auto r = weld_vertices(soup, {.tolerance = 1e-12});
    CHECK(r.surface.vertex_count() == 3);
    CHECK(r.report.count("merged_points") == 1);
    // the cluster keeps the first-read point
    CHECK(r.surface.positions[0] == Vec3(1, 0, 0));
    REQUIRE(r.report.find_changed("merged_vertex"));
    CHECK(r.report.find_changed("merged_vertex")->ids == std::vector<std::uint32_t>{0});
}

TEST_CASE("weld_vertices: relative tolerance scales with the diagonal", "[repair][weld]")
{
    auto soup = fixtures::cube_soup({0, 0, 0}, 1000.0);
    soup.points[0] += Vec3(1e-3, 0, 0); // 1e-3 on a diagonal of 1732
    CHECK(weld_vertices(soup).surface.vertex_count() == 9);
    CHECK(weld_vertices(soup, {.tolerance = 1e-7, .relative = true}).surface.vertex_count() == 9);
    const auto r = weld_vertices(soup, {.tolerance = 1e-6, .relative = true});
    CHECK(r.surface.vertex_count() == 8);
    CHECK(r.epsilon == Approx(1e-6 * std::sqrt(3.0) * 1000.0));
}

TEST_CASE("weld_vertices: transitive chains merge whatever the order", "[repair][weld]")
{
    // a - b - c spaced 0.6 eps apart: a and c are 1.2 eps apart but joined through b.
    const double eps = 1e-3;
    std::vector<Vec3> chain = {{0, 0, 0}, {0.6e-3, 0, 0}, {1.2e-3, 0, 0}};
    std::vector<int> order = {0, 1, 2};
    do {
        TriangleSoup soup;
        for (int i : order)
            soup.points.push_back(chain[static_cast<std::size_t>(i)]);
        // pad to full facets with far-away distinct points
        soup.points.push_back({5, 5, 5});
        soup.points.push_back({6, 5, 5});
        soup.points.push_back({5, 6, 5});
        const auto r = weld_vertices(soup, {.tolerance = eps});
        CHECK(r.surface.vertex_count() == 4);
        // the representative is the first point read
        CHECK(r.surface.positions[0] == chain[static_cast<std::size_t>(order[0])]);
        // the first facet collapsed entirely: reported as degenerate by the merge
        REQUIRE(r.report.find_flagged("degenerate_by_merge"));
        CHECK(r.report.find_flagged("degenerate_by_merge")->ids == std::vector<std::uint32_t>{0});
    } while (std::next_permutation(order.begin(), order.end()));
}

TEST_CASE("weld_vertices: pairs across bin boundaries are found (27 neighbours)", "[repair][weld]")
{
    // Random points plus a jittered copy of each within eps: every copy must merge with its
    // original, wherever the bin boundaries fall.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-10, 10), j(-0.4e-4, 0.4e-4);
    TriangleSoup soup;
    const int n = 3000;
    for (int i = 0; i < n; ++i)
        soup.points.push_back({u(rng), u(rng), u(rng)});
    for (int i = 0; i < n; ++i)
        soup.points.push_back(soup.points[static_cast<std::size_t>(i)] + Vec3(j(rng), j(rng), j(rng)));
    const auto r = weld_vertices(soup, {.tolerance = 1e-4});
    CHECK(r.surface.vertex_count() == static_cast<std::size_t>(n));
    CHECK(r.report.count("clusters") == n);
}

TEST_CASE("weld_vertices: a merge that makes an edge non-manifold is reported", "[repair][weld]")
{
    // Two triangles sharing edge (0,1) and a third whose edge lies eps away from it.
    TriangleSoup soup;
    soup.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0, -1, 0},
                   {0, 0, 1e-9}, {1, 0, 1e-9}, {0, 0, 1}};
    const auto exact = weld_vertices(soup);
    CHECK(exact.surface.vertex_count() == 7);
    CHECK_FALSE(exact.report.find_flagged("nonmanifold_by_merge"));
    const auto r = weld_vertices(soup, {.tolerance = 1e-6});
    CHECK(r.surface.vertex_count() == 5);
    REQUIRE(r.report.find_flagged("nonmanifold_by_merge"));
    CHECK(r.report.find_flagged("nonmanifold_by_merge")->ids == std::vector<std::uint32_t>{0, 1});
}

TEST_CASE("weld_vertices: bad tolerance is refused and a stop request is honoured", "[repair][weld]")
{
    const auto soup = fixtures::cube_soup();
    CHECK_THROWS_AS(weld_vertices(soup, {.tolerance = -1}), InvalidInput);
    CHECK_THROWS_AS(weld_vertices(soup, {.tolerance = std::numeric_limits<double>::quiet_NaN()}), InvalidInput);
    StopAlways stop;
    CHECK_THROWS_AS(weld_vertices(soup, {}, stop), Cancelled);
}

TEST_CASE("weld_vertices: an empty soup gives an empty surface", "[repair][weld]")
{
    const auto r = weld_vertices(TriangleSoup{});
    CHECK(r.surface.vertex_count() == 0);
    CHECK(r.surface.facet_count() == 0);
}

TEST_CASE("weld_vertices: facets far out of place (a record read out of step) are refused with the figures", "[repair][weld]")
{
    // A unit cube plus one facet with coordinates near 1e38 (a misaligned binary STL record):
    // the exact union spent minutes on such files. The span is 1e38 / ~1: refused.
    const TriangleSoup cube = fixtures::cube_soup();
    REQUIRE(cube.triangles.empty()); // 3 points per facet
    const auto with = [&cube](Vec3 a, Vec3 b, Vec3 c)
    {
        TriangleSoup s = cube;
        s.points.insert(s.points.end(), {a, b, c});
        if (!s.part.empty())
            s.part.push_back(s.part.back());
        if (!s.source_facet.empty())
            s.source_facet.push_back(static_cast<std::uint32_t>(s.source_facet.size()));
        return s;
    };
    try
    {
        (void)weld_vertices(with({1.6e38, -3.2e38, 1e-30}, {2.5e37, 1.0, -1.1e38}, {0.5, 7e37, 3e36}));
        FAIL("not refused");
    }
    catch (const InvalidInput& e)
    {
        CHECK(std::string(e.what()).find("typical facet edge") != std::string::npos);
    }
    // A large but sane span (a 1e8-long strip beside the cube) is kept, as is the cube itself.
    CHECK(weld_vertices(with({0, 0, 0}, {1e8, 0, 0}, {1e8, 1, 0})).surface.facet_count() == 13);
    CHECK(weld_vertices(cube).surface.facet_count() == 12);
}
