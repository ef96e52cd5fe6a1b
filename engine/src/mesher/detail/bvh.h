#pragma once
// Internal: a bounding-volume hierarchy over a subset of a triangle list, for closest-point
// queries (projection onto the background facets of one patch, Hausdorff sampling).
#include <cstdint>
#include <vector>

#include "engine/core/soup.h"

namespace engine::detail {

struct ClosestHit
{
    Vec3 point{0.0};
    std::uint32_t facet = invalid_id;
    double distance2 = 1e300;
    double u = 0.0, v = 0.0, w = 0.0; //!< barycentric coordinates of point in facet
};

//! Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5),
//! with its barycentric coordinates.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double& u,
                         double& v, double& w);

class TriangleBvh
{
public:
    TriangleBvh() = default;
    //! Builds over the listed facets (empty list = all facets). Their corners are copied in
    //! leaf order (a query reads one contiguous run per leaf, not three scattered vertices).
    void build(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles,
               std::vector<std::uint32_t> facets = {});
    bool empty() const { return nodes_.empty(); }
    //! Closest point on the indexed facets; only hits closer than sqrt(max_distance2) are
    //! returned (facet stays invalid_id otherwise).
    ClosestHit closest(const Vec3& p, double max_distance2 = 1e300) const;
    //! True if some indexed facet lies within sqrt(max_distance2) of p (distance <= bound).
    //! Stops at the first such facet: for a maximum of minimum distances (Hausdorff), a point
    //! that has one cannot raise the maximum and needs no exact closest point.
    //! `hint` (optional, in/out) names the entry that answered the last query: it is tried
    //! first, which answers most queries of points taken in a spatially coherent order.
    bool any_within(const Vec3& p, double max_distance2, std::uint32_t* hint = nullptr) const;
    //! Appends to \p out every indexed facet within sqrt(max_distance2) of p (distance <= bound),
    //! in no particular order.
    void all_within(const Vec3& p, double max_distance2, std::vector<std::uint32_t>& out) const;

private:
    struct Node
    {
        Vec3 lo, hi;
        std::uint32_t first, count; // leaf: facets_[first, first+count); inner: count = 0
        std::uint32_t left, right;
    };
    std::uint32_t build_node(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles,
                             std::uint32_t first, std::uint32_t count, std::vector<Vec3>& centroid);
    static constexpr int kStack = 128;
    void push_children(const Node& n, const Vec3& p, std::uint32_t* stack, int& top) const;
    std::vector<std::uint32_t> facets_;
    std::vector<Vec3> corners_; //!< 3 per entry of facets_, in the same order
    std::vector<Node> nodes_;
};

} // namespace engine::detail
