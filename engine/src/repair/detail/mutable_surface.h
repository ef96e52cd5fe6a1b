#pragma once
// A triangle list that stages §4.1 edit in place (diagonal swaps, edge collapses, node moves):
// vertex -> facet incidence as a CSR built once plus a small overflow for later additions;
// stale entries are filtered on use. Only the few flagged facets are ever touched, so the cost
// is the O(n) build.
#include <unordered_map>
#include <vector>

#include "detail/surface_ops.h"

namespace engine::detail {

class MutableSurface
{
public:
    explicit MutableSurface(const IndexedSoup& s);

    IndexedSoup s;
    std::vector<char> alive;

    //! Alive facets using vertex v.
    std::vector<std::uint32_t> facets_of(std::uint32_t v) const;
    //! Entries of v's incidence lists, stale ones included (an upper bound of its valence).
    std::size_t incidence_count(std::uint32_t v) const;
    //! Alive facets other than \p except that use both a and b.
    std::vector<std::uint32_t> facets_on_edge(std::uint32_t a, std::uint32_t b, std::uint32_t except) const;
    //! Corner c of f whose edge c -> c+1 joins {a, b}, or -1.
    int edge_corner(std::uint32_t f, std::uint32_t a, std::uint32_t b) const;
    //! Replaces facet f's corners (records the new incidences).
    void set(std::uint32_t f, const Tri& t);
    Vec3 normal(std::uint32_t f) const { return unit_or_zero(facet_cross(s.positions, s.triangles[f])); }
    //! Swaps the diagonal of the quad formed by f and its consistent neighbour g across f's edge
    //! corner c (Fig. 4). Checks: the new diagonal is not an edge yet, both new facets face like
    //! \p reference (dot > min_dot) and \p accept(new1, new2) holds. Returns false and changes
    //! nothing otherwise.
    template <class Accept>
    bool swap_diagonal(std::uint32_t f, int c, std::uint32_t g, const Vec3& reference, double min_dot,
                       Accept accept)
    {
        const Tri tf = s.triangles[f];
        const std::uint32_t a = tf[static_cast<std::size_t>(c)], b = tf[static_cast<std::size_t>((c + 1) % 3)],
                            p = tf[static_cast<std::size_t>((c + 2) % 3)];
        const int d = edge_corner(g, a, b);
        if (d < 0)
            return false;
        const Tri tg = s.triangles[g];
        if (tg[static_cast<std::size_t>(d)] != b) // g must traverse b -> a (consistent)
            return false;
        const std::uint32_t q = tg[static_cast<std::size_t>((d + 2) % 3)];
        if (q == p || !facets_on_edge(p, q, invalid_id).empty())
            return false;
        const Tri n1 = {a, q, p}, n2 = {q, b, p};
        const Vec3 m1 = unit_or_zero(facet_cross(s.positions, n1));
        const Vec3 m2 = unit_or_zero(facet_cross(s.positions, n2));
        if (glm::dot(m1, reference) <= min_dot || glm::dot(m2, reference) <= min_dot)
            return false;
        if (!accept(n1, n2))
            return false;
        set(f, n1);
        set(g, n2);
        return true;
    }
    //! The surface with dead facets dropped; \p new_id gets old -> new facet ids.
    IndexedSoup compact(std::vector<std::uint32_t>& new_id) const;

private:
    std::vector<std::uint32_t> offsets_, facets_;
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> extra_;
};

} // namespace engine::detail
