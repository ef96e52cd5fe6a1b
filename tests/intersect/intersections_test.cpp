#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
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

// Concatenates cubes, one part each (or one part for all when single_part).
IndexedSoup cubes(const std::vector<std::pair<Vec3, double>>& list, bool single_part = false)
{
    IndexedSoup s;
    for (std::size_t i = 0; i < list.size(); ++i)
        fixtures::append_part(s, fixtures::cube_surface(list[i].first, list[i].second),
                              single_part ? 0u : static_cast<std::uint32_t>(i),
                              !single_part || i == 0 ? "cube" + std::to_string(i) : "");
    return s;
}

// Closed, manifold, consistently oriented, nothing degenerate; returns the signed volume.
double check_clean(const IndexedSoup& s)
{
    const Diagnosis d = diagnose(s);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    return d.signed_volume;
}

// Every output vertex lies on one of the input's axis-aligned cube faces.
bool on_cube_surface(const Vec3& p, const std::vector<std::pair<Vec3, double>>& list)
{
    for (const auto& [o, s] : list) {
        bool inside = true, on_face = false;
        for (int k = 0; k < 3; ++k) {
            if (p[k] < o[k] || p[k] > o[k] + s)
                inside = false;
            if (p[k] == o[k] || p[k] == o[k] + s)
                on_face = true;
        }
        if (inside && on_face)
            return true;
    }
    return false;
}

} // namespace

TEST_CASE("remove_intersections: two crossing cubes become their union (Fig. 16)",
          "[repair][intersections]")
{
    const std::vector<std::pair<Vec3, double>> list = {{{0, 0, 0}, 1.0}, {{0.3, 0.4, -0.2}, 1.0}};
    const auto r = remove_intersections(cubes(list));
    const double volume = check_clean(r.surface);
    CHECK(volume == Approx(2.0 - 0.7 * 0.6 * 0.8).epsilon(1e-12));
    CHECK(r.all_fixed);
    CHECK(r.report.count("intersecting_pairs") == 1);
    const auto* pairs = r.report.find_flagged("part_pair");
    REQUIRE(pairs);
    CHECK(pairs->ids == std::vector<std::uint32_t>{0, 1});
    const auto* curves = r.report.find_flagged("intersection_curve");
    REQUIRE(curves);
    CHECK(curves->item_count() >= 1);
    CHECK(r.report.count("facets_cut") > 0);
    CHECK(r.report.count("pieces_removed_inside") > 0);
    // The curve lies on both cubes' surfaces; every output point lies on the input surface.
    for (const auto v : curves->ids) {
        const Vec3 p = r.surface.positions[v];
        CHECK(on_cube_surface(p, {list[0]}));
        CHECK(on_cube_surface(p, {list[1]}));
    }
    for (const auto& p : r.surface.positions)
        CHECK(on_cube_surface(p, list));
    REQUIRE(r.surface.part.size() == r.surface.triangles.size());
    CHECK(std::count(r.surface.part.begin(), r.surface.part.end(), 1u) > 0);
}

TEST_CASE("remove_intersections: the curve of two crossing cubes is one closed loop",
          "[repair][intersections]")
{
    const auto r = remove_intersections(cubes({{{0, 0, 0}, 1.0}, {{0.5, 0.5, 0.5}, 1.0}}));
    CHECK(check_clean(r.surface) == Approx(2.0 - 0.125).epsilon(1e-12));
    const auto* curves = r.report.find_flagged("intersection_curve");
    REQUIRE(curves);
    REQUIRE(curves->item_count() == 1);
    CHECK(curves->ids.front() == curves->ids.back());
    CHECK(curves->ids.size() >= 7); // the hexagonal loop of Fig. 16, vertices at its corners
}

TEST_CASE("remove_intersections: a cube inside a cube is removed", "[repair][intersections]")
{
    const auto r = remove_intersections(cubes({{{0, 0, 0}, 3.0}, {{1, 1, 1}, 1.0}}));
    CHECK(check_clean(r.surface) == Approx(27.0));
    CHECK(r.surface.facet_count() == 12);
    CHECK(r.report.count("shells_removed_inside") == 1);
    CHECK(std::count(r.surface.part.begin(), r.surface.part.end(), 1u) == 0);
}

TEST_CASE("remove_intersections: a cavity shell inside its solid is kept", "[repair][intersections]")
{
    auto s = cubes({{{0, 0, 0}, 3.0}, {{1, 1, 1}, 1.0}}, true);
    for (std::size_t f = 12; f < 24; ++f)
        std::swap(s.triangles[f][1], s.triangles[f][2]); // inner shell inward: a void
    const auto r = remove_intersections(s);
    CHECK(check_clean(r.surface) == Approx(26.0));
    CHECK(r.surface.facet_count() == 24);
    CHECK(r.report.count("shells_removed_inside") == 0);
}

