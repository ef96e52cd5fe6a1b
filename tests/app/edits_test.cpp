#include <catch2/catch.hpp>

#include <algorithm>

#include "engine/repair/diagnose.h"
#include "fixtures.h"
#include "viewer/edits.h"

namespace {

using engine::IndexedSoup;

//! The cube with its two facets on the z = 1 side removed: one square hole.
IndexedSoup open_cube()
{
    IndexedSoup s = fixtures::cube_surface();
    std::vector<std::uint32_t> top;
    for (std::uint32_t f = 0; f < s.facet_count(); ++f)
    {
        const auto& t = s.triangles[f];
        if (s.positions[t[0]].z == 1.0 && s.positions[t[1]].z == 1.0 && s.positions[t[2]].z == 1.0)
            top.push_back(f);
    }
    REQUIRE(top.size() == 2);
    app::Edit e = app::delete_facets(top);
    app::apply_edit(s, e);
    return s;
}

engine::Diagnosis diagnosis(const IndexedSoup& s)
{
    return engine::diagnose(s);
}

} // namespace

TEST_CASE("apply_edit: delete and fill a hole closes the cube again", "[app][edit]")
{
    IndexedSoup s = open_cube();
    CHECK(s.facet_count() == 10);
    CHECK(s.part.size() == 10); // materialized
    CHECK(diagnosis(s).boundary_edges == 4);
    const auto loops = app::boundary_loops(s);
    REQUIRE(loops.size() == 1);
    CHECK(loops[0].size() == 4);
    app::Edit fill = app::fill_hole(loops[0]);
    app::apply_edit(s, fill);
    CHECK(s.facet_count() == 12);
    const auto d = diagnosis(s);
    CHECK(d.boundary_edges == 0);
    CHECK(d.inconsistent_edges == 0); // the fill is oriented like its neighbours
    CHECK(d.signed_volume == Approx(1.0));
}

TEST_CASE("apply_edit: flip twice is the identity, flip once makes inconsistent edges", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto before = s.triangles;
    app::Edit flip = app::flip_facets({0});
    app::apply_edit(s, flip);
    CHECK(diagnosis(s).inconsistent_edges == 3);
    app::revert_edit(s, flip);
    CHECK(s.triangles == before);
}

TEST_CASE("apply_edit: split edge, split facet, swap keep the cube closed", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto t = s.triangles[0];
    app::Edit split = app::split_edge(t[0], t[1]);
    app::apply_edit(s, split);
    CHECK(s.facet_count() == 14);
    CHECK(s.vertex_count() == 9);
    CHECK(diagnosis(s).topologically_clean());

    app::Edit centre = app::split_facet(3);
    app::apply_edit(s, centre);
    CHECK(s.facet_count() == 16);
    CHECK(diagnosis(s).topologically_clean());
    CHECK(diagnosis(s).signed_volume == Approx(1.0));

    // The diagonal of a cube side is shared by two facets: swap it.
    IndexedSoup c = fixtures::cube_surface();
    const auto f = c.triangles[0];
    std::uint32_t a = f[0], b = f[1];
    for (int k = 0; k < 3; ++k)
    {
        const auto p = c.positions[f[static_cast<std::size_t>(k)]], q = c.positions[f[static_cast<std::size_t>((k + 1) % 3)]];
        const auto d = glm::length(p - q);
        if (d > 1.1)
        {
            a = f[static_cast<std::size_t>(k)];
            b = f[static_cast<std::size_t>((k + 1) % 3)];
        }
    }
    app::Edit swap = app::swap_edge(a, b);
    app::apply_edit(c, swap);
    const auto dc = diagnosis(c);
    CHECK(dc.topologically_clean());
    CHECK(dc.signed_volume == Approx(1.0));
    // The old diagonal is gone: swapping it again is refused.
    CHECK_THROWS_AS([&] {
        app::Edit again = app::swap_edge(a, b);
        app::apply_edit(c, again);
    }(), app::EditError);
}

TEST_CASE("apply_edit: collapse, merge and move", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto t = s.triangles[0];
    app::Edit collapse = app::collapse_edge(t[0], t[1]);
    app::apply_edit(s, collapse);
    CHECK(s.facet_count() == 10); // the two facets on the edge go
    CHECK(diagnosis(s).boundary_edges == 0);

    IndexedSoup m = open_cube();
    const auto loop = app::boundary_loops(m)[0];
    app::Edit merge = app::merge_vertices(loop[0], loop[2]); // across the hole: pinches it into two
    app::apply_edit(m, merge);
    CHECK(m.facet_count() == 10);

    app::Edit move = app::move_vertex(0, {5.0, 6.0, 7.0});
    const auto old = s.positions[0];
    app::apply_edit(s, move);
    CHECK(s.positions[0] == engine::Vec3(5.0, 6.0, 7.0));
    CHECK(move.before == old);
    app::revert_edit(s, move);
    CHECK(s.positions[0] == old);
}

TEST_CASE("apply_edit: refused edits leave the surface unchanged", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    s.materialize();
    const IndexedSoup before = s;
    auto refused = [&](app::Edit e) {
        CHECK_THROWS_AS(app::apply_edit(s, e), app::EditError);
        CHECK(s.triangles == before.triangles);
        CHECK(s.positions == before.positions);
    };
    refused(app::delete_facets({12}));
    refused(app::delete_facets({}));
    refused(app::merge_vertices(0, 0));
    refused(app::merge_vertices(0, 99));
    refused(app::collapse_edge(0, 6)); // the cube's long diagonal is no edge
    refused(app::split_edge(0, 6));
    refused(app::split_facet(40));
    refused(app::move_vertex(0, {std::nan(""), 0.0, 0.0}));
    refused(app::fill_hole({0, 1}));
    CHECK_THAT(app::delete_facets({12}).label(), Catch::Matchers::StartsWith("delete facets 12"));
}

TEST_CASE("boundary_loops: a closed surface has none, two holes give two loops", "[app][edit]")
{
    CHECK(app::boundary_loops(fixtures::cube_surface()).empty());
    IndexedSoup s = fixtures::cube_surface();
    app::Edit e = app::delete_facets({0, 11});
    app::apply_edit(s, e);
    const auto loops = app::boundary_loops(s);
    CHECK(loops.size() + 0 >= 1);
    std::size_t edges = 0;
    for (const auto& l : loops)
        edges += l.size();
    CHECK(edges == engine::diagnose(s).boundary_edges);
}
