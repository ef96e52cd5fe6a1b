#pragma once
//! \file size_field.h
//! \brief Target edge length h over the background surface, stored at its vertices and
//! interpolated linearly over its facets: uniform h, surface curvature (from vertex normals
//! inside patches, so long thin CAD facets add no noise and features add no false curvature),
//! feature-curve curvature and length, min/max clamps and a gradation limit.
#include <cstdint>
#include <vector>

#include "engine/core/incidence.h"
#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/features/detect_features.h"

namespace engine {

struct SizeOptions
{
    //! Target edge length; <= 0 means 2 % of the bounding-box diagonal.
    double h = 0.0;
    //! Smallest size curvature may ask for; <= 0 means h / 10.
    double h_min = 0.0;
    //! Largest size; <= 0 means h.
    double h_max = 0.0;
    //! Curvature sizing: the centre of a triangle of size h on a sphere of radius R lies about
    //! h²/(6R) below it, so h <= sqrt(6 R tol) keeps the deviation below tol. tol = chord_tolerance × diagonal;
    //! 3e-4 (with the crease rule 5 tol / θ) keeps the two-sided Hausdorff distance near or
    //! under the 0.1 % on the corpus CAD parts (plate_holes 0.097 %, flange 0.053 %).
    //! 0 = off.
    double chord_tolerance = 3e-4;
    //! Floor of the crease rule h <= 5 tol / θ: min(0.3 h, crease_floor_factor × tol / θ).
    //! The plain 0.3 h floor (kept for tiny letter and chamfer patches) leaves a crease just
    //! under the feature angle 0.054 h off the mesh (0.135 % of the diagonal at h = diagonal/40:
    //! admesh/hourglass, conveyor-basic, thingi10k/100827); a floor in tol / θ keeps the
    //! deviation in tol wherever h_min allows. Only where both facets are wider across the
    //! crease than crease_floor_factor × tol / θ (over a narrower facet a triangle leaves the
    //! fold by ~its width·θ: thingi10k/61459's needle fans went 34 k -> 122 k triangles
    //! without this condition). 0 = the plain 0.3 h floor.
    double crease_floor_factor = 9.0;
    //! Optional cap of h at R / elements_per_radian (Netgen's "curvature safety"); 0 = off.
    double elements_per_radian = 0.0;
    //! Apply the same rules to the curvature of the feature curves (hole rims on flat faces).
    bool curve_curvature = true;
    //! With curve_curvature (session 15): a corner where exactly two curves end, turning by no
    //! more than 60° and next to a curved part (a neighbour along them turns by 5° or more), gets
    //! the size of that turn too: a fillet cut short by a 45° corner (gearwheel.bin's lightening
    //! holes; at h = 1 the wall's triangles cut the fillet by 0.136 % of the diagonal without).
    bool corner_curvature = true;
    //! A feature curve gets at least this many segments (a small hole is not a triangle).
    int min_segments_closed_curve = 6;
    //! Narrow patches: h <= narrow_factor × the distance across the patch between facing
    //! boundary edges (a gear tooth's flank, a slot). 0 = off.
    double narrow_factor = 1.0;
    //! Smallest size the narrow rule may ask for, when below h_min; <= 0 means h_min. (For a
    //! strip narrower than h_min: h / 100 lifts thingi10k/1004825 from 99.40 % to 99.9 % of
    //! the triangles at 30° or more at diagonal/40.)
    double narrow_h_min = 0.0;
    //! Strips too thin to mesh across (session 10): the narrow rule skips a facing boundary
    //! edge closer than narrow_wiggle_width × h_min that the patch boundary reaches from the
    //! vertex within narrow_wiggle_factor × their distance (the end of a strip, a needle fan's
    //! zigzag). At h_min such a strip gets slivers anyway, only more of them (thingi10k/61459:
    //! 0.003–0.019 wide chamfer strips at h_min 0.21). 0 = off.
    double narrow_wiggle_factor = 4.0;
    double narrow_wiggle_width = 0.2;
    //! Gradation: h(x) <= h(y) + gradation·|x − y| (Dijkstra over the background edges).
    double gradation = 0.3;
    //! Feature curves are followed to within curve_tolerance × diagonal: where a chord of the
    //! discretised curve leaves the input polyline by more, the farthest polyline vertex becomes
    //! a node (a kink below the corner angle, a letter's outline). Applies to uniform sizing
    //! too. 0 = off.
    double curve_tolerance = 1e-4;
};

struct SizeField
{
    std::vector<double> vertex_h; //!< per background vertex
    double h = 0.0, h_min = 0.0, h_max = 0.0;
    //! Absolute distance a discretised feature curve may stray from its polyline (0 = no limit).
    double curve_tolerance = 0.0;
    //! counts: h, h_min, h_max, vertex_h_min, vertex_h_mean, curvature_limited_vertices.
    StageReport report;

    //! h at the point with barycentric coordinates (u, v, w) in facet \p t.
    double at(const Tri& t, double u, double v, double w) const
    {
        return u * vertex_h[t[0]] + v * vertex_h[t[1]] + w * vertex_h[t[2]];
    }
};

//! \brief Computes the size field of \p surface with \p features. Pure.
//! \throw InvalidInput if the features are not those of \p surface or options are not finite.
//! \throw Cancelled.
SizeField compute_size_field(const IndexedSoup& surface, const Features& features,
                             const SizeOptions& options = {}, Progress& progress = no_progress());

//! As above with the vertex → corner incidence of \p surface already built (the mesher builds
//! it once and shares it). \throw InvalidInput also if \p incidence is not that of \p surface.
SizeField compute_size_field(const IndexedSoup& surface, const Features& features,
                             const VertexIncidence& incidence, const SizeOptions& options = {},
                             Progress& progress = no_progress());

//! "Uniform" sizing: h everywhere except where the geometry cannot be meshed at h at all:
//! radii below 1.5 h (at least ~9 elements around a hole, elements_per_radian = 1.5) and
//! patches narrower than h, graded from there (0.3). Chord tolerance is off.
SizeOptions uniform_size(double h);

} // namespace engine
