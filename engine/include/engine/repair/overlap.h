#pragma once
//! \file overlap.h
//! \brief Removing overlap (paper §4.2.1), plus what real files add to it: duplicate facets,
//! non-manifold edges and vertices pinched between two fans.
//!
//! 1. Facets on the same three vertices: copies in the same orientation are removed (one is
//!    kept). A pair in opposite orientations (a two-sided sheet, Fig. 7's completely overlapping
//!    facets) is removed when every edge has an even number of other facets and still has two
//!    once all such pairs are gone (an internal wall between solids glued face to face); a
//!    double-sided sheet, whose edges would be left bare, keeps one side, unless it is a fin: pairs
//!    joined through edges that keep no facet, hanging off the rest of the surface (an edge keeps
//!    two facets or more), none of whose edges keeps one, and holding at most 0.5 % of the area,
//!    go as a whole (a zero-volume flap; one side kept is a sheet whose only cover is its own
//!    back face). In a component that is double-sided throughout (a render model drawn from both
//!    sides) the sides kept are chosen to agree across its edges (session 11).
//!    A pair whose edges all
//!    have an odd number of other facets is reduced to the facet that agrees with them;
//!    otherwise both are kept and flagged.
//! 2. The paper's edge table: an edge has one or two facets, two only when they traverse it in
//!    opposite directions (Fig. 10); edges with more facets are split into pairs by the radial
//!    order of the facets around them. Zones = facets connected through two-facet edges (Fig. 11).
//! 3. Where a one-facet edge has the same two nodes as an edge of another zone (three or more
//!    facets on the node pair), the zones are candidates. The zone with the largest area is kept;
//!    a smaller zone is removed **only if every vertex and facet centroid of it lies within
//!    `tolerance` of the kept zone**. Candidates that fail the test are kept and flagged.
//! 4. Non-manifold splitting: every vertex gets one copy per fan of facets connected through its
//!    paired edges, so non-manifold edges and pinched vertices become manifold (same positions:
//!    a file format that welds by coordinates will show them again).
#include "engine/core/edges.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct OverlapOptions
{
    //! Distance (× bounding-box diagonal) within which a removed zone must lie on the kept one.
    double tolerance = 1e-6;
    //! Remove duplicate facets (same vertices) as described above.
    bool remove_duplicates = true;
    //! Remove a double-sided fin (opposed duplicates whose other edges keep no facet) hanging off
    //! the rest of the surface as a whole, both sides, instead of keeping one side (session 10).
    bool remove_fins = true;
    //! Session 11: in a render model drawn from both sides (a connected component every facet of
    //! which is there in both orientations) the sides kept agree with each other (chosen
    //! breadth-first across the edges that keep two facets), instead of each pair keeping the
    //! side that comes first by vertex order. Sheets attached to one-sided surface keep the old
    //! choice.
    bool consistent_sides = true;
    //! Remove zones covered by a larger zone (paper step 3).
    bool remove_covered_zones = true;
    //! Duplicate vertices so that every fan is its own vertex (non-manifold edges and vertices).
    bool split_nonmanifold = true;
};

struct OverlapResult
{
    IndexedSoup surface;
    //! changed: "duplicate_kept" (facets whose copies were removed), "removed_zone" (vertices of
    //! each removed zone, grouped), "split_vertex" (per split vertex: the original id then its
    //! new copies, grouped). flagged: "opposed_duplicate" (facet pairs kept), "overlap_kept"
    //! (zones that share node pairs with a larger zone but do not lie on it, facets grouped),
    //! "nonmanifold_edge_left" (edges that still have an unpaired use after splitting),
    //! "overlap_within_zone" (node pairs where coincident facets fell into one zone, so the
    //! zone test could not separate them: kept; vertex ids before the split).
    //! counts: zones_before, zones_after, duplicates_removed, opposed_facets_removed, fin_facets_removed,
    //! zones_removed, facets_removed, vertices_split, area_before, area_after; when a render
    //! model drawn from both sides kept agreeing sides (session 11): sheet_sides_agreed (pairs
    //! whose side was chosen so) and sheet_sides_turned (of those, the ones that kept the side
    //! coming second by vertex order, i.e. differ from the old choice).
    StageReport report;
    //! Edge table of `surface` (engine/core/edges.h) when the stage had one at hand, else
    //! empty; run_repair() hands it to the next stage so the table is not built again.
    EdgeTable edges;
};

//! \brief Removes overlapping facets. Pure.
//! \throw InvalidInput for out-of-range vertex ids or a negative tolerance. \throw Cancelled.
//! \p input_edges, when given, must be build_edge_table() of \p surface (it saves building it).
OverlapResult remove_overlaps(const IndexedSoup& surface, const OverlapOptions& options = {},
                              Progress& progress = no_progress(),
                              const EdgeTable* input_edges = nullptr);

} // namespace engine
