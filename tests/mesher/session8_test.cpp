// Session 8: the narrow-patch rule may ask for sizes below h_min down to narrow_h_min (a strip
// narrower than h_min is meshed across with good triangles); by default h_min holds for it too.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

TEST_CASE("size field: with narrow_h_min a strip narrower than h / 10 gets sizes below h_min",
          "[mesher][size][corpus]")
{
    // thingi10k/1004825 at diagonal/40: with the narrow rule clamped at h / 10 (the default)
    // 99.40 % of the triangles are at 30° or more (the yardstick wants 99.5 %).
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/1004825.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    const double diag = bounding_box(rr.surface.positions).diagonal();
    MeshOptions o;
    o.size.h = diag / 40.0;
    o.size.narrow_h_min = o.size.h / 100.0;
    const MeshResult r = mesh_surface(rr.surface, o);
    const auto& sf = r.size.report;
    CAPTURE(sf.count("narrow_below_h_min_vertices"), sf.count("vertex_h_min"), r.quality.min_angle_below_30,
            r.quality.triangles);
    CHECK(sf.count("narrow_below_h_min_vertices") > 0);
    CHECK(sf.count("vertex_h_min") < 0.99 * o.size.h / 10.0);
    CHECK(sf.count("vertex_h_min") >= 0.999 * o.size.h / 100.0);
    CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
    CHECK(r.quality.self_intersecting_pairs == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);

    // By default h_min is a floor for every rule.
    MeshOptions given = o;
    given.size.narrow_h_min = 0.0;
    const SizeField f = compute_size_field(rr.surface, r.features, given.size);
    CHECK(f.report.count("narrow_below_h_min_vertices") == 0);
    CHECK(f.report.count("vertex_h_min") >= 0.999 * o.size.h / 10.0);
}

#include "intersect/arrangement.h"
#include "mesher/detail/untangle.h"

TEST_CASE("untangle: an interior vertex pushed across its ring goes back onto the surface", "[mesher][untangle]")
{
    // A flat 6 x 6 grid in z = 0 (the background too); one interior vertex dragged in the
    // plane past two of its neighbours: its triangles overlap theirs (coplanar crossings).
    IndexedSoup bg;
    const int n = 6;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            bg.positions.emplace_back(i, j, 0.0);
    auto at = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            bg.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            bg.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    std::vector<Vec3> V = bg.positions;
    std::vector<Tri> T = bg.triangles;
    const std::uint32_t v = at(3, 3);
    V[v] = Vec3(4.6, 3.3, 0.0); // past (4, 3)
    std::vector<std::uint8_t> kind(V.size(), 0);
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            if (i == 0 || j == 0 || i == n || j == n)
                kind[at(i, j)] = 1; // the rim is a feature curve
    const std::vector<std::uint32_t> patch(T.size(), 0), bg_patch(bg.triangles.size(), 0);
    const std::vector<std::pair<std::uint32_t, std::uint32_t>> features;
    const auto before = intersect::self_intersections(V, T);
    REQUIRE(!before.empty());
    detail::UntangleInput in;
    in.positions = &V;
    in.triangles = &T;
    in.patch_of_facet = &patch;
    in.vertex_kind = &kind;
    in.feature_edges = &features;
    in.background = &bg;
    in.background_patch = &bg_patch;
    const detail::UntangleResult r = detail::untangle(in, before);
    CAPTURE(before.size(), r.moves, r.swaps);
    CHECK(r.moves + r.swaps > 0);
    CHECK(intersect::self_intersections(V, T).empty());
    // the rim stayed where it was, every vertex is on the background plane
    for (std::uint32_t w = 0; w < V.size(); ++w)
    {
        CHECK(V[w].z == 0.0);
        if (kind[w] != 0)
            CHECK(V[w] == bg.positions[w]);
    }
    // no triangle turned over
    for (const Tri& t : T)
        CHECK(glm::cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]).z > 0.0);
}

TEST_CASE("mesh_surface: the untangle pass removes crossings the retries left", "[mesher][untangle][corpus]")
{
    // thingi10k/73338 at diagonal/40: the kept round had 15 crossing pairs (session 7); the
    // pass swaps edges there. Measured within one run: the pairs it was given against the pairs
    // left, so the load-dependent retry rounds do not matter.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/73338.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    MeshOptions o;
    o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
    const MeshResult r = mesh_surface(rr.surface, o);
    const double given = r.report.count("untangle_pairs_before");
    CAPTURE(given, r.report.count("untangle_moves"), r.report.count("untangle_swaps"),
            r.quality.self_intersecting_pairs);
    if (given == 0)
        SUCCEED("no crossing pair left by the retries in this run");
    else
    {
        CHECK(r.report.count("untangle_moves") + r.report.count("untangle_swaps") > 0);
        CHECK(double(r.quality.self_intersecting_pairs) < given);
    }
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
}