TEST_CASE("remove_intersections: cubes touching along a whole face (coplanar contact)",
          "[repair][intersections]")
{
    const auto r = remove_intersections(cubes({{{0, 0, 0}, 1.0}, {{1, 0, 0}, 1.0}}));
    CHECK(check_clean(r.surface) == Approx(2.0).epsilon(1e-12));
    CHECK(r.report.count("intersecting_pairs") == 1);
    // no facet of the shared wall x = 1 survives
    for (const auto& t : r.surface.triangles) {
        bool all_on_wall = true;
        for (const auto v : t)
            all_on_wall = all_on_wall && r.surface.positions[v].x == 1.0;
        CHECK_FALSE(all_on_wall);
    }
}

TEST_CASE("remove_intersections: cubes sharing a face region", "[repair][intersections]")
{
    SECTION("contact inside one face")
    {
        const auto r = remove_intersections(cubes({{{0, 0, 0}, 1.0}, {{1, 0.25, 0.25}, 0.5}}));
        CHECK(check_clean(r.surface) == Approx(1.0 + 0.125).epsilon(1e-12));
    }
    SECTION("offset faces overlapping in a quarter")
    {
        const auto r = remove_intersections(cubes({{{0, 0, 0}, 1.0}, {{1, 0.5, 0.5}, 1.0}}));
        CHECK(check_clean(r.surface) == Approx(2.0).epsilon(1e-12));
        CHECK(r.report.count("intersecting_pairs") == 1);
    }
}

TEST_CASE("remove_intersections: shells of a single part are the parts", "[repair][intersections]")
{
    const auto r = remove_intersections(cubes({{{0, 0, 0}, 1.0}, {{0.5, 0.5, 0.5}, 1.0}}, true));
    CHECK(r.report.count("parts") == 2);
    CHECK(check_clean(r.surface) == Approx(1.875).epsilon(1e-12));
}

TEST_CASE("remove_intersections: separate parts are left as they are", "[repair][intersections]")
{
    const auto in = cubes({{{0, 0, 0}, 1.0}, {{2, 0, 0}, 1.0}});
    const auto r = remove_intersections(in);
    CHECK(r.surface.facet_count() == 24);
    CHECK(check_clean(r.surface) == Approx(2.0));
    CHECK(r.report.count("intersecting_pairs") == 0);
    CHECK(r.report.count("facets_cut") == 0);
}

TEST_CASE("remove_intersections: three cubes in a row crossing pairwise", "[repair][intersections]")
{
    const auto r = remove_intersections(
        cubes({{{0, 0, 0}, 1.0}, {{0.5, 0, 0}, 1.0}, {{1.0, 0.25, 0.25}, 1.0}}));
    // union: [0,1.5]x[0,1]^2 plus [1,2]x[.25,1.25]^2 minus overlap [1,1.5]x[.25,1]^2
    const double expected = 1.5 + 1.0 - 0.5 * 0.75 * 0.75;
    CHECK(check_clean(r.surface) == Approx(expected).epsilon(1e-12));
    CHECK(r.report.count("intersecting_pairs") == 3);
}

TEST_CASE("remove_intersections: stops when asked", "[repair][intersections]")
{
    const auto in = cubes({{{0, 0, 0}, 1.0}, {{0.5, 0.5, 0.5}, 1.0}});
    StopAlways stop;
    CHECK_THROWS_AS(remove_intersections(in, {}, stop), Cancelled);
}

TEST_CASE("remove_intersections: bad vertex ids are an InvalidInput", "[repair][intersections]")
{
    IndexedSoup s;
    s.positions = {{0, 0, 0}};
    s.triangles = {{0, 1, 2}};
    CHECK_THROWS_AS(remove_intersections(s), InvalidInput);
}

TEST_CASE("run_repair: intersections is the last stage", "[repair][intersections][pipeline]")
{
    const auto names = repair_stage_names();
    REQUIRE(!names.empty());
    CHECK(names.back() == "intersections");
    auto surface = cubes({{{0, 0, 0}, 1.0}, {{0.5, 0.5, 0.5}, 1.0}});
    surface.materialize();
    const auto run = run_repair(fixtures::to_soup(surface));
    CHECK(run.reports.back().stage == "intersections");
    CHECK(check_clean(run.surface) == Approx(1.875).epsilon(1e-12));
}
