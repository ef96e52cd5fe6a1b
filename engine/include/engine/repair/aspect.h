#pragma once
//! \file aspect.h
//! \brief High-aspect-ratio facets (paper §4.1.1), zero-area ones included.
//!
//! A facet with edges l1 ≥ l2 ≥ l3 is high-aspect when (l2 + l3)·cos α < l1 (eq. 4 as
//! docs/algorithms.md reads it). **Isolated** (l3 > 0.05·l1, a flat obtuse facet, Fig. 4): the
//! diagonal is swapped with the neighbour across the longest edge. **Connecting** (l3 ≤ 0.05·l1,
//! a needle, Fig. 5): the short edge is collapsed, which removes the facet with its neighbour
//! across that edge. Facets with a repeated vertex have no area and are removed.
//! Every change is checked before it is made: the new facets must face like the neighbour
//! (no fold), may not be high-aspect themselves (no worse facet), a swap may not create an edge
//! that exists and a collapse must keep the neighbourhood a disk (link condition). What fails
//! the checks is left as it is and reported. One exception: two exactly zero-area facets on one
//! line across their longest edge (no swap can help) are both removed — no area is lost and the
//! zero-width crack they leave is closed by fill_gaps.
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct AspectOptions
{
    double alpha_degrees = 1.5;     //!< α of eq. 4
    double connecting_ratio = 0.05; //!< l3 ≤ ratio·l1: connecting type (Fig. 5)
    int max_passes = 4;             //!< a fix can expose a neighbour: repeat, at most this often
    //! A collapse u <- v may move the surface by at most this fraction of |uv|: v's distance to
    //! the facets that replace its star, plus what earlier collapses moved there, and the swept
    //! volume over the star's area. Exactly zero-area needles are exempt. Negative: no bound
    //! (the rule before session 9, which lost 29 % of Generic_Twin_left's volume).
    double max_displacement = 0.01;
    //! ... but a move of up to this many float32 steps of the coordinates is always allowed
    //! (below what writing a binary STL rounds by).
    double float_steps = 2.0;
    //! ... and so is a move of up to this fraction of the bounding-box diagonal (without it
    //! manifold/Offset1.obj's float32 union kept a touching edge).
    double max_displacement_diagonal = 2e-6;
};

struct AspectResult
{
    IndexedSoup surface;
    //! changed: "swapped_diagonal" (the two facets of each swap, in pairs), "collapsed_edge"
    //! (the kept vertex of each collapsed short edge), "removed_collinear_pair" (the vertices of
    //! each removed pair of zero-area facets). flagged: "unrevised_high_aspect" (facets
    //! left as they are because every fix failed its checks). counts: found_isolated,
    //! found_connecting, found_repeated_vertex, swapped, collapsed, facets_removed, unrevised,
    //! area_before, area_after.
    StageReport report;
};

//! \brief Revises high-aspect-ratio facets. Pure.
//! \throw InvalidInput for out-of-range vertex ids or α outside (0°, 45°). \throw Cancelled.
AspectResult revise_high_aspect(const IndexedSoup& surface, const AspectOptions& options = {},
                                Progress& progress = no_progress());

} // namespace engine
