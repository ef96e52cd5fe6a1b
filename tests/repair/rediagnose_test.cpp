// rediagnose(): the incremental diagnosis after an edit equals the full one, field by field,
// on corpus models (a clean CAD part and defective ones), for every kind of hand edit the
// viewer makes. The edits here are written out in the test (engine tests do not link the
// viewer); the viewer's own edits are checked the same way in tests/app/edits_test.cpp.
#include <catch2/catch.hpp>

#include <algorithm>
#include <functional>

#include "engine/io/read.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"
#include "diagnosis_check.h"
#include "fixtures.h"

using namespace engine;

namespace {

IndexedSoup load(const std::string& relative)
{
    return weld_vertices(read_model(fixtures::corpus(relative))).surface;
}

// ---- the edits, as the viewer makes them (app/viewer/edits.cpp), each with its change ----

SurfaceChange remove_flagged(IndexedSoup& s, const std::vector<char>& removed)
{
    SurfaceChange change;
    change.new_facet_id.assign(s.triangles.size(), invalid_id);
    std::size_t kept = 0;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        if (!removed[f]) {
            change.new_facet_id[f] = static_cast<std::uint32_t>(kept);
            s.triangles[kept++] = s.triangles[f];
        }
    s.triangles.resize(kept);
    return change;
}

SurfaceChange delete_facets(IndexedSoup& s, const std::vector<std::uint32_t>& ids)
{
    std::vector<char> removed(s.triangles.size(), 0);
    for (const auto f : ids)
        removed[f] = 1;
    return remove_flagged(s, removed);
}

SurfaceChange flip(IndexedSoup& s, const std::vector<std::uint32_t>& ids)
{
    for (const auto f : ids)
        std::swap(s.triangles[f][1], s.triangles[f][2]);
    SurfaceChange change;
    change.changed_facets = ids;
    return change;
}

bool has(const Tri& t, std::uint32_t v)
{
    return t[0] == v || t[1] == v || t[2] == v;
}

SurfaceChange merge(IndexedSoup& s, std::uint32_t to, std::uint32_t from)
{
    std::vector<char> removed(s.triangles.size(), 0);
    std::vector<std::uint32_t> touched;
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        Tri& t = s.triangles[f];
        if (!has(t, from))
            continue;
        for (auto& v : t)
            if (v == from)
                v = to;
        removed[f] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
        if (!removed[f])
            touched.push_back(static_cast<std::uint32_t>(f));
    }
    SurfaceChange change = remove_flagged(s, removed);
    for (const auto f : touched)
        change.changed_facets.push_back(change.new_facet_id[f]);
    return change;
}

SurfaceChange collapse(IndexedSoup& s, std::uint32_t v0, std::uint32_t v1)
{
    s.positions[v0] = 0.5 * (s.positions[v0] + s.positions[v1]);
    SurfaceChange change = merge(s, v0, v1);
    change.moved_vertices = {v0};
    return change;
}

//! Splits every facet on edge a-b at its midpoint (the second halves appended).
SurfaceChange split_edge(IndexedSoup& s, std::uint32_t a, std::uint32_t b)
{
    s.positions.push_back(0.5 * (s.positions[a] + s.positions[b]));
    const auto m = static_cast<std::uint32_t>(s.positions.size() - 1);
    SurfaceChange change;
    const std::size_t n = s.triangles.size();
    for (std::size_t f = 0; f < n; ++f) {
        Tri t = s.triangles[f];
        if (!has(t, a) || !has(t, b))
            continue;
        while (!((t[0] == a || t[0] == b) && (t[1] == a || t[1] == b)))
            std::rotate(t.begin(), t.begin() + 1, t.end());
        s.triangles[f] = {t[0], m, t[2]};
        s.triangles.push_back({m, t[1], t[2]});
        change.changed_facets.push_back(static_cast<std::uint32_t>(f));
    }
    return change;
}

SurfaceChange split_facet(IndexedSoup& s, std::uint32_t f)
{
    const Tri t = s.triangles[f];
    s.positions.push_back((s.positions[t[0]] + s.positions[t[1]] + s.positions[t[2]]) / 3.0);
    const auto m = static_cast<std::uint32_t>(s.positions.size() - 1);
    s.triangles[f] = {t[0], t[1], m};
    s.triangles.push_back({t[1], t[2], m});
    s.triangles.push_back({t[2], t[0], m});
    SurfaceChange change;
    change.changed_facets = {f};
    return change;
}

