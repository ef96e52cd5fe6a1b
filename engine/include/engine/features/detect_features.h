#pragma once
//! \file detect_features.h
//! \brief Geometric features of a repaired surface (paper §2, its ref. 3): ridge, boundary,
//! non-manifold and part-boundary edges, corners, the feature graph (polyline curves between
//! corners, as background vertex ids) and the patches they bound. The mesher's initial fronts.
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/edges.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct FeatureOptions
{
    //! Start threshold: an edge whose facet normals differ by more than this is a ridge (deg).
    //! 35° sits between the 30° dihedral of a 12-sided cylinder (not a feature) and the 45° of
    //! an octagonal prism's edges (a feature).
    double feature_angle_degrees = 35.0;
    //! Continue threshold (hysteresis): an edge above this angle that prolongs a ridge (turns
    //! by less than continue_turn_degrees) is a ridge too, so fading creases are not cut up.
    double continue_angle_degrees = 20.0;
    double continue_turn_degrees = 25.0;
    //! Wide creases (session 19): an edge whose facets meet at more than this angle (deg), below
    //! the feature angle, is a ridge too where the plane of each of its two facets goes on for
    //! at least wide_crease_width_fraction of the bounding-box diagonal away from it: a CAD edge
    //! between two flat faces (the 32° edges in the engraved 20 mm cube's Y, which the mesh cut
    //! across, 0.05 % of the diagonal off). The facets of a tessellated cylinder or a scan are
    //! narrower than that (bunny: at most 1.7 %), so they stay smooth. 0 = off.
    double wide_crease_angle_degrees = 25.0;
    double wide_crease_width_fraction = 0.025;
    //! A feature vertex with two feature edges turning by more than this is a corner (deg).
    double corner_angle_degrees = 40.0;
    //! Edges between facets of different `part` ids are features.
    bool part_boundaries = true;
    //! A patch whose mean width (2·area/perimeter) is below this fraction of the bounding-box
    //! diagonal is a sliver (a strip between two ridges left by a T-junction repair, a one-facet
    //! fin): it is merged into its largest neighbour by dropping the plain ridge edges between
    //! them (reported as changed: sliver_patch, sliver_ridge_edge). Its curves would otherwise
    //! force mesh nodes far closer than h on both sides. 0 = keep every patch.
    double sliver_width_fraction = 5e-4;
    //! Needle facets (session 10): a facet whose smallest altitude (2·area / longest edge) is
    //! below this fraction of the bounding-box diagonal has a normal that is mostly rounding
    //! noise (thingi10k/61459: needles 30 long and 1e-5 wide, on coordinates of 5 decimals).
    //! The dihedral angle across such a fan is measured between the facets on its two sides
    //! (crossing the needles through their long edges), given to one end edge of the fan, and
    //! the edges inside the fan are smooth. 0 = off (every facet's own normal): the default,
    //! since with 1e-5 it made thingi10k/61459 and 61460 worse (docs/mesher.md, session 10).
    double needle_height_fraction = 0.0;
    //! Strips hanging off a patch (session 10): the components of facets joined across smooth
    //! edges at least this fraction of the diagonal long; one narrower than the sliver width
    //! (and long) has its shorter smooth border edges made plain ridges, so the sliver merge
    //! joins it across its long side (reported as changed: strip_cut_edge). 0 = off.
    double strip_cut_fraction = 1e-3;
    //! Strips of thin facets (session 12): in that search a facet whose height (2·area / longest
    //! edge) is below this fraction of the sliver width is never joined to an ordinary facet, so
    //! a strip of caps is found even where long smooth edges join it to the face at its ends
    //! (PrusaSlicer's BIBO bed: the seam where two stacked boxes' walls, 1 float ulp apart, meet
    //! is a strip of caps 7.6e-6 wide in the plane of the floor; its curves were meshed with 821
    //! triangles below 1°). 0 = off (session 10's search, by edge length only).
    double strip_thin_facet_fraction = 1e-4;
    //! Tips of thin cones (session 13): a vertex on no feature whose facet angles sum to less
    //! than this (degrees; a flat point has 360) is a point the surface ends in, though its
    //! creases are below the feature angle (thingi10k/1004825: 9° cones, 76° at the tip). Two
    //! of its edges about opposite each other are made features (feature_apex) and followed
    //! over the smoothest way on to a feature vertex, so the tip is a corner between two
    //! patches: the mesh has a node there. Nothing is marked unless both ways arrive within
    //! apex_walk_steps edges. 0 = off.
    double apex_angle_sum_degrees = 120.0;
    int apex_walk_steps = 64;
};

