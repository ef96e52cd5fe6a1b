#pragma once
//! \file intersections.h
//! \brief Repair II (paper §4.3): remove the intersections between parts — a union that keeps
//! every piece of surface lying outside all other parts and drops the pieces inside.
//!
//! An exact mesh arrangement of the whole soup (Zhou et al. 2016): every facet is intersected
//! with every other (box-intersection broad phase, exact constructions, coplanar overlaps,
//! touching faces and folds through shared vertices included), cut facets are re-triangulated
//! with the intersection segments as constraints, and each patch between intersection curves is
//! kept iff the winding number of the input is positive on exactly one side (exact ray count).
//! Parts (the input's `part` ids, or with one part its shells) only name the pairs that met.
//! Open shells have no inside: they are passed through untouched. See docs/intersections.md.
#include <cstdint>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct IntersectionOptions
{
    //! Remove the stretched facets the cut created where it is safe (paper step 6): collapses of
    //! new vertices (along their curve only) and flips of non-curve edges, each moving the surface
    //! by no more than the output's precision; input vertices never move; changed facets are
    //! re-checked exactly and the whole step undone on any intersection (docs/intersections.md).
    bool improve_cut_facets = true;
    //! Session 13, the stage's last pass: a sliver (height over its longest edge below
    //! sliver_height times the diagonal; TetGen -p refuses a corner within 1e-8 of the bounding
    //! box of an edge as a "very small input feature") has that edge flipped where the facet
    //! across it is of the same part and in the same plane (exactly, or within
    //! sliver_plane_tolerance of the diagonal), the edge is not on an intersection curve and the
    //! flip makes no fold, no degenerate facet, no crossing (exact) and no non-manifold edge. No
    //! point moves. Counts sliver_flip_*; changed "sliver_flip" (facet pairs).
    bool flip_slivers = true;
    double sliver_height = 1e-7;          //!< relative to the diagonal of the output's box
    double sliver_plane_tolerance = 1e-9; //!< relative to the diagonal
    //! When true, a single-part input is split into its closed shells (paper: parts may be
    //! shells); when false, shells of one part are only intersected if they cross.
    bool shells_as_parts = true;
    //! A shell whose edges do not balance only because Repair I could not orient it across its
    //! non-manifold edges (each of its manifold patches is consistent, but patches meeting at an
    //! edge of three or more facets disagree) is re-oriented patch by patch so that every edge
    //! balances, and then united like any closed shell (count "open_shells_reoriented").
    bool reorient_open_shells = true;
    //! Session 9: before the union, where edges are used by an odd number of facets (layers
    //! glued without their contact face), split facets at T-junctions (a vertex of another odd
    //! edge on the edge, exactly or within 1e-6 of the diagonal) and cap planar rims of odd edges
    //! (within 2e-4 of the diagonal) with a triangulation on their own vertices. Shells without
    //! odd edges are not touched. Counts layer_odd_edges_before/after, layer_tjunction_splits,
    //! layer_edges_snapped, layer_caps, layer_cap_facets (only when there were odd edges).
    bool close_layers = true;
    //! Session 11, with close_layers: an odd rim left after the splits and caps that bounds, mod
    //! 2, a set of existing facets with solid on both sides (generalized winding number of the
    //! rest >= 1 on either side: fin faces and floor strips kept between glued bodies whose own
    //! contact faces are missing, thingi10k/42722) has that set taken out before the union, which
    //! would never keep such facets as surface. Counts layer_walls, layer_wall_facets,
    //! layer_wall_area, layer_walls_refused; changed "internal_wall_removed" (rim vertices).
    bool remove_internal_walls = true;
    //! Uncut input facets (half kept, half removed) whose inside/outside decision is checked
    //! against the generalized winding number of the input; any disagreement and the stage
    //! returns its input unchanged, flagged unresolved. 0 = no check.
    std::size_t verify_samples = 64;
    //! Round the new vertices (intersection points) to float32-representable doubles, choosing
    //! among the neighbouring floats one that creates no intersection or degenerate facet, so a
    //! float32 STL of the result is as clean as the double surface. Input vertices never move.
    //! Applied only when every input coordinate is float32-representable (STL input), or with
    //! round_inputs_to_float.
    bool round_to_float = true;
    //! With round_to_float: the output will be stored in float32 (the CLI sets it for STL
    //! output), so also round and check every input vertex float32 cannot hold -- all points of a
    //! double input (OBJ, OFF, PLY), points earlier stages made (hole fills, moved nodes).
    //! Vertices that are float32 already never move.
    bool round_inputs_to_float = false;
    //! With float32 rounding: where the rounded union still has crossing facets, the union is
    //! taken again of the rounded surface (its points then never move; only the few new points
    //! of the new cuts are rounded), up to this many times, each pass kept only if it leaves
    //! fewer bad facets (count "rounding_reunions"). 0 = never.
    int rounding_reunions = 2;
    //! Also check the whole output for self-intersections and degenerate facets, exactly, on the
    //! coordinates as returned (facets with a new vertex are always checked: only they can be
    //! wrong); what is found is flagged "unresolved_facet".
    bool verify_output = false;
    //! Session 16, a bound on the exact arrangement's work, checked after the broad phase and the
    //! filtered pair tests and before any exact construction (under a second on 3 000 facets).
    //! Facets of a real assembly meet along curves: the corpus' densest model has 5.0 meeting
    //! pairs per facet of the arrangement, most well under 2. A soup whose vertex indices were
    //! scrambled (long random facets, each crossing hundreds of others) has 30 to 120, and its
    //! union runs for minutes to hours: the constraint segments on a cut facet cross each other
    //! (80 such facets at 11.5 pairs per facet already take 6 s, 320 at 46 take 165 s). Where the
    //! meeting pairs exceed max_pairs_per_facet per facet, the union is not attempted: the stage
    //! returns its input unchanged, all_fixed false, counts failed and pair_bound_exceeded (1),
    //! meeting_pairs, arrangement_facets, pairs_per_facet, most_pairs_of_a_facet,
    //! max_pairs_per_facet, a warning with the figures, and flags the facets that meet others as
    //! "unresolved_facet". The bound applies to the first union pass only (not to the second cap
    //! orientation nor to the re-unions of the rounded surface), not to use_cgal_autorefine.
    //! 0 = no bound (docs/intersections.md, session 16).
    double max_pairs_per_facet = 12.0;
    //! Use CGAL 5.5's experimental autorefinement (the stage before the arrangement) instead of
    //! the exact arrangement; it is also the fallback if the arrangement throws.
    bool use_cgal_autorefine = false;
};

