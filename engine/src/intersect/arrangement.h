#pragma once
// Internal interface of the exact mesh arrangement (Zhou, Grinspun, Zorin, Jacobson 2016) that
// the intersections stage is built on. Split into translation units so a change to one phase
// does not recompile the others (each CGAL TU takes a minute here).
#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/repair/intersections.h"

namespace engine::intersect {

//! Key of the undirected edge a-b (the smaller vertex id in the high half).
inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b)
{
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

//! The union of the closed components of \p input by an exact arrangement and winding numbers.
//! Fills every report key of IntersectionResult. Throws Cancelled; any other exception means the
//! arrangement failed and the caller may fall back.
IntersectionResult arrangement_union(const IndexedSoup& input, const IntersectionOptions& options,
                                     Progress& progress);

//! The intersection curves as polylines of output vertices ("intersection_curve", one polyline
//! per offset range): \p adjacency is the undirected graph of intersection edges (vertex ->
//! neighbours, symmetric). Open chains are walked first, from their ends and branch points; the
//! closed loops that are left after them.
ElementSet intersection_curves(const std::map<std::uint32_t, std::vector<std::uint32_t>>& adjacency);

//! Pairs of facets (indices into \p tris) that intersect other than in a shared vertex or edge,
//! on the double coordinates as they are (exact predicates). Only pairs with at least one facet
//! in \p subset are tested when \p subset is non-null (a 0/1 flag per facet).
std::vector<std::pair<std::uint32_t, std::uint32_t>>
self_intersections(const std::vector<Vec3>& points, const std::vector<Tri>& tris,
                   const std::vector<char>* subset = nullptr);

//! True if the two facets intersect other than in a shared vertex or edge (the pair test of
//! self_intersections(), exact predicates).
bool triangles_cross(const std::vector<Vec3>& points, const Tri& a, const Tri& b);
//! The same test with 3D predicates only, without the 2D projection certificate that
//! triangles_cross() tries first (tests compare the two).
bool triangles_cross_3d(const std::vector<Vec3>& points, const Tri& a, const Tri& b);

//! The float32 value nearest to \p x, as a double. Through a volatile float: GCC 12's SLP
//! vectorizer at -O3 folds static_cast<double>(static_cast<float>(x)) on glm vectors into x.
double float_value(double x);

//! True if the facet has a repeated vertex or three exactly collinear corners.
bool degenerate(const std::vector<Vec3>& points, const Tri& t);

//! Checks the facets around the vertices flagged in \p movable (the new ones: all others are
//! exact input) for intersections and collapse, exactly. With \p to_float they are first rounded
//! to float32-representable doubles; where that spoils a facet, the neighbouring float values of
//! the vertex are tried, and if none is clean the vertex keeps its double value. Returns the
//! vertices left in double and the facets that are still bad (both sorted).
struct RoundingOutcome
{
    std::size_t rounded = 0;                  //!< vertices moved to a float value
    std::size_t snapped_elsewhere = 0;        //!< of those, not the nearest float
    std::vector<std::uint32_t> kept_double;   //!< vertices where no float value was clean
    std::vector<std::uint32_t> bad_facets;    //!< facets still intersecting/degenerate after all
    //! Needles (a corner strictly inside the opposite edge after rounding) removed by splitting
    //! their neighbour across that edge at the corner, exactly in its plane: (a, b) = facet a
    //! now holds a piece of facet b and takes its part and provenance.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> took_attributes_of;
    std::size_t needles_split = 0;
};
RoundingOutcome round_to_float(std::vector<Vec3>& points, std::vector<Tri>& tris,
                               const std::vector<char>& movable, bool to_float, Progress& progress);

//! Paper step 6 (§4.3): removes stretched facets the cut created, where it is safe. A facet is a
//! sliver when its height is below 1e-4 of its longest edge or its smallest angle below 1°; only
//! slivers with a new vertex (created by the cut) are candidates. Two operations, each accepted
//! only if it moves no point of the surface by more than \p tol (the distance of the removed
//! vertex, or of the flipped quad's corners, from the new facets' planes), flips no facet normal
//! and raises the smallest angle of the facets it changes:
//! - collapse of a new vertex v into a neighbour w. Input vertices never move (v is a new one). A
//!   vertex on an intersection curve only collapses along it: v has exactly two curve edges, (v,w)
//!   is one of them, and v lies within tol of the segment between its curve neighbours. Link
//!   condition and manifold edges around v required.
//! - flip of a non-curve edge between two facets of the same part that are coplanar within tol,
//!   the quad convex, the new edge not already present.
//! Afterwards the changed facets are checked exactly (self_intersections() and degenerate());
//! if anything is found, every change is undone (\p reverted). Dead facets are removed from
//! \p tris; \p origin gives the old index of each facet kept; unused vertices stay in \p points.
//! \p curve_edges (undirected, key min<<32|max) is updated.
struct ImproveOutcome
{
    std::size_t slivers_before = 0, slivers_after = 0; //!< cut-created slivers (with a new vertex)
    std::size_t collapses = 0, flips = 0;
    bool reverted = false;
    std::vector<std::uint32_t> origin;
};
ImproveOutcome improve_cut_facets(const std::vector<Vec3>& points, std::vector<Tri>& tris,
                                  const std::vector<char>& movable, const std::vector<std::uint32_t>& part,
                                  std::set<std::uint64_t>& curve_edges, double tol, Progress& progress);

//! True if the facet's height is below 1e-4 of its longest edge or its smallest angle below 1°.
bool is_sliver(const std::vector<Vec3>& points, const Tri& t);

//! Session 13, the stage's last pass: flips the longest edge of each sliver (height over that
//! edge below \p min_height) where the facet across it is of the same part and in the same
//! plane (exact orientation, or the lines ab and cd of the quad at most \p plane_tol apart: the
//! most the surface can move), the edge is not in \p curve (undirected keys min<<32|max) and has
//! exactly two facets, the new edge does not exist, both new facets turn the same way as the
//! larger old one in its dominant projection (exact: no fold, no degenerate facet) and the
//! smaller height of the pair rises. No point moves. Passes until nothing flips (at most \p
//! max_passes); then every changed facet is checked exactly against all others
//! (self_intersections(), degenerate()); facets of a bad flip are frozen and the pass starts again
//! (three attempts, then nothing is kept: \p reverted). Facets flagged in \p frozen are never
//! flipped. Facet ids do not change; \p flipped lists the changed facets, two per flip.
struct SliverFlipOutcome
{
    std::size_t slivers_before = 0, slivers_after = 0; //!< facets with height < min_height
    std::size_t flips = 0, passes = 0, retries = 0;
    std::size_t refused_crease = 0, refused_curve = 0, refused_other = 0; //!< in the last pass
    bool reverted = false;
    std::vector<std::uint32_t> flipped;
};
SliverFlipOutcome flip_slivers(const std::vector<Vec3>& points, std::vector<Tri>& tris,
                               const std::vector<std::uint32_t>& part, const std::set<std::uint64_t>& curve_edges,
                               const std::vector<char>& frozen, double min_height, double plane_tol, int max_passes,
                               Progress& progress);

} // namespace engine::intersect