//! Why an edge is a feature (bit mask; 0 = not a feature).
enum FeatureBits : std::uint8_t
{
    feature_ridge = 1,
    feature_boundary = 2,       //!< one facet
    feature_nonmanifold = 4,    //!< more than two facets
    feature_part = 8,           //!< facets of different parts
    feature_inconsistent = 16,  //!< two facets traversing it the same way
    feature_user = 32,          //!< added by edit_features()
    feature_apex = 64,          //!< a cut from the tip of a thin cone to a feature
};

//! A polyline of feature edges from corner to corner (closed loops repeat their first vertex).
struct FeatureCurve
{
    std::vector<std::uint32_t> vertices; //!< background vertex ids, >= 2
    std::vector<std::uint32_t> edges;    //!< edge ids (into Features::edges), vertices.size()-1
    bool closed = false;                 //!< a loop without a corner: front() == back()
};

struct Features
{
    EdgeTable edges;                      //!< edge table of the background surface
    std::vector<std::uint8_t> feature;    //!< per edge: FeatureBits, 0 = smooth
    std::vector<std::uint8_t> suppressed; //!< per edge: 1 = removed by the user, never a ridge
    //! per edge: angle between facet normals (0 if n/a); for an edge of a needle fan, the angle
    //! between the facets on the fan's two sides at one end edge and 0 on the others.
    std::vector<float> dihedral_degrees;
    //! per facet: 1 = needle (see FeatureOptions::needle_height_fraction). Empty = none.
    std::vector<std::uint8_t> needle;
    //! per facet: the facet whose normal stands for it: itself, or for a needle the first
    //! non-needle facet of the same patch across its fan (invalid_id if there is none). Empty =
    //! every facet itself.
    std::vector<std::uint32_t> normal_facet;
    std::vector<std::uint8_t> corner;     //!< per vertex: 1 = corner of the feature graph
    std::vector<FeatureCurve> curves;
    std::vector<std::uint32_t> curve_of_edge; //!< per edge: curve id or invalid_id
    std::vector<std::uint32_t> patch_of_facet;
    std::size_t patch_count = 0;
    //! flagged: ridge_edge, boundary_edge, nonmanifold_edge, part_boundary_edge (vertex pairs),
    //! corner (vertices), feature_curve (vertex lists, one item per curve), patch (facet lists).
    //! counts: feature_edges, ridges, corners, curves, closed_curves, patches, smooth_patches.
    StageReport report;

    bool is_feature(std::size_t edge) const { return feature[edge] != 0; }
};

//! \brief Detects the features of \p surface. Pure. Non-manifold, boundary and inconsistent
//! edges are features (never an error); degenerate facets have no normal and add no ridge.
//! \throw InvalidInput if a triangle refers to a vertex out of range. \throw Cancelled.
Features detect_features(const IndexedSoup& surface, const FeatureOptions& options = {},
                         Progress& progress = no_progress());

//! A user edit of the feature set (the viewer's add/remove tools).
struct FeatureEdit
{
    std::vector<std::pair<std::uint32_t, std::uint32_t>> add_edges;    //!< vertex pairs
    std::vector<std::pair<std::uint32_t, std::uint32_t>> remove_edges; //!< vertex pairs
    std::vector<std::uint32_t> remove_curves;                          //!< curve ids of \p before
    std::vector<std::uint32_t> add_curves; //!< curve ids of \p before to re-add (undo)
};

//! \brief Applies \p edit to \p before and rebuilds corners, curves and patches. Pure.
//! Boundary and non-manifold edges cannot be removed (the mesher needs them): they are kept
//! and a warning says so; a pair that is no edge of the surface is a warning too.
//! report.stage = "edit_features"; changed: added_feature_edge, removed_feature_edge.
Features edit_features(const IndexedSoup& surface, const Features& before, const FeatureEdit& edit,
                       const FeatureOptions& options = {});

//! Id of the edge (v0, v1) in \p edges (either order), or invalid_id.
std::uint32_t find_edge(const EdgeTable& edges, std::uint32_t v0, std::uint32_t v1);

} // namespace engine
