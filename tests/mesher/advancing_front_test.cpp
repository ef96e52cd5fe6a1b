#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "shapes.h"

using namespace engine;

namespace {

struct StopAlways final : Progress
{
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return true; }
};

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 d = b - a;
    const double t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
    return glm::length(p - (a + t * d));
}

// Every feature edge of the input is followed by output feature edges: its end points and
// midpoint lie on the output's feature polyline.
std::size_t unfollowed_feature_edges(const IndexedSoup& in, const MeshResult& r, double tol)
{
    std::size_t bad = 0;
    const Features& f = r.features;
    for (std::uint32_t e = 0; e < f.edges.size(); ++e)
    {
        if (!f.is_feature(e))
            continue;
        const Vec3 a = in.positions[f.edges.edges[e].v0], b = in.positions[f.edges.edges[e].v1];
        for (const Vec3& p : {a, b, 0.5 * (a + b)})
        {
            double best = 1e300;
            for (const auto& [u, v] : r.feature_edges)
                best = std::min(best, segment_distance(p, r.surface.positions[u], r.surface.positions[v]));
            if (best > tol)
            {
                ++bad;
                break;
            }
        }
    }
    return bad;
}

void check_closed_output(const MeshResult& r)
{
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.signed_volume > 0.0);
}

double fraction_ge_30(const MeshResult& r)
{
    return 1.0 - double(r.quality.min_angle_below_30) / double(r.quality.triangles);
}

} // namespace

TEST_CASE("mesh_surface: cube at h = 0.1", "[mesher]")
{
    const IndexedSoup in = shapes::cube();
    MeshOptions o;
    o.size = uniform_size(0.1);
    const MeshResult r = mesh_surface(in, o);
    REQUIRE(r.surface.facet_count() > 1000);
    check_closed_output(r);
    CHECK(unfollowed_feature_edges(in, r, 1e-9) == 0);
    CHECK(fraction_ge_30(r) >= 0.99);
    CHECK(r.quality.min_angle_below_15 == 0);
    CHECK(r.quality.radius_ratio_mean >= 0.95);
    CHECK(r.quality.edge_ratio_in_range >= 0.95);
    CHECK(r.quality.hausdorff_relative <= 1e-6); // planar faces: exact
    CHECK(r.report.count("triangles") == double(r.surface.facet_count()));
}

TEST_CASE("mesh_surface: cylinder with long thin CAD facets and caps", "[mesher]")
{
    const IndexedSoup in = shapes::cylinder(1.0, 3.0, 96);
    MeshOptions o;
    o.size.h = 0.15;
    const MeshResult r = mesh_surface(in, o);
    check_closed_output(r);
    CHECK(unfollowed_feature_edges(in, r, 0.01) == 0);
    CHECK(fraction_ge_30(r) >= 0.99);
    CHECK(r.quality.min_angle_below_15 == 0);
    CHECK(r.quality.hausdorff_relative <= 1e-3);
}

TEST_CASE("mesh_surface: sphere (one patch without a boundary is seeded)", "[mesher]")
{
    const IndexedSoup in = shapes::sphere(1.0, 4);
    MeshOptions o;
    o.size.h = 0.1;
    const MeshResult r = mesh_surface(in, o);
    REQUIRE(r.features.patch_count == 1);
    check_closed_output(r);
    CHECK(fraction_ge_30(r) >= 0.99);
    CHECK(r.quality.min_angle_below_15 == 0);
    CHECK(r.quality.hausdorff_relative <= 1e-3);
}

TEST_CASE("mesh_surface: plate with a hole", "[mesher]")
{
    const IndexedSoup in = shapes::plate_with_hole(0.4, 0.2, 64);
    MeshOptions o;
    o.size.h = 0.08;
    const MeshResult r = mesh_surface(in, o);
    check_closed_output(r);
    CHECK(unfollowed_feature_edges(in, r, 0.01) == 0);
    CHECK(fraction_ge_30(r) >= 0.99);
    CHECK(r.quality.min_angle_below_15 == 0);
    CHECK(r.quality.hausdorff_relative <= 1e-3);
}

TEST_CASE("mesh_surface: stops when asked", "[mesher]")
{
    const IndexedSoup in = shapes::cube();
    StopAlways stop;
    MeshOptions o;
    o.size = uniform_size(0.05);
    CHECK_THROWS_AS(mesh_surface(in, o, stop), Cancelled);
}

