#include "viewer/edits.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/geometric.hpp>

#include "engine/core/edges.h"
#include "engine/core/error.h"
#include "engine/repair/fill_loop.h"

namespace app {

namespace {

using engine::Tri;
using engine::Vec3;

std::string join(const std::vector<std::uint32_t>& ids, std::size_t max_shown = 6)
{
    std::string text;
    for (std::size_t i = 0; i < ids.size() && i < max_shown; ++i)
    {
        if (i > 0)
            text += ' ';
        text += std::to_string(ids[i]);
    }
    if (ids.size() > max_shown)
        text += " ...";
    return text;
}

void check_vertex(const engine::IndexedSoup& s, std::uint32_t v, const std::string& what)
{
    if (v >= s.vertex_count())
        throw EditError(what + ": vertex " + std::to_string(v) + " does not exist (" +
                        std::to_string(s.vertex_count()) + " vertices)");
}

std::vector<std::uint32_t> checked_facets(const engine::IndexedSoup& s, std::vector<std::uint32_t> ids,
                                          const std::string& what)
{
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    if (ids.empty())
        throw EditError(what + ": no facet selected");
    if (ids.back() >= s.facet_count())
        throw EditError(what + ": facet " + std::to_string(ids.back()) + " does not exist (" +
                        std::to_string(s.facet_count()) + " facets)");
    return ids;
}

bool has(const Tri& t, std::uint32_t v)
{
    return t[0] == v || t[1] == v || t[2] == v;
}

//! Facets using both v0 and v1 (the edge's facets), in id order.
std::vector<std::uint32_t> edge_facets(const engine::IndexedSoup& s, std::uint32_t v0, std::uint32_t v1)
{
    std::vector<std::uint32_t> out;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        if (has(s.triangles[f], v0) && has(s.triangles[f], v1))
            out.push_back(static_cast<std::uint32_t>(f));
    return out;
}

//! Removes the facets whose flag is set, keeping the others (and part/source) in order.
//! Returns old id -> new id (invalid_id = removed), or an empty map when none was removed.
std::vector<std::uint32_t> remove_facets(engine::IndexedSoup& s, const std::vector<char>& removed)
{
    if (std::find(removed.begin(), removed.end(), char{1}) == removed.end())
        return {};
    std::vector<std::uint32_t> new_id(s.triangles.size(), engine::invalid_id);
    std::size_t kept = 0;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
    {
        if (removed[f])
            continue;
        s.triangles[kept] = s.triangles[f];
        s.part[kept] = s.part[f];
        s.source_facet[kept] = s.source_facet[f];
        new_id[f] = static_cast<std::uint32_t>(kept);
        ++kept;
    }
    s.triangles.resize(kept);
    s.part.resize(kept);
    s.source_facet.resize(kept);
    return new_id;
}

void append_facet(engine::IndexedSoup& s, const Tri& t, std::size_t like)
{
    s.triangles.push_back(t);
    s.part.push_back(s.part[like]);
    s.source_facet.push_back(s.source_facet[like]);
}

std::uint32_t append_vertex(engine::IndexedSoup& s, const Vec3& p)
{
    s.positions.push_back(p);
    return static_cast<std::uint32_t>(s.positions.size() - 1);
}

//! Replaces \p from by \p to in every facet; removes the facets left with a repeated vertex.
//! Returns the change (the facets that had \p from and stay are changed).
engine::SurfaceChange merge_into(engine::IndexedSoup& s, std::uint32_t to, std::uint32_t from)
{
    std::vector<char> removed(s.triangles.size(), 0);
    std::vector<std::uint32_t> touched;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
    {
        Tri& t = s.triangles[f];
        const bool had = has(t, from);
        for (auto& v : t)
            if (v == from)
                v = to;
        // Any facet with a repeated vertex goes, also one that had it before the merge.
        removed[f] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
        if (had && !removed[f])
            touched.push_back(static_cast<std::uint32_t>(f));
    }
    engine::SurfaceChange change;
    change.new_facet_id = remove_facets(s, removed);
    for (const auto f : touched)
        change.changed_facets.push_back(change.new_facet_id.empty() ? f : change.new_facet_id[f]);
    return change;
}


//! Ear clipping of a planar-ish polygon (vertex ids in order) projected on its Newell plane.
std::vector<Tri> ear_clip(const engine::IndexedSoup& s, const std::vector<std::uint32_t>& loop)
{
    const std::size_t n = loop.size();
    Vec3 normal(0.0);
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec3& a = s.positions[loop[i]];
        const Vec3& b = s.positions[loop[(i + 1) % n]];
        normal += glm::cross(a, b);
    }
    const double length = glm::length(normal);
    std::vector<Tri> out;
    if (!(length > 0.0) || !std::isfinite(length))
    {
        // No plane (a degenerate loop): a fan is as good as anything.
        for (std::size_t i = 1; i + 1 < n; ++i)
            out.push_back({loop[0], loop[i], loop[i + 1]});
        return out;
    }
    normal /= length;
    const Vec3 helper = std::abs(normal.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = glm::normalize(glm::cross(helper, normal));
    const Vec3 w = glm::cross(normal, u);
    struct P
    {
        double x, y;
    };
    std::vector<P> p(n);
    for (std::size_t i = 0; i < n; ++i)
        p[i] = {glm::dot(s.positions[loop[i]], u), glm::dot(s.positions[loop[i]], w)};
    auto cross = [&](std::size_t a, std::size_t b, std::size_t c) {
        return (p[b].x - p[a].x) * (p[c].y - p[a].y) - (p[b].y - p[a].y) * (p[c].x - p[a].x);
    };
    std::vector<std::size_t> ring(n);
    for (std::size_t i = 0; i < n; ++i)
        ring[i] = i;
    while (ring.size() > 3)
    {
        const std::size_t m = ring.size();
        std::size_t best = m; // the first ear, or the most convex corner when there is none
        double best_cross = -1e300;
        for (std::size_t i = 0; i < m; ++i)
        {
            const std::size_t a = ring[(i + m - 1) % m], b = ring[i], c = ring[(i + 1) % m];
            const double cr = cross(a, b, c);
            if (cr > best_cross)
            {
                best_cross = cr;
                best = i;
            }
            if (cr <= 0.0)
                continue;
            bool empty = true;
            for (std::size_t j = 0; j < m && empty; ++j)
            {
                const std::size_t q = ring[j];
                if (q == a || q == b || q == c)
                    continue;
                empty = !(cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0);
            }
            if (empty)
            {
                best = i;
                break;
            }
        }
        const std::size_t a = ring[(best + m - 1) % m], b = ring[best], c = ring[(best + 1) % m];
        out.push_back({loop[a], loop[b], loop[c]});
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(best));
    }
    out.push_back({loop[ring[0]], loop[ring[1]], loop[ring[2]]});
    return out;
}

} // namespace

