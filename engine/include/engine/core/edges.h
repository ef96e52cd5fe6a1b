#pragma once
//! \file edges.h
//! \brief Undirected edge table of a triangle list: every edge with the facets that use it and
//! the direction each facet traverses it. Built by sorting, O(n log n) worst, no hashing.
#include <cstdint>
#include <vector>

#include "engine/core/soup.h"

namespace engine {

struct EdgeTable
{
    struct Edge
    {
        std::uint32_t v0, v1; //!< v0 < v1
    };
    //! Distinct undirected edges (facets with a repeated vertex skip their zero-length edges).
    std::vector<Edge> edges;
    //! CSR: the uses of edge e are uses[offsets[e] .. offsets[e+1]).
    std::vector<std::uint32_t> offsets;
    //! One use = facet id * 4 + corner (0..2, the edge from corner c to c+1) ; see facet()/forward().
    std::vector<std::uint32_t> uses;

    std::size_t size() const { return edges.size(); }
    std::uint32_t use_count(std::size_t e) const { return offsets[e + 1] - offsets[e]; }
    static std::uint32_t facet(std::uint32_t use) { return use >> 2; }
    static int corner(std::uint32_t use) { return static_cast<int>(use & 3u); }
};

//! Builds the edge table of \p triangles over \p vertex_count vertices.
EdgeTable build_edge_table(const std::vector<Tri>& triangles, std::size_t vertex_count);

//! The table of the triangle list that keeps facet f as facet new_facet_id[f] (invalid_id =
//! removed; kept facets in their old order, as keep_facets() in the repair stages does): the
//! uses of removed facets dropped, edges left without uses dropped. Equal to building the table
//! of the new list, in O(uses) without sorting.
EdgeTable remap_edge_table(const EdgeTable& table, const std::vector<std::uint32_t>& new_facet_id);

//! The table of \p triangles from the table \p old of an earlier state of the same list, where
//! facets may have changed corners (swaps, flips, renamed or split vertices) and facets may have
//! been appended; none removed (remap_edge_table() first). Equal to build_edge_table() of
//! \p triangles, in O(uses) plus a sort of the uses of changed facets and edges only: stages
//! that edit a few facets hand the table on instead of rebuilding it.
EdgeTable update_edge_table(const EdgeTable& old, const std::vector<Tri>& triangles);

//! The same, when the caller knows the facets that changed or were appended: \p changed lists
//! (in any order, repeats allowed) every such facet. Cheaper: no facet of the old table is read.
EdgeTable update_edge_table(const EdgeTable& old, const std::vector<Tri>& triangles,
                            const std::vector<std::uint32_t>& changed);

//! True if the use traverses its edge from v0 to v1 (the smaller id first).
inline bool traverses_forward(const std::vector<Tri>& triangles, std::uint32_t use)
{
    const auto& t = triangles[EdgeTable::facet(use)];
    const int c = EdgeTable::corner(use);
    return t[static_cast<std::size_t>(c)] < t[static_cast<std::size_t>((c + 1) % 3)];
}

} // namespace engine