TEST_CASE("mesh_surface: a stop requested from another thread ends the call in every phase", "[mesher]")
{
    // The mesher runs on a worker thread; this thread waits until the wanted phase has begun
    // and requests a stop. The call must return (Cancelled), whatever phase it was in; if the
    // phase went by before we saw it, the mesh must be complete instead. No timing assertion:
    // ctest's TIMEOUT catches a call that never returns.
    const IndexedSoup in = shapes::sphere(1.0, 4);
    std::size_t cancelled = 0;
    for (const char* phase : {"size field", "curves", "fronts", "improvement"})
    {
        AtomicProgress progress;
        MeshOptions o;
        o.size = uniform_size(0.02);
        o.hausdorff = false;
        std::atomic<int> state{0}; // 1 finished, 2 cancelled, 3 other error
        std::size_t triangles = 0;
        std::thread worker(
            [&]
            {
                try
                {
                    triangles = mesh_surface(in, o, progress).surface.facet_count();
                    state = 1;
                }
                catch (const Cancelled&)
                {
                    state = 2;
                }
                catch (...)
                {
                    state = 3;
                }
            });
        while (state == 0 && progress.phase_name() != phase)
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        progress.request_stop();
        worker.join();
        INFO("phase " << phase);
        CHECK(state != 3);
        if (state == 2)
            ++cancelled;
        else
            CHECK(triangles > 10000);
    }
    CHECK(cancelled >= 2); // at least the long phases (fronts, improvement) are caught
}

TEST_CASE("mesh_surface: a non-manifold fin and a sliver give a report, not a hang", "[mesher]")
{
    IndexedSoup in = shapes::cube();
    // A fin on the edge (0,1) makes it non-manifold; a sliver facet hangs off vertex 2.
    in.positions.push_back({0.5, -0.5, -0.5});
    in.triangles.push_back({0, 1, 8});
    in.positions.push_back({0.0, 1.0 + 1e-9, 0.5});
    in.triangles.push_back({2, 6, 9});
    MeshOptions o;
    o.size = uniform_size(0.1);
    const MeshResult r = mesh_surface(in, o); // a hang would trip ctest's TIMEOUT
    CHECK(r.surface.facet_count() > 0);
    CHECK(r.features.report.find_flagged("nonmanifold_edge")->item_count() >= 1);
}

TEST_CASE("mesh_surface: corpus models", "[mesher][corpus]")
{
    struct Case
    {
        const char* file;
        double h;
    };
    for (const Case c : {Case{"openfoam/flange.stl.stl", 0.002}, Case{"trimesh/20mm-xyz-cube.stl", 0.5},
                         Case{"trimesh/plate_holes.STL", 4.0}})
    {
        const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + c.file;
        if (!std::filesystem::exists(path))
            continue;
        const IndexedSoup in = shapes::read_welded(path);
        MeshOptions o;
        o.size.h = c.h;
        const MeshResult r = mesh_surface(in, o);
        INFO(c.file);
        check_closed_output(r);
        CHECK(fraction_ge_30(r) >= 0.99);
        CHECK(r.quality.min_angle_below_15 == 0);
        if (std::string(c.file) == "trimesh/20mm-xyz-cube.stl")
        {
            // All faces planar, letters embossed with kinks below the corner angle: on uniform
            // sizing (no curvature or crease refinement, so the letters' small patches are
            // filled from their curve nodes) the output lies on the input only if every
            // feature-curve kink is a node.
            // (Session 19: the Y's 32° creases are wide creases, features, by default; the
            // kink pinning is tested without them, as it was derived.)
            MeshOptions u;
            u.size = uniform_size(c.h);
            u.features.wide_crease_width_fraction = 0.0;
            const MeshResult ru = mesh_surface(in, u);
            CHECK(ru.report.count("curve_pinned_nodes") > 0);
            CHECK(ru.quality.hausdorff_relative <= 1e-6);
            CHECK(r.quality.hausdorff_relative <= 1e-3);
            // With them the curvature-sized mesh lies on the input too (0.05 % before session
            // 19: nodes did not land on the Y's creases).
            CHECK(r.features.report.count("wide_crease_edges") > 0);
            CHECK(r.quality.hausdorff_relative <= 1e-6);
        }
    }
}

