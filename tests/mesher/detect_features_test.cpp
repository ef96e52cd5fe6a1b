#include <catch2/catch.hpp>

#include "engine/features/detect_features.h"
#include "engine/repair/weld.h"
#include "shapes.h"

#include <map>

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

namespace {

// A unit cube whose edge y = 1, z = 1 is chamfered by a strip of width w·√2 (convex polygons,
// fan-triangulated and oriented outwards).
IndexedSoup chamfered_cube(double w)
{
    IndexedSoup s;
    auto poly = [&](std::initializer_list<Vec3> pts)
    {
        const std::uint32_t base = static_cast<std::uint32_t>(s.positions.size());
        Vec3 g(0.0);
        for (const Vec3& p : pts)
        {
            s.positions.push_back(p);
            g += p;
        }
        g /= static_cast<double>(pts.size());
        for (std::uint32_t i = 1; i + 1 < pts.size(); ++i)
        {
            Tri t{base, base + i, base + i + 1};
            const Vec3 n = glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]);
            if (glm::dot(n, g - Vec3(0.5)) < 0.0)
                std::swap(t[1], t[2]);
            s.triangles.push_back(t);
        }
    };
    const double a = 1.0 - w;
    poly({{0, 0, 1}, {1, 0, 1}, {1, a, 1}, {0, a, 1}});             // top
    poly({{0, 1, 0}, {1, 1, 0}, {1, 1, a}, {0, 1, a}});             // back
    poly({{0, a, 1}, {1, a, 1}, {1, 1, a}, {0, 1, a}});             // chamfer
    poly({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});             // bottom
    poly({{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}});             // front
    poly({{0, 0, 0}, {0, 1, 0}, {0, 1, a}, {0, a, 1}, {0, 0, 1}});  // left
    poly({{1, 0, 0}, {1, 1, 0}, {1, 1, a}, {1, a, 1}, {1, 0, 1}});  // right
    engine::TriangleSoup raw;
    raw.points = s.positions;
    raw.triangles = s.triangles;
    return engine::weld_vertices(raw).surface;
}

} // namespace

TEST_CASE("detect_features: a sliver patch is merged into its largest neighbour", "[mesher][features]")
{
    // Chamfer 1.4e-4 wide on a unit cube: mean width below 5e-4 of the diagonal, a sliver.
    const IndexedSoup thin = chamfered_cube(1e-4);
    const Features f = detect_features(thin);
    CHECK(f.patch_count == 6);
    CHECK(f.report.count("sliver_patch_facets") == 2);
    REQUIRE(f.report.find_changed("sliver_ridge_edge"));
    CHECK(f.report.find_changed("sliver_ridge_edge")->item_count() >= 1);
    // Off: the chamfer is its own patch.
    FeatureOptions off;
    off.sliver_width_fraction = 0.0;
    CHECK(detect_features(thin, off).patch_count == 7);
    // A real chamfer (0.14 wide) stays.
    const Features wide = detect_features(chamfered_cube(0.1));
    CHECK(wide.patch_count == 7);
    CHECK(wide.report.count("sliver_patch_facets") == 0);
}

TEST_CASE("detect_features: a sliver patch joins across its long side, not its end", "[mesher][features]")
{
    // The chamfer's largest neighbours are the pentagonal end faces (x = 0 and x = 1, area
    // ~1), which it touches only at its two short ends (length 1.4e-4); top and back (area
    // 0.9999) run along its long sides. Joining an end face kept both long ridges, so the
    // strip was still meshed as a strip (thingi10k/61460: 1° triangles along a 30-long strip).
    // Joining across a long side drops that side's ridge: length 1.
    const IndexedSoup thin = chamfered_cube(1e-4);
    const Features f = detect_features(thin);
    REQUIRE(f.report.find_changed("sliver_ridge_edge"));
    const auto& ids = f.report.find_changed("sliver_ridge_edge")->ids; // vertex pairs
    REQUIRE(ids.size() % 2 == 0);
    double dropped = 0.0;
    for (std::size_t i = 0; i < ids.size(); i += 2)
        dropped += glm::length(thin.positions[ids[i + 1]] - thin.positions[ids[i]]);
    CHECK(dropped == Approx(1.0).epsilon(1e-9));
    // Both end faces keep their whole border: still ridges all round.
    CHECK(f.patch_count == 6);
}

