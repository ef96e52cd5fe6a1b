// Session 10: features and size on needle backgrounds. Since the repair keeps needle facets
// whose collapse would move the surface (docs/repair.md, session 9), thin chamfer strips of
// thingi10k/61459 hang off a face by one short smooth edge, and the narrow rule took the end of
// every strip (a wiggle of the patch boundary) for a narrow region.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include "engine/features/detect_features.h"
#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/size_field.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

namespace {

IndexedSoup repaired(const char* rel)
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + rel;
    REQUIRE(std::filesystem::exists(path));
    return run_repair(read_model(path)).surface;
}

std::size_t changed_count(const StageReport& r, const std::string& kind)
{
    for (const ElementSet& set : r.changed)
        if (set.kind == kind)
            return set.ids.size();
    return 0;
}

} // namespace

TEST_CASE("features: a thin strip hanging off a face by a short edge is cut off and merged",
          "[mesher][features][corpus]")
{
    const IndexedSoup s = repaired("thingi10k/61459.stl");
    const Features with = detect_features(s);
    FeatureOptions off;
    off.strip_cut_fraction = 0.0;
    const Features without = detect_features(s, off);
    CAPTURE(with.report.count("strip_cut_edges"), with.report.count("sliver_patch_facets"),
            without.report.count("sliver_patch_facets"));
    // The 0.015-wide strip hangs off its face by one 0.019 edge: that edge is made a ridge.
    CHECK(with.report.count("strip_cut_edges") >= 1);
    CHECK(changed_count(with.report, "strip_cut_edge") == 2 * static_cast<std::size_t>(with.report.count("strip_cut_edges")));
    CHECK(without.report.count("strip_cut_edges") == 0);
    // Boundary, non-manifold and part edges are untouched: the same feature bits there.
    for (std::size_t e = 0; e < with.edges.size(); ++e)
    {
        const std::uint8_t structural = feature_boundary | feature_nonmanifold | feature_part | feature_inconsistent;
        CHECK((with.feature[e] & structural) == (without.feature[e] & structural));
    }
}

TEST_CASE("size field: the end of a strip is a wiggle of the patch boundary, not a narrow region",
          "[mesher][size][corpus]")
{
    const IndexedSoup s = repaired("thingi10k/61459.stl");
    const Features f = detect_features(s);
    SizeOptions o;
    o.h = bounding_box(s.positions).diagonal() / 40.0;
    const SizeField with = compute_size_field(s, f, o);
    SizeOptions no_wiggle = o;
    no_wiggle.narrow_wiggle_factor = 0.0;
    const SizeField without = compute_size_field(s, f, no_wiggle);
    auto at_floor = [](const SizeField& sf)
    { return std::count_if(sf.vertex_h.begin(), sf.vertex_h.end(), [&](double x) { return x <= 1.0001 * sf.h_min; }); };
    CAPTURE(with.report.count("vertex_h_mean"), without.report.count("vertex_h_mean"), at_floor(with), at_floor(without));
    // Without the wiggle test, 16 strip-end vertices (0.003–0.019 from the facing edge) sit at
    // h_min and the gradation spreads it over the faces.
    CHECK(at_floor(without) > at_floor(with) + 8);
    CHECK(with.report.count("vertex_h_mean") > 1.1 * without.report.count("vertex_h_mean"));
    for (std::size_t v = 0; v < s.vertex_count(); ++v)
        CHECK(with.vertex_h[v] >= without.vertex_h[v]); // the test only ever skips a limit
}

