#pragma once
//! \file mesh_quality.h
//! \brief Quality of a surface mesh against its background surface: angle and radius-ratio
//! histograms, edge length / h, approximate two-sided Hausdorff distance, closedness.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine {

struct QualityOptions
{
    double h = 0.0;                             //!< uniform target size (edge/h statistics)
    const std::vector<double>* vertex_h = nullptr; //!< or a target size per mesh vertex
    bool hausdorff = true;
    bool self_intersections = true; //!< exact pairwise test of the triangles (box tree)
    //! The crossing pairs of this mesh when the caller has already found them (the mesher's
    //! retry check): used instead of testing again. Not owned.
    const std::vector<std::pair<std::uint32_t, std::uint32_t>>* known_self_intersections = nullptr;
};

struct MeshQuality
{
    std::size_t triangles = 0;
    double min_angle = 0.0, max_angle = 0.0; //!< degrees, over all triangles
    std::size_t min_angle_below_30 = 0, min_angle_below_15 = 0;
    double radius_ratio_mean = 0.0, radius_ratio_min = 0.0; //!< 2r/R, 1 = equilateral
    std::array<std::size_t, 12> min_angle_histogram{};      //!< 5° bins, [0,5) .. [55,60]
    std::array<std::size_t, 12> max_angle_histogram{};      //!< 10° bins, [60,70) .. [170,180]
    std::array<std::size_t, 10> radius_ratio_histogram{};   //!< 0.1 bins
    double edge_ratio_mean = 0.0;        //!< edge length / h
    double edge_ratio_in_range = 0.0;    //!< fraction of edges with length/h in [0.7, 1.4]
    double hausdorff = 0.0, hausdorff_relative = 0.0; //!< absolute, and / background diagonal
    double mesh_to_surface = 0.0, surface_to_mesh = 0.0;
    std::size_t boundary_edges = 0, nonmanifold_edges = 0, inconsistent_edges = 0;
    //! Pairs of triangles that meet other than in their shared vertices or edge (exact
    //! predicates on the double coordinates): a volume mesher refuses such a surface.
    std::size_t self_intersecting_pairs = 0;
    bool closed_manifold_oriented() const
    {
        return boundary_edges == 0 && nonmanifold_edges == 0 && inconsistent_edges == 0;
    }
    //! The same figures as counts (with the histograms as hist_* counts); flagged:
    //! min_angle_below_15, min_angle_below_30, self_intersecting (facet ids).
    StageReport report;
};

//! \brief Measures \p mesh. Distances: mesh vertices and facet centroids to the nearest point
//! of \p background, and background vertices and facet centroids to the mesh (exact distance
//! to the nearest triangle through a BVH; the sampling makes it approximate). Pure.
MeshQuality evaluate_quality(const IndexedSoup& mesh, const IndexedSoup& background,
                             const QualityOptions& options = {}, Progress& progress = no_progress());

} // namespace engine
