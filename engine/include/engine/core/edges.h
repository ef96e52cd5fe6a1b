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

//! True if the use traverses its edge from v0 to v1 (the smaller id first).
bool traverses_forward(const std::vector<Tri>& triangles, std::uint32_t use);

} // namespace engine