//! Swaps the diagonal of facets f and its neighbour across its first edge used by exactly one
//! other, consistently oriented facet; false when f has no such edge.
bool swap_edge(IndexedSoup& s, std::uint32_t f, SurfaceChange& change)
{
    for (std::size_t c = 0; c < 3; ++c) {
        const std::uint32_t a = s.triangles[f][c], b = s.triangles[f][(c + 1) % 3];
        const std::uint32_t p = s.triangles[f][(c + 2) % 3];
        std::vector<std::uint32_t> other;
        for (std::size_t g = 0; g < s.triangles.size(); ++g)
            if (g != f && has(s.triangles[g], a) && has(s.triangles[g], b))
                other.push_back(static_cast<std::uint32_t>(g));
        if (other.size() != 1)
            continue;
        Tri t = s.triangles[other[0]];
        while (!(t[0] == b && t[1] == a)) {
            std::rotate(t.begin(), t.begin() + 1, t.end());
            if (t == s.triangles[other[0]])
                break;
        }
        if (!(t[0] == b && t[1] == a) || t[2] == p)
            continue;
        s.triangles[f] = {a, t[2], p};
        s.triangles[other[0]] = {t[2], b, p};
        change.changed_facets = {f, other[0]};
        return true;
    }
    return false;
}

//! Appends a fan over the boundary loop-ish chain starting at boundary edge a-b: the facet
//! (b, a, c) for the next boundary vertex c, plus one more on a fresh vertex (as fill-hole does:
//! appended facets on existing and new vertices).
SurfaceChange fill_at(IndexedSoup& s, std::uint32_t a, std::uint32_t b, std::uint32_t c)
{
    s.triangles.push_back({b, a, c});
    s.positions.push_back((s.positions[a] + s.positions[b] + s.positions[c]) / 3.0);
    s.triangles.push_back({c, a, static_cast<std::uint32_t>(s.positions.size() - 1)});
    return {};
}

SurfaceChange move_vertex(IndexedSoup& s, std::uint32_t v, const Vec3& to)
{
    s.positions[v] = to;
    SurfaceChange change;
    change.moved_vertices = {v};
    return change;
}

//! A deterministic facet id spread over the surface.
std::uint32_t pick(const IndexedSoup& s, std::size_t k)
{
    return static_cast<std::uint32_t>((k * 2654435761u) % s.triangles.size());
}

const ElementSet* flagged(const Diagnosis& d, const char* kind)
{
    const ElementSet* set = d.report.find_flagged(kind);
    return set && !set->ids.empty() ? set : nullptr;
}

using EditFn = std::function<SurfaceChange(IndexedSoup&, const Diagnosis&)>;

struct NamedEdit
{
    const char* name;
    EditFn apply;
};

