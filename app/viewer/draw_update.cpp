#include "viewer/draw_update.h"

#include <algorithm>
#include <cstdint>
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

} // namespace

std::shared_ptr<DrawData> update_draw_data(const std::shared_ptr<const DrawData>& base_ptr, const Model& before,
                                           const Model& after, const engine::SurfaceChange& change)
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
        base.corner_flags.size() != 3 * f0 || !base.corner_deviation.empty() || v1 < v0 ||
        base.line_offsets[1] > base.line_indices.size() || base.wire_facet_offsets.back() != base.line_offsets[1])
        return nullptr;

    // Old id of each kept facet (kept facets keep their order: the map is increasing).
    const bool identity = change.new_facet_id.empty();
    if (!identity && change.new_facet_id.size() != f0)
        throw engine::InvalidInput("draw update: the facet map has " + std::to_string(change.new_facet_id.size()) +
                                   " entries for " + std::to_string(f0) + " facets");
    std::vector<std::uint32_t> old_of_new;
    std::size_t first_shift = f0; // new id from which kept facets sit at another index than before
    if (!identity)
    {
        old_of_new.reserve(f0);
        for (std::size_t g = 0; g < f0; ++g)
        {
            const std::uint32_t n = change.new_facet_id[g];
            if (n == engine::invalid_id)
            {
                first_shift = std::min(first_shift, old_of_new.size());
                continue;
            }
            if (n != old_of_new.size())
                throw engine::InvalidInput("draw update: the facet map does not keep the facets' order");
            old_of_new.push_back(static_cast<std::uint32_t>(g));
        }
    }
    const std::size_t kept = identity ? f0 : old_of_new.size();
    if (kept > f1)
        throw engine::InvalidInput("draw update: more facets kept than the new surface has");
    first_shift = std::min(first_shift, kept);
    auto old_id = [&](std::size_t n) { return identity ? n : std::size_t{old_of_new[n]}; };

    // Facets whose corners are made again: changed, appended, and (below) those of moved vertices.
    std::vector<char> rebuilt(f1, 0);
    std::size_t changed = 0;
    for (const auto f : change.changed_facets)
    {
        if (f >= f1)
            throw engine::InvalidInput("draw update: changed facet " + std::to_string(f) + " out of range");
        if (f < kept && !rebuilt[f])
            ++changed;
        rebuilt[f] = 1;
    }
    std::fill(rebuilt.begin() + static_cast<std::ptrdiff_t>(kept), rebuilt.end(), char{1});
    const std::size_t touched = (f0 - kept) + changed + (f1 - kept);
    if (static_cast<double>(touched) > draw_update_max_fraction * static_cast<double>(std::max(f0, f1)))
        return nullptr;

    std::vector<char> moved(v1, 0);
    std::vector<std::uint32_t> moved_list;
    for (const auto v : change.moved_vertices)
    {
        if (v >= v1)
            throw engine::InvalidInput("draw update: moved vertex " + std::to_string(v) + " out of range");
        if (!moved[v] && v < v0)
            moved_list.push_back(v);
        moved[v] = 1;
    }
    std::sort(moved_list.begin(), moved_list.end());

    // Edges whose uses change: those of changed and appended facets (new corners) and of changed
    // and removed facets (old corners). Every other edge keeps its uses, under the new ids.
    std::vector<Pair> edges;
    for (std::size_t f = 0; f < f1; ++f)
        if (rebuilt[f])
        {
            add_edges(t1[f], edges);
            if (f < kept)
                add_edges(t0[old_id(f)], edges);
        }
    if (!identity)
        for (std::size_t g = 0; g < f0; ++g)
            if (change.new_facet_id[g] == engine::invalid_id)
                add_edges(t0[g], edges);
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    std::vector<char> end_vertex(v1, 0);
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
    for (std::size_t f = kept; f < f1; ++f)
        rewire[f] = 1;
    for (const auto f : change.changed_facets)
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

    auto out = std::make_shared<DrawData>();
    DrawData& d = *out;
    d.origin = base.origin;

    // Corner arrays: copied from base in runs of consecutive old ids, then the rebuilt facets.
    // Fresh memory faults in 4 KB pages on these VMs (architecture.md): ask for huge pages.
    engine::resize_huge(d.corner_positions, 3 * f1);
    engine::resize_huge(d.corner_normals, 3 * f1);
    engine::resize_huge(d.corner_flags, 3 * f1);
    for (std::size_t n = 0; n < kept;)
    {
        std::size_t end = n + 1;
        while (end < kept && old_id(end) == old_id(end - 1) + 1)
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
                const std::uint32_t n = identity ? g : change.new_facet_id[g];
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
    d.vertex_positions.assign(base.vertex_positions.begin(), base.vertex_positions.end());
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
    engine::reserve_huge(d.line_indices, base.line_indices.size() + 6 * (f1 - kept) + 64);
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
    // Every facet from first_shift on sits at another index than in base (a removal before it).
    const std::size_t shifted_from = first_shift < kept ? first_shift : f1;
    dirty.erase(std::remove_if(dirty.begin(), dirty.end(), [&](std::uint32_t f) { return f >= shifted_from; }),
                dirty.end());
    std::sort(dirty.begin(), dirty.end());
    dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
    for (const auto f : dirty)
    {
        if (!delta->facets.empty() && delta->facets.back().second == f)
            ++delta->facets.back().second;
        else
            delta->facets.emplace_back(f, std::size_t{f} + 1);
    }
    if (shifted_from < f1)
    {
        if (!delta->facets.empty() && delta->facets.back().second == shifted_from)
            delta->facets.back().second = f1;
        else
            delta->facets.emplace_back(shifted_from, f1);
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
                const std::uint32_t n = identity ? g : (g < f0 ? change.new_facet_id[g] : engine::invalid_id);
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
