#include "diagnosis_check.h"

#include <catch2/catch.hpp>

namespace fixtures {

using namespace engine;

namespace {

void require_same_set(const ElementSet& a, const ElementSet& b)
{
    INFO("set " << b.kind);
    REQUIRE(a.kind == b.kind);
    REQUIRE(a.type == b.type);
    REQUIRE(a.description == b.description);
    REQUIRE(a.ids == b.ids);
    REQUIRE(a.offsets == b.offsets);
}

} // namespace

//! Every field of the two diagnoses, the floating sums bit for bit (report.seconds apart).
void require_same_diagnosis(const Diagnosis& inc, const Diagnosis& full)
{
    REQUIRE(inc.facets == full.facets);
    REQUIRE(inc.vertices == full.vertices);
    REQUIRE(inc.parts == full.parts);
    REQUIRE(inc.edges == full.edges);
    REQUIRE(inc.boundary_edges == full.boundary_edges);
    REQUIRE(inc.nonmanifold_edges == full.nonmanifold_edges);
    REQUIRE(inc.inconsistent_edges == full.inconsistent_edges);
    REQUIRE(inc.shells == full.shells);
    REQUIRE(inc.degenerate_facets == full.degenerate_facets);
    REQUIRE(inc.duplicate_facets == full.duplicate_facets);
    REQUIRE(inc.high_aspect_facets == full.high_aspect_facets);
    REQUIRE(inc.slivers == full.slivers);
    REQUIRE(inc.area == full.area);
    REQUIRE(inc.signed_volume == full.signed_volume);
    REQUIRE(inc.bbox.min == full.bbox.min);
    REQUIRE(inc.bbox.max == full.bbox.max);
    REQUIRE(inc.shell_of_facet == full.shell_of_facet);
    REQUIRE(inc.report.stage == full.report.stage);
    REQUIRE(inc.report.counts == full.report.counts);
    REQUIRE(inc.report.warnings == full.report.warnings);
    REQUIRE(inc.report.changed.empty());
    REQUIRE(inc.report.flagged.size() == full.report.flagged.size());
    for (std::size_t i = 0; i < full.report.flagged.size(); ++i)
        require_same_set(inc.report.flagged[i], full.report.flagged[i]);
}

} // namespace fixtures
