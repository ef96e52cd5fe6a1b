#include <catch2/catch.hpp>

#include "engine/features/detect_features.h"
#include "shapes.h"

using namespace engine;

TEST_CASE("detect_features: a cube has 12 ridges, 8 corners, 12 curves, 6 patches", "[mesher][features]")
{
    const IndexedSoup s = shapes::cube();
    const Features f = detect_features(s);
    CHECK(f.report.count("ridges") == 12);
    CHECK(f.report.count("corners") == 8);
    CHECK(f.curves.size() == 12);
    CHECK(f.patch_count == 6);
    for (const FeatureCurve& c : f.curves)
        CHECK(c.vertices.size() == 2);
}

TEST_CASE("detect_features: a finely faceted cylinder has two rim loops and three patches", "[mesher][features]")
{
    const IndexedSoup s = shapes::cylinder(1.0, 2.0, 48);
    const Features f = detect_features(s);
    CHECK(f.patch_count == 3);
    CHECK(f.curves.size() == 2);
    CHECK(f.report.count("corners") == 0);
    for (const FeatureCurve& c : f.curves)
    {
        CHECK(c.closed);
        CHECK(c.vertices.size() == 49);
    }
}

TEST_CASE("edit_features: removing a curve merges patches and the change is reported", "[mesher][features]")
{
    const IndexedSoup s = shapes::cube();
    const Features f = detect_features(s);
    FeatureEdit edit;
    edit.remove_curves = {0};
    const Features g = edit_features(s, f, edit);
    CHECK(g.patch_count == 5);
    REQUIRE(g.report.find_changed("removed_feature_edge"));
    CHECK(g.report.find_changed("removed_feature_edge")->item_count() == 1);
    // And back.
    FeatureEdit undo;
    undo.add_edges = {{f.edges.edges[f.curves[0].edges[0]].v0, f.edges.edges[f.curves[0].edges[0]].v1}};
    const Features h = edit_features(s, g, undo);
    CHECK(h.patch_count == 6);
    CHECK(h.report.find_changed("added_feature_edge")->item_count() == 1);
    // A pair that is no edge is a warning, not an error.
    FeatureEdit bad;
    bad.add_edges = {{0, 7}};
    CHECK(edit_features(s, f, bad).report.warnings.size() == 1);
}

TEST_CASE("detect_features: a non-manifold edge is a feature, not a crash", "[mesher][features]")
{
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
    s.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    const Features f = detect_features(s);
    REQUIRE(f.report.find_flagged("nonmanifold_edge"));
    CHECK(f.report.find_flagged("nonmanifold_edge")->item_count() == 1);
    CHECK(f.patch_count == 3);
}
