#pragma once
//! \file gaps.h
//! \brief Filling gaps (paper §4.2.2): holes are covered with new facets, cracks are closed by
//! dividing the neighbouring facets so the two sides meet (Fig. 14). See docs/repair.md for the
//! classification rule.
//!
//! 1. One-facet edges (after the pairing of remove_overlaps, orientation propagated internally)
//!    are linked into loops in the direction new facets would traverse them; a loop through
//!    one vertex twice is split there into simple loops.
//! 2. The edges of each loop are grouped by folding (turning) angle; a node is merged with its
//!    nearest node of a different group (of its own loop, not adjacent, or of another loop) when
//!    closer than max(l_s, merge_relative · r) (l_s: the loop's shortest edge, r: the
//!    bounding-box diagonal) and not joined to it by an edge; then the loops are rebuilt
//!    (Fig. 12). Nearest-only keeps a large l_s from chaining a whole loop into one node.
//!    Exception: two loops whose nodes would merge only with each other, facing opposite ways
//!    (the two rims of a ring) and sharing no position, with the ring a hole by the rule of 3
//!    (width 2A/P >= crack_ratio · ē over both rims and the bridge), are not merged but joined
//!    by a bridge (their closest node pair) into one loop and filled as a hole: merging would drag
//!    one rim across the gap (common3d/teapot: a lid 0.1 inside its pot, edges 0.2).
//! 3. Each loop of perimeter P, vector area A and mean edge ē is a **crack** when its width
//!    2A/P is below crack_ratio · ē (filling it would make slivers), else a **hole**.
//! 4. A crack is zipped from its sharpest tip t (neighbours a, b on the loop): a and b are merged
//!    when closer than the crack tolerance, else the nearer one is inserted into the facet edge
//!    on the other side (a T-junction split), each move checked against the tolerance
//!    max(2 · width, merge distance). A zip that cannot go on leaves the rest to the hole filler.
//! 5. A hole of at most max_dp_nodes nodes is triangulated by dynamic programming (Liepa 2003):
//!    least area plus a shape term, folds against the neighbouring facets and diagonals that
//!    already exist penalised; bigger loops by ear clipping in their best-fit plane. New facets
//!    are then refined (centroid splits and Delaunay flips) to the size of the loop's edges.
#include <cstddef>

#include "engine/core/edges.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct GapOptions
{
    //! r factor of the paper's merge distance max(l_s, 1e-7 r).
    double merge_relative = 1e-7;
    //! Consecutive gap edges turning by more than this start a new group (Fig. 12b), degrees.
    double fold_angle_degrees = 30.0;
    //! A gap is a crack when 2·area/perimeter < crack_ratio · mean edge length.
    double crack_ratio = 0.25;
    bool merge_nodes = true;
    bool close_cracks = true;
    bool fill_holes = true;
    //! Refine hole fills to the size of the loop's edges.
    bool refine = true;
    //! Loops up to this many nodes are triangulated by the O(n³) dynamic programme; bigger ones
    //! are first cut along short chords into pieces of at most this many (O(n²) in all).
    std::size_t max_dp_nodes = 32;
};

struct GapResult
{
    IndexedSoup surface;
    //! flagged: "hole" and "crack" (loop vertices, grouped, as found after merging),
    //! "open_chain" (one-facet edges that could not be linked into a loop), "boundary_edge_left".
    //! changed: "merged_node" (per merge: kept vertex, then the ones merged into it, grouped),
    //! "hole_fill" (new facets, grouped per hole), "crack_split" (facets divided or added to close
    //! cracks, grouped per crack). counts: gaps, holes, cracks, cracks_closed, cracks_filled,
    //! nodes_merged, merge_area_change (area the node merges of step 2 added, negative if they
    //! took some: not part of hole_fill_area), loop_pairs_bridged, facets_added, facets_removed,
    //! boundary_edges_left, hole_fill_area (area of the new hole facets), area_before,
    //! area_after, fills_refused_fold, fills_refused_crossing, isolated_facets_removed and
    //! isolated_area_removed (facets sharing no vertex with any other facet, removed first when
    //! the rest of the surface holds more area: a lone sheet is part of no solid).
    //! flagged "hole_left_open": loops (vertices, grouped) left open because every fill tried
    //! folded back onto a facet beside the loop (> 160°: a flat single sheet, whose only "fill"
    //! is its own back face) or crossed the surface around it.
    StageReport report;
    //! Edge table of `surface` (engine/core/edges.h) when the stage had one at hand, else
    //! empty; run_repair() hands it to the next stage so the table is not built again.
    EdgeTable edges;
};

//! \brief Fills holes and closes cracks. Pure. New facets take the part and source_facet of a
//! facet beside them.
//! \throw InvalidInput for out-of-range vertex ids or bad options. \throw Cancelled.
//! \p input_edges, when given, must be build_edge_table() of \p surface (it saves building it).
GapResult fill_gaps(const IndexedSoup& surface, const GapOptions& options = {},
                    Progress& progress = no_progress(),
                    const EdgeTable* input_edges = nullptr);

} // namespace engine