std::string Edit::label() const
{
    switch (kind)
    {
    case Kind::DeleteFacets:
        return "delete facets " + join(facets);
    case Kind::FlipFacets:
        return "flip facets " + join(facets);
    case Kind::MergeVertices:
        return "merge vertices " + std::to_string(v0) + " " + std::to_string(v1);
    case Kind::CollapseEdge:
        return "collapse edge " + std::to_string(v0) + " " + std::to_string(v1);
    case Kind::SwapEdge:
        return "swap edge " + std::to_string(v0) + " " + std::to_string(v1);
    case Kind::SplitEdge:
        return "split edge " + std::to_string(v0) + " " + std::to_string(v1);
    case Kind::SplitFacet:
        return "split facet " + join(facets);
    case Kind::MoveVertex:
        return "move vertex " + std::to_string(v0);
    case Kind::FillHole:
        return "fill hole (" + std::to_string(loop.size()) + " edges)";
    }
    return "edit";
}

Edit delete_facets(std::vector<std::uint32_t> facets)
{
    Edit e;
    e.kind = Edit::Kind::DeleteFacets;
    e.facets = std::move(facets);
    return e;
}

Edit flip_facets(std::vector<std::uint32_t> facets)
{
    Edit e;
    e.kind = Edit::Kind::FlipFacets;
    e.facets = std::move(facets);
    return e;
}

namespace {
Edit vertex_pair(Edit::Kind kind, std::uint32_t v0, std::uint32_t v1)
{
    Edit e;
    e.kind = kind;
    e.v0 = v0;
    e.v1 = v1;
    return e;
}
} // namespace

