#pragma once
// Helpers shared by the repair stages (not public API): facet geometry, the paper's pairing of
// facet uses into edges (§4.2.1 step 1), union-find, facet removal with provenance.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/edges.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace engine::detail {

inline Vec3 facet_cross(const std::vector<Vec3>& P, const Tri& t)
{
    return glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
}
inline double facet_area(const std::vector<Vec3>& P, const Tri& t)
{
    return 0.5 * glm::length(facet_cross(P, t));
}
inline Vec3 unit_or_zero(const Vec3& v)
{
    const double l = glm::length(v);
    return l > 0.0 ? v / l : Vec3(0.0);
}
double total_area(const IndexedSoup& s);
inline bool has_repeated_vertex(const Tri& t)
{
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}
inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b)
{
    const std::uint64_t lo = a < b ? a : b, hi = a < b ? b : a;
    return (lo << 32) | hi;
}

//! Facet adjacency after pairing: across[3f+c] is the corner slot 3g+d of the facet on the other
//! side of edge c (t[c] -> t[c+1]) of f, or invalid_id when that edge is a one-facet edge.
struct Adjacency
{
    std::vector<std::uint32_t> across;
    std::size_t unpaired = 0;     //!< one-facet edges (uses left alone)
    std::size_t inconsistent = 0; //!< pairs whose two facets traverse the edge the same way
};

//! Pairs the uses of every edge. Two uses in opposite directions form a manifold edge. An edge
//! with more uses is split into pairs by sorting its facets around it (radial order) and pairing
//! neighbours in that order, preferring consistently oriented pairs whose wedge is inside both
//! (two solids touching along an edge stay two solids). With \p consistent_only, two uses in the
//! same direction are never paired (the paper's edge definition, Fig. 10); otherwise they are, as
//! a last resort, so orientation can be propagated across them.
Adjacency pair_edges(const IndexedSoup& s, const EdgeTable& table, bool consistent_only);

struct UnionFind
{
    std::vector<std::uint32_t> parent;
    explicit UnionFind(std::size_t n);
    std::uint32_t find(std::uint32_t i);
    //! Joins the sets; the smaller root id becomes the root.
    void unite(std::uint32_t a, std::uint32_t b);
};

//! Connected components of facets through the adjacency; returns the component of each facet
//! (0..count-1 in order of first facet) and sets \p count.
std::vector<std::uint32_t> facet_components(const Adjacency& adj, std::size_t facets,
                                            std::size_t& count);

//! The surface without the facets whose keep flag is 0 (part/source_facet follow). \p new_id,
//! when given, receives old facet id -> new facet id (invalid_id for removed ones).
IndexedSoup keep_facets(const IndexedSoup& s, const std::vector<char>& keep,
                        std::vector<std::uint32_t>* new_id = nullptr);

//! Squared distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
double point_triangle_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

//! Adds (or extends) the ElementSet of that kind in \p sets.
ElementSet& element_set(std::vector<ElementSet>& sets, const std::string& kind, ElementType type,
                        const std::string& description);

//! Standard counts every repair stage reports: facets_in/out, removed/added, area before/after.
void report_totals(StageReport& r, const IndexedSoup& in, const IndexedSoup& out,
                   std::size_t removed, std::size_t added);

//! Ids remapped through new_id, dropping removed ones.
void remap_ids(std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& new_id);

} // namespace engine::detail

namespace engine::detail {

//! True if \p t is a table a stage may use for \p s instead of building one: given, complete,
//! naming only facets of \p s (a cheap plausibility check, not a proof of equality).
bool usable_edges(const EdgeTable* t, const IndexedSoup& s);

//! Throws InvalidInput (naming the stage) if a triangle refers to a vertex out of range.
void check_vertex_ids(const IndexedSoup& s, const char* stage);

//! Facets bucketed in a uniform grid for "is this point within d of these facets" queries.
class FacetGrid
{
public:
    FacetGrid(const IndexedSoup& s, const std::vector<std::uint32_t>& facets, double cell);
    //! True if some facet of the grid lies within \p d of \p p.
    bool near(const Vec3& p, double d) const;

private:
    const IndexedSoup& s_;
    double cell_;
    std::vector<std::uint64_t> keys_;       // sorted cell keys (one per facet-cell pair)
    std::vector<std::uint32_t> facet_of_;   // parallel to keys_
    std::vector<std::uint32_t> big_;        // facets spanning too many cells: always tested
    std::uint64_t key(long long x, long long y, long long z) const;
};

} // namespace engine::detail

namespace engine::detail {

//! Breadth-first orientation parity over the adjacency: 1 = the facet must be reversed to agree
//! with the first facet of its component. Conflicts (non-orientable) are ignored.
std::vector<std::uint8_t> propagate_parity(const IndexedSoup& s, const Adjacency& adj);

//! One copy of a vertex per fan of its facets connected through the paired edges of \p adj, so
//! non-manifold edges and pinched vertices become manifold (copies keep the position; the first
//! fan keeps the vertex id).
struct FanSplit
{
    std::vector<std::vector<std::uint32_t>> copies; //!< per split vertex: itself, then its copies
    std::vector<std::uint32_t> renamed;             //!< facets with a corner on a new copy
};
FanSplit split_fans(IndexedSoup& s, const Adjacency& adj);

} // namespace engine::detail
