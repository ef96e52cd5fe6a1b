#include <catch2/catch.hpp>

#include "engine/core/report.h"
#include "engine/core/report_json.h"

using namespace engine;

TEST_CASE("StageReport: counts keep their order and can be replaced", "[core][report]")
{
    StageReport r;
    r.set_count("b", 2);
    r.set_count("a", 1);
    r.set_count("b", 3);
    REQUIRE(r.counts.size() == 2);
    CHECK(r.counts[0].first == "b");
    CHECK(r.count("b") == 3);
    CHECK(r.count("missing", -1) == -1);
}

TEST_CASE("ElementSet: items are ids, id pairs for edges, or offset ranges", "[core][report]")
{
    ElementSet facets{"f", ElementType::Facet, "", {1, 2, 3}, {}};
    ElementSet edges{"e", ElementType::Edge, "", {1, 2, 3, 4}, {}};
    ElementSet loops{"l", ElementType::Vertex, "", {1, 2, 3, 4, 5}, {0, 3, 5}};
    CHECK(facets.item_count() == 3);
    CHECK(edges.item_count() == 2);
    CHECK(loops.item_count() == 2);
}

TEST_CASE("to_json: a report as the CLI writes it", "[core][report]")
{
    StageReport r;
    r.stage = "weld";
    r.set_count("vertices", 8);
    r.set_count("epsilon", 0.25);
    r.warnings.push_back("something");
    r.flagged.push_back({"boundary_edge", ElementType::Edge, "open", {0, 1, 1, 2, 2, 0}, {}});
    const auto j = to_json(r, 4);
    CHECK(j["stage"] == "weld");
    CHECK(j["counts"]["vertices"].is_number_integer());
    CHECK(j["counts"]["vertices"] == 8);
    CHECK(j["counts"]["epsilon"] == 0.25);
    REQUIRE(j["flagged"].size() == 1);
    CHECK(j["flagged"][0]["type"] == "edge");
    CHECK(j["flagged"][0]["count"] == 3);
    CHECK(j["flagged"][0]["ids"].size() == 4);
    CHECK(j["flagged"][0]["truncated"] == true);
    CHECK(j["warnings"][0] == "something");
}
