#pragma once
//! \file diagnose.h
//! \brief Diagnosis of an indexed surface: the defect counts of `surfmend-cli inspect`, with
//! the definitions of ../shared/data/models/MANIFEST.md, and the elements behind each count.
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct DiagnoseOptions
{
    //! α of the paper's high-aspect-ratio test (eq. 4), in degrees. See docs/algorithms.md for
    //! how eq. 4 is read: a facet is high-aspect when (l2 + l3)·cos α < l1.
    double alpha_degrees = 1.5;
    //! A non-degenerate facet whose height is below this fraction of its longest edge is a sliver.
    double sliver_ratio = 1e-4;
};

struct Diagnosis
{
    std::size_t facets = 0;
    std::size_t vertices = 0; //!< vertices referenced by at least one facet
    std::size_t parts = 0;
    std::size_t edges = 0;
    std::size_t boundary_edges = 0;     //!< used by exactly one facet
    std::size_t nonmanifold_edges = 0;  //!< used by more than two facets
    std::size_t inconsistent_edges = 0; //!< two facets traversing the edge in the same direction
    std::size_t shells = 0;             //!< components of facets sharing a vertex
    std::size_t degenerate_facets = 0;  //!< a repeated vertex or three exactly collinear corners
    std::size_t duplicate_facets = 0;   //!< same three vertices as an earlier facet, any order
    std::size_t high_aspect_facets = 0; //!< paper eq. 4, degenerate ones included
    std::size_t slivers = 0;
    //! Pairs of facets that meet other than in a shared vertex or edge (exact; the definition of
    //! ../shared/tools/meshstats.py). Counted only by diagnose_written() (engine/pipeline.h),
    //! which sets self_intersections_tested; diagnose() leaves it 0.
    std::size_t self_intersecting_pairs = 0;
    bool self_intersections_tested = false;
    double area = 0.0;
    double signed_volume = 0.0; //!< meaningful for closed, oriented shells
    Box3 bbox;
    //! Shell id (0..shells-1, in order of first facet) of each facet.
    std::vector<std::uint32_t> shell_of_facet;
    //! flagged: boundary_edge, nonmanifold_edge, inconsistent_edge (vertex pairs),
    //! degenerate_facet, duplicate_facet, high_aspect_facet, sliver_facet (facet ids).
    StageReport report;

    //! Closed, manifold, consistently oriented, nothing degenerate (self-intersection not tested).
    bool topologically_clean() const
    {
        return boundary_edges == 0 && nonmanifold_edges == 0 && inconsistent_edges == 0 &&
               degenerate_facets == 0;
    }
    //! topologically_clean() and no self-intersecting pair (where they were tested).
    bool clean() const { return topologically_clean() && self_intersecting_pairs == 0; }
};

//! \brief Diagnoses \p surface; pure. O(n) apart from the duplicate-facet sort (O(n log n)).
//! \throw InvalidInput if a triangle refers to a vertex out of range. \throw Cancelled.
Diagnosis diagnose(const IndexedSoup& surface, const DiagnoseOptions& options = {},
                   Progress& progress = no_progress());

//! What an edit did to a surface, for rediagnose(): which facets it kept (and where), which
//! it changed or appended, which vertices it moved. A superset of the changed facets or moved
//! vertices is always allowed (it only costs time).
struct SurfaceChange
{
    //! Per facet of the old surface: its id in the new one, or invalid_id if it was removed.
    //! Kept facets keep their order, so they are the new facets 0..kept-1. Empty = every old
    //! facet kept under its own id.
    std::vector<std::uint32_t> new_facet_id;
    //! New ids of kept facets whose corners changed, in any order, repeats allowed. Facets
    //! appended after the kept ones (ids >= kept count) are changed without being listed.
    std::vector<std::uint32_t> changed_facets;
    //! Vertices whose position changed, any order, repeats allowed. Vertices appended by the
    //! edit need not be listed (only changed facets can use them).
    std::vector<std::uint32_t> moved_vertices;

    //! Number of old facets kept (\p old_facets = facet count of the old surface).
    std::size_t kept_count(std::size_t old_facets) const;
};

//! \brief The change \p first then \p second: \p first takes a surface of \p old_facets
//! facets to one of \p middle_facets, \p second takes that one on. Lets a replay of several
//! edits be re-diagnosed once.
SurfaceChange compose_changes(const SurfaceChange& first, const SurfaceChange& second,
                              std::size_t old_facets, std::size_t middle_facets);

//! \brief diagnose(\p after) from \p diagnosis = diagnose(\p before, \p options), where
//! \p change took \p before to \p after. Equal to the full diagnosis field by field (floating
//! sums included: they are re-added in facet order), report.seconds apart. Cost: a few linear
//! passes (one over the facets builds the vertex -> facet incidence of the vertices the change
//! touches by counting, and marks the used vertices; shells; area and volume sums; bounding
//! box) plus work in the size of the change: the edges of changed and removed facets are
//! re-classified from that incidence, the per-facet tests run on changed facets and on the
//! facets of moved vertices only, duplicates are looked up among the keys of changed and
//! removed facets. No sort of the whole surface (diagnose() sorts its edges and facet keys).
//! Falls back to diagnose(\p after) when \p after has fewer vertices than \p before.
//! \pre \p diagnosis is the diagnosis of \p before with \p options.
//! \throw InvalidInput if \p diagnosis does not match \p before's facet count, if the change
//! does not fit the two surfaces (map size, order, ids out of range) or if a changed facet
//! refers to a vertex out of range. \throw Cancelled.
Diagnosis rediagnose(const IndexedSoup& before, const Diagnosis& diagnosis, const IndexedSoup& after,
                     const SurfaceChange& change, const DiagnoseOptions& options = {},
                     Progress& progress = no_progress());

//! The paper's eq. 4 on one facet's corners (see DiagnoseOptions::alpha_degrees).
bool is_high_aspect(const Vec3& a, const Vec3& b, const Vec3& c, double cos_alpha);

} // namespace engine