namespace {
// A roof: the profile (0,0) (10,0) (10,1) (5,1+5·tan(slope)) (0,1) in x-z, extruded 10 along y;
// its ridge at x = 5 is a crease of 2·slope between two faces 5 wide.
// ridge_x moves the ridge (both slopes keep the angle: one face narrows).
IndexedSoup roof(double slope_degrees, double ridge_x = 5.0)
{
    IndexedSoup s;
    const double t = std::tan(slope_degrees * 3.14159265358979323846 / 180.0);
    const double top = 1.0 + ridge_x * t;
    const double px[5] = {0, 10, 10, ridge_x, 0}, pz[5] = {0, 0, top - (10.0 - ridge_x) * t, top, 1};
    for (const double y : {0.0, 10.0})
        for (int i = 0; i < 5; ++i)
            s.positions.push_back({px[i], y, pz[i]});
    for (std::uint32_t i = 0; i < 5; ++i)
    {
        const std::uint32_t j = (i + 1) % 5;
        s.triangles.push_back({i, 5 + i, 5 + j});
        s.triangles.push_back({i, 5 + j, j});
    }
    for (std::uint32_t i = 1; i < 4; ++i)
    {
        s.triangles.push_back({0, i, i + 1});
        s.triangles.push_back({5, 5 + i + 1, 5 + i});
    }
    return s;
}

// Each facet split into four at its edge midpoints (shared), `levels` times.
IndexedSoup subdivided(IndexedSoup s, int levels)
{
    for (int l = 0; l < levels; ++l)
    {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto at = [&](std::uint32_t a, std::uint32_t b)
        {
            const auto key = std::minmax(a, b);
            const auto it = mid.find(key);
            if (it != mid.end())
                return it->second;
            const auto m = static_cast<std::uint32_t>(s.positions.size());
            s.positions.push_back(0.5 * (s.positions[a] + s.positions[b]));
            mid.emplace(key, m);
            return m;
        };
        std::vector<Tri> out;
        for (const Tri& t : s.triangles)
        {
            const std::uint32_t ab = at(t[0], t[1]), bc = at(t[1], t[2]), ca = at(t[2], t[0]);
            out.push_back({t[0], ab, ca});
            out.push_back({ab, t[1], bc});
            out.push_back({ca, bc, t[2]});
            out.push_back({ab, bc, ca});
        }
        s.triangles = out;
    }
    return s;
}

bool is_ridge(const Features& f, std::uint32_t a, std::uint32_t b)
{
    for (std::uint32_t e = 0; e < f.edges.size(); ++e)
        if ((f.edges.edges[e].v0 == std::min(a, b) && f.edges.edges[e].v1 == std::max(a, b)))
            return (f.feature[e] & feature_ridge) != 0;
    return false;
}
} // namespace

TEST_CASE("detect_features: a crease below the feature angle between two wide flat faces is a ridge",
          "[mesher][features][session19]")
{
    // The roof's ridge (vertices 3 and 8) is 32°, below the 35° start: a wide crease.
    const IndexedSoup s = roof(16.0);
    const Features f = detect_features(s);
    CHECK(is_ridge(f, 3, 8));
    CHECK(f.report.count("wide_crease_edges") == 1);
    REQUIRE(f.report.find_changed("wide_crease_edge"));
    CHECK(f.report.find_changed("wide_crease_edge")->item_count() == 1);
    CHECK(f.patch_count == 7); // both roof faces, two walls, the floor, two gables
    // Off, and below the wide-crease angle: smooth, the two roof faces one patch.
    FeatureOptions off;
    off.wide_crease_width_fraction = 0.0;
    const Features g = detect_features(s, off);
    CHECK_FALSE(is_ridge(g, 3, 8));
    CHECK(g.patch_count == 6);
    const Features h = detect_features(roof(11.0)); // 22°
    CHECK_FALSE(is_ridge(h, 3, 8));
    CHECK(h.report.count("wide_crease_edges") == 0);
}

TEST_CASE("detect_features: an 11-sided cylinder's creases are ridges only where its facets are wide",
          "[mesher][features][session19]")
{
    // 32.7° between side facets 0.56 wide: wide against 2.5 % of the diagonal of a short
    // cylinder (0.09), narrow against that of a long one (2.5).
    const Features wide = detect_features(shapes::cylinder(1.0, 2.0, 11));
    CHECK(wide.report.count("wide_crease_edges") == 11);
    CHECK(wide.patch_count == 13);
    const Features narrow = detect_features(shapes::cylinder(1.0, 100.0, 11));
    CHECK(narrow.report.count("wide_crease_edges") == 0);
    CHECK(narrow.patch_count == 3);
}

TEST_CASE("detect_features: a wide crease is found across many small facets, and needs both faces wide",
          "[mesher][features][session19]")
{
    // Subdivided five times, no facet of the roof reaches the width (0.36) from the ridge: the
    // walk over the coplanar facets must find it. The ridge line is 32 edges.
    const Features fine = detect_features(subdivided(roof(16.0), 5));
    CHECK(fine.report.count("wide_crease_edges") == 32);
    CHECK(fine.report.count("wide_crease_walk_visits") > 64); // more than the candidates' own facets
    CHECK(fine.report.count("wide_crease_unchecked") == 0);
    CHECK(fine.patch_count == 7);
    // The ridge moved to x = 9.9: one face 9.9 wide, the other 0.1 (below the width): smooth.
    const IndexedSoup lean = roof(16.0, 9.9);
    const Features f = detect_features(lean);
    CHECK_FALSE(is_ridge(f, 3, 8));
    CHECK(f.report.count("wide_crease_candidates") == 1);
    CHECK(f.report.count("wide_crease_edges") == 0);
    CHECK(f.patch_count == 6);
}