Edit merge_vertices(std::uint32_t keep, std::uint32_t merged)
{
    return vertex_pair(Edit::Kind::MergeVertices, keep, merged);
}
Edit collapse_edge(std::uint32_t v0, std::uint32_t v1)
{
    return vertex_pair(Edit::Kind::CollapseEdge, v0, v1);
}
Edit swap_edge(std::uint32_t v0, std::uint32_t v1)
{
    return vertex_pair(Edit::Kind::SwapEdge, v0, v1);
}
Edit split_edge(std::uint32_t v0, std::uint32_t v1)
{
    return vertex_pair(Edit::Kind::SplitEdge, v0, v1);
}

Edit split_facet(std::uint32_t facet)
{
    Edit e;
    e.kind = Edit::Kind::SplitFacet;
    e.facets = {facet};
    return e;
}

Edit move_vertex(std::uint32_t vertex, const engine::Vec3& position)
{
    Edit e;
    e.kind = Edit::Kind::MoveVertex;
    e.v0 = vertex;
    e.position = position;
    return e;
}

Edit fill_hole(std::vector<std::uint32_t> loop)
{
    Edit e;
    e.kind = Edit::Kind::FillHole;
    e.loop = std::move(loop);
    return e;
}

engine::SurfaceChange apply_edit(engine::IndexedSoup& s, Edit& edit)
{
    const std::string what = edit.label();
    s.materialize();
    engine::SurfaceChange change;
    switch (edit.kind)
    {
    case Edit::Kind::DeleteFacets:
    {
        const auto ids = checked_facets(s, edit.facets, what);
        std::vector<char> removed(s.triangles.size(), 0);
        for (const auto f : ids)
            removed[f] = 1;
        change.new_facet_id = remove_facets(s, removed);
        break;
    }
    case Edit::Kind::FlipFacets:
    {
        const auto ids = checked_facets(s, edit.facets, what);
        for (const auto f : ids)
            std::swap(s.triangles[f][1], s.triangles[f][2]);
        change.changed_facets = ids;
        break;
    }
    case Edit::Kind::MergeVertices:
    {
        check_vertex(s, edit.v0, what);
        check_vertex(s, edit.v1, what);
        if (edit.v0 == edit.v1)
            throw EditError(what + ": the two vertices are the same");
        change = merge_into(s, edit.v0, edit.v1);
        break;
    }
    case Edit::Kind::CollapseEdge:
    {
        check_vertex(s, edit.v0, what);
        check_vertex(s, edit.v1, what);
        if (edit.v0 == edit.v1 || edge_facets(s, edit.v0, edit.v1).empty())
            throw EditError(what + ": no such edge");
        s.positions[edit.v0] = 0.5 * (s.positions[edit.v0] + s.positions[edit.v1]);
        change = merge_into(s, edit.v0, edit.v1);
        change.moved_vertices = {edit.v0};
        break;
    }
    case Edit::Kind::SwapEdge:
    {
        check_vertex(s, edit.v0, what);
        check_vertex(s, edit.v1, what);
        const auto faces = edge_facets(s, edit.v0, edit.v1);
        if (faces.size() != 2)
            throw EditError(what + ": the edge has " + std::to_string(faces.size()) +
                            " facets, a swap needs exactly two");
        // Rotate each facet so that it starts with the edge: (a, b, opposite).
        auto rotated = [&](std::uint32_t f) {
            Tri t = s.triangles[f];
            while (!((t[0] == edit.v0 || t[0] == edit.v1) && (t[1] == edit.v0 || t[1] == edit.v1)))
                std::rotate(t.begin(), t.begin() + 1, t.end());
            return t;
        };
        const Tri t1 = rotated(faces[0]);
        const Tri t2 = rotated(faces[1]);
        if (t1[0] != t2[1] || t1[1] != t2[0])
            throw EditError(what + ": the two facets are not consistently oriented");
        const std::uint32_t p = t1[2], q = t2[2];
        if (p == q || !edge_facets(s, p, q).empty())
            throw EditError(what + ": the swapped edge " + std::to_string(p) + "-" + std::to_string(q) +
                            " already exists");
        // t1 = (a, b, p), t2 = (b, a, q): the quad is a, q, b, p; cut it along p-q.
        const std::uint32_t a = t1[0], b = t1[1];
        s.triangles[faces[0]] = {a, q, p};
        s.triangles[faces[1]] = {q, b, p};
        change.changed_facets = faces;
        break;
    }
    case Edit::Kind::SplitEdge:
    {
        check_vertex(s, edit.v0, what);
        check_vertex(s, edit.v1, what);
        const auto faces = edge_facets(s, edit.v0, edit.v1);
        if (edit.v0 == edit.v1 || faces.empty())
            throw EditError(what + ": no such edge");
        const std::uint32_t m = append_vertex(s, 0.5 * (s.positions[edit.v0] + s.positions[edit.v1]));
        for (const auto f : faces)
        {
            Tri t = s.triangles[f];
            while (!((t[0] == edit.v0 || t[0] == edit.v1) && (t[1] == edit.v0 || t[1] == edit.v1)))
                std::rotate(t.begin(), t.begin() + 1, t.end());
            s.triangles[f] = {t[0], m, t[2]};
            append_facet(s, {m, t[1], t[2]}, f);
        }
        change.changed_facets = faces; // the halves appended after them are changed anyway
        break;
    }
    case Edit::Kind::SplitFacet:
    {
        const auto ids = checked_facets(s, edit.facets, what);
        const std::uint32_t f = ids.front();
        const Tri t = s.triangles[f];
        const std::uint32_t m = append_vertex(
            s, (s.positions[t[0]] + s.positions[t[1]] + s.positions[t[2]]) / 3.0);
        s.triangles[f] = {t[0], t[1], m};
        append_facet(s, {t[1], t[2], m}, f);
        append_facet(s, {t[2], t[0], m}, f);
        change.changed_facets = {f};
        break;
    }
    case Edit::Kind::MoveVertex:
    {
        check_vertex(s, edit.v0, what);
        if (!std::isfinite(edit.position.x) || !std::isfinite(edit.position.y) ||
            !std::isfinite(edit.position.z))
            throw EditError(what + ": the position is not finite");
        edit.before = s.positions[edit.v0];
        s.positions[edit.v0] = edit.position;
        change.moved_vertices = {edit.v0};
        break;
    }
    case Edit::Kind::FillHole:
    {
        if (edit.loop.size() < 3)
            throw EditError(what + ": a hole needs at least three vertices");
        for (const auto v : edit.loop)
            check_vertex(s, v, what);
        // The new facets take part and provenance from a facet on the loop.
        std::size_t like = 0;
        const auto neighbours = edge_facets(s, edit.loop[0], edit.loop[1]);
        if (!neighbours.empty())
            like = neighbours.front();
        else if (s.triangles.empty())
            throw EditError(what + ": the surface has no facet");
        // The engine's per-loop filler (the gaps stage's, on the facets around the loop; not
        // refined: n - 2 facets, as a hand fill is expected). A loop that is not a boundary loop
        // of the surface (a hand-typed one) is not its input: ear clipping below.
        engine::FillLoopResult fill;
        engine::FillLoopOptions options;
        options.refine = false;
        try
        {
            fill = engine::fill_loop(s, edit.loop, options);
        }
        catch (const engine::InvalidInput& e)
        {
            fill.why_not = e.what();
        }
        if (!fill.filled())
        {
            // The fallback: ear clipping on the loop's plane (fine for flat loops only).
            edit.note = "filled by ear clipping on the loop's plane: " + fill.why_not;
            for (const Tri& t : ear_clip(s, edit.loop))
                append_facet(s, t, like);
            break;
        }
        edit.note = "filled by the gap filler (" + std::to_string(fill.facets.size()) + " facets, " +
                    std::to_string(fill.new_positions.size()) + " new vertices)";
        if (!fill.fold_check_passed)
            edit.note += "; " + std::to_string(fill.report.find_flagged("fill_folded")->ids.size()) +
                         " fold back onto the surface";
        if (!fill.crossing_check_passed)
            edit.note += "; " + std::to_string(fill.report.find_flagged("fill_crossing")->ids.size()) +
                         " cross the surface";
        for (const Vec3& p : fill.new_positions)
            append_vertex(s, p);
        for (std::size_t k = 0; k < fill.facets.size(); ++k)
            append_facet(s, fill.facets[k], fill.like_facet[k]);
        break;
    }
    }
    return change;
}

