#pragma once
//! \file advancing_front.h
//! \brief Direct surface triangulation by the advancing-front method on the repaired STL as
//! background grid (Ito & Nakahashi 2002 §2; Nakahashi & Sharov 1995): feature curves are
//! discretised first (∫ds/h, shared nodes ⇒ conforming patches), then each patch is filled by
//! a front whose new points are projected onto the background facets of that patch, then the
//! mesh is improved by edge swaps and smoothing with re-projection. See docs/mesher.md.
#include <cstdint>
#include <mutex>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/features/detect_features.h"
#include "engine/mesher/mesh_quality.h"
#include "engine/mesher/remesh.h"
#include "engine/mesher/size_field.h"

namespace engine {

//! A copy of the growing mesh that a viewer thread can draw while the mesher runs.
class MeshSnapshot
{
public:
    //! Called by the mesher (every few thousand triangles and at the end).
    void publish(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles);
    //! The latest copy; \p revision is bumped at each publish().
    IndexedSoup take(std::uint64_t* revision = nullptr) const;
    std::uint64_t revision() const;

private:
    mutable std::mutex mutex_;
    IndexedSoup mesh_;
    std::uint64_t revision_ = 0;
};

struct MeshOptions
{
    FeatureOptions features;
    SizeOptions size;
    //! Passes of edge swaps (max-min angle, never across a feature curve).
    int swap_passes = 4;
    //! Passes of smoothing with re-projection (nodes on curves slide along them, corners stay).
    int smoothing_passes = 4;
    //! The split passes of the improvement phase also split a swappable edge longer than this
    //! many times h at its ends, in any triangle (session 19: a front that took an existing node
    //! two sizes away left 3.5-long triangles on plate_holes' hole walls, where h is 1.9, and its
    //! Hausdorff distance). 0 = only the triangles below 30° are split. The split passes' own
    //! test still applies (longest edge > 1.3 h or > 1.5 × the shortest), so a factor below 1.3
    //! acts as 1.3 on triangles that are not slender. A split may leave triangles down to 20°
    //! (split_ok) for the swaps and smoothing after it.
    double split_long_factor = 1.6;
    //! Curve segments the curve tolerance forces short (session 20): where two consecutive
    //! fixed nodes of a curve (corners, ends, nodes pinned at polyline kinks) lie closer than
    //! this many times h at them, the size around that segment is lowered to its length and
    //! graded at short_segment_gradation, and the curves are discretised again with it. Without
    //! it the triangles on such a segment get the size of the field around it and an angle of
    //! ~length/h at their apex (the PLA symbol's 0.4-high walls: 36 of its 60 triangles below
    //! 30°). Segments shorter than a quarter of h_min are left alone (no size can mesh those well
    //! at a reasonable cost). 0 = off.
    double short_segment_factor = 0.5;
    double short_segment_gradation = 0.5;
    //! Rounds of the clean-up after the swap and smoothing passes, aimed at the triangles below
    //! 30° (edge collapses, curve nodes searched along their curve, swaps, smoothing; see
    //! docs/mesher.md, session 6). 0 = the improvement phase of session 5.
    int cleanup_passes = 3;
    //! Clean-up rounds: a curve edge under a triangle below 30° is split when it is 1.5 to this
    //! many times as long as the triangle's height over it (a strip between two curves, a cap on
    //! a long curve segment). Narrower strips get no better from a split per round (tried up to
    //! 40: more triangles, a smaller share at 30°).
    double cleanup_split_ratio = 10.0;
    //! Per patch: rounds of "remove a layer around the stuck front, reduce h, retry".
    int max_recoveries = 6;
    //! Where the finished mesh has crossing triangles (not more than 2 % of them), mesh again
    //! (at most this many times, each retry within twice the first round's work, counted in the
    //! mesher's stop checks so the result does not depend on the machine) with smaller sizes
    //! around them (half the pair's longest edge, then half of min(edge, target size), graded)
    //! and keep the round with the fewest crossing pairs + edges not shared by two triangles.
    int crossing_retries = 2;
    //! After the retries, a local pass on the crossing pairs left: interior vertices moved onto
    //! the background of their patch and interior edges swapped, each change kept only if the
    //! triangles it touches cross fewer others (exact test) with no angle made worse than
    //! min(before, 20°). Needs crossing_retries > 0 (it runs on the crossing check's pairs);
    //! skipped where more than 2 % of the triangles (at least 64 pairs) cross, as the retries are.
    bool untangle = true;
    //! After the retries and the untangle pass, where the kept mesh still has crossing pairs
    //! or edges not shared by two triangles (folds alone: no, TetGen accepts most) and the
    //! background has none of them: remesh
    //! the whole background by local operations that are each checked exactly (remesh.h) and
    //! take that result if it is clean (report: remesh_used, remesh_seconds, a warning). Needs
    //! crossing_retries > 0 (it runs on the crossing check's result).
    bool remesh_fallback = true;
    //! A front triangle (and a checked ear or fan) must not cross the triangles of the patches
    //! meshed before its own (exact test): two patches close together, or meeting at an acute
    //! angle, are otherwise meshed blind to each other.
    bool check_other_patches = true;
    //! Ears, front triangles with an existing node and edge swaps must stay on their patch:
    //! refused are an ear of three curve nodes facing away from the patch's background, a new
    //! edge between two curve nodes whose midpoint lies on another patch, and a triangle with a
    //! curve node whose centroid is nearer another patch than its own. Else a patch that goes
    //! around a ledge narrower than h (a wall above it and a face below it, one patch) closes
    //! across the ledge, over the ledge's triangles (sl1s bed, thingi10k/771610; session 11).
    bool check_off_patch = true;
    //! The improvement phase (swaps, smoothing, splits, collapses) keeps a change only if its new
    //! triangles cross (exact test, against every patch's triangles near them) no more triangles
    //! than the ones they replace: the swaps and smoothing otherwise add crossing pairs next to
    //! fills and thin parts (docs/mesher.md, session 12).
    bool check_improvement = true;
    //! An edge's first two tries refuse a front triangle on an existing node whose new edge joins
    //! two curve nodes that are both front neighbours of one corner (the usual way a front closes
    //! a corner). Off: on trimesh/suzanne.ply (and .stl) it leaves no crossing pair after the
    //! retries, but it changes most CAD outputs (up to 13 % more triangles) and makes
    //! thingi10k/73342 worse; see docs/mesher.md, session 12.
    bool refuse_corner_chords = false;
    //! Round every output position to a float32 value before the crossing check, so the
    //! check (and the retries, and the quality report) see the mesh a float32 STL holds: a
    //! double mesh free of crossings can cross once written (trimesh/rabbit at diagonal/40: 0
    //! pairs in double, 6 in the float32 file that TetGen then refused). Float32 values are
    //! written exactly by every writer, so it is on by default (the viewer exports after
    //! meshing, to any format); the CLI turns it off for formats that hold doubles.
    bool round_to_float = true;
    //! With round_to_float (session 14): a vertex whose nearest float makes a triangle around it
    //! cross another or collapse takes another float around its double position (up to two
    //! spacings per axis) where that leaves fewer such triangles; sheets closer than the float
    //! spacing (a flap lying back on its neighbour) crossed only once rounded. A mesh clean at
    //! the nearest floats is rounded as without it. false = every vertex to its nearest float.
    bool round_to_float_search = true;
    //! Refuse (InvalidInput, before any curve or front work) when the size field asks for more
    //! than this many triangles (Σ facet area / (√3/4 · h²) with h the largest size at the
    //! facet's corners, plus the curve nodes Σ length / h; an estimate on the low side, report
    //! count `expected_triangles`): a size absurdly small for the model
    //! (or a model absurdly large for the size, e.g. a stray vertex at 1e11 in a file of unit
    //! size) gets a clear message instead of hours of work and memory exhaustion. 2e7 triangles
    //! is ~200 s of meshing and a few GB here. 0 = no limit.
    double max_triangles = 2e7;
    //! Per patch: front steps allowed per expected triangle (facet area / local h²; plus the same
    //! per initial front edge). Running out ends the patch (ear clipping) with a warning and
    //! the flagged set "front_budget_exhausted": the front never runs unbounded.
    double front_budget = 64.0;
    //! An existing front node is taken before a new point only if its triangle has a smallest
    //! angle of at least this (degrees) and is at least 80 % as good as the new point's (a front
    //! neighbour closing a front angle below 75° always is). 30 gives far fewer angles below
    //! 30° on CAD models (fandisk: 198 -> 7 of ~10 k) but lets fronts run over each other on
    //! some organic meshes (libigl/camelhead: 28 k -> 160 k triangles and holes), so it is off.
    double prefer_existing_min_angle_degrees = 0.0;
    //! Session 12: snapping to background vertices. An interior node within snap_reach × its
    //! size of a background vertex on no feature (a crease junction or bump of a coarse
    //! tessellation) that lies farther than the curve tolerance from the node's triangles moves
    //! onto it (the vertices farthest off first) if its triangles face their reference within
    //! 60°, the way there stays on the patch and the ring then lies nearer the surface: once
    //! before the clean-up rounds (no angle below 25° that was not there; the node is then
    //! pinned, the rounds repair its ring) and once at the end (no new angle below 30°). Such
    //! vertices hold the surface-to-mesh maximum of most corpus models above 0.1 % of the
    //! diagonal (trimesh/rabbit at diagonal/40, crease floor off: 0.187 -> 0.128 %). 0 = off.
    double snap_reach = 0.8;
    //! Session 15: inserting background vertices. After each snap pass, a background vertex on
    //! no feature that still lies farther than insert_min_error × the curve tolerance from the
    //! mesh (no movable node within the snap's reach: curve nodes, pinned nodes, another patch,
    //! farther than snap_reach × h) becomes a new pinned node: the triangle of its patch it
    //! projects into (or the edge, near one) is split there, the new node's ring improved by
    //! edge swaps (never across a curve) and its free neighbours smoothed. Kept only if the
    //! changed triangles face their reference, cross no more triangles (the improvement guard),
    //! follow the surface better and leave no angle below what the snap pass accepts at that
    //! point (25° before the clean-up rounds, 30° at the end); else undone. Report count
    //! `inserted_background_vertices`.
    bool insert_background_vertices = true;
    //! Rounds of smoothing of the free nodes around an inserted one (each followed by the swaps).
    int insert_smoothing = 2;
    //! The insertion serves vertices farther than this × the curve tolerance (the snap's
    //! threshold, 1e-4 of the diagonal by default) from the mesh: 5e-4, half the 0.1 %.
    //! At 1 (the snap's), organic backgrounds whose mesh is as fine as their facets got
    //! thousands of insertions for no gain (libigl/camelhead: 2 513, +19 % triangles, 172 of
    //! 32 710 below 30°, i.e. under 99.5 % at 30° or more, Hausdorff unchanged at 0.205 %);
    //! at 5 it keeps the gains (rabbit, teapot, hourglass, sl1s bed, busted) with 59 there.
    double insert_min_error = 5.0;
    //! Compute the quality report (Hausdorff included) at the end.
    bool quality = true;
    bool hausdorff = true;
    //! Options of the remesh fallback (its round_to_float is taken from this struct's).
    RemeshOptions remesh;
    MeshSnapshot* snapshot = nullptr; //!< optional, not owned
};

struct MeshResult
{
    //! The new mesh: part per facet is the background part of its patch, source_facet the
    //! background facet nearest to the facet's centroid at creation.
    IndexedSoup surface;
    std::vector<std::uint32_t> patch_of_facet;
    std::vector<std::uint8_t> vertex_kind; //!< 0 inside a patch, 1 on a feature curve, 2 corner
    std::vector<double> vertex_h;          //!< target size at each output vertex
    //! Output edges that discretise feature curves (vertex pairs, v0 < v1).
    std::vector<std::pair<std::uint32_t, std::uint32_t>> feature_edges;
    Features features;
    SizeField size;
    MeshQuality quality;
    //! stage "advancing_front". counts: triangles, vertices, per-phase seconds (seconds_*),
    //! triangles_per_second, recoveries, fallback_fills, swaps, quality figures. flagged:
    //! stuck_front (edges of the output where a front got stuck), fallback_fill (facets made by
    //! the last-resort ear clipping), min_angle_below_15. warnings: one line per stuck patch.
    StageReport report;
};

//! \brief Meshes \p background (closed or open, manifold or not: non-manifold edges become
//! features). Detects features with options.features. Pure; works out of place.
//! \throw InvalidInput on a triangle referring to a missing vertex or non-finite options.
//! \throw Cancelled on a stop request (checked at least every few hundred front steps).
MeshResult mesh_surface(const IndexedSoup& background, const MeshOptions& options = {},
                        Progress& progress = no_progress());

//! As above with features the caller has edited (edit_features()).
MeshResult mesh_surface(const IndexedSoup& background, const Features& features,
                        const MeshOptions& options = {}, Progress& progress = no_progress());

} // namespace engine
