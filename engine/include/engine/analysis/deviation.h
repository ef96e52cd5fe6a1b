#pragma once
//! \file deviation.h
//! \brief Per-vertex deviation of a mesh from a reference surface (the viewer's deviation
//! colour map of a mesher result against its input). Additive helper beside the mesher: it
//! reuses the mesher's closest-point BVH and changes nothing in it.
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/soup.h"

namespace engine {

//! \brief Two-sided deviation of \p mesh from \p reference, per vertex of \p mesh:
//! the larger of (a) the vertex's own distance to the nearest point of \p reference and
//! (b) the distances to \p mesh of the reference vertices and facet centroids whose nearest
//! mesh facet uses this vertex. (a) alone is ~0 for a mesher that projects its points onto the
//! input; (b) shows where the mesh's facets cut across curved or missed parts of the input.
//! Exact point-triangle distances through BVHs; the sampling of (b) makes it approximate. Pure.
//! \return one value per vertex of \p mesh (all 0 if either side has no facet).
//! \throw InvalidInput if a triangle of either surface refers to a missing vertex.
//! \throw Cancelled on a stop request (checked every 4096 points). Phase "deviation".
std::vector<double> vertex_deviation(const IndexedSoup& mesh, const IndexedSoup& reference,
                                     Progress& progress = no_progress());

} // namespace engine