void revert_edit(engine::IndexedSoup& s, const Edit& edit)
{
    if (edit.kind == Edit::Kind::MoveVertex)
        s.positions[edit.v0] = edit.before;
    else if (edit.kind == Edit::Kind::FlipFacets)
        for (const auto f : edit.facets)
            std::swap(s.triangles[f][1], s.triangles[f][2]);
}

namespace {

//! Fill-order half-edges of the boundary: the facet goes a -> b, the hole's facets go b -> a.
struct Half
{
    std::uint32_t from, to;
};

//! Chains the halves (in edge-table order) into closed loops.
std::vector<std::vector<std::uint32_t>> chain_loops(const std::vector<Half>& halves)
{
    std::multimap<std::uint32_t, std::size_t> outgoing;
    for (std::size_t i = 0; i < halves.size(); ++i)
        outgoing.emplace(halves[i].from, i);
    std::vector<char> used(halves.size(), 0);
    std::vector<std::vector<std::uint32_t>> loops;
    for (std::size_t start = 0; start < halves.size(); ++start)
    {
        if (used[start])
            continue;
        std::vector<std::uint32_t> loop;
        std::vector<std::size_t> taken;
        std::size_t h = start;
        bool closed = false;
        while (true)
        {
            used[h] = 1;
            taken.push_back(h);
            loop.push_back(halves[h].from);
            if (halves[h].to == halves[start].from)
            {
                closed = true;
                break;
            }
            std::size_t next = halves.size();
            const auto range = outgoing.equal_range(halves[h].to);
            for (auto it = range.first; it != range.second; ++it)
                if (!used[it->second])
                {
                    next = it->second;
                    break;
                }
            if (next == halves.size())
                break;
            h = next;
        }
        if (closed && loop.size() >= 3)
            loops.push_back(std::move(loop));
    }
    return loops;
}

} // namespace

