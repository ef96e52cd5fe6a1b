#pragma once
//! \file incidence.h
//! \brief Vertex → facet-corner incidence of a triangle list in compressed rows (CSR): the
//! corners of vertex v are corners[offsets[v] .. offsets[v+1]), each facet id × 3 + corner, in
//! increasing facet order. Built in two counting passes, O(n), no hashing. Shared by the mesher
//! (walks from a background vertex to its facets) and the size field (vertex normals).
#include <cstdint>
#include <vector>

#include "engine/core/soup.h"

namespace engine {

struct VertexIncidence
{
    std::vector<std::uint32_t> offsets; //!< vertex_count + 1 entries
    std::vector<std::uint32_t> corners; //!< facet * 3 + corner

    std::size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    std::uint32_t begin(std::uint32_t v) const { return offsets[v]; }
    std::uint32_t end(std::uint32_t v) const { return offsets[v + 1]; }
    static std::uint32_t facet(std::uint32_t corner) { return corner / 3; }
    static int corner_index(std::uint32_t corner) { return static_cast<int>(corner % 3); }
};

//! \brief Builds the incidence of \p triangles over \p vertex_count vertices. Corners that refer
//! to a vertex >= vertex_count are skipped (bad input never writes out of bounds).
VertexIncidence build_vertex_incidence(const std::vector<Tri>& triangles, std::size_t vertex_count);

} // namespace engine
