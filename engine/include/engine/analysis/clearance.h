#pragma once
//! \file clearance.h
//! \brief Where a closed, crossing-free surface still comes closer to itself than a volume mesher
//! resolves: a vertex within a tiny distance of a facet that has no corner at the vertex's
//! position. Exact crossing tests do not see these (nothing crosses), yet TetGen merges points
//! closer than its tolerance (-T, 1e-8 of the bounding-box diagonal) and then aborts on the
//! facets that nearly overlap ("Found two facets nearly overlap", or an uncaught exception).
//! Typical causes, all found in the corpus: the two nodes of a pinch a float step apart (the
//! mesher's float rounding before session 21, pymeshfix/planar_mesh.ply), a fin of the input
//! thinner than the tolerance, a closed shell of zero thickness and two parts touching at a
//! point 6e-8 apart (common3d/beetle.obj's repair), slivers folded 2e-5° onto their neighbours
//! where the union cut two nearly coincident faces (prusa-slicer/PrusaResearch-mini_bed.stl).
//! Additive analysis: it changes nothing.
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct ClearanceOptions
{
    //! Contact distance as a fraction of the bounding-box diagonal (must be >= 0): TetGen's
    //! default tolerance. Measured in session 21: every TetGen refusal of this kind in the mesh
    //! yardstick has contacts below it (beetle 3.4e-9, planar_mesh 5.7e-9, the mini bed 1e-10),
    //! and thingi10k/68435's mesh, with three contacts at 3.3e-8, is accepted.
    double relative_tolerance = 1e-8;
    //! Judge the positions rounded to float32 first (what a binary STL holds; the ids and the
    //! reported distances are those of the rounded surface).
    bool float32 = false;
};

struct NearContact
{
    std::uint32_t vertex = invalid_id; //!< the vertex
    std::uint32_t facet = invalid_id;  //!< the nearest facet without a corner at its position
    double distance = 0.0;
};

struct ClearanceResult
{
    double tolerance = 0.0;            //!< the absolute contact distance used
    std::vector<NearContact> contacts; //!< one per vertex in contact, by vertex id
    //! Stage "clearance": counts near_contact_vertices, near_contact_min_distance (absolute;
    //! 0 when none), clearance_tolerance; flagged near_contact_vertex (vertex ids) and
    //! near_contact_facet (the facets they are near).
    StageReport report;
};

//! \brief Finds every vertex of \p surface that lies within relative_tolerance × diagonal of a
//! facet with no corner at the vertex's position (corner copies at one point, a pinch, are not
//! contacts). Closest points through a BVH over the facets; linear in practice. Pure.
//! \throw InvalidInput on a negative tolerance or a triangle that refers to a missing vertex.
//! \throw Cancelled on a stop request (checked every 4096 vertices). Phase "clearance".
ClearanceResult find_near_contacts(const IndexedSoup& surface, const ClearanceOptions& options = {},
                                   Progress& progress = no_progress());

} // namespace engine