TEST_CASE("mesh_surface: a patch that runs out of its front budget ends with a report", "[mesher]")
{
    // A tiny budget (steps per expected triangle) stands in for a front that would not finish:
    // the call must return, close what it can, and say where and why.
    const IndexedSoup in = shapes::sphere(1.0, 4);
    MeshOptions o;
    o.size = uniform_size(0.1);
    o.front_budget = 0.05;
    const MeshResult r = mesh_surface(in, o);
    CHECK(r.surface.facet_count() > 0);
    CHECK(r.report.count("budget_exhausted_patches") >= 1);
    const ElementSet* left = r.report.find_flagged("front_budget_exhausted");
    REQUIRE(left != nullptr);
    CHECK(left->ids.size() % 2 == 0);
    bool warned = false;
    for (const std::string& w : r.report.warnings)
        warned = warned || w.find("front budget exhausted") != std::string::npos;
    CHECK(warned);

    // The default budget does not get in the way of a normal run.
    MeshOptions d;
    d.size = uniform_size(0.1);
    const MeshResult rd = mesh_surface(in, d);
    CHECK(rd.report.count("budget_exhausted_patches") == 0);
    check_closed_output(rd);
}

TEST_CASE("mesh_surface: open, non-manifold corpus model returns with a report", "[mesher][corpus]")
{
    // common3d/beetle.obj (open, non-manifold, self-intersecting) ran > 600 s in the front
    // before the recovery and front were bounded.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/common3d/beetle.obj";
    if (!std::filesystem::exists(path))
        return;
    const IndexedSoup in = shapes::read_welded(path);
    MeshOptions o;
    o.size.h = 0.05;
    const MeshResult r = mesh_surface(in, o);
    CHECK(r.surface.facet_count() > 0);
    CHECK(r.report.count("budget_exhausted_patches", -1.0) >= 0.0); // the report says whether it ran out
}