std::vector<std::vector<std::uint32_t>> boundary_loops(const engine::IndexedSoup& s)
{
    const engine::EdgeTable table = engine::build_edge_table(s.triangles, s.vertex_count());
    std::vector<Half> halves;
    for (std::size_t e = 0; e < table.size(); ++e)
    {
        if (table.use_count(e) != 1)
            continue;
        const std::uint32_t use = table.uses[table.offsets[e]];
        const Tri& t = s.triangles[engine::EdgeTable::facet(use)];
        const int c = engine::EdgeTable::corner(use);
        halves.push_back({t[static_cast<std::size_t>((c + 1) % 3)], t[static_cast<std::size_t>(c)]});
    }
    return chain_loops(halves);
}

std::vector<std::vector<std::uint32_t>> boundary_loops(const engine::IndexedSoup& s, const engine::Diagnosis& d)
{
    const engine::ElementSet* boundary = d.report.find_flagged("boundary_edge");
    if (!boundary || boundary->ids.empty())
        return {};
    // The boundary edges in edge-table order (v0 < v1, sorted); find each one's only use by
    // one pass over the facets, looking up only corners whose both ends are on the boundary.
    std::vector<std::uint64_t> keys;
    std::vector<char> on_boundary(s.vertex_count(), 0);
    for (std::size_t i = 0; i + 1 < boundary->ids.size(); i += 2)
    {
        keys.push_back((std::uint64_t{boundary->ids[i]} << 32) | boundary->ids[i + 1]);
        on_boundary[boundary->ids[i]] = on_boundary[boundary->ids[i + 1]] = 1;
    }
    std::vector<Half> halves(keys.size(), Half{engine::invalid_id, engine::invalid_id});
    for (const Tri& t : s.triangles)
        for (std::size_t c = 0; c < 3; ++c)
        {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (a == b || !on_boundary[a] || !on_boundary[b])
                continue;
            const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
            const auto it = std::lower_bound(keys.begin(), keys.end(), key);
            if (it != keys.end() && *it == key)
                halves[static_cast<std::size_t>(it - keys.begin())] = {b, a};
        }
    return chain_loops(halves);
}

} // namespace app
