#pragma once
//! \file sticking.h
//! \brief Sticking facets (paper §4.1.2): adjacent facets whose normals differ by more than
//! `angle_degrees` (they cling to each other face to face).
//!
//! Flagged facets are classified as the paper does: (a) a flagged facet surrounded by three
//! flagged ones = a node in the wrong position (Fig. 6): the node is moved onto the best-fit
//! plane of its other neighbours; (b) two flagged facets on the same three nodes = completely
//! overlapping (Fig. 7): left to remove_overlaps, which removes such pairs when the edges allow;
//! (c) three flagged facets on three nodes = outside protruding (Fig. 8) and (d) two flagged
//! facets on two nodes = inside protruding (Fig. 9): the shared edge is swapped. A change is kept
//! only if it lowers the number of flagged edges around it and makes no fold or degenerate facet;
//! the fixes repeat up to max_iterations times (a swap often exposes the next protruding facet).
#include "engine/core/edges.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct StickingOptions
{
    double angle_degrees = 160.0; //!< normals of adjacent facets further apart than this: flagged
    int max_iterations = 8;
};

struct StickingResult
{
    IndexedSoup surface;
    //! flagged: "sticking_edge" (vertex pairs still flagged after the stage), "overlapping_pair"
    //! (kind b, facets, deferred to remove_overlaps). changed: "moved_node" (kind a),
    //! "swapped_edge" (facet pairs, kinds c and d). counts: flagged_edges_before/after,
    //! kind_wrong_node, kind_overlapping, kind_outside_protruding, kind_inside_protruding,
    //! nodes_moved, edges_swapped, iterations.
    StageReport report;
    //! Edge table of `surface` (engine/core/edges.h) when the stage had one at hand, else
    //! empty; run_repair() hands it to the next stage so the table is not built again.
    EdgeTable edges;
};

//! \brief Flags and revises sticking facets. Pure.
//! \throw InvalidInput for out-of-range vertex ids or an angle outside (90°, 180°).
//! \throw Cancelled.
//! \p input_edges, when given, must be build_edge_table() of \p surface (it saves building it).
StickingResult revise_sticking(const IndexedSoup& surface, const StickingOptions& options = {},
                               Progress& progress = no_progress(),
                               const EdgeTable* input_edges = nullptr);

} // namespace engine
