#include <catch2/catch.hpp>

#include <algorithm>
#include <map>

#include "engine/core/edges.h"
#include "engine/core/predicates.h"
#include "fixtures.h"

using namespace engine;

TEST_CASE("build_edge_table: a closed cube has 18 edges of two uses each", "[core][edges]")
{
    const auto cube = fixtures::cube_surface();
    const auto table = build_edge_table(cube.triangles, cube.positions.size());
    REQUIRE(table.size() == 18);
    for (std::size_t e = 0; e < table.size(); ++e) {
        CHECK(table.use_count(e) == 2);
        CHECK(table.edges[e].v0 < table.edges[e].v1);
        // outward-oriented: the two facets traverse the edge in opposite directions
        CHECK(traverses_forward(cube.triangles, table.uses[table.offsets[e]]) !=
              traverses_forward(cube.triangles, table.uses[table.offsets[e] + 1]));
    }
}

TEST_CASE("build_edge_table: uses name the facet and the corner", "[core][edges]")
{
    const std::vector<Tri> tris = {{0, 1, 2}, {2, 1, 3}, {4, 4, 5}};
    const auto table = build_edge_table(tris, 6);
    // 0-1, 1-2 (shared), 2-0, 1-3, 3-2, and 4-5 (twice, from the degenerate facet; 4-4 is skipped)
    REQUIRE(table.size() == 6);
    std::size_t shared = 0;
    for (std::size_t e = 0; e < table.size(); ++e)
        if (table.edges[e].v0 == 1 && table.edges[e].v1 == 2) {
            shared = e;
            REQUIRE(table.use_count(e) == 2);
        }
    const auto u0 = table.uses[table.offsets[shared]];
    const auto u1 = table.uses[table.offsets[shared] + 1];
    CHECK(EdgeTable::facet(u0) != EdgeTable::facet(u1));
    const auto& last = table.edges.back();
    CHECK(last.v0 == 4);
    CHECK(last.v1 == 5);
    CHECK(table.use_count(table.size() - 1) == 2);
}

namespace {

// The table by definition: every (smaller, larger) vertex pair with its uses in facet order.
std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> reference_table(const std::vector<Tri>& tris)
{
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> ref;
    for (std::uint32_t f = 0; f < tris.size(); ++f)
        for (std::uint32_t c = 0; c < 3; ++c) {
            const auto a = tris[f][c], b = tris[f][(c + 1) % 3];
            if (a != b)
                ref[std::minmax(a, b)].push_back(f * 4 + c);
        }
    return ref;
}

void check_equal(const EdgeTable& table, const std::vector<Tri>& tris)
{
    const auto ref = reference_table(tris);
    REQUIRE(table.size() == ref.size());
    std::size_t e = 0;
    for (const auto& [key, uses] : ref) {
        CHECK(table.edges[e].v0 == key.first);
        CHECK(table.edges[e].v1 == key.second);
        const std::vector<std::uint32_t> got(table.uses.begin() + table.offsets[e],
                                             table.uses.begin() + table.offsets[e + 1]);
        CHECK(got == uses);
        ++e;
    }
}

// A fan of 40 facets around vertex 0 (more uses on one vertex than the small-list sort takes),
// a non-manifold edge of three facets, a facet with a repeated vertex.
std::vector<Tri> mixed_triangles()
{
    std::vector<Tri> tris;
    for (std::uint32_t i = 1; i <= 40; ++i)
        tris.push_back({0, i, i % 40 + 1});
    tris.push_back({41, 42, 43});
    tris.push_back({42, 41, 44});
    tris.push_back({41, 42, 45});
    tris.push_back({46, 46, 47});
    tris.push_back({3, 1, 2});
    return tris;
}

} // namespace

TEST_CASE("build_edge_table: equals the table by definition, high-valence vertices included", "[core][edges]")
{
    const auto tris = mixed_triangles();
    check_equal(build_edge_table(tris, 48), tris);
    // A vertex count that is too small never writes out of range: the ids decide.
    check_equal(build_edge_table(tris, 3), tris);
    check_equal(build_edge_table({}, 0), {});
}

TEST_CASE("remap_edge_table: equals building the table of the kept facets", "[core][edges]")
{
    const auto tris = mixed_triangles();
    const auto table = build_edge_table(tris, 48);
    std::vector<std::uint32_t> new_id(tris.size(), invalid_id);
    std::vector<Tri> kept;
    for (std::uint32_t f = 0; f < tris.size(); ++f)
        if (f % 3 != 1) {
            new_id[f] = static_cast<std::uint32_t>(kept.size());
            kept.push_back(tris[f]);
        }
    check_equal(remap_edge_table(table, new_id), kept);
}

TEST_CASE("update_edge_table: equals building the table after swaps, renames and new facets", "[core][edges]")
{
    auto tris = mixed_triangles();
    const auto old = build_edge_table(tris, 48);
    tris[3] = {0, 5, 4};         // a flipped facet of the fan
    tris[10] = {0, 11, 48};      // a split vertex (new id)
    tris[41] = {41, 41, 44};     // became degenerate
    tris[43] = {46, 47, 49};     // gained its edges
    tris.push_back({45, 42, 50}); // appended, on an existing edge
    tris.push_back({1, 2, 3});
    check_equal(update_edge_table(old, tris), tris);
    check_equal(update_edge_table(old, tris, {3, 10, 41, 43, 45, 46, 3}), tris); // 45, 46 appended
    // Nothing changed: the same table.
    const auto same = mixed_triangles();
    check_equal(update_edge_table(old, same), same);
}

TEST_CASE("collinear_exact: exact, not within a tolerance", "[core][predicates]")
{
    CHECK(collinear_exact({0, 0, 0}, {1, 1, 1}, {2, 2, 2}));
    CHECK(collinear_exact({0, 0, 0}, {0, 0, 0}, {2, 2, 2}));
    CHECK_FALSE(collinear_exact({0, 0, 0}, {1, 1, 1}, {2, 2, 2.0000000000000004}));
    // 0.1 * 3 is not 0.3 in binary: these are not exactly collinear
    CHECK_FALSE(collinear_exact({0, 0, 0}, {0.1, 0.1, 0.1}, {0.3, 0.3, 0.1 * 3}));
    CHECK(orient3d_exact({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}) != 0);
    CHECK(orient3d_exact({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 7, 0}) == 0);
}