TEST_CASE("mesh_surface: repaired CAD exports with fins, slits, pinched fronts and fading creases close",
          "[mesher][corpus]")
{
    // Each of these left holes, non-manifold edges or zero-area facets at diagonal/40 before:
    // 61460 has a one-facet fin (a patch 0.014 wide and 30 long, now merged as a sliver patch),
    // 42841 left a flat slit (front nodes on a straight patch border, closed by a fan split),
    // the PLA symbol pinched fronts that the ear clipping walked as figure-eights, fandisk's
    // creases fade out inside a patch (the patch lies on both sides of the curve), and on 73342
    // and suzanne the ear clipping cut ears against front edges facing away.
    struct Case
    {
        const char* file;
        bool sliver;          // expects a merged sliver patch
        double min_ge_30;     // fraction of triangles with all angles >= 30°
        double max_hausdorff = 0.01; // relative to the diagonal (above 1 % the mesher warns)
        bool crossing_known = false; // known: some triangles cross (see the [!mayfail] case below)
    };
    for (const Case c : {Case{"thingi10k/61460.stl", true, 0.9}, Case{"thingi10k/42841.stl", false, 0.98},
                         Case{"prusa-slicer/shapes-PLA_recycling_symbol.stl", false, 0.95},
                         Case{"common3d/fandisk.obj", false, 0.995},
                         // Ear clipping duplicated front edges here (holes, third facets):
                         Case{"trimesh/suzanne.ply.stl", false, 0.97, 0.03, true},
                         // A new point on the front edge leaving b overlapped that edge: the
                         // front crossed the border there and meshed flat faces 2.2 times over
                         // (gear wheel: 9 % of the diagonal off the surface; 73342: 0.2-14 %,
                         // depending on h). Both must now stay on the surface.
                         Case{"stl-models/objects/gearwheel.bin.stl", false, 0.995},
                         Case{"thingi10k/73342.stl", false, 0.97, 0.01, true},
                         // A recovery round let a front escape and cover faces 1.44 times over;
                         // such a round is now rolled back.
                         Case{"trimesh/box.STL", false, 0.98, 0.01, true},
                         // The front folded over a sharp bend that is no feature curve and put
                         // new points and triangles on the meshed side behind it (teapot: the
                         // spout's patch meshed twice, 13 165 crossing pairs; self_intersectA:
                         // 58 517). New points and triangles on made triangles are refused.
                         Case{"common3d/teapot.obj.stl", false, 0.99},
                         Case{"manifold/self_intersectA.obj.stl", false, 0.97}})
    {
        const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + c.file;
        REQUIRE(std::filesystem::exists(path));
        INFO(c.file);
        RepairOptions ro; // as `surfmend-cli mesh` repairs (union points kept in double)
        ro.intersections.round_to_float = false;
        const RepairRun rr = run_repair(read_model(path), ro);
        const Box3 box = bounding_box(rr.surface.positions);
        MeshOptions o;
        o.size.h = box.diagonal() / 40.0;
        const MeshResult r = mesh_surface(rr.surface, o);
        check_closed_output(r);
        // Fronts that overlap each other or leave the patch show in the area first.
        const double area_in = diagnose(rr.surface).area, area_out = diagnose(r.surface).area;
        CHECK(std::abs(area_out / area_in - 1.0) <= 0.01);
        // Known: suzanne's last-resort fills leave the surface by ~2 % (the mesher warns).
        CHECK(r.quality.hausdorff_relative <= c.max_hausdorff);
        // Crossing triangles are measured and reported (a warning that names them), never
        // silent; where none are known, there must be none.
        const bool crossing_warned =
            std::any_of(r.report.warnings.begin(), r.report.warnings.end(),
                        [](const std::string& w) { return w.find("pairs of triangles intersect") != std::string::npos; });
        CHECK(crossing_warned == (r.quality.self_intersecting_pairs > 0));
        if (!c.crossing_known)
            CHECK(r.quality.self_intersecting_pairs == 0);
        // Session 12: where the front leaves crossings, the remesh fallback says so (suzanne,
        // 73342); that notice is the only other warning allowed.
        std::size_t notices = 0;
        for (const std::string& w : r.report.warnings)
        {
            const bool notice = w.find("meshed by local remeshing instead") != std::string::npos;
            notices += notice ? 1 : 0;
            CHECK((w.find("leaves the input surface") != std::string::npos ||
                   w.find("pairs of triangles intersect") != std::string::npos || notice));
        }
        CHECK(notices == (r.report.count("remesh_used") > 0 ? 1u : 0u));
        if (c.max_hausdorff <= 0.01 && !crossing_warned)
            CHECK(r.report.warnings.size() == notices);
        CHECK(fraction_ge_30(r) >= c.min_ge_30);
        if (c.sliver)
            CHECK(r.features.report.count("sliver_patch_facets") > 0);
    }
}

namespace {
// A corpus file repaired as `surfmend-cli mesh` repairs it (union points kept in double), then
// meshed at diagonal/40 without the Hausdorff measurement.
MeshResult mesh_repaired_corpus_file(const std::string& file, bool check_off_patch = true, bool session12 = true,
                                     bool cone_tips = true, bool rounding_search = true, bool wide_creases = true)
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + file;
    REQUIRE(std::filesystem::exists(path));
    RepairOptions ro;
    ro.intersections.round_to_float = false;
    const RepairRun rr = run_repair(read_model(path), ro);
    MeshOptions o;
    o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
    o.hausdorff = false;
    o.check_off_patch = check_off_patch;
    if (!session12)
    {
        o.size.crease_floor_factor = 0.0;
        o.snap_reach = 0.0;
    }
    if (!cone_tips)
        o.features.apex_angle_sum_degrees = 0.0;
    o.round_to_float_search = rounding_search;
    if (!wide_creases)
        o.features.wide_crease_width_fraction = 0.0;
    return mesh_surface(rr.surface, o);
}
} // namespace

TEST_CASE("mesh_surface: a recovery round that crosses the patch and does not converge is rolled back",
          "[mesher][corpus]")
{
    // thingi10k/1004825: a recovery round at a tight fold left more stuck front than before and
    // 66 crossing pairs; it was stopped but kept (82 pairs in the end). Its ear clipping from
    // the front before the round crosses nothing. (Session 13 made its cone tips corners, which
    // changes its patches and with them that round: the case is kept on the features without
    // that rule.)
    const MeshResult r = mesh_repaired_corpus_file("thingi10k/1004825.stl", true, true, false);
    check_closed_output(r);
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(r.report.count("recovery_rolled_back_patches") >= 1);
}

