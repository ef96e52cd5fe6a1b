#pragma once
//! \file weld.h
//! \brief Node identification (paper §3): merge corners closer than ε into shared vertices.
//!
//! Exact duplicates are merged first by hashing their bits (-0.0 == +0.0). With ε > 0 the
//! distinct points are put in spatial bins no smaller than ε and each is compared with the
//! points of the 27 surrounding bins; pairs within ε are joined by union-find, so transitive
//! clusters resolve the same way whatever the input order. Linear time in the number of corners.
#include <cstdint>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct WeldOptions
{
    //! ε of paper eq. 1. 0 = merge bit-identical coordinates only.
    double tolerance = 0.0;
    //! When true, ε = tolerance × bounding-box diagonal.
    bool relative = false;
};

struct WeldResult
{
    IndexedSoup surface;
    //! Flagged: "degenerate_by_merge" facets (degenerate only because of the ε merge) and
    //! "nonmanifold_by_merge" edges (more than two facets only because of it). Changed:
    //! "merged_vertex" vertices that absorbed more than one distinct input coordinate.
    //! Counts: input_corners, distinct_points, vertices, epsilon, merged_points, clusters,
    //! longest_chain (largest distance between a merged point and its representative).
    StageReport report;
    double epsilon = 0.0; //!< the absolute ε used
};

//! \brief Identifies nodes. Pure: \p raw is not modified. Facets that become degenerate are kept.
//! Each vertex takes the position of the lowest-numbered input point of its cluster.
//! \throw InvalidInput if tolerance is negative or not finite, or the bounding box is more than
//! 1e9 times the median facet edge (facets far out of place: a misread record, stray vertices).
//! \throw Cancelled on a stop request.
WeldResult weld_vertices(const TriangleSoup& raw, const WeldOptions& options = {},
                         Progress& progress = no_progress());

} // namespace engine