TEST_CASE("mesher: thingi10k/61459 with its needles kept meshes at 99.5 % of triangles >= 30 degrees",
          "[mesher][corpus]")
{
    // main after the repair kept the needles: 96 k triangles, 99.30 % >= 30°, TetGen refused.
    const IndexedSoup s = repaired("thingi10k/61459.stl");
    MeshOptions o;
    o.size.h = bounding_box(s.positions).diagonal() / 40.0;
    const MeshResult r = mesh_surface(s, o);
    CAPTURE(r.quality.triangles, r.quality.min_angle_below_30, r.report.count("tiny_curves_merged"));
    CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
    CHECK(r.quality.triangles < 50000);
    CHECK(r.quality.self_intersecting_pairs == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(r.quality.hausdorff_relative < 0.001);

    // Both session-10 rules off give main's result back.
    MeshOptions old = o;
    old.features.strip_cut_fraction = 0.0;
    old.size.narrow_wiggle_factor = 0.0;
    const MeshResult b = mesh_surface(s, old);
    CAPTURE(b.quality.triangles, b.quality.min_angle_below_30);
    CHECK(double(b.quality.min_angle_below_30) > 0.005 * double(b.quality.triangles));
    CHECK(b.quality.triangles > 80000);
}

TEST_CASE("features: needle fans (opt-in) give one ridge per fan, not one per needle side",
          "[mesher][features][corpus]")
{
    const IndexedSoup s = repaired("thingi10k/61459.stl");
    FeatureOptions o;
    o.needle_height_fraction = 1e-5;
    const Features f = detect_features(s, o);
    CHECK(f.report.count("needle_facets") == 11);
    REQUIRE(f.needle.size() == s.facet_count());
    REQUIRE(f.normal_facet.size() == s.facet_count());
    // No edge between two needles is a ridge, and every needle's stand-in is an ordinary
    // facet of its own patch.
    for (std::size_t e = 0; e < f.edges.size(); ++e)
    {
        if (f.edges.use_count(e) != 2)
            continue;
        const std::uint32_t f0 = EdgeTable::facet(f.edges.uses[f.edges.offsets[e]]);
        const std::uint32_t f1 = EdgeTable::facet(f.edges.uses[f.edges.offsets[e] + 1]);
        if (f.needle[f0] && f.needle[f1])
            CHECK((f.feature[e] & feature_ridge) == 0);
    }
    for (std::uint32_t x = 0; x < s.facet_count(); ++x)
        if (f.needle[x] && f.normal_facet[x] != invalid_id)
        {
            CHECK(!f.needle[f.normal_facet[x]]);
            CHECK(f.patch_of_facet[f.normal_facet[x]] == f.patch_of_facet[x]);
        }
    // Off by default: every facet stands for itself.
    const Features d = detect_features(s);
    CHECK(d.report.count("needle_facets") == 0);
    for (std::uint32_t x = 0; x < s.facet_count(); ++x)
        CHECK(d.normal_facet[x] == x);
}

TEST_CASE("features: a strip of caps one float ulp wide is cut off its face and merged (session 12)",
          "[mesher][features][corpus]")
{
    // PrusaSlicer's BIBO bed: two stacked boxes whose walls at x = ±107 are one float ulp apart.
    // The union leaves the seam as a strip of caps 7.6e-6 wide lying in the floor's plane
    // (z = -3), joined to the floor at its ends through smooth edges 4–7 long.
    const IndexedSoup s = repaired("prusa-slicer/BIBO-BIBO2_bed.stl");
    const Features with = detect_features(s);
    FeatureOptions off;
    off.strip_thin_facet_fraction = 0.0;
    const Features without = detect_features(s, off);
    CAPTURE(with.report.count("strip_cut_edges"), with.report.count("sliver_patch_facets"),
            without.report.count("strip_cut_edges"), without.report.count("sliver_patch_facets"));
    CHECK(with.report.count("strip_cut_edges") >= 4);
    CHECK(with.report.count("sliver_patch_facets") >= 4);
    CHECK(without.report.count("sliver_patch_facets") == 0);

    MeshOptions o;
    o.size.h = bounding_box(s.positions).diagonal() / 40.0;
    o.hausdorff = false;
    const MeshResult m_with = mesh_surface(s, with, o);
    const MeshResult m_without = mesh_surface(s, without, o);
    const auto share30 = [](const MeshResult& m)
    { return 1.0 - static_cast<double>(m.quality.min_angle_below_30) / static_cast<double>(m.surface.facet_count()); };
    CAPTURE(m_with.quality.min_angle, share30(m_with), m_without.quality.min_angle, share30(m_without));
    // Without the cut, the seam's two curves 7.6e-6 apart close by ear clipping into hundreds of
    // triangles below 1° (and TetGen's -q1.4 refinement grows past 3.5 GB on them).
    CHECK(m_without.quality.min_angle < 1.0);
    CHECK(m_without.quality.min_angle_below_15 > 400);
    CHECK(m_with.quality.min_angle_below_15 < 40);
    CHECK(share30(m_with) >= 0.995);
    CHECK(m_with.quality.self_intersecting_pairs == 0);
    CHECK(m_with.quality.boundary_edges == 0);
}
