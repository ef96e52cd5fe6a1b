#include "bvh.h"

#include <algorithm>
#include <numeric>

namespace engine::detail {

Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double& u,
                         double& v, double& w)
{
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0)
    {
        u = 1, v = 0, w = 0;
        return a;
    }
    const Vec3 bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3)
    {
        u = 0, v = 1, w = 0;
        return b;
    }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    {
        const double t = d1 / (d1 - d3);
        u = 1 - t, v = t, w = 0;
        return a + t * ab;
    }
    const Vec3 cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6)
    {
        u = 0, v = 0, w = 1;
        return c;
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    {
        const double t = d2 / (d2 - d6);
        u = 1 - t, v = 0, w = t;
        return a + t * ac;
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    {
        const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        u = 0, v = 1 - t, w = t;
        return b + t * (c - b);
    }
    const double sum = va + vb + vc;
    if (!(sum > 0.0)) // degenerate facet: fall back to its first corner
    {
        u = 1, v = 0, w = 0;
        return a;
    }
    const double den = 1.0 / sum;
    v = vb * den;
    w = vc * den;
    u = 1.0 - v - w;
    return a + ab * v + ac * w;
}

void TriangleBvh::build(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles,
                        std::vector<std::uint32_t> facets)
{
    facets_ = std::move(facets);
    if (facets_.empty())
    {
        facets_.resize(triangles.size());
        std::iota(facets_.begin(), facets_.end(), 0u);
    }
    nodes_.clear();
    corners_.clear();
    if (facets_.empty())
        return;
    std::vector<Vec3> centroid(triangles.size());
    for (const std::uint32_t f : facets_)
    {
        const Tri& t = triangles[f];
        centroid[f] = (positions[t[0]] + positions[t[1]] + positions[t[2]]) / 3.0;
    }
    nodes_.reserve(2 * facets_.size() / 2 + 1);
    build_node(positions, triangles, 0, static_cast<std::uint32_t>(facets_.size()), centroid);
    corners_.resize(3 * facets_.size());
    for (std::size_t i = 0; i < facets_.size(); ++i)
    {
        const Tri& t = triangles[facets_[i]];
        for (std::size_t c = 0; c < 3; ++c)
            corners_[3 * i + c] = positions[t[c]];
    }
}

std::uint32_t TriangleBvh::build_node(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles,
                                      std::uint32_t first, std::uint32_t count, std::vector<Vec3>& centroid)
{
    const std::uint32_t id = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    Vec3 lo(1e300), hi(-1e300), clo(1e300), chi(-1e300);
    for (std::uint32_t i = first; i < first + count; ++i)
    {
        const Tri& t = triangles[facets_[i]];
        for (int c = 0; c < 3; ++c)
        {
            lo = glm::min(lo, positions[t[c]]);
            hi = glm::max(hi, positions[t[c]]);
        }
        clo = glm::min(clo, centroid[facets_[i]]);
        chi = glm::max(chi, centroid[facets_[i]]);
    }
    nodes_[id].lo = lo;
    nodes_[id].hi = hi;
    if (count <= 4)
    {
        nodes_[id].first = first;
        nodes_[id].count = count;
        return id;
    }
    // Median split on the longest axis of the centroid box: balanced whatever the facet shapes.
    const Vec3 ext = chi - clo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    const std::uint32_t mid = first + count / 2;
    std::nth_element(facets_.begin() + first, facets_.begin() + mid, facets_.begin() + first + count,
                     [&](std::uint32_t a, std::uint32_t b)
                     { return centroid[a][axis] < centroid[b][axis]; });
    const std::uint32_t l = build_node(positions, triangles, first, mid - first, centroid);
    const std::uint32_t r = build_node(positions, triangles, mid, first + count - mid, centroid);
    nodes_[id].first = 0;
    nodes_[id].count = 0;
    nodes_[id].left = l;
    nodes_[id].right = r;
    return id;
}

namespace {
inline double box_distance2(const Vec3& p, const Vec3& lo, const Vec3& hi)
{
    const Vec3 d = glm::max(glm::max(lo - p, p - hi), Vec3(0.0));
    return glm::dot(d, d);
}
} // namespace

// Pushes an inner node's children, the nearer one last so it is visited first (the bound
// shrinks quickly).
void TriangleBvh::push_children(const Node& n, const Vec3& p, std::uint32_t* stack, int& top) const
{
    if (top + 2 > kStack)
        return; // cannot happen with a median split (depth ~ log2 n)
    const double dl = box_distance2(p, nodes_[n.left].lo, nodes_[n.left].hi);
    const double dr = box_distance2(p, nodes_[n.right].lo, nodes_[n.right].hi);
    stack[top++] = dl < dr ? n.right : n.left;
    stack[top++] = dl < dr ? n.left : n.right;
}

ClosestHit TriangleBvh::closest(const Vec3& p, double max_distance2) const
{
    ClosestHit best;
    best.distance2 = max_distance2;
    if (nodes_.empty())
        return best;
    std::uint32_t stack[kStack];
    int top = 0;
    stack[top++] = 0;
    while (top > 0)
    {
        const Node& n = nodes_[stack[--top]];
        if (box_distance2(p, n.lo, n.hi) >= best.distance2)
            continue;
        if (n.count > 0)
        {
            for (std::uint32_t i = n.first; i < n.first + n.count; ++i)
            {
                const Vec3* c = &corners_[3 * static_cast<std::size_t>(i)];
                double u, v, w;
                const Vec3 q = closest_on_triangle(p, c[0], c[1], c[2], u, v, w);
                const Vec3 d = q - p;
                const double d2 = glm::dot(d, d);
                if (d2 < best.distance2)
                {
                    best = {q, facets_[i], d2, u, v, w};
                }
            }
            continue;
        }
        push_children(n, p, stack, top);
    }
    return best;
}

bool TriangleBvh::any_within(const Vec3& p, double max_distance2, std::uint32_t* hint) const
{
    if (nodes_.empty())
        return false;
    auto near = [&](std::uint32_t i) {
        const Vec3* c = &corners_[3 * static_cast<std::size_t>(i)];
        double u, v, w;
        const Vec3 d = closest_on_triangle(p, c[0], c[1], c[2], u, v, w) - p;
        return glm::dot(d, d) <= max_distance2;
    };
    if (hint && *hint < facets_.size() && near(*hint))
        return true;
    std::uint32_t stack[kStack];
    int top = 0;
    stack[top++] = 0;
    while (top > 0)
    {
        const Node& n = nodes_[stack[--top]];
        if (box_distance2(p, n.lo, n.hi) > max_distance2)
            continue;
        if (n.count > 0)
        {
            for (std::uint32_t i = n.first; i < n.first + n.count; ++i)
                if (near(i))
                {
                    if (hint)
                        *hint = i;
                    return true;
                }
            continue;
        }
        push_children(n, p, stack, top);
    }
    return false;
}

void TriangleBvh::all_within(const Vec3& p, double max_distance2, std::vector<std::uint32_t>& out) const
{
    if (nodes_.empty())
        return;
    // A growing stack: push_children() drops children once its fixed stack is full, which a
    // nearest-point query survives but an "every facet" query would not.
    std::vector<std::uint32_t> stack{0};
    while (!stack.empty())
    {
        const Node& n = nodes_[stack.back()];
        stack.pop_back();
        if (box_distance2(p, n.lo, n.hi) > max_distance2)
            continue;
        if (n.count > 0)
        {
            for (std::uint32_t i = n.first; i < n.first + n.count; ++i)
            {
                const Vec3* c = &corners_[3 * static_cast<std::size_t>(i)];
                double u, v, w;
                const Vec3 d = closest_on_triangle(p, c[0], c[1], c[2], u, v, w) - p;
                if (glm::dot(d, d) <= max_distance2)
                    out.push_back(facets_[i]);
            }
            continue;
        }
        stack.push_back(n.left);
        stack.push_back(n.right);
    }
}

} // namespace engine::detail
