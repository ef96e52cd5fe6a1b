// Session 19: long edges in good triangles split; wide creases below the feature angle are
// features. Both measured by the mesh's Hausdorff distance to the input, at the peer table's sizes.
#include <catch2/catch.hpp>


#include "engine/mesher/advancing_front.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

namespace {

void check_clean(const MeshResult& r, std::size_t below_30 = 0)
{
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(r.quality.min_angle_below_30 <= below_30);
}

} // namespace

TEST_CASE("mesher: edges far longer than h are split in good triangles too (trimesh/plate_holes.STL)",
          "[mesher][corpus][session19]")
{
    // At h = 2 the front closed triangles 3–3.5 long over existing nodes on a hole wall of radius
    // 5.5 where h is 1.9 (the curvature rule): their chords gave the model's Hausdorff distance,
    // 0.063 % of the diagonal (Netgen's mesh at this h: 0.066 %). Split: 0.056 %.
    const IndexedSoup s = fixtures::repaired_corpus("trimesh/plate_holes.STL");
    MeshOptions o;
    o.size.h = 2.0;
    const MeshResult split = mesh_surface(s, o);
    CAPTURE(split.quality.hausdorff_relative, split.quality.triangles);
    check_clean(split);
    CHECK(split.quality.hausdorff_relative < 6.0e-4);
    o.split_long_factor = 0.0;
    const MeshResult kept = mesh_surface(s, o);
    CAPTURE(kept.quality.hausdorff_relative, kept.quality.triangles);
    check_clean(kept);
    CHECK(kept.quality.hausdorff_relative > 6.0e-4);
    // A few hundred splits, not a finer mesh.
    CHECK(split.quality.triangles > kept.quality.triangles);
    CHECK(double(split.quality.triangles) < 1.01 * double(kept.quality.triangles));
}

TEST_CASE("mesher: the engraved cube's 32° creases are features and the mesh lies on the input (trimesh/20mm-xyz-cube.stl)",
          "[mesher][corpus][session19]")
{
    // The Y's creases (32.3°, below the 35° feature angle) between flat faces 3 mm wide: smooth
    // before, so the mesh cut across them (0.05 % of the diagonal at h = 0.5; Netgen 0.000 %).
    const IndexedSoup s = fixtures::repaired_corpus("trimesh/20mm-xyz-cube.stl");
    MeshOptions o;
    o.size.h = 0.5;
    const MeshResult wide = mesh_surface(s, o);
    CAPTURE(wide.quality.hausdorff_relative, wide.quality.triangles);
    check_clean(wide);
    CHECK(wide.features.report.count("wide_crease_edges") == 4);
    CHECK(wide.quality.hausdorff_relative < 1e-6);
    o.features.wide_crease_width_fraction = 0.0;
    const MeshResult smooth = mesh_surface(s, o);
    CAPTURE(smooth.quality.hausdorff_relative, smooth.quality.triangles);
    check_clean(smooth, 10); // (4 below 30° there)
    CHECK(smooth.quality.hausdorff_relative > 1e-4);
}