struct IntersectionResult
{
    //! One closed, oriented surface per connected solid; `part` = the input part each facet came
    //! from, `source_facet` = the input facet it is a piece of.
    IndexedSoup surface;
    //! Flagged: "intersection_curve" (vertex polylines in the output, via offsets; closed loops
    //! repeat their first vertex), "part_pair" (Part ids, two per pair: the parts that met;
    //! shell ids when a single-part input was split into shells), "unresolved_facet" (output
    //! facets that still intersect; only when some intersection could not be removed),
    //! "open_shell_crossing" (Facet ids, two per pair: crossing pairs where a facet of an open
    //! shell, passed through unresolved, takes part; only when there are any).
    //! Changed: "cut_facet" (output facets that are pieces of a cut input facet).
    //! Counts: input_facets, degenerate_dropped, parts, shells, intersecting_pairs,
    //! facets_cut, intersection_edges, curves, pieces_removed_inside, shells_removed_inside,
    //! flips, output_facets, all_fixed (1/0), part_by_part (1 when the fallback ran),
    //! verified_samples, verify_mismatches, seconds_prepare/refine/classify/output.
    //! The exact arrangement adds: method_arrangement, intersecting_facet_pairs, new_vertices,
    //! coincident_groups, patches, ray_retries, unresolved_patches, unresolved_facets,
    //! open_shells_untouched, open_facets_untouched, nonmanifold_edges_by_contact, float_input,
    //! rounded_to_float, rounded_to_other_float, kept_double, seconds_intersect/rounding,
    //! step6_slivers_before/after, step6_collapses, step6_flips, step6_reverted,
    //! rounding_reunions (second union passes of the rounded surface that were kept),
    //! open_shell_crossing_pairs, pairs_per_facet (facet pairs that meet, by the filtered tests,
    //! per facet of the arrangement: what max_pairs_per_facet bounds);
    //! arrangement_failed when it threw and the CGAL method ran instead.
    StageReport report;
    //! Input facet id per output facet (same as surface.source_facet, before source_of()).
    std::vector<std::uint32_t> input_facet;
    bool all_fixed = true; //!< false if some self-intersections could not be removed
};

//! \brief Computes the union of the parts of \p input. Pure: \p input is not modified.
//! \pre \p input is closed (or nearly) and consistently oriented, outward. Degenerate facets
//! (zero area) are dropped first and counted; nothing else is removed unless it is inside.
//! \throw InvalidInput if a triangle refers to a vertex out of range.
//! \throw Cancelled on a stop request (checked between phases and while cutting).
IntersectionResult remove_intersections(const IndexedSoup& input,
                                        const IntersectionOptions& options = {},
                                        Progress& progress = no_progress());

} // namespace engine
