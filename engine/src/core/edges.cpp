#include "engine/core/edges.h"

#include <algorithm>
#include <memory>

#include "engine/core/memory.h"

namespace engine {

EdgeTable build_edge_table(const std::vector<Tri>& triangles, std::size_t vertex_count)
{
    // Counting sort of the uses by their smaller vertex, then a sort of each vertex's few uses
    // by (larger vertex, use): two passes over the uses plus tiny sorts, where a radix sort of
    // packed pairs needs three or more scatter passes (this table is built by every diagnosis
    // and by most repair stages, so it matters). Uses of one edge stay in facet order.
    std::size_t nv = vertex_count;
    for (const auto& t : triangles)
        for (const auto v : t)
            nv = std::max<std::size_t>(nv, std::size_t{v} + 1); // never write out of range
    std::vector<std::uint32_t> start(nv + 1, 0);
    std::size_t n = 0;
    for (const auto& t : triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[static_cast<std::size_t>(c)];
            const std::uint32_t b = t[static_cast<std::size_t>((c + 1) % 3)];
            if (a == b)
                continue; // a zero-length edge of a degenerate facet is no edge
            ++start[std::min(a, b) + 1];
            ++n;
        }
    for (std::size_t v = 0; v < nv; ++v)
        start[v + 1] += start[v];
    // (larger vertex << 32 | use) per use, grouped by smaller vertex; not zero-filled first.
    std::unique_ptr<std::uint64_t[]> items(new std::uint64_t[std::max<std::size_t>(1, n)]);
    advise_huge_pages(items.get(), n * sizeof(std::uint64_t));
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t f = 0; f < triangles.size(); ++f) {
            const auto& t = triangles[f];
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t a = t[static_cast<std::size_t>(c)];
                const std::uint32_t b = t[static_cast<std::size_t>((c + 1) % 3)];
                if (a == b)
                    continue;
                const std::uint64_t use = f * 4 + static_cast<std::size_t>(c);
                items[fill[std::min(a, b)]++] = (std::uint64_t{std::max(a, b)} << 32) | use;
            }
        }
    }
    EdgeTable table;
    reserve_huge(table.uses, n);
    table.uses.resize(n);
    reserve_huge(table.edges, n / 2 + 2);
    reserve_huge(table.offsets, n / 2 + 3);
    for (std::size_t v = 0; v < nv; ++v) {
        std::uint64_t* b = items.get() + start[v];
        std::uint64_t* e = items.get() + start[v + 1];
        if (e - b > 24)
            std::sort(b, e);
        else
            for (std::uint64_t* i = b + 1; i < e; ++i) // insertion sort: a vertex has few uses
                for (std::uint64_t* j = i; j > b && j[-1] > j[0]; --j)
                    std::swap(j[-1], j[0]);
        for (std::uint64_t* i = b; i < e; ++i) {
            const auto k = static_cast<std::size_t>(i - items.get());
            const auto hi = static_cast<std::uint32_t>(*i >> 32);
            if (i == b || static_cast<std::uint32_t>(i[-1] >> 32) != hi) {
                table.offsets.push_back(static_cast<std::uint32_t>(k));
                table.edges.push_back({static_cast<std::uint32_t>(v), hi});
            }
            table.uses[k] = static_cast<std::uint32_t>(*i);
        }
    }
    table.offsets.push_back(static_cast<std::uint32_t>(n));
    return table;
}

EdgeTable remap_edge_table(const EdgeTable& table, const std::vector<std::uint32_t>& new_facet_id)
{
    EdgeTable out;
    out.edges.reserve(table.edges.size());
    out.offsets.reserve(table.offsets.size());
    reserve_huge(out.uses, table.uses.size());
    for (std::size_t e = 0; e < table.size(); ++e) {
        const auto first = static_cast<std::uint32_t>(out.uses.size());
        for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
            const auto u = table.uses[k];
            const auto f = EdgeTable::facet(u);
            const auto nf = f < new_facet_id.size() ? new_facet_id[f] : invalid_id;
            if (nf != invalid_id)
                out.uses.push_back(nf * 4 + static_cast<std::uint32_t>(EdgeTable::corner(u)));
        }
        if (out.uses.size() > first) {
            out.offsets.push_back(first);
            out.edges.push_back(table.edges[e]);
        }
    }
    out.offsets.push_back(static_cast<std::uint32_t>(out.uses.size()));
    return out;
}

