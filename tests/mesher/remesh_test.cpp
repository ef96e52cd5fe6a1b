// Session 12: the intersection-safe remesher (remesh.h) and the mesher's fallback to it where
// the advancing front leaves crossing pairs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/mesh_quality.h"
#include "engine/mesher/remesh.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "intersect/arrangement.h"
#include "shapes.h"

using namespace engine;

namespace {

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 d = b - a;
    const double dd = glm::dot(d, d);
    const double t = dd > 0.0 ? std::clamp(glm::dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
    return glm::length(a + t * d - p);
}

// trimesh/suzanne.ply repaired as the CLI does, and the mesh yardstick's size for it (diagonal/40).
constexpr double kSuzanneH = 0.0943842659;
RepairRun repaired_suzanne()
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/trimesh/suzanne.ply";
    REQUIRE(std::filesystem::exists(path));
    return run_repair(read_model(path));
}

// Closed, manifold, consistently oriented, no degenerate facet, no crossing pair (exact, by
// vertex id: the fixtures have no two vertices at one point).
void check_clean(const IndexedSoup& s)
{
    const Diagnosis d = diagnose(s);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(intersect::self_intersections(s.positions, s.triangles).empty());
}

// Every output feature edge lies on a background feature curve: its ends within end_tol of a
// background feature edge (float32 rounding), its midpoint within mid_tol (a chord of a curved
// curve); and every background corner is still an output vertex (within end_tol).
void check_features(const IndexedSoup& bg, const Features& f, const RemeshResult& r, double end_tol, double mid_tol)
{
    std::vector<std::pair<Vec3, Vec3>> segs;
    for (std::size_t e = 0; e < f.edges.size(); ++e)
        if (f.is_feature(e))
            segs.push_back({bg.positions[f.edges.edges[e].v0], bg.positions[f.edges.edges[e].v1]});
    auto distance = [&](const Vec3& p)
    {
        double d = 1e300;
        for (const auto& [a, b] : segs)
            d = std::min(d, segment_distance(p, a, b));
        return d;
    };
    REQUIRE(!r.feature_edges.empty());
    double end = 0.0, mid = 0.0;
    for (const auto& [a, b] : r.feature_edges)
    {
        const Vec3 &pa = r.surface.positions[a], &pb = r.surface.positions[b];
        end = std::max({end, distance(pa), distance(pb)});
        mid = std::max(mid, distance(0.5 * (pa + pb)));
    }
    CHECK(end <= end_tol);
    CHECK(mid <= mid_tol);
    std::size_t lost = 0;
    for (std::size_t v = 0; v < bg.positions.size(); ++v)
    {
        if (!f.corner[v])
            continue;
        double d = 1e300;
        for (const Vec3& p : r.surface.positions)
            d = std::min(d, glm::length(p - bg.positions[v]));
        lost += d > end_tol ? 1 : 0;
    }
    CHECK(lost == 0);
}

RemeshResult remesh(const IndexedSoup& bg, double h, Features& f)
{
    f = detect_features(bg);
    SizeOptions so;
    so.h = h;
    const SizeField size = compute_size_field(bg, f, so);
    return remesh_surface(bg, f, size);
}

} // namespace

TEST_CASE("remesh_surface: a plate with a hole becomes a clean isotropic mesh with its features", "[mesher][remesh]")
{
    const IndexedSoup bg = shapes::plate_with_hole(0.4, 0.3, 32);
    Features f;
    const RemeshResult r = remesh(bg, 0.08, f);
    CAPTURE(r.report.count("triangles"), r.report.count("min_angle_below_30"), r.report.count("refused_crossing"));
    REQUIRE(r.surface.facet_count() > 10 * bg.facet_count());
    check_clean(r.surface);
    CHECK(r.report.count("crossing_pairs", 1) == 0);
    CHECK(r.report.count("not_two_edges", 1) == 0);
    CHECK(r.patch_of_facet.size() == r.surface.facet_count());
    CHECK(r.vertex_kind.size() == r.surface.vertex_count());
    CHECK(r.vertex_h.size() == r.surface.vertex_count());
    check_features(bg, f, r, 1e-6, 3e-4 * bounding_box(bg.positions).diagonal());
    // Every output vertex is float32 (the CLI writes STL).
    for (const Vec3& p : r.surface.positions)
        CHECK(Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z)) == p);
    QualityOptions qo;
    qo.vertex_h = &r.vertex_h;
    const MeshQuality q = evaluate_quality(r.surface, bg, qo);
    CHECK(q.hausdorff_relative < 1e-3);
    // Flat faces, straight and circular curves: nearly every triangle at 30° or more.
    CHECK(double(q.min_angle_below_30) <= 0.02 * double(q.triangles));
}