std::vector<NamedEdit> edits()
{
    return {
        {"delete facets",
         [](IndexedSoup& s, const Diagnosis& d) {
             std::vector<std::uint32_t> ids = {pick(s, 1), pick(s, 2), pick(s, 3)};
             for (const char* kind : {"duplicate_facet", "degenerate_facet", "sliver_facet"})
                 if (const auto* set = flagged(d, kind))
                     ids.push_back(set->ids.front());
             std::sort(ids.begin(), ids.end());
             ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
             return delete_facets(s, ids);
         }},
        {"delete the first of a duplicate pair",
         [](IndexedSoup& s, const Diagnosis& d) {
             std::vector<std::uint32_t> ids = {pick(s, 4)};
             if (const auto* set = flagged(d, "duplicate_facet")) {
                 // the earlier facet with the same corners as the first flagged duplicate
                 Tri key = s.triangles[set->ids.front()];
                 std::sort(key.begin(), key.end());
                 for (std::uint32_t f = 0; f < set->ids.front(); ++f) {
                     Tri k = s.triangles[f];
                     std::sort(k.begin(), k.end());
                     if (k == key) {
                         ids = {f};
                         break;
                     }
                 }
             }
             return delete_facets(s, ids);
         }},
        {"flip",
         [](IndexedSoup& s, const Diagnosis&) { return flip(s, {pick(s, 5), pick(s, 6)}); }},
        {"flip a facet on an inconsistent or boundary edge",
         [](IndexedSoup& s, const Diagnosis& d) {
             std::uint32_t v = s.triangles[pick(s, 7)][0];
             if (const auto* set = flagged(d, "inconsistent_edge"))
                 v = set->ids.front();
             else if (const auto* b = flagged(d, "boundary_edge"))
                 v = b->ids.front();
             std::uint32_t f = 0;
             while (!has(s.triangles[f], v))
                 ++f;
             return flip(s, {f});
         }},
        {"fill at a boundary edge",
         [](IndexedSoup& s, const Diagnosis& d) {
             std::uint32_t a = s.triangles[pick(s, 8)][0], b = s.triangles[pick(s, 8)][1];
             std::uint32_t c = s.triangles[pick(s, 9)][2];
             if (const auto* set = flagged(d, "boundary_edge")) {
                 a = set->ids[0];
                 b = set->ids[1];
                 c = set->ids.size() >= 4 ? set->ids[3] : set->ids[1];
                 if (c == a || c == b)
                     c = s.triangles[pick(s, 9)][2];
             }
             if (c == a || c == b)
                 c = s.triangles[pick(s, 10)][0] == a ? s.triangles[pick(s, 10)][1] : s.triangles[pick(s, 10)][0];
             return fill_at(s, a, b, c);
         }},
        {"merge vertices",
         [](IndexedSoup& s, const Diagnosis& d) {
             std::uint32_t keep = s.triangles[pick(s, 11)][0], gone = s.triangles[pick(s, 11)][1];
             if (const auto* set = flagged(d, "boundary_edge")) {
                 keep = set->ids[0];
                 gone = set->ids.size() >= 4 ? set->ids[2] : set->ids[1];
             }
             if (keep == gone)
                 gone = s.triangles[pick(s, 11)][2];
             return merge(s, keep, gone);
         }},
        {"merge two far vertices (a pinch)",
         [](IndexedSoup& s, const Diagnosis&) {
             return merge(s, s.triangles[pick(s, 12)][0], s.triangles[pick(s, 13)][1]);
         }},
        {"collapse edge",
         [](IndexedSoup& s, const Diagnosis&) {
             const Tri t = s.triangles[pick(s, 14)];
             return collapse(s, t[0], t[1]);
         }},
        {"swap",
         [](IndexedSoup& s, const Diagnosis&) {
             SurfaceChange change;
             for (std::size_t k = 15; k < 15 + 4 * s.triangles.size(); ++k)
                 if (swap_edge(s, pick(s, k), change))
                     break;
             // thingi10k/138207 has no manifold, consistent edge: then nothing changes
             // (an empty change, checked like the others); fandisk always has one.
             if (s.triangles.size() == 12946)
                 REQUIRE(!change.changed_facets.empty());
             return change;
         }},
        {"split edge",
         [](IndexedSoup& s, const Diagnosis& d) {
             const Tri t = s.triangles[pick(s, 16)];
             if (const auto* set = flagged(d, "nonmanifold_edge"))
                 return split_edge(s, set->ids[0], set->ids[1]); // three or more facets split
             return split_edge(s, t[1], t[2]);
         }},
        {"split facet", [](IndexedSoup& s, const Diagnosis&) { return split_facet(s, pick(s, 17)); }},
        {"move vertex",
         [](IndexedSoup& s, const Diagnosis&) {
             const Tri t = s.triangles[pick(s, 18)];
             // onto a neighbour: its facets become degenerate
             return move_vertex(s, t[0], s.positions[t[1]]);
         }},
        {"move vertex off the surface",
         [](IndexedSoup& s, const Diagnosis&) {
             const std::uint32_t v = s.triangles[pick(s, 19)][2];
             return move_vertex(s, v, s.positions[v] * 1.5 + Vec3(0.25, -0.5, 1.0));
         }},
    };
}

