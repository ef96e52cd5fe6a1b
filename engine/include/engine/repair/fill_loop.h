#pragma once
//! \file fill_loop.h
//! \brief Filling one chosen boundary loop (a hand fix: the viewer's "fill a chosen hole") with
//! the gaps stage's hole filler (gaps.h step 5: Liepa's dynamic programme, folds against the
//! neighbouring facets penalised, optional refinement, the stage's fold and crossing checks),
//! without running the stage on the whole surface.
//!
//! How: the stage runs on the facets around the loop (\p rings rings of them: a small surface
//! whose other boundary is far from the loop), with node merging and crack zipping off and
//! every loop a hole, and the fill outlined by exactly the loop's edges is taken (the union of
//! several when the stage split a loop through one vertex twice into simple loops). The stage's
//! crossing check sees only those facets, so the kept fill is then checked again against the
//! whole surface: a new facet that folds back onto the facet across a loop edge (> 160°, the
//! stage's rule) or crosses any facet of the surface (the stage's exact test) is reported.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct FillLoopOptions
{
    //! Refine the fill to the size of the loop's edges (centroid splits, Delaunay flips; adds
    //! vertices). Off: the loop's own vertices only, n - 2 facets for n nodes.
    bool refine = true;
    //! Loops up to this many nodes by the O(n³) programme, bigger ones cut first (gaps.h).
    std::size_t max_dp_nodes = 32;
    //! Rings of facets around the loop's vertices the stage runs on (>= 1).
    std::size_t rings = 2;
};

struct FillLoopResult
{
    //! The fill, to be appended to the surface: vertex ids below surface.vertex_count() are the
    //! surface's, id surface.vertex_count() + k is new_positions[k]. Oriented like the facets
    //! beside the loop. Empty when the loop was left open (why_not says why).
    std::vector<Tri> facets;
    std::vector<Vec3> new_positions;
    //! Per new facet: the surface facet beside the loop it takes part and source_facet from.
    std::vector<std::uint32_t> like_facet;
    //! No new facet folds back onto a facet across a loop edge (> 160°). False when left open
    //! because every fill folded.
    bool fold_check_passed = false;
    //! No new facet crosses a facet of the whole surface (or another new facet). False when
    //! left open because every fill crossed.
    bool crossing_check_passed = false;
    std::string why_not; //!< set when facets is empty
    //! stage "fill_loop". changed: "hole_fill" (the new facets, with the ids they get when
    //! appended: surface.facet_count() + i). flagged: "fill_folded", "fill_crossing" (those of
    //! them failing a check), "hole_left_open" (the loop's vertices, when not filled). counts:
    //! loop_nodes, facets_added, vertices_added, fill_area, patch_facets (what the stage ran
    //! on), fold_check_passed, crossing_check_passed (1/0).
    StageReport report;

    bool filled() const { return !facets.empty(); }
};

//! \brief Fills the boundary loop \p loop of \p surface (its vertices in order, either way
//! round; consecutive ones, and the last and first, joined by an edge of one facet). Pure.
//! \pre every edge of the loop is a boundary edge of \p surface (used by exactly one facet).
//! \throw InvalidInput for fewer than three vertices, out-of-range or repeated-in-a-row ids, a
//! loop edge that is not a boundary edge, or rings == 0.
FillLoopResult fill_loop(const IndexedSoup& surface, std::span<const std::uint32_t> loop,
                         const FillLoopOptions& options = {});

} // namespace engine