TEST_CASE("remesh_surface: trimesh/suzanne at the yardstick's size is clean", "[mesher][remesh][corpus]")
{
    const RepairRun rr = repaired_suzanne();
    Features f;
    const RemeshResult r = remesh(rr.surface, kSuzanneH, f);
    CAPTURE(r.report.count("triangles"), r.report.count("min_angle_below_30"), r.report.count("seconds"));
    REQUIRE(r.surface.facet_count() > 20000);
    check_clean(r.surface);
    const double diag = bounding_box(rr.surface.positions).diagonal();
    check_features(rr.surface, f, r, 1e-6 * diag, 3e-4 * diag);
    QualityOptions qo;
    qo.vertex_h = &r.vertex_h;
    const MeshQuality q = evaluate_quality(r.surface, rr.surface, qo);
    CHECK(q.self_intersecting_pairs == 0);
    CHECK(q.hausdorff_relative < 2e-3);
    CHECK(double(q.min_angle_below_30) <= 0.01 * double(q.triangles));
}

TEST_CASE("mesh_surface: where the front leaves crossings, the remesh fallback gives a clean mesh (suzanne)",
          "[mesher][remesh][corpus]")
{
    // Main (session 11) left 14 crossing pairs here after its retries and untangle pass.
    const RepairRun rr = repaired_suzanne();
    MeshOptions o;
    o.size.h = kSuzanneH;
    o.hausdorff = false;
    // Without the session's Hausdorff changes (crease floor, snap pass), with which this front
    // happens to end clean in its second round: the test needs a front that crosses.
    o.size.crease_floor_factor = 0.0;
    o.snap_reach = 0.0;
    const MeshResult r = mesh_surface(rr.surface, o);
    CAPTURE(r.report.count("remesh_front_crossing_pairs"), r.report.count("remesh_seconds"));
    CHECK(r.report.count("remesh_used") == 1);
    check_clean(r.surface);
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(r.patch_of_facet.size() == r.surface.facet_count());
    CHECK(r.vertex_kind.size() == r.surface.vertex_count());
    CHECK(r.vertex_h.size() == r.surface.vertex_count());
    for (const auto& [a, b] : r.feature_edges)
        CHECK((a < b && b < r.surface.vertex_count()));
    REQUIRE(r.report.warnings.size() == 1);
    CHECK(r.report.warnings[0].find("meshed by local remeshing instead") != std::string::npos);

    // Without it the front's own result crosses.
    MeshOptions off = o;
    off.remesh_fallback = false;
    const MeshResult front = mesh_surface(rr.surface, off);
    CHECK(front.report.count("remesh_used") == 0);
    CHECK(!intersect::self_intersections(front.surface.positions, front.surface.triangles).empty());
}

TEST_CASE("mesh_surface: when the remesh fallback is kept, the dropped front's warnings go with it (suzanne)",
          "[mesher][remesh][corpus]")
{
    // A front starved of steps stops on every patch with a budget warning and closes by ear
    // clipping, which crosses; the fallback then remeshes cleanly. The front's warnings describe
    // the mesh that was dropped: left in, they made `surfmend-cli mesh` exit 1 on a clean result.
    const RepairRun rr = repaired_suzanne();
    MeshOptions o;
    o.size.h = kSuzanneH;
    o.hausdorff = false;
    o.front_budget = 0.05; // 0.3 still closes clean by ear clipping (50 warnings, no fallback)
    const MeshResult r = mesh_surface(rr.surface, o);
    CAPTURE(r.report.count("remesh_front_crossing_pairs"), r.report.count("remesh_front_warnings_dropped"),
            r.report.count("crossing_rounds"), r.report.count("crossing_pairs_first_round"), r.report.warnings.size(),
            r.report.count("remesh_background_manifold"));
    REQUIRE(r.report.count("remesh_used") == 1);
    check_clean(r.surface);
    CHECK(r.report.count("remesh_front_warnings_dropped") > 0);
    REQUIRE(r.report.warnings.size() == 1);
    CHECK(r.report.warnings[0].find("meshed by local remeshing instead") != std::string::npos);
}