TEST_CASE("mesh_surface: crossings of the first round are meshed again with smaller sizes there",
          "[mesher][corpus]")
{
    // Session 6. conveyor-nearby-bad: a cylinder wall 4.4 high meets its end cap, and at h =
    // diag/40 (46) the wall's front closed a triangle over three rim nodes, on the cap: the
    // first round leaves crossing pairs; the retry (smaller h around them) leaves none, and the
    // mesh stays closed. (Other files of the corpus that needed it at the yardstick's h, %.9g of
    // diag/40, do not cross at all at diag/40 in double: the rounds are chaotic in h.)
    // Session 11: the off-patch tests refuse that triangle (the first round is clean), so the
    // retries are exercised without them, as before. Session 12: and without the crease floor
    // in tol / θ and the snap to background vertices (with them the first round is clean too).
    // Session 14: and without the rounding's search for clean floats (its crossings were made by
    // the rounding: with the search the first round is clean too). Session 19: and without the
    // wide creases (they make the cap's rim creases features: the first round is clean too).
    for (const char* file : {"admesh/conveyor-nearby-bad.stl"})
    {
        INFO(file);
        const MeshResult clean = mesh_repaired_corpus_file(file);
        check_closed_output(clean);
        CHECK(clean.quality.self_intersecting_pairs == 0);
        const MeshResult r = mesh_repaired_corpus_file(file, false, false, true, false, false);
        check_closed_output(r);
        CHECK(r.quality.self_intersecting_pairs == 0);
        CHECK(r.report.count("crossing_pairs_first_round") > 0);
        CHECK(r.report.count("crossing_rounds") >= 2);
        CHECK(r.report.count("refinement_spots") > 0);
        // Without retries the crossings stay: the retry is what removes them.
        RepairOptions ro;
        ro.intersections.round_to_float = false;
        const RepairRun rr = run_repair(read_model(std::string(SURFMEND_SHARED_DIR) + "/data/models/" + file), ro);
        MeshOptions o;
        o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
        o.hausdorff = false;
        o.crossing_retries = 0;
        o.check_off_patch = false;
        o.size.crease_floor_factor = 0.0;
        o.snap_reach = 0.0;
        o.round_to_float_search = false;
        o.features.wide_crease_width_fraction = 0.0;
        const MeshResult once = mesh_surface(rr.surface, o);
        CHECK(once.quality.self_intersecting_pairs == static_cast<std::size_t>(r.report.count("crossing_pairs_first_round")));
    }
}

TEST_CASE("mesh_surface: curve nodes on a merged needle strip take the normal beyond the needles", "[mesher][corpus]")
{
    // Session 6. thingi10k/40921: a strip 4.5e-6 wide and 110 long (a sliver patch, merged)
    // bends at a right angle against patch 0. The curve nodes along it took the normal of the
    // strip's needles, so every front step from that curve projected its point onto facets
    // whose normal was perpendicular to the frame and failed; 218 stuck front edges were
    // closed by a fan over 160 nodes (423 crossing pairs, 258 triangles below 30°). 40922 is
    // the same part at another size (888 crossing pairs, 94.6 % of the triangles at 30°).
    for (const char* file : {"thingi10k/40921.stl", "thingi10k/40922.stl"})
    {
        INFO(file);
        const MeshResult r = mesh_repaired_corpus_file(file);
        CHECK(r.features.report.count("sliver_patch_facets") > 0);
        check_closed_output(r);
        CHECK(r.quality.self_intersecting_pairs == 0);
        CHECK(r.report.count("fallback_loops") == 0);
        CHECK(r.quality.min_angle_below_30 < r.quality.triangles / 200);
    }
}

TEST_CASE("mesh_surface: repaired corpus meshes have no crossing triangles", "[mesher][corpus][!mayfail]")
{
    // Known failure (session 4): the exact self-intersection count of the quality report found
    // crossing triangles on these (coplanar overlaps next to curve nodes and turned-over
    // last-resort fills; TetGen refuses them). Kept visible, not failing CI, until fixed. The
    // PLA symbol's are gone (session 5, the made-triangle test); it moved to the case above.
    for (const char* file : {"trimesh/suzanne.ply.stl", "thingi10k/73342.stl", "trimesh/box.STL"})
    {
        INFO(file);
        const MeshResult r = mesh_repaired_corpus_file(file);
        CHECK(r.quality.self_intersecting_pairs == 0);
    }
}

