#pragma once
//! \file orient.h
//! \brief Revising incorrect orientations (paper §4.2.3).
//!
//! Zones are facets connected through consistently traversed edges (§4.2.1 step 2). Flipping
//! whole zones until one remains per shell is done as one breadth-first pass over the facet
//! adjacency (edges of more than two facets are paired as in remove_overlaps), carrying the
//! flip parity; per shell the parity that flips the smaller area is used. Then the outside
//! check: every closed shell is made to enclose positive volume (signed volume about its own
//! centroid), and a closed shell that lies inside an odd number of other closed shells (a
//! cavity; generalized winding number of a point of it) is turned inward. Open shells keep the
//! majority orientation and are flagged: their outside is not defined.
#include "engine/core/edges.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct OrientOptions
{
    //! Run the outside check (closed shells outward, cavities inward).
    bool outward = true;
};

struct OrientResult
{
    IndexedSoup surface;
    //! changed: "flipped_facet" (facets whose corner order was reversed). flagged:
    //! "open_shell" (one facet per shell whose outside is undefined), "non_orientable" (edges
    //! where the parity could not be satisfied, a Möbius-like shell). counts: zones_before,
    //! zones_after, shells, closed_shells, cavities, flipped_facets, shells_turned.
    StageReport report;
    //! Edge table of `surface` (engine/core/edges.h) when the stage had one at hand, else
    //! empty; run_repair() hands it to the next stage so the table is not built again.
    EdgeTable edges;
};

//! \brief Orients every shell consistently, closed shells outward. Pure.
//! \throw InvalidInput for out-of-range vertex ids. \throw Cancelled.
//! \p input_edges, when given, must be build_edge_table() of \p surface (it saves building it).
OrientResult orient_surface(const IndexedSoup& surface, const OrientOptions& options = {},
                            Progress& progress = no_progress(),
                            const EdgeTable* input_edges = nullptr);

} // namespace engine