TEST_CASE("remesh_surface: past its work budget it returns nothing and says so", "[mesher][remesh]")
{
    const IndexedSoup bg = shapes::plate_with_hole(0.4, 0.3, 32);
    const Features f = detect_features(bg);
    SizeOptions so;
    so.h = 0.08;
    const SizeField size = compute_size_field(bg, f, so);
    RemeshOptions tight;
    tight.work_budget = 1.0; // one exact test per expected triangle: far too few to finish
    const RemeshResult cut = remesh_surface(bg, f, size, tight);
    CHECK(cut.surface.facet_count() == 0);
    CHECK(cut.report.count("work_budget_exhausted") == 1);
    REQUIRE(cut.report.warnings.size() == 1);
    CHECK(cut.report.warnings[0].find("work budget exhausted") != std::string::npos);
    // Session 13: the work done so far is reported (it read 0: the counts were set only at the
    // end, which a stopped run never reaches).
    CHECK(cut.report.count("work") > 1.0 * cut.report.count("expected_triangles"));
    CHECK(cut.report.count("work_budget") > 0);
    // The default budget is far from binding on an ordinary surface.
    const RemeshResult full = remesh_surface(bg, f, size);
    CAPTURE(full.report.count("work"), full.report.count("expected_triangles"));
    CHECK(full.surface.facet_count() > 0);
    CHECK(full.report.count("work_budget_exhausted") == 0);
    CHECK(full.report.count("work") < 0.5 * RemeshOptions{}.work_budget * full.report.count("expected_triangles"));
    // Session 17: the triangles the crossing checks' grid queries hand over are charged too, 16
    // to a unit (on the fuzz campaign's needle each check got ~14 000 and only the exact tests
    // counted: the flips ran > 600 s). A budget the exact tests alone fit in, but not with the
    // candidates, now stops the run.
    const double candidates = full.report.count("candidates");
    CHECK(candidates > full.report.count("expected_triangles"));
    RemeshOptions exact_only;
    exact_only.work_budget = (full.report.count("work") - candidates / 32.0) / full.report.count("expected_triangles");
    CHECK(remesh_surface(bg, f, size, exact_only).report.count("work_budget_exhausted") == 1);
}

TEST_CASE("remesh_surface: by a fold of the background no split node is left double (common3d/beetle.obj)",
          "[mesher][remesh][corpus]")
{
    // Session 13: the background (repaired as `surfmend-cli mesh` does, new points kept double)
    // has 5 folds, flaps lying back on a neighbour within an ulp; exact midpoints there found no
    // clean float32 position, 4 were left double and, rounded for the file, made 8 crossing
    // pairs (the fallback was refused). Now such splits are rounded at once and checked.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/common3d/beetle.obj";
    REQUIRE(std::filesystem::exists(path));
    RepairOptions ro;
    ro.intersections.round_to_float = false;
    const RepairRun rr = run_repair(read_model(path), ro);
    Features f;
    const RemeshResult r = remesh(rr.surface, 0.025206831207110304, f);
    CAPTURE(r.report.count("triangles"), r.report.count("kept_double"), r.report.count("fold_splits_rounded"),
            r.report.count("fold_splits_refused"), r.report.count("seconds"));
    REQUIRE(r.report.count("background_crossing_pairs", 1) == 0);
    CHECK(r.report.count("background_folds") > 0);
    REQUIRE(r.surface.facet_count() > 40000);
    CHECK(r.report.count("kept_double", 1) == 0);
    CHECK(r.report.count("crossing_pairs", 1) == 0);
    CHECK(r.report.count("not_two_edges", 1) == 0);
}

TEST_CASE("remesh_surface: the clean-up counts triangles below 30 degrees, not only the smallest angle (suzanne)",
          "[mesher][remesh][corpus]")
{
    // Session 13 (remeshq13): the clean-up keeps an operation only if it leaves no more
    // triangles below 30° around it, and either fewer (the smallest angle not lower) or a larger
    // smallest angle (Rule::improve_share; plain max-min pushed good triangles below 30° and
    // refused every change in a fan holding a corner's small input angle); it tries all three
    // edges for a flip, searches 16 directions at 7 distances before the centroid move, and runs
    // up to 30 rounds. Every operation keeps the exact checks. Main: 176 below 30° of 58 298;
    // now 110 of 58 322.
    const RepairRun rr = repaired_suzanne();
    Features f;
    const RemeshResult r = remesh(rr.surface, kSuzanneH, f);
    CAPTURE(r.report.count("triangles"), r.report.count("min_angle_below_30"), r.report.count("seconds"),
            r.report.count("seconds_cleanup"));
    REQUIRE(r.surface.facet_count() > 20000);
    check_clean(r.surface);
    CHECK(r.report.count("crossing_pairs", 1) == 0);
    CHECK(r.report.count("kept_double", 1) == 0);
    const double diag = bounding_box(rr.surface.positions).diagonal();
    check_features(rr.surface, f, r, 1e-6 * diag, 3e-4 * diag);
    QualityOptions qo;
    qo.vertex_h = &r.vertex_h;
    const MeshQuality q = evaluate_quality(r.surface, rr.surface, qo);
    CHECK(q.hausdorff_relative < 2e-3);
    CHECK(r.report.count("min_angle_below_30") <= 140);
}