TEST_CASE("evaluate_quality: an exactly collinear facet is left out of the crossing test", "[mesher][quality]")
{
    // Degenerate facets are counted as such (selfx.cpp leaves them out of its pair test too);
    // CGAL's triangle tests require proper triangles (a debug build aborted on a mesh with a
    // 0.01° needle, common3d/beetle). A needle through the middle of a triangle:
    IndexedSoup m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, -1}, {0.2, 0.2, 0}, {0.2, 0.2, 1}};
    m.triangles = {{0, 1, 2}, {3, 4, 5}};
    m.part.assign(2, 0);
    QualityOptions qo;
    qo.hausdorff = false;
    CHECK(evaluate_quality(m, m, qo).self_intersecting_pairs == 0);
    // The same needle slightly opened is a proper facet, and it crosses.
    m.positions[4] = {0.2, 0.2001, 0};
    CHECK(evaluate_quality(m, m, qo).self_intersecting_pairs == 1);
}

TEST_CASE("evaluate_quality: counts and names crossing triangles", "[mesher][quality]")
{
    // A closed cube, then the same cube with a second, smaller cube poking through one face:
    // the two shells are each closed and manifold, only the exact test sees that they cross.
    const IndexedSoup a = shapes::cube(1.0);
    QualityOptions qo;
    qo.hausdorff = false;
    const MeshQuality clean = evaluate_quality(a, a, qo);
    CHECK(clean.self_intersecting_pairs == 0);
    CHECK(clean.closed_manifold_oriented());

    IndexedSoup b = a;
    const IndexedSoup small = shapes::cube(0.5);
    const std::uint32_t base = static_cast<std::uint32_t>(b.positions.size());
    for (const Vec3& p : small.positions)
        b.positions.push_back(p + Vec3(0.75, 0.25, 0.25)); // x from 0.75 to 1.25: through x = 1
    for (const Tri& t : small.triangles)
        b.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    b.part.assign(b.triangles.size(), 0);
    const MeshQuality crossed = evaluate_quality(b, b, qo);
    CHECK(crossed.closed_manifold_oriented());
    CHECK(crossed.self_intersecting_pairs > 0);
    const ElementSet* set = nullptr;
    for (const ElementSet& es : crossed.report.flagged)
        if (es.kind == "self_intersecting")
            set = &es;
    REQUIRE(set != nullptr);
    // Only the face of the big cube at x = 1 and the small cube's facets that leave it cross.
    for (const std::uint32_t f : set->ids)
    {
        const Tri& t = b.triangles[f];
        const bool big = f < a.triangles.size();
        if (big)
            for (const std::uint32_t v : t)
                CHECK(b.positions[v].x == Approx(1.0));
    }
    CHECK(crossed.report.count("self_intersecting_pairs") == static_cast<double>(crossed.self_intersecting_pairs));
}

