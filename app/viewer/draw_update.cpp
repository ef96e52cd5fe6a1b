#include "viewer/draw_update.h"

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/memory.h"
#include "engine/core/soup.h"
#include "viewer/mesher.h"

namespace app {

namespace {

using Pair = std::pair<std::uint32_t, std::uint32_t>; // undirected edge, smaller id first

Pair key_of(std::uint32_t a, std::uint32_t b)
{
    return a < b ? Pair{a, b} : Pair{b, a};
}

//! Appends the non-degenerate edges of \p t.
void add_edges(const engine::Tri& t, std::vector<Pair>& out)
{
    for (std::size_t c = 0; c < 3; ++c)
        if (t[c] != t[(c + 1) % 3])
            out.push_back(key_of(t[c], t[(c + 1) % 3]));
}

//! The buffers of dropped arrays, kept for the next update (make_recycled_draw_data()).
struct SpareBuffers
{
    std::mutex mutex;
    std::vector<glm::vec3> positions, normals, vertices;
    std::vector<std::uint32_t> flags, lines, wire;

    std::size_t bytes() const
    {
        return (positions.capacity() + normals.capacity() + vertices.capacity()) * sizeof(glm::vec3) +
               (flags.capacity() + lines.capacity() + wire.capacity()) * sizeof(std::uint32_t);
    }
};

SpareBuffers& spare()
{
    static SpareBuffers buffers;
    return buffers;
}

//! Buffers below this stay with malloc (small ones are cheap to get again).
constexpr std::size_t spare_min_bytes = std::size_t{8} << 20;

template <class T>
void donate(std::vector<T>& from, std::vector<T>& slot)
{
    if (from.capacity() * sizeof(T) >= spare_min_bytes && from.capacity() > slot.capacity())
    {
        from.clear();
        slot.swap(from); // the slot's smaller one is freed with `from`
    }
}

//! \p v (empty) gets the spare buffer of its kind when that holds at least \p n elements.
template <class T>
void take_spare(std::vector<T>& v, std::vector<T>& slot, std::size_t n)
{
    if (v.capacity() < n && slot.capacity() >= n)
    {
        v.swap(slot);
        v.clear();
    }
}

struct RecyclingDelete
{
    void operator()(DrawData* d) const
    {
        {
            SpareBuffers& s = spare();
            const std::lock_guard<std::mutex> lock(s.mutex);
            donate(d->corner_positions, s.positions);
            donate(d->corner_normals, s.normals);
            donate(d->vertex_positions, s.vertices);
            donate(d->corner_flags, s.flags);
            donate(d->line_indices, s.lines);
            donate(d->wire_facet_offsets, s.wire);
        }
        delete d;
    }
};

} // namespace

std::shared_ptr<DrawData> make_recycled_draw_data()
{
    return std::shared_ptr<DrawData>(new DrawData, RecyclingDelete{});
}

void release_spare_draw_buffers()
{
    SpareBuffers& s = spare();
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.positions = {};
    s.normals = {};
    s.vertices = {};
    s.flags = {};
    s.lines = {};
    s.wire = {};
}

std::size_t spare_draw_buffer_bytes()
{
    SpareBuffers& s = spare();
    const std::lock_guard<std::mutex> lock(s.mutex);
    return s.bytes();
}

FacetMatch match_of_change(const engine::SurfaceChange& change, std::size_t facets_before, std::size_t facets_after,
                           std::size_t vertices_before, std::size_t vertices_after)
{
    FacetMatch m;
    m.facets_before = facets_before;
    m.facets_after = facets_after;
    m.vertices_before = vertices_before;
    m.vertices_after = vertices_after;
    m.old_of_new.assign(facets_after, engine::invalid_id);
    const bool identity = change.new_facet_id.empty();
    if (!identity && change.new_facet_id.size() != facets_before)
        throw engine::InvalidInput("draw update: the facet map has " + std::to_string(change.new_facet_id.size()) +
                                   " entries for " + std::to_string(facets_before) + " facets");
    std::size_t kept = 0;
    for (std::size_t g = 0; g < facets_before; ++g)
    {
        const std::uint32_t n = identity ? static_cast<std::uint32_t>(g) : change.new_facet_id[g];
        if (n == engine::invalid_id)
            continue;
        if (n != kept)
            throw engine::InvalidInput("draw update: the facet map does not keep the facets' order");
        if (n >= facets_after)
            throw engine::InvalidInput("draw update: more facets kept than the new surface has");
        m.old_of_new[n] = static_cast<std::uint32_t>(g);
        ++kept;
    }
    for (const auto f : change.changed_facets)
    {
        if (f >= facets_after)
            throw engine::InvalidInput("draw update: changed facet " + std::to_string(f) + " out of range");
        if (m.old_of_new[f] != engine::invalid_id)
            m.changed.push_back(f);
    }
    std::sort(m.changed.begin(), m.changed.end());
    m.changed.erase(std::unique(m.changed.begin(), m.changed.end()), m.changed.end());
    for (const auto v : change.moved_vertices)
    {
        if (v >= vertices_after)
            throw engine::InvalidInput("draw update: moved vertex " + std::to_string(v) + " out of range");
        if (v < vertices_before)
            m.moved_vertices.push_back(v);
    }
    std::sort(m.moved_vertices.begin(), m.moved_vertices.end());
    m.moved_vertices.erase(std::unique(m.moved_vertices.begin(), m.moved_vertices.end()), m.moved_vertices.end());
    return m;
}

FacetMatch compose_matches(const FacetMatch& first, const FacetMatch& second)
{
    if (first.facets_after != second.facets_before || first.vertices_after != second.vertices_before)
        throw engine::InvalidInput("draw update: the two matches do not meet");
    FacetMatch m;
    m.facets_before = first.facets_before;
    m.facets_after = second.facets_after;
    m.vertices_before = first.vertices_before;
    m.vertices_after = second.vertices_after;
    std::vector<char> changed_middle(first.facets_after, 0);
    for (const auto f : first.changed)
        changed_middle[f] = 1;
    std::vector<char> changed_last(second.facets_after, 0);
    for (const auto f : second.changed)
        changed_last[f] = 1;
    m.old_of_new.assign(second.facets_after, engine::invalid_id);
    for (std::size_t c = 0; c < second.facets_after; ++c)
    {
        const std::uint32_t b = second.old_of_new[c];
        if (b == engine::invalid_id)
            continue;
        m.old_of_new[c] = first.old_of_new[b];
        if (m.old_of_new[c] != engine::invalid_id && (changed_last[c] || changed_middle[b]))
            m.changed.push_back(static_cast<std::uint32_t>(c));
    }
    // Vertices that exist at both ends but not in the middle were made again: count them moved.
    const std::size_t both = std::min(m.vertices_before, m.vertices_after);
    for (const auto* list : {&first.moved_vertices, &second.moved_vertices})
        for (const auto v : *list)
            if (v < both)
                m.moved_vertices.push_back(v);
    for (std::size_t v = first.vertices_after; v < both; ++v)
        m.moved_vertices.push_back(static_cast<std::uint32_t>(v));
    std::sort(m.moved_vertices.begin(), m.moved_vertices.end());
    m.moved_vertices.erase(std::unique(m.moved_vertices.begin(), m.moved_vertices.end()), m.moved_vertices.end());
    return m;
}

FacetMatch invert_match(const FacetMatch& match)
{
    FacetMatch m;
    m.facets_before = match.facets_after;
    m.facets_after = match.facets_before;
    m.vertices_before = match.vertices_after;
    m.vertices_after = match.vertices_before;
    m.old_of_new.assign(match.facets_before, engine::invalid_id);
    for (std::size_t n = 0; n < match.old_of_new.size(); ++n)
        if (const std::uint32_t g = match.old_of_new[n]; g != engine::invalid_id)
        {
            if (g >= match.facets_before || m.old_of_new[g] != engine::invalid_id)
                throw engine::InvalidInput("draw update: the facet match is not one to one");
            m.old_of_new[g] = static_cast<std::uint32_t>(n);
        }
    for (const auto f : match.changed)
        m.changed.push_back(match.old_of_new[f]);
    std::sort(m.changed.begin(), m.changed.end());
    m.moved_vertices = match.moved_vertices;
    return m;
}

std::shared_ptr<DrawData> update_draw_data(const std::shared_ptr<const DrawData>& base_ptr, const Model& before,
                                           const Model& after, const engine::SurfaceChange& change)
{
    if (!base_ptr)
        return nullptr;
    return update_draw_data(base_ptr, before, after,
                            match_of_change(change, before.surface.facet_count(), after.surface.facet_count(),
                                            before.surface.vertex_count(), after.surface.vertex_count()));
}

std::shared_ptr<DrawData> update_draw_data(const std::shared_ptr<const DrawData>& base_ptr, const Model& before,
                                           const Model& after, const FacetMatch& match)
{
    if (!base_ptr)
        return nullptr;
    const DrawData& base = *base_ptr;
    const auto& t0 = before.surface.triangles;
    const auto& t1 = after.surface.triangles;
    const auto& p1 = after.surface.positions;
    const std::size_t f0 = t0.size(), f1 = t1.size();
    const std::size_t v0 = before.surface.vertex_count(), v1 = after.surface.vertex_count();
    if (base.facet_count() != f0 || base.vertex_positions.size() != v0 || base.wire_facet_offsets.size() != f0 + 1 ||
        base.corner_flags.size() != 3 * f0 || !base.corner_deviation.empty() ||
        base.line_offsets[1] > base.line_indices.size() || base.wire_facet_offsets.back() != base.line_offsets[1])
        return nullptr;
    if (match.facets_before != f0 || match.facets_after != f1 || match.old_of_new.size() != f1 ||
        match.vertices_before != v0 || match.vertices_after != v1)
        throw engine::InvalidInput("draw update: the facet match does not fit the two surfaces");

    // Old id of each facet of after (invalid: made anew); new id of each old facet (invalid: removed).
    const std::vector<std::uint32_t>& old_of_new = match.old_of_new;
    std::vector<std::uint32_t> new_of_old(f0, engine::invalid_id);
    std::size_t matched = 0;
    for (std::size_t n = 0; n < f1; ++n)
        if (const std::uint32_t g = old_of_new[n]; g != engine::invalid_id)
        {
            if (g >= f0 || new_of_old[g] != engine::invalid_id)
                throw engine::InvalidInput("draw update: the facet match is not one to one");
            new_of_old[g] = static_cast<std::uint32_t>(n);
            ++matched;
        }
    auto has_old = [&](std::size_t n) { return old_of_new[n] != engine::invalid_id; };
    auto old_id = [&](std::size_t n) { return std::size_t{old_of_new[n]}; };

    // Facets whose corners are made again: changed, new, and (below) those of moved vertices.
    std::vector<char> rebuilt(f1, 0);
    std::size_t changed = 0;
    for (const auto f : match.changed)
    {
        if (f >= f1)
            throw engine::InvalidInput("draw update: changed facet " + std::to_string(f) + " out of range");
        if (has_old(f) && !rebuilt[f])
            ++changed;
        rebuilt[f] = 1;
    }
    for (std::size_t n = 0; n < f1; ++n)
        if (!has_old(n))
            rebuilt[n] = 1;
    const std::size_t touched = (f0 - matched) + changed + (f1 - matched);
    if (static_cast<double>(touched) > draw_update_max_fraction * static_cast<double>(std::max(f0, f1)))
        return nullptr;

    // Vertices whose position may differ: the moved ones and the new ones (past v0).
    std::vector<char> moved(v1, 0);
    std::vector<std::uint32_t> moved_list;
    for (const auto v : match.moved_vertices)
    {
        if (v >= std::min(v0, v1))
            throw engine::InvalidInput("draw update: moved vertex " + std::to_string(v) + " out of range");
        if (!moved[v])
            moved_list.push_back(v);
        moved[v] = 1;
    }
    std::sort(moved_list.begin(), moved_list.end());
    for (std::size_t v = v0; v < v1; ++v)
        moved[v] = 1; // only facets made anew use them, unless vertex ids were reused

    // Edges whose uses change: those of changed and appended facets (new corners) and of changed
    // and removed facets (old corners). Every other edge keeps its uses, under the new ids.
    std::vector<Pair> edges;
    for (std::size_t f = 0; f < f1; ++f)
        if (rebuilt[f])
        {
            add_edges(t1[f], edges);
            if (has_old(f))
                add_edges(t0[old_id(f)], edges);
        }
    for (std::size_t g = 0; g < f0; ++g)
        if (new_of_old[g] == engine::invalid_id)
            add_edges(t0[g], edges);
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    std::vector<char> end_vertex(std::max(v0, v1), 0); // removed facets may use vertices past v1 (an undone split)
    for (const auto& [a, b] : edges)
        end_vertex[a] = end_vertex[b] = 1;

    // One pass over the new facets: the box of the used vertices, the facets of moved vertices,
    // and the uses (vertex, facet) of the vertices of those edges.
    engine::Box3 box;
    std::vector<Pair> incidence;
    for (std::size_t f = 0; f < f1; ++f)
    {
        const engine::Tri& t = t1[f];
        bool uses_moved = false, uses_end = false;
        for (const auto v : t)
        {
            if (v >= v1)
                throw engine::InvalidInput("draw update: facet " + std::to_string(f) + " uses a missing vertex");
            box.add(p1[v]);
            uses_moved = uses_moved || moved[v];
            uses_end = uses_end || end_vertex[v];
        }
        if (uses_moved)
            rebuilt[f] = 1;
        if (uses_end)
            for (const auto v : t)
                if (end_vertex[v])
                    incidence.emplace_back(v, static_cast<std::uint32_t>(f));
    }
    std::sort(incidence.begin(), incidence.end());
    incidence.erase(std::unique(incidence.begin(), incidence.end()), incidence.end());

    // The owner (highest use = facet * 4 + corner) of each such edge in the new surface, and the
    // facets using one: their owned edges are found again, all others copy theirs.
    constexpr std::uint32_t none = ~std::uint32_t{0};
    std::vector<std::uint32_t> owner(edges.size(), none);
    std::vector<char> rewire(f1, 0);
    for (std::size_t f = 0; f < f1; ++f)
        if (!has_old(f))
            rewire[f] = 1;
    for (const auto f : match.changed)
        rewire[f] = 1;
    for (std::size_t e = 0; e < edges.size(); ++e)
    {
        const auto [a, b] = edges[e];
        const auto lo = std::lower_bound(incidence.begin(), incidence.end(), Pair{a, 0u});
        for (auto it = lo; it != incidence.end() && it->first == a; ++it)
        {
            const engine::Tri& t = t1[it->second];
            for (std::uint32_t c = 0; c < 3; ++c)
                if (key_of(t[c], t[(c + 1) % 3]) == edges[e] && t[c] != t[(c + 1) % 3])
                {
                    owner[e] = owner[e] == none ? it->second * 4 + c : std::max(owner[e], it->second * 4 + c);
                    rewire[it->second] = 1;
                }
        }
    }
    auto affected = [&](const Pair& key) -> std::size_t {
        const auto it = std::lower_bound(edges.begin(), edges.end(), key);
        return it != edges.end() && *it == key ? static_cast<std::size_t>(it - edges.begin()) : edges.size();
    };

    auto out = make_recycled_draw_data();
    DrawData& d = *out;
    d.origin = base.origin;
    {
        // The buffers of arrays dropped since (the previous edit's): no fresh pages to fault in.
        SpareBuffers& s = spare();
        const std::lock_guard<std::mutex> lock(s.mutex);
        take_spare(d.corner_positions, s.positions, 3 * f1);
        take_spare(d.corner_normals, s.normals, 3 * f1);
        take_spare(d.corner_flags, s.flags, 3 * f1);
        take_spare(d.vertex_positions, s.vertices, v1);
        take_spare(d.line_indices, s.lines, base.line_indices.size() + 6 * (f1 - matched) + 64);
        take_spare(d.wire_facet_offsets, s.wire, f1 + 1);
    }

    // Corner arrays: copied from base in runs of consecutive old ids, then the rebuilt facets.
    // Fresh memory faults in 4 KB pages on these VMs (architecture.md): ask for huge pages.
    engine::resize_huge(d.corner_positions, 3 * f1);
    engine::resize_huge(d.corner_normals, 3 * f1);
    engine::resize_huge(d.corner_flags, 3 * f1);
    for (std::size_t n = 0; n < f1;)
    {
        if (!has_old(n))
        {
            ++n;
            continue;
        }
        std::size_t end = n + 1;
        while (end < f1 && has_old(end) && old_id(end) == old_id(end - 1) + 1)
            ++end;
        const auto from = static_cast<std::ptrdiff_t>(3 * old_id(n)), count = static_cast<std::ptrdiff_t>(3 * (end - n));
        const auto to = static_cast<std::ptrdiff_t>(3 * n);
        std::copy(base.corner_positions.begin() + from, base.corner_positions.begin() + from + count,
                  d.corner_positions.begin() + to);
        std::copy(base.corner_normals.begin() + from, base.corner_normals.begin() + from + count,
                  d.corner_normals.begin() + to);
        std::copy(base.corner_flags.begin() + from, base.corner_flags.begin() + from + count,
                  d.corner_flags.begin() + to);
        n = end;
    }
    std::vector<std::uint32_t> dirty; // facets whose corner arrays differ from base at their index
    for (std::size_t f = 0; f < f1; ++f)
        if (rebuilt[f])
        {
            facet_corners(p1, t1[f], d.origin, &d.corner_positions[3 * f], &d.corner_normals[3 * f]);
            d.corner_flags[3 * f] = d.corner_flags[3 * f + 1] = d.corner_flags[3 * f + 2] = 0u;
            dirty.push_back(static_cast<std::uint32_t>(f));
        }
    // The old diagnosis's facet flags go; the new one's are set by add_diagnosis_draw_data().
    for (const char* kind : {"degenerate_facet", "duplicate_facet"})
        if (const engine::ElementSet* set = before.diagnosis.report.find_flagged(kind);
            set && set->type == engine::ElementType::Facet)
            for (const auto g : set->ids)
            {
                if (g >= f0)
                    continue;
                const std::uint32_t n = new_of_old[g];
                if (n == engine::invalid_id)
                    continue;
                for (std::size_t c = 0; c < 3; ++c)
                    d.corner_flags[3 * std::size_t{n} + c] &= ~std::uint32_t{facet_degenerate | facet_duplicate};
                dirty.push_back(n);
            }
    for (const char* kind : {"degenerate_facet", "duplicate_facet"})
        if (const engine::ElementSet* set = after.diagnosis.report.find_flagged(kind);
            set && set->type == engine::ElementType::Facet)
            for (const auto f : set->ids)
                if (f < f1)
                    dirty.push_back(f);

    // Vertices: all of base's, the moved ones again, the new ones.
    engine::reserve_huge(d.vertex_positions, v1);
    d.vertex_positions.assign(base.vertex_positions.begin(),
                              base.vertex_positions.begin() + static_cast<std::ptrdiff_t>(std::min(v0, v1)));
    d.vertex_positions.resize(v1);
    for (const auto v : moved_list)
        d.vertex_positions[v] = glm::vec3(p1[v] - d.origin);
    for (std::size_t v = v0; v < v1; ++v)
        d.vertex_positions[v] = glm::vec3(p1[v] - d.origin);
    if (!box.empty())
    {
        d.bbox_min = glm::vec3(box.min - d.origin);
        d.bbox_max = glm::vec3(box.max - d.origin);
    }

    // Wireframe, facet by facet in the order of the owners (to_draw_data()).
    engine::reserve_huge(d.line_indices, base.line_indices.size() + 6 * (f1 - matched) + 64);
    engine::resize_huge(d.wire_facet_offsets, f1 + 1);
    d.wire_facet_offsets[0] = 0;
    for (std::size_t f = 0; f < f1; ++f)
    {
        if (!rewire[f])
        {
            // A run of facets that copy their wire from consecutive old facets: one copy.
            std::size_t end = f + 1;
            while (end < f1 && !rewire[end] && old_id(end) == old_id(end - 1) + 1)
                ++end;
            const std::size_t g = old_id(f), g_end = old_id(end - 1) + 1;
            const std::uint32_t from = base.wire_facet_offsets[g];
            const auto shift = static_cast<std::int64_t>(d.line_indices.size()) - static_cast<std::int64_t>(from);
            d.line_indices.insert(d.line_indices.end(), base.line_indices.begin() + static_cast<std::ptrdiff_t>(from),
                                  base.line_indices.begin() + static_cast<std::ptrdiff_t>(base.wire_facet_offsets[g_end]));
            for (std::size_t k = 0; k < end - f; ++k)
                d.wire_facet_offsets[f + k + 1] =
                    static_cast<std::uint32_t>(static_cast<std::int64_t>(base.wire_facet_offsets[g + k + 1]) + shift);
            f = end - 1;
            continue;
        }
        else
        {
            const engine::Tri& t = t1[f];
            for (std::uint32_t c = 0; c < 3; ++c)
            {
                const std::uint32_t a = t[c], b = t[(c + 1) % 3];
                if (a == b)
                    continue;
                const Pair key = key_of(a, b);
                const std::size_t e = affected(key);
                bool owns = false;
                if (e < edges.size())
                    owns = owner[e] == static_cast<std::uint32_t>(f) * 4 + c;
                else
                {
                    // A kept, unchanged facet and an edge whose uses did not change: it owns the
                    // edge iff it did (at its last corner along that edge).
                    const std::size_t g = old_id(f);
                    bool listed = false;
                    for (std::size_t i = base.wire_facet_offsets[g]; i < base.wire_facet_offsets[g + 1]; i += 2)
                        listed = listed || (base.line_indices[i] == key.first && base.line_indices[i + 1] == key.second);
                    bool later = false;
                    for (std::uint32_t k = c + 1; k < 3; ++k)
                        later = later || (t[k] != t[(k + 1) % 3] && key_of(t[k], t[(k + 1) % 3]) == key);
                    owns = listed && !later;
                }
                if (owns)
                {
                    d.line_indices.push_back(key.first);
                    d.line_indices.push_back(key.second);
                }
            }
        }
        d.wire_facet_offsets[f + 1] = static_cast<std::uint32_t>(d.line_indices.size());
    }
    d.line_offsets[1] = d.line_indices.size();
    add_diagnosis_draw_data(d, after.surface, &after.diagnosis.report);
    add_model_draw_data(d, after);

    // What differs from base, for the GPU copy.
    auto delta = std::make_shared<DrawDelta>();
    delta->base = base_ptr;
    delta->touched_facets = touched;
    delta->vertices = std::move(moved_list);
    // Facets at another index than their old one (after a removal or an undone one before them),
    // made anew, rebuilt or with other flags: in ranges, one pass.
    std::vector<char> differs(f1, 0);
    for (const auto f : dirty)
        differs[f] = 1;
    for (std::size_t n = 0; n < f1; ++n)
        if (!has_old(n) || old_id(n) != n)
            differs[n] = 1;
    for (std::size_t n = 0; n < f1;)
    {
        if (!differs[n])
        {
            ++n;
            continue;
        }
        std::size_t end = n + 1;
        while (end < f1 && differs[end])
            ++end;
        delta->facets.emplace_back(n, end);
        n = end;
    }
    if (base.corner_points.empty() && d.corner_points.empty())
    {
        const std::size_t n = std::min(base.line_indices.size(), d.line_indices.size());
        delta->first_line = static_cast<std::size_t>(
            std::mismatch(d.line_indices.begin(), d.line_indices.begin() + static_cast<std::ptrdiff_t>(n),
                          base.line_indices.begin())
                .first -
            d.line_indices.begin());
    }

    // The coarse stand-in: base's through small edits (drawn only while the camera moves).
    if (f1 > lod_min_facets)
    {
        const std::size_t stale = (base.lod ? base.lod->stale_facets : 0) + touched;
        if (!base.lod || static_cast<double>(stale) > lod_stale_fraction * static_cast<double>(f1))
            add_lod(d, after.surface);
        else
        {
            auto lod = std::make_shared<LodSurface>();
            lod->cells = base.lod->cells;
            lod->stale_facets = stale;
            const LodSurface& from = *base.lod;
            lod->corner_positions.reserve(from.corner_positions.size());
            lod->corner_normals.reserve(from.corner_normals.size());
            lod->source_facet.reserve(from.source_facet.size());
            for (std::size_t k = 0; k < from.facet_count(); ++k)
            {
                const std::uint32_t g = from.source_facet[k];
                const std::uint32_t n = g < f0 ? new_of_old[g] : engine::invalid_id;
                if (n == engine::invalid_id || n >= f1)
                    continue; // stood for removed facets only as far as the stand-in knows
                lod->source_facet.push_back(n);
                for (std::size_t c = 0; c < 3; ++c)
                {
                    lod->corner_positions.push_back(from.corner_positions[3 * k + c]);
                    lod->corner_normals.push_back(from.corner_normals[3 * k + c]);
                }
            }
            delta->lod_kept = lod->source_facet.size() == from.source_facet.size();
            d.lod = std::move(lod);
        }
    }
    d.delta = std::move(delta);
    return out;
}

} // namespace app