TEST_CASE("remesh_surface: a needle's splits stop at the triangle cap instead of tripling per sweep",
          "[mesher][remesh]")
{
    // Session 15 (the fuzz campaign's spike: a cube vertex moved to z = 8192). Splitting every
    // long edge of a needle splits its long diagonals into nodes inside it, so each sweep made
    // three times the triangles while halving their length: 5.3 M triangles for 32 k expected
    // at h = 1, then minutes of collapses until the work budget. A three-sided pyramid 4096 high
    // on a base of radius 0.5 at h = 1 (~12 k expected triangles) went the same way.
    const IndexedSoup bg = shapes::cone(0.5, 4096.0, 3);
    const Features f = detect_features(bg);
    SizeOptions so;
    so.h = 1.0;
    const SizeField size = compute_size_field(bg, f, so);
    const RemeshResult r = remesh_surface(bg, f, size);
    const double expected = r.report.count("expected_triangles");
    CAPTURE(expected, r.report.count("splits"), r.report.count("work"));
    CHECK(r.surface.facet_count() == 0);
    CHECK(r.report.count("triangle_cap_exhausted") == 1);
    CHECK(r.report.count("work_budget_exhausted") == 1);
    // Stopped before the sweep that would pass the cap: at most 32 splits (64 triangles) per
    // expected triangle, and no exact test spent yet (the splits at exact midpoints need none).
    CHECK(r.report.count("splits") <= 32.0 * expected + 32768.0);
    CHECK(r.report.count("work") < expected);
    REQUIRE(r.report.warnings.size() == 1);
    CHECK(r.report.warnings[0].find("times the expected triangles") != std::string::npos);
}

namespace {
// The fuzz campaign's spike repaired (/work/runs/s15/spike_repaired.stl, 16 facets): a unit cube
// with a needle 8192 high whose three long facets are one patch around one feature curve.
IndexedSoup repaired_spike()
{
    IndexedSoup s;
    s.positions.push_back({0.0, 0.0, 0.0});
    s.positions.push_back({0.005773502867668867, 0.9942265152931213, 0.9942265152931213});
    s.positions.push_back({0.0, 1.0, 1.7999757246966277e-38});
    s.positions.push_back({0.0, 0.0, 0.9900000095367432});
    s.positions.push_back({1.0, 0.0, 0.0});
    s.positions.push_back({1.0, 0.5, 0.5});
    s.positions.push_back({1.0, 0.0, 1.0});
    s.positions.push_back({1.0, 1.0, 0.0});
    s.positions.push_back({0.0, 1.0, 8192.0});
    s.positions.push_back({1.0, 1.0, 1.0});
    s.positions.push_back({0.007071067579090595, 0.9929289221763611, 1.0000008344650269});
    s.positions.push_back({0.0, 0.009999999776482582, 1.0});
    s.triangles.push_back({0u, 1u, 2u});
    s.triangles.push_back({0u, 3u, 1u});
    s.triangles.push_back({4u, 5u, 6u});
    s.triangles.push_back({4u, 7u, 5u});
    s.triangles.push_back({0u, 6u, 3u});
    s.triangles.push_back({0u, 4u, 6u});
    s.triangles.push_back({8u, 9u, 10u});
    s.triangles.push_back({0u, 7u, 4u});
    s.triangles.push_back({11u, 10u, 9u});
    s.triangles.push_back({3u, 6u, 5u});
    s.triangles.push_back({3u, 5u, 7u});
    s.triangles.push_back({7u, 0u, 2u});
    s.triangles.push_back({7u, 2u, 1u});
    s.triangles.push_back({7u, 1u, 3u});
    s.triangles.push_back({11u, 8u, 10u});
    s.triangles.push_back({11u, 9u, 8u});
    return s;
}
} // namespace

TEST_CASE("mesh_surface: the front left on both sides of a curve inside its patch is reported, not dropped (spike)",
          "[mesher]")
{
    // Session 15: at h = 2 the front cannot advance on the needle's facets (narrower than one
    // triangle height), and the ear clipping removed the unmeshed curve's two sides as 11 679
    // two-edge loops "enclosing nothing": the mesh closed below z = 505 with no warning but the
    // Hausdorff one. Those loops now stay and are reported as a hole.
    MeshOptions o;
    o.size.h = 2.0;
    o.hausdorff = false;
    const MeshResult r = mesh_surface(repaired_spike(), o);
    std::size_t left_warnings = 0;
    for (const std::string& w : r.report.warnings)
        left_warnings += w.find("front edges could not be closed") != std::string::npos ? 1 : 0;
    CAPTURE(r.report.warnings);
    CHECK(left_warnings >= 1);
    CHECK(r.report.count("budget_exhausted_patches") == 0);
    // Session 16: the stuck edges there have no triangle on either side, so a recovery round
    // removes nothing and makes nothing; the rounds stop after the first (session 15 ran all
    // six, identical; at h = 0.2 each one retried 80 k edges).
    CHECK(r.report.count("recovery_unchanged_patches") >= 1);
    CHECK(r.report.count("recoveries") <= 2);
}
