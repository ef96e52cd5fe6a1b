#pragma once
// Internal: a last local pass on a finished mesh that removes crossing triangle pairs by moving
// interior vertices (onto the background of their patch) and swapping interior edges, each
// change checked exactly against the triangles around it.
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/soup.h"

namespace engine::detail {

struct UntangleInput
{
    //! The mesh (changed in place): positions, triangles, patch per triangle, vertex kinds
    //! (0 inside a patch, else on a feature curve or a corner: never moved), feature edges
    //! (v0 < v1: never swapped).
    std::vector<Vec3>* positions = nullptr;
    std::vector<Tri>* triangles = nullptr;
    const std::vector<std::uint32_t>* patch_of_facet = nullptr;
    const std::vector<std::uint8_t>* vertex_kind = nullptr;
    const std::vector<std::pair<std::uint32_t, std::uint32_t>>* feature_edges = nullptr;
    //! The background surface and the patch of each of its facets (moved vertices are
    //! projected onto the background facets of their patch).
    const IndexedSoup* background = nullptr;
    const std::vector<std::uint32_t>* background_patch = nullptr;
    //! Round moved positions to float32 (the mesher's round_to_float).
    bool round_to_float = true;
    //! A change may not make the smallest angle around it smaller than this (radians), unless
    //! it was smaller already.
    double min_angle = 0.35; // 20°
};

struct UntangleResult
{
    std::size_t moves = 0, swaps = 0; //!< changes kept
    std::size_t pairs_before = 0;     //!< crossing pairs given
};

//! Removes what it can of the crossing pairs \p pairs (triangle indices) of the mesh; the
//! caller checks the whole mesh again afterwards. Changes only triangles near the pairs; a
//! change is kept only if the triangles it touches cross strictly fewer triangles than before
//! (counted exactly) and keep their orientation. Stops after looking at 2e8 triangles.
UntangleResult untangle(const UntangleInput& in, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs);

} // namespace engine::detail
