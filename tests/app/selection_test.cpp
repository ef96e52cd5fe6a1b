#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>

#include "fixtures.h"
#include "viewer/edits.h"
#include "viewer/files.h"
#include "viewer/selection.h"

TEST_CASE("grow_by_zone: across manifold edges only, grow_by_angle stops at creases", "[app][selection]")
{
    engine::IndexedSoup two = fixtures::cube_surface();
    // A second cube far away: another zone.
    const auto other = fixtures::cube_surface({5, 0, 0});
    for (auto t : other.triangles)
    {
        for (auto& v : t)
            v += 8;
        two.triangles.push_back(t);
    }
    two.positions.insert(two.positions.end(), other.positions.begin(), other.positions.end());
    CHECK(app::grow_by_zone(two, {0}).size() == 12);
    CHECK(app::grow_by_zone(two, {0, 12}).size() == 24);
    // A cube side: two coplanar facets; 90° creases stop a 20° growth.
    CHECK(app::grow_by_angle(two, {0}, 20.0).size() == 2);
    CHECK(app::grow_by_angle(two, {0}, 95.0).size() == 12);
}

TEST_CASE("nearest_corner / nearest_edge of a picked facet", "[app][selection]")
{
    const engine::IndexedSoup s = fixtures::cube_surface();
    const auto& t = s.triangles[0];
    const engine::Vec3 near_first = s.positions[t[0]] * 0.9 + s.positions[t[1]] * 0.05 + s.positions[t[2]] * 0.05;
    CHECK(app::nearest_corner(s, 0, near_first) == t[0]);
    const engine::Vec3 mid01 = 0.5 * (s.positions[t[0]] + s.positions[t[1]]);
    const auto e = app::nearest_edge(s, 0, mid01);
    CHECK(e.first == t[0]);
    CHECK(e.second == t[1]);
}

TEST_CASE("Selection, item_ids and item_bounds", "[app][selection]")
{
    app::Selection sel;
    sel.set_facets({3, 1, 3}, false);
    CHECK(sel.facets == std::vector<std::uint32_t>{1, 3});
    const auto change = sel.change;
    sel.set_facets({2}, true);
    CHECK(sel.facets == std::vector<std::uint32_t>{1, 2, 3});
    CHECK(sel.change > change);
    sel.clear();
    CHECK(sel.empty());

    const engine::IndexedSoup s = fixtures::cube_surface();
    engine::ElementSet edges;
    edges.type = engine::ElementType::Edge;
    edges.ids = {0, 1, 2, 3};
    CHECK(app::item_ids(edges, 1) == std::vector<std::uint32_t>{2, 3});
    CHECK(app::item_ids(edges, 2).empty());
    engine::ElementSet loops;
    loops.type = engine::ElementType::Facet;
    loops.ids = {0, 1, 2};
    loops.offsets = {0, 1, 3};
    CHECK(app::item_ids(loops, 1) == std::vector<std::uint32_t>{1, 2});
    CHECK_FALSE(app::item_bounds(s, loops, 1).empty());
    CHECK(app::item_bounds(s, loops, 5).empty());
}

TEST_CASE("list_directory and RecentFiles", "[app][files]")
{
    const std::string dir = fixtures::temp_dir() + "/browse";
    std::filesystem::create_directories(dir + "/sub");
    fixtures::write_file(dir + "/b.STL", "x");
    fixtures::write_file(dir + "/a.obj.gz", "x");
    fixtures::write_file(dir + "/notes.txt", "x");
    fixtures::write_file(dir + "/.hidden.stl", "x");
    fixtures::write_file(dir + "/sub/c.stl", "x");
    std::string error;
    const auto entries = app::list_directory(dir, app::model_extensions(), error);
    CHECK(error.empty());
    REQUIRE(entries.size() == 3);
    CHECK(entries[0].name == "sub");
    CHECK(entries[0].directory);
    CHECK(entries[1].name == "a.obj.gz");
    CHECK(entries[2].name == "b.STL");
    CHECK(app::list_directory(dir + "/none", {}, error).empty());
    CHECK_FALSE(error.empty());

    app::RecentFiles recent(2);
    recent.add(dir + "/b.STL");
    recent.add(dir + "/a.obj.gz");
    recent.add(dir + "/b.STL");
    REQUIRE(recent.paths().size() == 2);
    CHECK(recent.paths()[0] == dir + "/b.STL");
    recent.add(dir + "/sub/c.stl");
    CHECK(recent.paths().size() == 2);
    const std::string file = dir + "/config/surfmend/recent.txt";
    CHECK(recent.save(file) == "");
    app::RecentFiles loaded(2);
    loaded.load(file);
    CHECK(loaded.paths() == recent.paths());

    ::setenv("XDG_CONFIG_HOME", "/tmp/xdg-test", 1);
    CHECK(app::recent_files_path() == "/tmp/xdg-test/surfmend/recent.txt");
    ::unsetenv("XDG_CONFIG_HOME");
}
