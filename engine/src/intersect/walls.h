#pragma once
// Session 11: internal walls, a step of close_layers() (arrangement.cpp) before the union.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/core/soup.h"

namespace engine::intersect {

//! What find_internal_walls() found.
struct WallSearch
{
    std::vector<std::uint32_t> facets;       //!< facets (indices into tris) of the walls, sorted
    std::vector<std::uint32_t> rim_vertices; //!< each wall's rim (vertex ids), grouped by rim_offsets
    std::vector<std::uint32_t> rim_offsets;  //!< walls + 1 entries, or empty
    std::size_t rims = 0;                    //!< rims (components of odd edges) looked at
    std::size_t walls = 0;                   //!< rims closed by removing a wall
    std::size_t refused = 0;                 //!< walls found but not inside the solid
    double area = 0.0;                       //!< area of the wall facets
};

//! A CAD export that glues bodies together sometimes keeps a piece of a contact face between
//! them (a fin face, a strip of the floor one body stood on) where the other body's matching
//! face is missing: the shell then has edges of an odd number of facets, and no orientation can
//! close it. Mod 2, such a rim is the boundary of the leftover faces themselves. For each rim
//! (connected component of \p odd, undirected edge keys min << 32 | max, every vertex of even
//! degree), this looks for the set of existing facets near it (the facets on the rim, then up to
//! two rings of edge neighbours) whose boundary mod 2 is exactly the rim, of least area (a
//! linear system over GF(2)), and keeps it as a wall only if it lies inside the solid that the
//! rest of the surface closes: with all the walls found taken out, the generalized winding
//! number at each wall facet's centroid, moved off the facet by min(1e-4 \p diag, 1e-3 of its
//! smallest height) to either side, is an integer >= 1 within 0.25 on both sides. Such facets
//! have solid on both sides: the union would never keep them as surface. Removing them leaves
//! the rim's edges even. A rim around a missing face (a cube without a facet: the only "wall" is
//! the other five faces, with nothing on either side) is refused. Facets flagged in \p dead
//! count as absent. Pure; bounded work (rims of at most 512 edges, 2 048 candidates, and
//! 5e7 facet pairs in the winding test, else nothing is taken).
WallSearch find_internal_walls(const std::vector<Vec3>& points, const std::vector<Tri>& tris,
                               const std::vector<char>& dead, const std::vector<std::uint64_t>& odd,
                               double diag);

} // namespace engine::intersect
