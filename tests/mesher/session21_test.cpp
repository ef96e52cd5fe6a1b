// Session 21: where a closed, crossing-free surface is still too close to itself for TetGen
// (engine/analysis/clearance.h), and pinch copies kept at one point by the float rounding.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/analysis/clearance.h"
#include "engine/core/error.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/mesh_quality.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

namespace {

// Distance from p to triangle (a, b, c) by brute force: the nearest of the interior projection
// (when inside) and the three edges.
double point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c)
{
    auto segment = [&](const Vec3& u, const Vec3& v)
    {
        const Vec3 d = v - u;
        const double t = std::clamp(glm::dot(p - u, d) / glm::dot(d, d), 0.0, 1.0);
        return glm::length(p - (u + t * d));
    };
    double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
    const Vec3 n = glm::cross(b - a, c - a);
    const double nn = glm::dot(n, n);
    if (nn > 0.0)
    {
        const Vec3 q = p - (glm::dot(p - a, n) / nn) * n;
        const bool inside = glm::dot(glm::cross(b - a, q - a), n) >= 0.0 && glm::dot(glm::cross(c - b, q - b), n) >= 0.0 &&
                            glm::dot(glm::cross(a - c, q - c), n) >= 0.0;
        if (inside)
            best = std::min(best, glm::length(p - q));
    }
    return best;
}

// x as the nearest float (through a volatile: GCC 12 at -O3 may fold a plain double(float(x))).
double to_float(double x)
{
    volatile float f = static_cast<float>(x);
    return static_cast<double>(f);
}

Vec3 to_float(const Vec3& p) { return Vec3(to_float(p.x), to_float(p.y), to_float(p.z)); }

// Every vertex's distance to the nearest facet without a corner at its position, by brute force.
std::vector<double> brute_clearance(const IndexedSoup& s)
{
    std::vector<double> out(s.positions.size(), std::numeric_limits<double>::infinity());
    for (std::size_t v = 0; v < s.positions.size(); ++v)
        for (const Tri& t : s.triangles)
        {
            const Vec3 &a = s.positions[t[0]], &b = s.positions[t[1]], &c = s.positions[t[2]];
            const Vec3& p = s.positions[v];
            if (a == p || b == p || c == p)
                continue;
            out[v] = std::min(out[v], point_triangle(p, a, b, c));
        }
    return out;
}

} // namespace

TEST_CASE("clearance: two cubes a hair apart are in contact, a millimetre apart they are not",
          "[analysis][clearance][session21]")
{
    for (const double gap : {1e-9, 1e-3})
    {
        IndexedSoup s;
        fixtures::append_part(s, fixtures::cube_surface({0, 0, 0}, 1.0), 0, "a");
        fixtures::append_part(s, fixtures::cube_surface({1.0 + gap, 0, 0}, 1.0), 1, "b");
        const ClearanceResult c = find_near_contacts(s);
        CAPTURE(gap, c.tolerance, c.contacts.size());
        CHECK(c.tolerance == Approx(1e-8 * std::sqrt((2.0 + gap) * (2.0 + gap) + 2.0)).epsilon(1e-12));
        if (gap < c.tolerance)
        {
            // The four corners of each facing square, each near the other cube's face.
            REQUIRE(c.contacts.size() == 8);
            for (const NearContact& k : c.contacts)
                CHECK(k.distance == Approx(gap).epsilon(1e-3));
            CHECK(c.report.count("near_contact_vertices") == 8);
            REQUIRE(c.report.find_flagged("near_contact_vertex") != nullptr);
            CHECK(c.report.find_flagged("near_contact_vertex")->ids.size() == 8);
        }
        else
        {
            CHECK(c.contacts.empty());
            CHECK(c.report.find_flagged("near_contact_vertex") == nullptr);
        }
    }
}

TEST_CASE("clearance: float32 judges the rounded positions", "[analysis][clearance][session21]")
{
    // Cubes 1e-9 apart at x = 10, where the float spacing is 9.5e-7: in double a contact at
    // every facing corner; in float32 the corners coincide (copies at one point, no contact).
    IndexedSoup s;
    fixtures::append_part(s, fixtures::cube_surface({0, 0, 0}, 10.0), 0, "a");
    fixtures::append_part(s, fixtures::cube_surface({10.0 + 1e-9, 0, 0}, 10.0), 1, "b");
    CHECK(find_near_contacts(s).contacts.size() == 8);
    CHECK(find_near_contacts(s, {.float32 = true}).contacts.empty());
}

TEST_CASE("clearance: copies of one point (a pinch) are no contact, and bad input is refused", "[analysis][clearance][session21]")
{
    // Two cubes sharing one corner by position, each with its own vertex there.
    IndexedSoup s;
    fixtures::append_part(s, fixtures::cube_surface({0, 0, 0}, 1.0), 0, "a");
    fixtures::append_part(s, fixtures::cube_surface({1, 1, 1}, 1.0), 1, "b");
    CHECK(find_near_contacts(s).contacts.empty());
    // Moved off by a hair, the corner becomes a contact (both copies, each near the other's facets).
    for (Vec3& p : s.positions)
        if (p == Vec3(1, 1, 1))
        {
            p = Vec3(1, 1, 1 + 1e-10);
            break;
        }
    CHECK(find_near_contacts(s).contacts.size() == 2);
    CHECK_THROWS_AS(find_near_contacts(s, {.relative_tolerance = -1.0}), InvalidInput);
    IndexedSoup broken = s;
    broken.triangles.push_back({0, 1, static_cast<std::uint32_t>(s.positions.size())});
    CHECK_THROWS_AS(find_near_contacts(broken), InvalidInput);
    CHECK(find_near_contacts(IndexedSoup{}).contacts.empty());
}