void check_model(const std::string& relative)
{
    const IndexedSoup start = load(relative);
    REQUIRE(start.triangles.size() > 20);
    const Diagnosis start_diagnosis = diagnose(start);
    // Each edit alone, from the loaded surface.
    for (const auto& edit : edits()) {
        INFO(relative << ": " << edit.name);
        IndexedSoup after = start;
        const SurfaceChange change = edit.apply(after, start_diagnosis);
        const Diagnosis full = diagnose(after);
        fixtures::require_same_diagnosis(rediagnose(start, start_diagnosis, after, change), full);
    }
    // All of them in a row, each re-diagnosed from the previous incremental diagnosis, and
    // the whole sequence at once through the composed change (a history replay).
    IndexedSoup current = start;
    Diagnosis current_diagnosis = start_diagnosis;
    SurfaceChange composed;
    for (const auto& edit : edits()) {
        INFO(relative << ": in a row, " << edit.name);
        IndexedSoup after = current;
        const SurfaceChange change = edit.apply(after, current_diagnosis);
        const Diagnosis inc = rediagnose(current, current_diagnosis, after, change);
        fixtures::require_same_diagnosis(inc, diagnose(after));
        composed = compose_changes(composed, change, start.triangles.size(), current.triangles.size());
        current = std::move(after);
        current_diagnosis = inc;
    }
    INFO(relative << ": composed");
    fixtures::require_same_diagnosis(rediagnose(start, start_diagnosis, current, composed), current_diagnosis);
}

} // namespace

TEST_CASE("rediagnose: equals diagnose after every kind of edit, clean CAD part (fandisk)",
          "[repair][diagnose][rediagnose]")
{
    check_model("common3d/fandisk.obj");
}

TEST_CASE("rediagnose: equals diagnose after every kind of edit, open and degenerate (conveyor)",
          "[repair][diagnose][rediagnose]")
{
    check_model("admesh/conveyor-fill-holes-bad.stl");
}

TEST_CASE("rediagnose: equals diagnose after every kind of edit, boundary, non-manifold, "
          "inconsistent, duplicate (thingi10k 96727, 138207, 42722)",
          "[repair][diagnose][rediagnose]")
{
    for (const char* model : {"thingi10k/96727.stl", "thingi10k/138207.stl", "thingi10k/42722.stl"})
        check_model(model);
}

TEST_CASE("rediagnose: the edit's effect shows (the incremental result is not the old one)",
          "[repair][diagnose][rediagnose]")
{
    const IndexedSoup start = fixtures::cube_surface();
    const Diagnosis d0 = diagnose(start);
    IndexedSoup open = start;
    const SurfaceChange change = delete_facets(open, {2, 3}); // the top
    const Diagnosis d1 = rediagnose(start, d0, open, change);
    CHECK(d1.boundary_edges == 4);
    CHECK(d1.facets == 10);
    CHECK(d1.edges == 17);
    IndexedSoup flipped = open;
    const Diagnosis d2 = rediagnose(open, d1, flipped, flip(flipped, {5}));
    CHECK(d2.inconsistent_edges > 0);
    CHECK(d2.inconsistent_edges + d2.boundary_edges > d1.boundary_edges);
    fixtures::require_same_diagnosis(d2, diagnose(flipped));
}

TEST_CASE("rediagnose: a change that does not fit is refused", "[repair][diagnose][rediagnose]")
{
    const IndexedSoup start = fixtures::cube_surface();
    const Diagnosis d0 = diagnose(start);
    IndexedSoup after = start;
    SurfaceChange bad_size;
    bad_size.new_facet_id = {0, 1, 2};
    CHECK_THROWS_AS(rediagnose(start, d0, after, bad_size), InvalidInput);
    SurfaceChange reordered;
    reordered.new_facet_id = {1, 0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
    CHECK_THROWS_AS(rediagnose(start, d0, after, reordered), InvalidInput);
    SurfaceChange out_of_range;
    out_of_range.changed_facets = {12};
    CHECK_THROWS_AS(rediagnose(start, d0, after, out_of_range), InvalidInput);
    IndexedSoup bad = start;
    bad.triangles[0][0] = 99;
    SurfaceChange bad_vertex;
    bad_vertex.changed_facets = {0};
    CHECK_THROWS_AS(rediagnose(start, d0, bad, bad_vertex), InvalidInput);
    // the diagnosis of another surface (11 facets) for a 12-facet one
    IndexedSoup fewer = start;
    const Diagnosis d_fewer = diagnose([&] { auto c = start; delete_facets(c, {0}); return c; }());
    CHECK_THROWS_AS(rediagnose(start, d_fewer, fewer, SurfaceChange{}), InvalidInput);
}
