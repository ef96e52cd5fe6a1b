#pragma once
//! \file remesh.h
//! \brief Intersection-safe isotropic remeshing of a surface by local operations (Botsch &
//! Kobbelt 2004, "A remeshing approach to multiresolution modeling"), driven by a SizeField:
//! edges longer than 4/3 h split, shorter than 4/5 h collapsed, edges flipped to raise the
//! smallest angle, vertices moved tangentially and projected back onto the background, then an
//! angle-driven clean-up. Feature edges stay features. Every operation that moves geometry is
//! kept only if the triangles it changes cross no other triangle (exact test), flip no normal,
//! are not degenerate and keep the mesh manifold, so a clean background gives a clean result.
//! The mesher's fallback where the advancing front leaves crossings (see docs/mesher.md).
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/features/detect_features.h"
#include "engine/mesher/size_field.h"

namespace engine {

struct RemeshOptions
{
    //! Rounds of split / collapse / flip / smoothing (Botsch & Kobbelt use 5 to 10).
    int iterations = 5;
    //! Smoothing sweeps per round (tangential relaxation, then projection on the background).
    int smoothing_steps = 1;
    //! Rounds of the angle-driven clean-up at the end: flips, collapses and moves aimed at
    //! triangles below 30°, each kept only if it leaves no more triangles below 30° around it
    //! and either fewer (the smallest angle not lower) or a larger smallest angle. Stops
    //! earlier when nothing changes or 3 rounds in a row leave as many below 30° (was 4
    //! rounds of max-min before session 13).
    int cleanup_passes = 30;
    //! Clean-up: the longest edge of a triangle below 30° is split when it is 1.5 to this many
    //! times the triangle's height over it (as MeshOptions::cleanup_split_ratio); at most one
    //! such split per 20 triangles.
    double cleanup_split_ratio = 10.0;
    //! An edge longer than split_ratio × h is split, one shorter than collapse_ratio × h is
    //! collapsed (unless that makes an edge longer than split_ratio × h).
    double split_ratio = 4.0 / 3.0;
    double collapse_ratio = 4.0 / 5.0;
    //! A collapse or flip may move the surface by at most this fraction of the bounding-box
    //! diagonal (distance of the removed vertex / the old edge from the new triangles).
    double max_deviation = 3e-4;
    //! A changed triangle's normal may turn by at most this much (degrees) in one operation.
    double max_normal_turn_degrees = 40.0;
    //! Round every new position to float32 (as MeshOptions::round_to_float): the result stays
    //! clean once written as float32. Positions that cannot be rounded cleanly stay double.
    bool round_to_float = true;
    //! Work bound: at most this many exact triangle-pair tests (an exhaustive scan counts as
    //! 1/16 per triangle scanned, and so does each triangle a grid query hands a crossing check)
    //! per triangle the size field asks for; past it nothing is
    //! returned (count work_budget_exhausted, a warning), so the call ends in bounded time on any
    //! machine (trimesh/cycloidal ran > 600 s without it; with 600 it gave up after 277 s, where
    //! a plate with a hole needed 225 per triangle, thingi10k/73342 138, the TriLAB bed 178:
    //! session 13's figures, exact tests only; charging the queried triangles adds up to 24 % to
    //! the runs that finish and ends cycloidal after 252 s, session 17). 0 = unbounded.
    //! With a budget, the splits are also capped at 16 × the expected triangles + 65536 (checked
    //! before each split sweep; counts work_budget_exhausted and triangle_cap_exhausted): the
    //! splits of a needle's long diagonals triple its triangles per sweep (session 15). The
    //! fallback's runs that finish use at most ~4 × the expected triangles (triangle_slots:
    //! TriLAB's bed 4.1, beetle 2.9, 73342 3.1, suzanne 2.3); 64 × let the fuzz spike at h = 0.2
    //! hold 5.9 GB (session 17).
    double work_budget = 600.0;
};

struct RemeshResult
{
    //! part per facet is that of its background patch, source_facet the background facet
    //! nearest to its centroid.
    IndexedSoup surface;
    std::vector<std::uint32_t> patch_of_facet; //!< the background patch (Features::patch_of_facet)
    std::vector<std::uint8_t> vertex_kind;     //!< 0 inside a patch, 1 on a feature curve, 2 corner
    std::vector<double> vertex_h;              //!< target size at each output vertex
    //! Output edges on background feature curves (vertex pairs, v0 < v1, sorted).
    std::vector<std::pair<std::uint32_t, std::uint32_t>> feature_edges;
    //! stage "remesh". counts: triangles, vertices, splits, collapses, flips, moves,
    //! refused_crossing (operations refused by the exact test), kept_double (vertices left
    //! unrounded), crossing_pairs (by position: vertices at one point count as shared),
    //! crossing_pairs_by_id, not_two_edges, folds, folds_off_features (the final exact check),
    //! min_angle_below_30, seconds, triangles_per_second; background_folds (background edges
    //! whose two facets fold back within 1°), fold_splits_rounded / fold_splits_refused (splits
    //! near such a fold, whose node is rounded to float32 at once and checked). work,
    //! work_budget, exhaustive_queries, candidates (triangles the crossing checks' grid queries
    //! handed over), triangle_slots (triangles made, dead ones included) and the operation counts
    //! are also set when the work budget stops the run (work_budget_exhausted). flagged: self_intersecting (facets of
    //! crossing pairs left, expected empty when the background is clean), min_angle_below_30.
    StageReport report;
};

//! \brief Remeshes \p background to the sizes of \p size, starting from its own triangles.
//! Pure; works out of place. Edges of \p background with more or fewer than two facets are
//! features (never flipped or collapsed across). If \p background has no crossing pairs, the
//! result has none (checked at the end with intersect::self_intersections; the report counts).
//! \pre \p features and \p size are those of \p background (detect_features, compute_size_field).
//! \throw InvalidInput if they are not, or a triangle refers to a missing vertex.
//! \throw Cancelled on a stop request (checked between sweeps).
RemeshResult remesh_surface(const IndexedSoup& background, const Features& features,
                            const SizeField& size, const RemeshOptions& options = {},
                            Progress& progress = no_progress());

} // namespace engine