namespace {

// The update itself: `changed` marks every facet whose corners changed or that is new. Uses of
// unchanged facets still hold; edges with a use of a changed facet are rebuilt from the
// unchanged uses they keep plus the uses of the changed facets, sorted and merged in.
EdgeTable update_with_mask(const EdgeTable& old, const std::vector<Tri>& triangles,
                           const std::vector<char>& changed)
{
    const std::size_t nf = triangles.size();
    auto is_changed = [&](std::uint32_t use) {
        const auto f = EdgeTable::facet(use);
        return f >= nf || changed[f];
    };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> fresh; // (v0 << 32 | v1, use)
    std::vector<char> edge_clean(old.size(), 1);
    for (std::size_t e = 0; e < old.size(); ++e) {
        bool clean = true;
        for (std::uint32_t k = old.offsets[e]; k < old.offsets[e + 1] && clean; ++k)
            clean = !is_changed(old.uses[k]);
        if (clean)
            continue;
        edge_clean[e] = 0;
        const std::uint64_t key = (std::uint64_t{old.edges[e].v0} << 32) | old.edges[e].v1;
        for (std::uint32_t k = old.offsets[e]; k < old.offsets[e + 1]; ++k)
            if (!is_changed(old.uses[k]))
                fresh.push_back({key, old.uses[k]});
    }
    for (std::size_t f = 0; f < nf; ++f) {
        if (!changed[f])
            continue;
        const auto& t = triangles[f];
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint32_t a = t[c], b = t[(c + 1) % 3];
            if (a != b)
                fresh.push_back({(std::uint64_t{std::min(a, b)} << 32) | std::max(a, b),
                                 static_cast<std::uint32_t>(f * 4 + c)});
        }
    }
    std::sort(fresh.begin(), fresh.end());
    EdgeTable out;
    reserve_huge(out.uses, old.uses.size() + fresh.size());
    reserve_huge(out.edges, old.size() + fresh.size());
    reserve_huge(out.offsets, old.size() + fresh.size() + 1);
    std::size_t e = 0, i = 0;
    auto old_key = [&](std::size_t x) { return (std::uint64_t{old.edges[x].v0} << 32) | old.edges[x].v1; };
    while (true) {
        while (e < old.size() && !edge_clean[e])
            ++e; // its uses are among the fresh ones
        const bool have_old = e < old.size(), have_new = i < fresh.size();
        if (!have_old && !have_new)
            break;
        if (have_old && (!have_new || old_key(e) < fresh[i].first)) {
            out.offsets.push_back(static_cast<std::uint32_t>(out.uses.size()));
            out.edges.push_back(old.edges[e]);
            out.uses.insert(out.uses.end(), old.uses.begin() + old.offsets[e], old.uses.begin() + old.offsets[e + 1]);
            ++e;
            continue;
        }
        // A rebuilt edge; an unchanged edge with the same key gets the new uses merged in.
        const std::uint64_t key = fresh[i].first;
        out.offsets.push_back(static_cast<std::uint32_t>(out.uses.size()));
        out.edges.push_back({static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key)});
        const std::size_t first = out.uses.size();
        if (have_old && old_key(e) == key) {
            out.uses.insert(out.uses.end(), old.uses.begin() + old.offsets[e], old.uses.begin() + old.offsets[e + 1]);
            ++e;
        }
        const std::size_t mid = out.uses.size();
        for (; i < fresh.size() && fresh[i].first == key; ++i)
            out.uses.push_back(fresh[i].second);
        std::inplace_merge(out.uses.begin() + static_cast<std::ptrdiff_t>(first),
                           out.uses.begin() + static_cast<std::ptrdiff_t>(mid), out.uses.end());
    }
    out.offsets.push_back(static_cast<std::uint32_t>(out.uses.size()));
    return out;
}

} // namespace

EdgeTable update_edge_table(const EdgeTable& old, const std::vector<Tri>& triangles)
{
    // A use still holds if its facet still has that edge at that corner. A facet is unchanged
    // if every edge it has now is such a use (counting catches facets that gained edges).
    const std::size_t nf = triangles.size();
    std::vector<std::uint8_t> held(nf, 0);
    for (std::size_t e = 0; e < old.size(); ++e)
        for (std::uint32_t k = old.offsets[e]; k < old.offsets[e + 1]; ++k) {
            const auto u = old.uses[k];
            if (EdgeTable::facet(u) >= nf)
                continue;
            const auto& t = triangles[EdgeTable::facet(u)];
            const int c = EdgeTable::corner(u);
            const std::uint32_t a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
            if (a != b && std::min(a, b) == old.edges[e].v0 && std::max(a, b) == old.edges[e].v1)
                ++held[EdgeTable::facet(u)];
        }
    std::vector<char> changed(nf, 0);
    for (std::size_t f = 0; f < nf; ++f) {
        const auto& t = triangles[f];
        const int edges = (t[0] != t[1]) + (t[1] != t[2]) + (t[2] != t[0]);
        changed[f] = held[f] != edges ? 1 : 0;
    }
    return update_with_mask(old, triangles, changed);
}

EdgeTable update_edge_table(const EdgeTable& old, const std::vector<Tri>& triangles,
                            const std::vector<std::uint32_t>& changed_facets)
{
    std::vector<char> changed(triangles.size(), 0);
    for (const auto f : changed_facets)
        if (f < changed.size())
            changed[f] = 1;
    return update_with_mask(old, triangles, changed);
}

} // namespace engine
