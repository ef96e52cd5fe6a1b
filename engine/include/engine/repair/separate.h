#pragma once
//! \file separate.h
//! \brief Solids that touch along an edge. The union (intersections) keeps such an edge with
//! four facets: non-manifold however its vertices are numbered, because STL (and every checker
//! that welds by coordinates) cannot hold two vertices at one position. Here each solid gets its
//! own copy of the edge, moved into that solid by a distance far below the model's size: two
//! closed manifold solids a hair apart instead of one non-manifold surface.
//!
//! 1. Edges by coordinates (vertices welded by exact position) with more than two facets; none:
//!    the surface is returned as it is.
//! 1b. (Session 10) Two facets on the same three positions facing opposite ways, one of their
//!    edges touching: a sheet of no volume; both are removed (opposite_pairs_removed).
//! 2. Every vertex is split into one copy per fan (the radial pairing of overlap: two solids
//!    touching along an edge stay two solids).
//! 2b. A closed shell of its own (after the split) with a facet on such an edge and a mean
//!    thickness 3·|volume|/area below sliver_thickness · r is removed: two triangulations of one
//!    slightly non-planar polygon facing opposite ways (a wall two solids share), which the union
//!    keeps as a sliver touching the rest along the polygon's rim.
//! 3. A copy on such an edge, in a closed shell (every edge of the shell is used as often in one
//!    direction as in the other, e.g. two facets in opposite directions, or four where the
//!    rounding left two sheets on one short edge: an open shell has no inside), moves against the area-weighted normal
//!    of its fan, i.e. into its own solid, by
//!    min(relative_offset · r, 1 % of its shortest edge) (r: bounding-box diagonal), rounded to
//!    float32 with to_float; where that rounds back onto the vertex (an edge a float step long),
//!    by two float steps of its largest coordinate instead.
//! 4. The facets around the moved vertices are checked exactly on the surface welded by
//!    coordinates (no crossing, no degenerate facet); the corners of a failing facet go back and
//!    are tried again at 1/16 and 1/256 of the distance; a copy that still crosses is then tried
//!    at the same three distances towards the mean of its neighbours instead (along the surface:
//!    where the fan is a thin plate its normals cancel and -normal points through a sheet).
//!    Then the edges by coordinates are counted again: fewer touching, no more open, or no
//!    vertex moves.
//! 5. (Session 10) An edge still touching after that gets a dent: the two facets one solid has
//!    on it are split at one new vertex a hair into that solid from the edge's midpoint (every
//!    solid on the edge but one), so the edge keeps the other solid's two facets and nothing
//!    else moves; needs no split vertex (a fan shared by both solids at one end) and works on
//!    edges shorter than the float step. Depths from two float steps (or relative_offset · r /
//!    256) up, checked like step 4; a dent that crosses or degenerates anything is not made.
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct SeparateOptions
{
    bool enabled = true;
    //! How far each copy moves into its solid, as a fraction of the bounding-box diagonal (at
    //! most 1 % of the shortest edge at the vertex).
    double relative_offset = 1e-5;
    //! Round the moved points to float32-representable doubles (the output is float32 STL).
    bool to_float = false;
    //! A closed shell on a touching edge whose mean thickness 3·|volume|/area is below this
    //! fraction of the bounding-box diagonal is removed (step 2b).
    double sliver_thickness = 1e-7;
    //! Step 5: dent the edges where solids still touch after the vertex moves.
    bool dents = true;
};

struct SeparateResult
{
    IndexedSoup surface;
    //! counts: touching_edges_before, touching_edges_after (edges by coordinates with more than
    //! two facets), vertices_split, vertices_separated, separation_distance, separation_reverted
    //! (1 when the check failed and nothing moved), sliver_shells_removed, sliver_area_removed, opposite_pairs_removed, edges_dented, dent_depth. changed: "separated_vertex" (moved copies), "dent_vertex" (new vertices of step 5).
    StageReport report;
};

//! \brief Moves apart the solids that touch along an edge (see the file comment). Pure.
//! \pre \p surface is oriented outward (orient_surface, intersections).
//! \throw InvalidInput for out-of-range vertex ids or a negative offset. \throw Cancelled.
SeparateResult separate_touching(const IndexedSoup& surface, const SeparateOptions& options = {},
                                 Progress& progress = no_progress());

} // namespace engine