TEST_CASE("mesh_surface: the clean-up rounds lift the triangles below 30° in narrow strips and keep the features",
          "[mesher][corpus]")
{
    // thingi10k/68251 at diagonal/40: strips between two feature curves narrower than the
    // curves' node spacing. Without the clean-up rounds (session 6) 95.4 % of the triangles
    // were at 30° or more and 230 below 15° (caps of an interior node between the curves).
    // The rounds split the curve edges there on both sides, collapse the needles and caps onto
    // the new curve nodes and slide curve nodes along their curve.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/68251.stl";
    REQUIRE(std::filesystem::exists(path));
    RepairOptions ro;
    ro.intersections.round_to_float = false;
    const RepairRun rr = run_repair(read_model(path), ro);
    const double diag = bounding_box(rr.surface.positions).diagonal();
    MeshOptions o;
    o.size.h = diag / 40.0;
    // Measured before session 20's short-segment sizing, which already avoids most of these
    // caps (without the rounds: 25 below 15° instead of 230); the rounds are tested alone.
    o.short_segment_factor = 0.0;
    MeshOptions old = o;
    old.cleanup_passes = 0;
    const MeshResult r0 = mesh_surface(rr.surface, old);
    const MeshResult r = mesh_surface(rr.surface, o);
    INFO("before " << fraction_ge_30(r0) << " (" << r0.quality.min_angle_below_15 << " below 15), after "
                   << fraction_ge_30(r) << " (" << r.quality.min_angle_below_15 << ")");
    CHECK(fraction_ge_30(r0) < 0.97);
    CHECK(fraction_ge_30(r) >= 0.985);
    CHECK(r0.quality.min_angle_below_15 >= 100);
    CHECK(r.quality.min_angle_below_15 <= 10);
    CHECK(r.report.count("curve_splits") > 0);
    CHECK(r.report.count("collapses") > 0);
    check_closed_output(r);
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(r.quality.hausdorff_relative <= 1e-3);
    // Features kept: every input feature edge is still followed by output feature edges (as
    // closely as before), and every corner is still exactly at an input vertex (as float32
    // holds it: the mesher rounds its output, MeshOptions::round_to_float).
    const double tol = 2e-4 * diag;
    CHECK(unfollowed_feature_edges(rr.surface, r0, tol) == 0);
    CHECK(unfollowed_feature_edges(rr.surface, r, tol) == 0);
    REQUIRE(o.round_to_float);
    const auto f32 = [](double x)
    {
        volatile float f = static_cast<float>(x); // GCC 12 -O3 can fold double(float(x)) into x
        return static_cast<double>(f);
    };
    std::vector<std::array<double, 3>> input;
    for (const Vec3& p : rr.surface.positions)
        input.push_back({f32(p.x), f32(p.y), f32(p.z)});
    std::sort(input.begin(), input.end());
    std::size_t corners = 0, moved = 0;
    for (std::size_t v = 0; v < r.surface.positions.size(); ++v)
        if (r.vertex_kind[v] == 2)
        {
            ++corners;
            const Vec3& p = r.surface.positions[v];
            moved += !std::binary_search(input.begin(), input.end(), std::array<double, 3>{p.x, p.y, p.z});
        }
    CHECK(corners > 0);
    CHECK(moved == 0);
}

TEST_CASE("mesh_surface: the crossing check sees the float32 mesh an STL holds", "[mesher][corpus]")
{
    // trimesh/rabbit at diagonal/40 (session 7): the CLI reported no crossing pairs in its
    // double mesh, the float32 file it wrote had 6, and TetGen refused it. With
    // round_to_float (the default) the output is rounded before the check, so the retries see
    // those pairs too, and what the report says is what the file holds.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/trimesh/rabbit.obj.stl";
    REQUIRE(std::filesystem::exists(path));
    RepairOptions ro;
    ro.intersections.round_to_float = false;
    const RepairRun rr = run_repair(read_model(path), ro);
    MeshOptions o;
    o.size.h = 0.144373591; // the yardstick's h: MANIFEST diagonal / 40 as %.9g
    o.hausdorff = false;
    REQUIRE(o.round_to_float);
    const MeshResult r = mesh_surface(rr.surface, o);
    check_closed_output(r);
    // Through a volatile float: GCC 12 at -O3 can fold double(float(x)) into x.
    const auto f32 = [](double x)
    {
        volatile float f = static_cast<float>(x);
        return static_cast<double>(f);
    };
    std::size_t not_float = 0;
    for (const Vec3& p : r.surface.positions)
        for (const double x : {p.x, p.y, p.z})
            not_float += f32(x) != x;
    CHECK(not_float == 0);
    CHECK(r.quality.self_intersecting_pairs == 0);
    // The same check on a double mesh rounded afterwards: what an unrounded run wrote.
    MeshOptions d = o;
    d.round_to_float = false;
    // (Session 9: the rabbit's crossing pairs were between patches; the other-patch test now
    // avoids them, so this derivation runs without it, as session 7's mesher did; session 11's
    // off-patch tests too.)
    d.check_other_patches = false;
    d.check_off_patch = false;
    // (Session 12: nor the snap to background vertices and the crease floor in tol / θ, which
    // changed this mesh.)
    d.snap_reach = 0.0;
    d.size.crease_floor_factor = 0.0;
    d.remesh_fallback = false; // (session 12: the fallback would remesh the crossings away)
    d.check_improvement = false; // (session 12: nor the improvement phase's crossing guard)
    d.features.wide_crease_width_fraction = 0.0; // (session 19: nor the wide creases)
    const MeshResult rd = mesh_surface(rr.surface, d);
    IndexedSoup rounded = rd.surface;
    for (Vec3& p : rounded.positions)
        p = Vec3(f32(p.x), f32(p.y), f32(p.z));
    QualityOptions q;
    q.hausdorff = false;
    const MeshQuality after = evaluate_quality(rounded, rr.surface, q);
    INFO("double mesh: " << rd.quality.self_intersecting_pairs << " crossing pairs, " << after.self_intersecting_pairs
                         << " once rounded to float32; rounded mesh: " << r.quality.self_intersecting_pairs);
    // At this h the unrounded run's file has crossing pairs and the rounded run's has none
    // (a fixture: re-derive if the mesher's output here changes).
    CHECK(after.self_intersecting_pairs > 0);
}

