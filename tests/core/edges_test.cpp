#include <catch2/catch.hpp>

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
