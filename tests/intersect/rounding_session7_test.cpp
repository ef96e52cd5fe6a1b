// Session 7: the float32 output of two corpus models that the union left with crossing facets or
// touching edges once rounded (manifold/Offset1.obj, manifold/openscad-nonmanifold-crash.obj),
// checked as a checker of the STL sees it (vertices welded by coordinates, exact predicates).
#include <catch2/catch.hpp>

#include <array>
#include <map>
#include <set>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
#include "fixtures.h"
#include "intersect/arrangement.h"

using namespace engine;

namespace {

// The surface as a float32 STL holds it: one vertex per distinct coordinate triple.
IndexedSoup welded(const IndexedSoup& s)
{
    IndexedSoup w;
    std::map<std::array<double, 3>, std::uint32_t> id;
    std::vector<std::uint32_t> remap(s.positions.size());
    for (std::uint32_t v = 0; v < s.positions.size(); ++v) {
        const auto& p = s.positions[v];
        const auto [it, fresh] =
            id.try_emplace({p.x + 0.0, p.y + 0.0, p.z + 0.0}, static_cast<std::uint32_t>(w.positions.size()));
        if (fresh)
            w.positions.push_back(p);
        remap[v] = it->second;
    }
    for (const auto& t : s.triangles)
        w.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    return w;
}

RepairRun repair_as_float_stl(const std::string& model, int reunions)
{
    const TriangleSoup raw = read_model(fixtures::corpus(model));
    RepairOptions o;
    o.intersections.round_to_float = true; // as the CLI does for STL output
    o.intersections.round_inputs_to_float = true;
    o.intersections.rounding_reunions = reunions;
    return run_repair(raw, o);
}

double signed_volume(const IndexedSoup& s)
{
    double v = 0.0;
    for (const auto& t : s.triangles)
        v += glm::dot(s.positions[t[0]], glm::cross(s.positions[t[1]], s.positions[t[2]])) / 6.0;
    return v;
}

} // namespace

TEST_CASE("intersections: manifold/Offset1.obj as float32 is free of crossings once the rounded union is "
          "taken again",
          "[intersect][arrangement][corpus]")
{
    // 39 shells of a double OBJ crossing in 5 pairs: clean in double; rounding every point to
    // float32 folded cut facets near two curves (13 crossing pairs, 7 touching edges) that no
    // float value nearby unfolded.
    const auto without = repair_as_float_stl("manifold/Offset1.obj", 0);
    CHECK(without.reports.back().count("unresolved_facets") > 0); // what the second pass is for

    const auto run = repair_as_float_stl("manifold/Offset1.obj", 2);
    const auto& rep = run.reports.back();
    INFO("reunions " << rep.count("rounding_reunions") << ", unresolved " << rep.count("unresolved_facets"));
    CHECK(rep.count("rounding_reunions") >= 1);
    CHECK(rep.count("unresolved_facets") == 0);
    const IndexedSoup w = welded(run.surface);
    CHECK(intersect::self_intersections(w.positions, w.triangles).empty());
    const auto d = diagnose(w);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    for (const auto& p : run.surface.positions)
        for (int k = 0; k < 3; ++k)
            CHECK(intersect::float_value(p[k]) == p[k]);
    // the enclosed volume is the double-precision union's (rounding moves points by a float step)
    RepairOptions exact;
    exact.intersections.round_to_float = false;
    const auto ref = run_repair(read_model(fixtures::corpus("manifold/Offset1.obj")), exact);
    CHECK(signed_volume(run.surface) == Approx(signed_volume(ref.surface)).epsilon(1e-4));
    // the curves of the first pass are carried over (by position) into the second pass's ids
    std::size_t curve_points = 0;
    for (const auto& e : rep.flagged)
        if (e.kind == "intersection_curve") {
            curve_points = e.ids.size();
            for (const auto v : e.ids)
                CHECK(v < run.surface.positions.size());
        }
    CHECK(curve_points > 0);
}

TEST_CASE("intersections: manifold/openscad-nonmanifold-crash.obj as float32: rounded crossings cut again "
          "and the touching solids moved apart",
          "[intersect][arrangement][corpus]")
{
    // One self-overlapping shell (6 429 crossing facet pairs). Rounded to float32 the union kept
    // 14 crossing pairs; and the separation of the solids touching along 16 edges moved nothing,
    // because one of those edges, a float step long, kept four facets, and a shell with an edge
    // that is not "two facets, opposite ways" was taken as open (no inside to move into).
    const auto run = repair_as_float_stl("manifold/openscad-nonmanifold-crash.obj", 2);
    const auto& rep = run.reports.back();
    INFO("reunions " << rep.count("rounding_reunions") << ", unresolved " << rep.count("unresolved_facets")
                     << ", touching " << rep.count("touching_edges_before") << " -> "
                     << rep.count("touching_edges_after"));
    CHECK(rep.count("unresolved_facets") == 0);
    CHECK(rep.count("vertices_separated") > 0);
    // Session 9: the sticking stage's move bound changed this input (touching 16 -> 5 before
    // the separation, 3 after); fewer is what the separation must give.
    CHECK(rep.count("touching_edges_after") < rep.count("touching_edges_before"));
    const IndexedSoup w = welded(run.surface);
    CHECK(intersect::self_intersections(w.positions, w.triangles).empty());
    const auto d = diagnose(w);
    CHECK(d.boundary_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.nonmanifold_edges <= static_cast<std::size_t>(rep.count("touching_edges_after")));
}