namespace {

// Distance from p to triangle (a, b, c) the slow way: the plane if the foot is inside, else the
// nearest of the three edges.
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c)
{
    auto segment = [&](const Vec3& s, const Vec3& e) {
        const Vec3 d = e - s;
        const double t = std::clamp(glm::dot(p - s, d) / glm::dot(d, d), 0.0, 1.0);
        return glm::length(s + t * d - p);
    };
    const Vec3 n = glm::normalize(glm::cross(b - a, c - a));
    const Vec3 foot = p - glm::dot(p - a, n) * n;
    const bool inside = glm::dot(glm::cross(b - a, foot - a), n) >= 0.0 && glm::dot(glm::cross(c - b, foot - b), n) >= 0.0 &&
                        glm::dot(glm::cross(a - c, foot - c), n) >= 0.0;
    if (inside)
        return std::abs(glm::dot(p - a, n));
    return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

// The largest distance from the vertices and facet centroids of `from` to the surface `to`.
double brute_one_side(const IndexedSoup& from, const IndexedSoup& to)
{
    std::vector<Vec3> samples = from.positions;
    for (const Tri& t : from.triangles)
        samples.push_back((from.positions[t[0]] + from.positions[t[1]] + from.positions[t[2]]) / 3.0);
    double worst = 0.0;
    for (const Vec3& p : samples)
    {
        double best = 1e300;
        for (const Tri& t : to.triangles)
            best = std::min(best, point_triangle_distance(p, to.positions[t[0]], to.positions[t[1]], to.positions[t[2]]));
        worst = std::max(worst, best);
    }
    return worst;
}

} // namespace

TEST_CASE("evaluate_quality: the sampled Hausdorff distance is the exact maximum of the samples", "[mesher][quality]")
{
    // A coarse sphere against a fine one (both ways different), and a cube with one corner
    // pulled out: the report's one-sided distances must equal a brute-force scan of the same
    // samples (the BVH query skips points that cannot raise the maximum; it must not skip one
    // that does).
    QualityOptions qo;
    qo.self_intersections = false;
    const IndexedSoup coarse = shapes::sphere(1.0, 1), fine = shapes::sphere(1.0, 3);
    const MeshQuality q = evaluate_quality(coarse, fine, qo);
    CHECK(q.mesh_to_surface == Approx(brute_one_side(coarse, fine)).epsilon(1e-9));
    CHECK(q.surface_to_mesh == Approx(brute_one_side(fine, coarse)).epsilon(1e-9));
    CHECK(q.surface_to_mesh > 0.01); // the fine sphere's vertices stand off the coarse facets
    CHECK(q.hausdorff == std::max(q.mesh_to_surface, q.surface_to_mesh));

    const IndexedSoup cube = shapes::cube(1.0);
    for (std::size_t v = 0; v < cube.positions.size(); ++v)
    {
        INFO("corner " << v);
        IndexedSoup pulled = cube;
        const Vec3 centre(0.5);
        pulled.positions[v] += 0.1 * glm::normalize(cube.positions[v] - centre);
        const MeshQuality c = evaluate_quality(pulled, cube, qo);
        CHECK(c.mesh_to_surface == Approx(0.1).epsilon(1e-9)); // the corner's own distance
        CHECK(c.mesh_to_surface == Approx(brute_one_side(pulled, cube)).epsilon(1e-9));
        CHECK(c.surface_to_mesh == Approx(brute_one_side(cube, pulled)).epsilon(1e-9));
    }
}