TEST_CASE("clearance: the contacts the beetle's repair leaves agree with a brute-force search (common3d/beetle.obj)",
          "[analysis][clearance][corpus][session21]")
{
    // Its repaired surface is clean by meshstats, and TetGen still refuses it: a closed shell of
    // zero thickness and two parts touching at a point 6e-8 apart.
    const IndexedSoup s = fixtures::repaired_corpus("common3d/beetle.obj");
    const ClearanceResult c = find_near_contacts(s);
    const std::vector<double> brute = brute_clearance(s);
    std::size_t expected = 0;
    for (const double d : brute)
        expected += d <= c.tolerance ? 1 : 0;
    CAPTURE(c.tolerance, expected);
    CHECK(expected > 0);
    REQUIRE(c.contacts.size() == expected);
    for (const NearContact& k : c.contacts)
        CHECK(k.distance == Approx(brute[k.vertex]).margin(1e-15));
}

TEST_CASE("mesher: the float rounding keeps the two nodes of a pinch at one point", "[mesher][session21]")
{
    // Two cubes touching at one corner, (1.1, 1.1, 1.1): not a float, and each cube has its own
    // vertex there. Before session 21 the rounding took the fans touching there for a crossing
    // and moved one node a float step away, a contact TetGen merges and aborts on.
    IndexedSoup s;
    fixtures::append_part(s, fixtures::cube_surface({0.1, 0.1, 0.1}, 1.0), 0, "a");
    fixtures::append_part(s, fixtures::cube_surface({1.1, 1.1, 1.1}, 1.0), 1, "b");
    MeshOptions o;
    o.size.h = 0.3;
    o.round_to_float = true;
    const MeshResult r = mesh_surface(s, o);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(r.quality.self_intersecting_pairs == 0);
    // Both nodes exactly at the pinch's nearest float, none a float step beside it.
    const Vec3 pinch = to_float(Vec3(1.1));
    std::size_t at_pinch = 0, beside = 0;
    for (const Vec3& p : r.surface.positions)
    {
        CHECK(p == to_float(p));
        at_pinch += p == pinch ? 1 : 0;
        beside += p != pinch && glm::length(p - pinch) < 1e-5 ? 1 : 0;
    }
    CHECK(at_pinch == 2);
    CHECK(beside == 0);
    const ClearanceResult c = find_near_contacts(r.surface);
    CAPTURE(c.report.count("near_contact_min_distance"));
    CHECK(c.contacts.empty());
}

TEST_CASE("mesher: planar_mesh's three pinches stay pinches in float32 (pymeshfix/planar_mesh.ply)",
          "[mesher][corpus][session21]")
{
    const IndexedSoup s = fixtures::repaired_corpus("pymeshfix/planar_mesh.ply");
    MeshOptions o;
    o.size.h = 1.1194261;
    o.round_to_float = true;
    const MeshResult r = mesh_surface(s, o);
    // The repaired surface's pinches: points with more than one vertex.
    std::vector<Vec3> pinches;
    {
        std::vector<Vec3> sorted = s.positions;
        auto less = [](const Vec3& a, const Vec3& b)
        { return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z < b.z; };
        std::sort(sorted.begin(), sorted.end(), less);
        for (std::size_t i = 1; i < sorted.size(); ++i)
            if (sorted[i] == sorted[i - 1] && (pinches.empty() || pinches.back() != sorted[i]))
                pinches.push_back(sorted[i]);
    }
    CAPTURE(pinches.size());
    REQUIRE(pinches.size() >= 3);
    const double diagonal = bounding_box(s.positions).diagonal();
    for (const Vec3& q : pinches)
    {
        // Every output vertex within 1e-6 of the diagonal of the pinch is at one point, and
        // there are at least two (one per fan). Before session 21 one of them was a float step away.
        std::vector<Vec3> near;
        for (const Vec3& p : r.surface.positions)
            if (glm::length(p - q) < 1e-6 * diagonal)
                near.push_back(p);
        CAPTURE(q.x, q.y, q.z, near.size());
        CHECK(near.size() >= 2);
        for (const Vec3& p : near)
            CHECK(p == near.front());
    }
}

TEST_CASE("mesh quality: crossings are judged by position, pinches touch and coincident facets cross",
          "[mesher][session21]")
{
    // Two cubes sharing a corner by position (own vertices there): the fans only touch.
    IndexedSoup pinch;
    fixtures::append_part(pinch, fixtures::cube_surface({0, 0, 0}, 1.0), 0, "a");
    fixtures::append_part(pinch, fixtures::cube_surface({1, 1, 1}, 1.0), 1, "b");
    QualityOptions q;
    q.hausdorff = false;
    q.h = 1.0;
    CHECK(evaluate_quality(pinch, pinch, q).self_intersecting_pairs == 0);
    // Two cubes face to face at x = 1, each with its own vertices there and the same diagonal:
    // two pairs of facets on the same three points, which the pair test on shared ids skips.
    IndexedSoup faces;
    fixtures::append_part(faces, fixtures::cube_surface({0, 0, 0}, 1.0), 0, "a");
    fixtures::append_part(faces, fixtures::cube_surface({1, 0, 0}, 1.0), 1, "b");
    CHECK(evaluate_quality(faces, faces, q).self_intersecting_pairs == 2);
}