TEST_CASE("separate: solids touching along an edge where one is a thin plate are moved apart along the plate",
          "[intersect][separate][corpus]")
{
    // thingi10k/73338: two solids touch along two edges; at one end of each, one solid is a
    // plate of next to no thickness (facets facing up and down), so the mean normal of its fan
    // points through the plate and every distance along -normal crossed it (2 non-manifold
    // edges by coordinates were left). Along the plate, towards its inside, the tip retracts.
    const auto run = repair_as_float_stl("thingi10k/73338.stl", 2);
    const auto& rep = run.reports.back();
    INFO("touching " << rep.count("touching_edges_before") << " -> " << rep.count("touching_edges_after"));
    CHECK(rep.count("touching_edges_before") > 0);
    CHECK(rep.count("touching_edges_after") == 0);
    CHECK(rep.count("vertices_separated") > 0);
    const IndexedSoup w = welded(run.surface);
    CHECK(intersect::self_intersections(w.positions, w.triangles).empty());
    const auto d = diagnose(w);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    // the moves are far below the model's size: the enclosed volume is the double union's
    RepairOptions exact;
    exact.intersections.round_to_float = false;
    const auto ref = run_repair(read_model(fixtures::corpus("thingi10k/73338.stl")), exact);
    CHECK(signed_volume(run.surface) == Approx(signed_volume(ref.surface)).epsilon(1e-5));
}

TEST_CASE("intersections: crossings involving an open shell are reported pair by pair",
          "[intersect][arrangement]")
{
    // A closed cube, an open flap (two triangles, no inside) through it, and a single triangle
    // crossing the flap: nothing can be resolved there (no winding number), so every crossing
    // pair with an open-shell facet is flagged, and none of the cube's own facets alone.
    IndexedSoup in = fixtures::cube_surface({0, 0, 0}, 1.0);
    auto add = [&](std::vector<Vec3> pts, std::vector<Tri> tris) {
        const auto base = static_cast<std::uint32_t>(in.positions.size());
        for (const auto& p : pts)
            in.positions.push_back(p);
        for (auto t : tris) {
            for (auto& v : t)
                v += base;
            in.triangles.push_back(t);
        }
    };
    // flap in the plane y = 0.5, from x = 0.5 to 2.5 (crosses the cube's face x = 1)
    add({{0.5, 0.5, 0.3}, {2.5, 0.5, 0.3}, {2.5, 0.5, 0.7}, {0.5, 0.5, 0.7}}, {{0, 1, 2}, {0, 2, 3}});
    // a triangle in the plane x = 2, through the flap, outside the cube
    add({{2.0, 0.2, 0.5}, {2.0, 0.8, 0.4}, {2.0, 0.8, 0.6}}, {{0, 1, 2}});
    IntersectionOptions o;
    o.round_to_float = false;
    const auto r = remove_intersections(in, o);
    REQUIRE(r.report.count("open_shells_untouched") == 2);
    const ElementSet* set = nullptr;
    for (const auto& e : r.report.flagged)
        if (e.kind == "open_shell_crossing")
            set = &e;
    REQUIRE(set != nullptr);
    CHECK(r.report.count("open_shell_crossing_pairs") == static_cast<double>(set->ids.size() / 2));
    // the exact pairs of the output that involve a pass-through facet, and only those
    const auto& T = r.surface.triangles;
    std::set<std::pair<std::uint32_t, std::uint32_t>> expected, got;
    for (const auto& [f, g] : intersect::self_intersections(r.surface.positions, T))
        if (r.input_facet[f] >= 12 || r.input_facet[g] >= 12)
            expected.insert({f, g});
    for (std::size_t i = 0; i + 1 < set->ids.size(); i += 2)
        got.insert({std::min(set->ids[i], set->ids[i + 1]), std::max(set->ids[i], set->ids[i + 1])});
    CHECK(expected.size() >= 3); // the flap with the cube's face x = 1 (both its triangles may) and the triangle
    CHECK(got == expected);
}
