// Exact self-intersection check on double coordinates and the float32 rounding of the union's
// new vertices. EPICK predicates are exact on double input, so "clean here" means clean in the
// file that stores these doubles (and, after round_to_float, in a float32 STL).
#include "intersect/arrangement.h"
#include "intersect/stars.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <unordered_map>

namespace engine::intersect {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

P3 pt(const Vec3& v) { return {v.x, v.y, v.z}; }

// A certificate that two proper facets meet in their shared corners only, from exact 2D
// orientations in the projection that drops the dominant axis of a's normal (dropping a
// coordinate is exact, and the filtered 2D predicates seldom need exact arithmetic). It is what
// makes the check cheap on planar faces: there every neighbouring pair is exactly coplanar, and
// the 3D predicates below (orientation == 0 cannot be certified by a filter) fall back to exact
// arithmetic for each. When a's projection is a proper triangle, the projection is one-to-one on
// a's plane, so
// - sharing edge pq: the other corners strictly on opposite sides of p'q' means no fold (were the
//   facets coplanar, the projection would keep their sides);
// - sharing vertex v: a line through v' along one of the four edges at v' with one facet's other
//   corners strictly on one side and the other's strictly on the other side (or on the line at
//   the edge itself) means the projections meet in v' only, and a point of a projecting to v' is
//   v;
// - sharing nothing: an edge line of a' or b' with the other triangle strictly outside means the
//   projections, and so the facets, are disjoint.
// False means "not decided here" (the exact 3D test follows), never "they intersect".
bool apart_in_projection(const std::vector<Vec3>& V, const Tri& a, const Tri& b, int common, int ia, int ib,
                         int ja, int jb)
{
    const Vec3 &a0 = V[a[0]], &a1 = V[a[1]], &a2 = V[a[2]];
    const Vec3 n = glm::cross(a1 - a0, a2 - a0);
    const Vec3 m = glm::abs(n);
    const int k = m.x >= m.y && m.x >= m.z ? 0 : (m.y >= m.z ? 1 : 2);
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    using P2 = K::Point_2;
    auto q = [&](const Vec3& v) { return P2(v[i], v[j]); };
    const P2 A2[3] = {q(a0), q(a1), q(a2)};
    const P2 B2[3] = {q(V[b[0]]), q(V[b[1]]), q(V[b[2]])};
    const auto sa = CGAL::orientation(A2[0], A2[1], A2[2]);
    if (sa == CGAL::COLLINEAR)
        return false;
    auto at = [](const P2* t, int c) -> const P2& { return t[(c % 3 + 3) % 3]; };
    if (common == 2) {
        const P2 &p = at(A2, ia), &r = at(A2, 3 - ia - ja), &s = at(B2, 3 - ib - jb);
        const P2& pq = at(A2, ja);
        const auto orr = CGAL::orientation(p, pq, r), os = CGAL::orientation(p, pq, s);
        return orr != CGAL::COLLINEAR && os != CGAL::COLLINEAR && orr != os;
    }
    if (common == 1) {
        const P2& v = at(A2, ia);
        const P2 *ao[2] = {&at(A2, ia + 1), &at(A2, ia + 2)}, *bo[2] = {&at(B2, ib + 1), &at(B2, ib + 2)};
        // the line v-e (e a corner of one facet): the facet's other corner f strictly on one
        // side, both other corners of the second facet strictly on the other
        auto splits = [&](const P2& e, const P2& f, const P2* const* other) {
            const auto sf = CGAL::orientation(v, e, f);
            if (sf == CGAL::COLLINEAR)
                return false;
            const auto o = CGAL::opposite(sf);
            return CGAL::orientation(v, e, *other[0]) == o && CGAL::orientation(v, e, *other[1]) == o;
        };
        return splits(*ao[0], *ao[1], bo) || splits(*ao[1], *ao[0], bo) || splits(*bo[0], *bo[1], ao) ||
               splits(*bo[1], *bo[0], ao);
    }
    // the edge c -> c+1 of t (orientation st) with all of u strictly outside
    auto outside = [](const P2* t, CGAL::Orientation st, const P2* u) {
        const auto o = CGAL::opposite(st);
        for (int c = 0; c < 3; ++c) {
            const P2 &e0 = t[c], &e1 = t[(c + 1) % 3];
            if (CGAL::orientation(e0, e1, u[0]) == o && CGAL::orientation(e0, e1, u[1]) == o &&
                CGAL::orientation(e0, e1, u[2]) == o)
                return true;
        }
        return false;
    };
    if (outside(A2, sa, B2))
        return true;
    const auto sb = CGAL::orientation(B2[0], B2[1], B2[2]);
    return sb != CGAL::COLLINEAR && outside(B2, sb, A2);
}

// The definition of ../shared/tools/selfx.cpp: sharing an edge, only a coplanar fold counts;
// sharing a vertex, an opposite edge through the other facet; else any common point.
bool facets_intersect(const std::vector<Vec3>& V, const Tri& a, const Tri& b, bool known_proper = false,
                      bool projection = true)
{
    int common = 0, ia = -1, ib = -1, ja = -1, jb = -1;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (a[static_cast<std::size_t>(i)] == b[static_cast<std::size_t>(j)]) {
                if (common == 0) {
                    ia = i;
                    ib = j;
                } else {
                    ja = i;
                    jb = j;
                }
                ++common;
            }
    auto A = [&](int i) { return pt(V[a[static_cast<std::size_t>((i % 3 + 3) % 3)]]); };
    auto B = [&](int i) { return pt(V[b[static_cast<std::size_t>((i % 3 + 3) % 3)]]); };
    if (common >= 3)
        return false;
    // Exactly collinear facets are degenerate, counted as such and left out of the pair test
    // (as selfx.cpp does); CGAL's triangle tests require proper triangles (a precondition
    // that only a debug build checks: a mesh with a 0.01° needle aborted there).
    // (self_intersections() leaves them out before the boxes: known_proper skips the two tests,
    // which were most of the cost of a pair.)
    if (!known_proper && (CGAL::collinear(A(0), A(1), A(2)) || CGAL::collinear(B(0), B(1), B(2))))
        return false;
    if (projection && apart_in_projection(V, a, b, common, ia, ib, ja, jb))
        return false;
    if (common == 2) {
        const int oa = 3 - ia - ja, ob = 3 - ib - jb;
        const P3 p = A(ia), q = A(ja), r = A(oa), s = B(ob);
        return CGAL::coplanar(p, q, r, s) && CGAL::coplanar_orientation(p, q, r, s) == CGAL::POSITIVE;
    }
    const K::Triangle_3 ta(A(0), A(1), A(2)), tb(B(0), B(1), B(2));
    if (common == 1) {
        // The other two corners of one facet strictly on one side of the other's plane: they
        // meet in the shared vertex only (most neighbours; cheap filtered predicates first).
        const auto ob = CGAL::orientation(A(0), A(1), A(2), B(ib + 1));
        if (ob != CGAL::COPLANAR && ob == CGAL::orientation(A(0), A(1), A(2), B(ib + 2)))
            return false;
        const auto oa = CGAL::orientation(B(0), B(1), B(2), A(ia + 1));
        if (oa != CGAL::COPLANAR && oa == CGAL::orientation(B(0), B(1), B(2), A(ia + 2)))
            return false;
        const K::Segment_3 sa(A(ia + 1), A(ia + 2)), sb(B(ib + 1), B(ib + 2));
        return CGAL::do_intersect(ta, sb) || CGAL::do_intersect(tb, sa);
    }
    return CGAL::do_intersect(ta, tb);
}

CGAL::Bbox_3 box_of(const std::vector<Vec3>& V, const Tri& t)
{
    return pt(V[t[0]]).bbox() + pt(V[t[1]]).bbox() + pt(V[t[2]]).bbox();
}

// Every pair of overlapping closed boxes, each once, through a uniform grid whose cell is 2-4
// times the median of the boxes' largest extents (below): a box goes into each cell it overlaps,
// and a pair is reported by the one cell holding the low corner of the two boxes' overlap. On a
// mesh of triangles of similar size this is several times faster than CGAL's
// box_self_intersection_d (plate_holes meshed at h = 2, 87 k boxes on planar faces: 0.40 s there;
// its segment tree gets no help from the many boxes that share one flat interval). Boxes spanning
// more than 64 cells, or not finite, are paired with every box apart from the grid (a scan when
// there are at most 64 of them and all are finite, else box_intersection_d), so a few huge facets
// cannot make a cell quadratic.
bool closed_overlap(const Box& x, const Box& y)
{
    return x.min_coord(0) <= y.max_coord(0) && y.min_coord(0) <= x.max_coord(0) && x.min_coord(1) <= y.max_coord(1) &&
           y.min_coord(1) <= x.max_coord(1) && x.min_coord(2) <= y.max_coord(2) && y.min_coord(2) <= x.max_coord(2);
}

template <class Callback>
void box_pairs(std::vector<Box>& boxes, Callback&& cb)
{
    const std::size_t n = boxes.size();
    if (n < 2)
        return;
    std::vector<double> ext(n);
    double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
    for (std::size_t i = 0; i < n; ++i) {
        double e = 0.0;
        for (int d = 0; d < 3; ++d) {
            e = std::max(e, boxes[i].max_coord(d) - boxes[i].min_coord(d));
            if (std::isfinite(boxes[i].min_coord(d)))
                lo[d] = std::min(lo[d], boxes[i].min_coord(d));
        }
        ext[i] = e;
    }
    // The cell: the 90th percentile of the extents, within [2, 4] times the median. The median
    // alone put each box into 4-7 cells and sent every box over 64 cells (1 240 of 144 k on the
    // gear wheel meshed at h = 1, sizes graded 0.13 to 1) to box_intersection_d, whose sort of
    // all n boxes then cost as much as the grid. Twice the median halves the entries at a few
    // more box tests per cell (cheap); at most 4 times keeps a model with a tenth of huge facets
    // from crowding every box into a few cells. (Gear wheel: 0.29 -> 0.15 s for the check.)
    const std::size_t k90 = std::min(n - 1, n - n / 10);
    std::nth_element(ext.begin(), ext.begin() + static_cast<std::ptrdiff_t>(k90), ext.end());
    const double p90 = ext[k90];
    if (n / 2 < k90)
        std::nth_element(ext.begin(), ext.begin() + static_cast<std::ptrdiff_t>(n / 2), ext.begin() + static_cast<std::ptrdiff_t>(k90));
    const double median = ext[n / 2];
    const double cell = std::clamp(p90, 2.0 * median, 4.0 * median);
    if (!(cell > 0.0) || !std::isfinite(cell) || !std::isfinite(lo[0] + lo[1] + lo[2])) {
        CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), cb);
        return;
    }
    constexpr std::uint64_t mask = 0x1fffff; // 21 bits per axis: far cells may share a key
    auto key = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k) {
        return ((i & mask) << 42) | ((j & mask) << 21) | (k & mask);
    };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
    entries.reserve(4 * n);
    std::vector<std::array<std::uint64_t, 3>> first(n); // a box's lowest cell
    std::vector<Box> big;
    for (std::uint32_t b = 0; b < n; ++b) {
        const Box& x = boxes[b];
        std::uint64_t i1[3];
        double span = 1.0;
        bool finite = true;
        for (int d = 0; d < 3; ++d) {
            const double a = (x.min_coord(d) - lo[d]) / cell, z = (x.max_coord(d) - lo[d]) / cell;
            finite = finite && std::isfinite(a) && std::isfinite(z) && a >= 0.0 && z < 1e15;
            if (!finite)
                break;
            first[b][static_cast<std::size_t>(d)] = static_cast<std::uint64_t>(a);
            i1[d] = static_cast<std::uint64_t>(z);
            span *= static_cast<double>(i1[d] - first[b][static_cast<std::size_t>(d)] + 1);
        }
        if (!finite || span > 64.0) {
            big.push_back(x);
            continue;
        }
        for (std::uint64_t i = first[b][0]; i <= i1[0]; ++i)
            for (std::uint64_t j = first[b][1]; j <= i1[1]; ++j)
                for (std::uint64_t k = first[b][2]; k <= i1[2]; ++k)
                    entries.emplace_back(key(i, j, k), b);
    }
    // Group the entries by cell: a counting sort by a hash of the cell key into a power-of-two
    // number of buckets (about one entry each), then a sort of each bucket's few entries, which
    // puts equal keys next to each other (a full sort of the entries was a sixth of the check).
    std::vector<std::pair<std::uint64_t, std::uint32_t>> grouped(entries.size());
    {
        std::size_t nb = 1;
        while (nb < entries.size())
            nb <<= 1;
        const int shift = 64 - std::max(1, std::countr_zero(nb));
        auto bucket = [&](std::uint64_t k) {
            return nb == 1 ? std::size_t{0} : static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift);
        };
        std::vector<std::size_t> start(nb + 1, 0);
        for (const auto& e : entries)
            ++start[bucket(e.first) + 1];
        for (std::size_t i = 0; i < nb; ++i)
            start[i + 1] += start[i];
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (const auto& e : entries)
            grouped[fill[bucket(e.first)]++] = e;
        for (std::size_t i = 0; i < nb; ++i)
            if (start[i + 1] - start[i] > 1)
                std::sort(grouped.begin() + static_cast<std::ptrdiff_t>(start[i]),
                          grouped.begin() + static_cast<std::ptrdiff_t>(start[i + 1]));
    }
    entries.clear();
    entries.shrink_to_fit();
    for (std::size_t s = 0; s < grouped.size();) {
        std::size_t e = s + 1;
        while (e < grouped.size() && grouped[e].first == grouped[s].first)
            ++e;
        const std::uint64_t here = grouped[s].first;
        for (std::size_t u = s; u < e; ++u) {
            const std::uint32_t bx = grouped[u].second;
            if (u > s && bx == grouped[u - 1].second)
                continue; // the same box twice in one key (cannot happen within 64 cells; kept safe)
            const Box& x = boxes[bx];
            for (std::size_t w = u + 1; w < e; ++w) {
                const std::uint32_t by = grouped[w].second;
                if (by == grouped[w - 1].second)
                    continue;
                // the overlap's low corner lies in the cell of the larger of the two lowest
                // cells on each axis (floor is monotone)
                if (key(std::max(first[bx][0], first[by][0]), std::max(first[bx][1], first[by][1]),
                        std::max(first[bx][2], first[by][2])) != here)
                    continue;
                const Box& y = boxes[by];
                if (closed_overlap(x, y))
                    cb(x, y);
            }
        }
        s = e;
    }
    if (big.empty())
        return;
    // the big ones against all (big pairs met in both orders: once)
    std::vector<char> is_big;
    bool all_finite = true;
    for (const Box& x : big) {
        if (x.info() >= is_big.size())
            is_big.resize(x.info() + 1, 0);
        is_big[x.info()] = 1;
        for (int d = 0; d < 3; ++d)
            all_finite = all_finite && std::isfinite(x.min_coord(d)) && std::isfinite(x.max_coord(d));
    }
    auto big_info = [&](std::uint32_t f) { return f < is_big.size() && is_big[f]; };
    if (all_finite && big.size() <= 64) {
        // A few big boxes: a scan of all boxes each (box_intersection_d sorts all n boxes, which
        // cost as much as the grid pass on a mesh with a handful of long triangles).
        for (const Box& x : big)
            for (const Box& y : boxes) {
                if (x.info() == y.info() || (big_info(y.info()) && x.info() > y.info()))
                    continue;
                if (closed_overlap(x, y))
                    cb(x, y);
            }
        return;
    }
    // (box_intersection_d reorders its ranges: the grid pass above is done with this order)
    CGAL::box_intersection_d(big.begin(), big.end(), boxes.begin(), boxes.end(), [&](const Box& x, const Box& y) {
        if (x.info() == y.info() || (big_info(y.info()) && x.info() > y.info()))
            return;
        cb(x, y);
    });
}

} // namespace

bool triangles_cross(const std::vector<Vec3>& points, const Tri& a, const Tri& b)
{
    return facets_intersect(points, a, b);
}

bool triangles_cross_3d(const std::vector<Vec3>& points, const Tri& a, const Tri& b)
{
    return facets_intersect(points, a, b, false, false);
}

double float_value(double x)
{
    volatile float f = static_cast<float>(x);
    return static_cast<double>(f);
}

bool degenerate(const std::vector<Vec3>& V, const Tri& t)
{
    return t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
           CGAL::collinear(pt(V[t[0]]), pt(V[t[1]]), pt(V[t[2]]));
}

std::vector<std::pair<std::uint32_t, std::uint32_t>>
self_intersections(const std::vector<Vec3>& V, const std::vector<Tri>& T, const std::vector<char>* subset)
{
    std::vector<Box> all, sub;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        if (degenerate(V, T[f]))
            continue;
        const Box b(box_of(V, T[f]), f);
        all.push_back(b);
        if (subset && (*subset)[f])
            sub.push_back(b);
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
    auto cb = [&](const Box& x, const Box& y) {
        const auto f = x.info(), g = y.info();
        if (f == g)
            return;
        if (subset && (*subset)[f] && (*subset)[g] && f > g)
            return; // both in the subset: met twice, count once
        if (facets_intersect(V, T[f], T[g], true))
            out.emplace_back(std::min(f, g), std::max(f, g));
    };
    if (subset)
        CGAL::box_intersection_d(sub.begin(), sub.end(), all.begin(), all.end(), cb);
    else
        box_pairs(all, cb);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

// Index of the corner of a collinear facet that lies strictly between the other two, or -1.
int middle_corner(const std::vector<Vec3>& V, const Tri& t)
{
    for (int i = 0; i < 3; ++i) {
        const Vec3 &m = V[t[static_cast<std::size_t>(i)]], &a = V[t[static_cast<std::size_t>((i + 1) % 3)]],
                   &b = V[t[static_cast<std::size_t>((i + 2) % 3)]];
        if (a == b || m == a || m == b)
            continue;
        // collinear already: strictly between on every axis where a and b differ
        bool between = true;
        for (int k = 0; k < 3; ++k)
            if (a[k] != b[k])
                between = between && (a[k] < b[k] ? (a[k] < m[k] && m[k] < b[k]) : (b[k] < m[k] && m[k] < a[k]));
        if (between)
            return i;
    }
    return -1;
}

RoundingOutcome round_to_float(std::vector<Vec3>& V, std::vector<Tri>& T,
                               const std::vector<char>& movable, bool to_float, Progress& progress)
{
    RoundingOutcome out;
    const std::vector<Vec3> original = V;
    if (to_float)
        for (std::size_t v = 0; v < V.size(); ++v)
            if (movable[v]) {
                const Vec3 r{float_value(V[v].x), float_value(V[v].y), float_value(V[v].z)};
                if (r != V[v])
                    ++out.rounded;
                V[v] = r;
            }
    progress.throw_if_stopped();
    // Only facets with a moved (new) vertex can intersect: the rest is exact input. Candidate
    // partners are found once, with boxes grown by more than any float step tried below.
    std::vector<std::vector<std::uint32_t>> star(V.size());
    std::vector<std::uint32_t> touched;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        bool t = false;
        for (const auto v : T[f])
            if (movable[v]) {
                star[v].push_back(f);
                t = true;
            }
        if (t)
            touched.push_back(f);
    }
    if (touched.empty())
        return out;
    auto grown = [&](const Tri& t) {
        CGAL::Bbox_3 b = box_of(V, t);
        const double m = 4e-7 * (std::max({std::abs(b.xmin()), std::abs(b.xmax()), std::abs(b.ymin()),
                                           std::abs(b.ymax()), std::abs(b.zmin()), std::abs(b.zmax())}) + 1e-30);
        return CGAL::Bbox_3(b.xmin() - m, b.ymin() - m, b.zmin() - m, b.xmax() + m, b.ymax() + m, b.zmax() + m);
    };
    std::vector<Box> all, sub;
    all.reserve(T.size());
    for (std::uint32_t f = 0; f < T.size(); ++f)
        all.emplace_back(grown(T[f]), f);
    for (const auto f : touched)
        sub.emplace_back(grown(T[f]), f);
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> partners;
    CGAL::box_intersection_d(sub.begin(), sub.end(), all.begin(), all.end(), [&](const Box& x, const Box& y) {
        if (x.info() != y.info())
            partners[x.info()].push_back(y.info());
    });
    auto facet_bad = [&](std::uint32_t f) {
        if (degenerate(V, T[f]))
            return true;
        for (const auto g : partners[f])
            if (!degenerate(V, T[g]) && facets_intersect(V, T[f], T[g]))
                return true;
        return false;
    };
    auto star_clean = [&](std::uint32_t v) {
        for (const auto f : star[v])
            if (facet_bad(f))
                return false;
        return true;
    };
    auto suspects_now = [&]() {
        std::vector<std::uint32_t> verts;
        for (const auto f : touched)
            if (facet_bad(f))
                for (const auto v : T[f])
                    if (movable[v])
                        verts.push_back(v);
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        return verts;
    };
    // Local snap search: the 8 floats around the exact value, nearest first. A star can be
    // spoilt by a neighbour not yet snapped, so the search runs in passes over what is bad.
    std::vector<char> settled(V.size(), 0);
    for (int pass = 0; pass < 4; ++pass) {
        const auto suspects = suspects_now();
        if (suspects.empty())
            break;
        const bool last = pass == 3;
        for (const auto v : suspects) {
            const Vec3 exact = original[v];
            // the nearest value and its two neighbours per axis, at the output's precision
            double c[3][3];
            for (int k = 0; k < 3; ++k) {
                if (to_float) {
                    const float f = static_cast<float>(float_value(exact[k]));
                    c[k][0] = std::nextafter(f, -std::numeric_limits<float>::infinity());
                    c[k][1] = f;
                    c[k][2] = std::nextafter(f, std::numeric_limits<float>::infinity());
                } else {
                    c[k][0] = std::nextafter(exact[k], -std::numeric_limits<double>::infinity());
                    c[k][1] = exact[k];
                    c[k][2] = std::nextafter(exact[k], std::numeric_limits<double>::infinity());
                }
            }
            std::vector<Vec3> options;
            for (int m = 0; m < 27; ++m)
                options.push_back({c[0][m % 3], c[1][(m / 3) % 3], c[2][m / 9]});
            std::stable_sort(options.begin(), options.end(), [&](const Vec3& a, const Vec3& b) {
                return glm::length(a - exact) < glm::length(b - exact);
            });
            bool done = false;
            for (std::size_t i = 0; i < options.size() && !done; ++i) {
                V[v] = options[i];
                done = star_clean(v);
                if (done && i > 0 && !settled[v]) {
                    ++out.snapped_elsewhere;
                    settled[v] = 1;
                }
            }
            if (!done) {
                V[v] = last ? exact : options[0];
                if (last && star_clean(v))
                    out.kept_double.push_back(v);
                else if (last)
                    V[v] = options[0]; // the double value does not help either: flagged below
            }
            progress.throw_if_stopped();
        }
    }
    // Needles left (a new vertex rounded onto the line of the opposite edge): split the
    // neighbour across that edge at the vertex and drop the needle. Both pieces lie exactly in
    // the neighbour's plane and inside it, so they meet nothing it did not meet; every edge
    // keeps its balance. The needle's slot takes the first piece.
    for (int round = 0; round < 4; ++round) {
        std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> by_edge; // directed
        auto dkey = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
        std::vector<std::uint32_t> needles;
        for (const auto f : touched)
            if (degenerate(V, T[f]) && middle_corner(V, T[f]) >= 0)
                needles.push_back(f);
        if (needles.empty())
            break;
        for (std::uint32_t f = 0; f < T.size(); ++f)
            for (int i = 0; i < 3; ++i)
                by_edge[dkey(T[f][static_cast<std::size_t>(i)], T[f][static_cast<std::size_t>((i + 1) % 3)])].push_back(f);
        std::vector<char> used(T.size(), 0);
        std::size_t done = 0;
        for (const auto f : needles) {
            if (used[f])
                continue;
            const int i = middle_corner(V, T[f]);
            const auto m = T[f][static_cast<std::size_t>(i)], a = T[f][static_cast<std::size_t>((i + 1) % 3)],
                       b = T[f][static_cast<std::size_t>((i + 2) % 3)];
            const auto it = by_edge.find(dkey(b, a));
            if (it == by_edge.end() || it->second.size() != 1)
                continue;
            const auto n = it->second.front();
            if (used[n] || n == f)
                continue;
            std::uint32_t d = invalid_id;
            for (const auto x : T[n])
                if (x != a && x != b)
                    d = x;
            if (d == invalid_id || d == m)
                continue;
            const Tri p1{b, m, d}, p2{m, a, d};
            if (degenerate(V, p1) || degenerate(V, p2))
                continue;
            T[f] = p1;
            T[n] = p2;
            used[f] = used[n] = 1;
            out.took_attributes_of.emplace_back(f, n);
            ++out.needles_split;
            ++done;
            if (std::find(touched.begin(), touched.end(), n) == touched.end())
                touched.push_back(n);
        }
        if (done == 0)
            break;
        // partners of the changed facets: the pieces lie inside the neighbour, so its partners
        for (const auto& [f, n] : out.took_attributes_of) {
            auto& pf = partners[f];
            const auto& pn = partners[n];
            pf.insert(pf.end(), pn.begin(), pn.end());
        }
    }
    for (const auto f : touched)
        if (facet_bad(f)) {
            out.bad_facets.push_back(f);
            for (const auto g : partners[f])
                if (!degenerate(V, T[g]) && facets_intersect(V, T[f], T[g]))
                    out.bad_facets.push_back(g);
        }
    std::sort(out.bad_facets.begin(), out.bad_facets.end());
    out.bad_facets.erase(std::unique(out.bad_facets.begin(), out.bad_facets.end()), out.bad_facets.end());
    return out;
}

namespace {

double min_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c)
{
    auto ang = [](const Vec3& p, const Vec3& q, const Vec3& r) {
        const Vec3 u = q - p, w = r - p;
        const double lu = glm::length(u), lw = glm::length(w);
        if (lu <= 0 || lw <= 0)
            return 0.0;
        return std::acos(std::clamp(glm::dot(u, w) / (lu * lw), -1.0, 1.0)) * 57.29577951308232;
    };
    return std::min({ang(a, b, c), ang(b, c, a), ang(c, a, b)});
}

double min_angle_of(const std::vector<Vec3>& V, const Tri& t) { return min_angle_deg(V[t[0]], V[t[1]], V[t[2]]); }

Vec3 normal_of(const std::vector<Vec3>& V, const Tri& t) { return glm::cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]); }

// Distance of p from the plane of t (infinite if t has no area in double).
double plane_distance(const std::vector<Vec3>& V, const Tri& t, const Vec3& p)
{
    const Vec3 n = normal_of(V, t);
    const double l = glm::length(n);
    if (!(l > 0))
        return std::numeric_limits<double>::infinity();
    return std::abs(glm::dot(p - V[t[0]], n)) / l;
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 d = b - a;
    const double l2 = glm::dot(d, d);
    const double s = l2 > 0 ? std::clamp(glm::dot(p - a, d) / l2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + s * d));
}

} // namespace

bool is_sliver(const std::vector<Vec3>& V, const Tri& t)
{
    const Vec3 &a = V[t[0]], &b = V[t[1]], &c = V[t[2]];
    const double l = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    const double h = l > 0 ? glm::length(glm::cross(b - a, c - a)) / l : 0.0;
    return h < 1e-4 * l || min_angle_deg(a, b, c) < 1.0;
}

ImproveOutcome improve_cut_facets(const std::vector<Vec3>& V, std::vector<Tri>& T, const std::vector<char>& movable,
                                  const std::vector<std::uint32_t>& part, std::set<std::uint64_t>& curve,
                                  double tol, Progress& progress)
{
    ImproveOutcome out;
    const std::vector<Tri> T0 = T;
    const std::set<std::uint64_t> curve0 = curve;
    auto has_new = [&](const Tri& t) { return movable[t[0]] || movable[t[1]] || movable[t[2]]; };
    for (const auto& t : T)
        if (has_new(t) && is_sliver(V, t))
            ++out.slivers_before;
    VertexStars stars(V.size(), T);
    std::vector<char> alive(T.size(), 1), changed(T.size(), 0);
    auto common = [&](std::uint32_t a, std::uint32_t b) { return stars.with_edge(T, a, b); };
    auto neighbours = [&](std::uint32_t v) {
        std::vector<std::uint32_t> n;
        for (const auto f : stars.of[v])
            for (const auto x : T[f])
                if (x != v)
                    n.push_back(x);
        std::sort(n.begin(), n.end());
        n.erase(std::unique(n.begin(), n.end()), n.end());
        return n;
    };
    auto try_collapse = [&](std::uint32_t v, std::uint32_t w) {
        if (!movable[v] || v == w)
            return false;
        const auto vw = common(v, w);
        if (vw.size() != 2)
            return false;
        std::uint32_t x = invalid_id, y = invalid_id;
        for (const auto f : vw)
            for (const auto k : T[f])
                if (k != v && k != w)
                    (x == invalid_id ? x : y) = k;
        if (x == invalid_id || y == invalid_id || x == y)
            return false;
        const auto nv = neighbours(v), nw = neighbours(w);
        std::vector<std::uint32_t> both;
        std::set_intersection(nv.begin(), nv.end(), nw.begin(), nw.end(), std::back_inserter(both));
        if (both.size() != 2)
            return false;
        for (const auto n : nv) // manifold edges around v only
            if (common(v, n).size() != 2)
                return false;
        std::vector<std::uint32_t> on_curve;
        for (const auto n : nv)
            if (curve.count(edge_key(v, n)))
                on_curve.push_back(n);
        std::uint32_t u = invalid_id;
        if (!on_curve.empty()) {
            if (on_curve.size() != 2 || !curve.count(edge_key(v, w)))
                return false;
            u = on_curve[0] == w ? on_curve[1] : on_curve[0];
            if (u == x || u == y) // the curve would run along the collapsed facet's edge
                return false;
            if (segment_distance(V[v], V[u], V[w]) > tol)
                return false;
        }
        double old_min = 180, new_min = 180;
        for (const auto f : stars.of[v]) {
            old_min = std::min(old_min, min_angle_of(V, T[f]));
            if (f == vw[0] || f == vw[1])
                continue;
            Tri t = T[f];
            for (auto& k : t)
                if (k == v)
                    k = w;
            if (degenerate(V, t) || glm::dot(normal_of(V, t), normal_of(V, T[f])) <= 0 ||
                plane_distance(V, t, V[v]) > tol)
                return false;
            new_min = std::min(new_min, min_angle_of(V, t));
        }
        if (!(new_min > old_min))
            return false;
        for (const auto f : vw) {
            alive[f] = 0;
            for (const auto k : T[f])
                if (k != v)
                    stars.drop(k, f);
        }
        for (const auto f : stars.of[v]) {
            if (!alive[f])
                continue;
            for (auto& k : T[f])
                if (k == v)
                    k = w;
            stars.of[w].push_back(f);
            changed[f] = 1;
        }
        stars.of[v].clear();
        if (u != invalid_id) {
            curve.erase(edge_key(v, w));
            curve.erase(edge_key(u, v));
            curve.insert(edge_key(u, w));
        }
        ++out.collapses;
        return true;
    };
    auto try_flip = [&](std::uint32_t f, int i) {
        const std::uint32_t a = T[f][static_cast<std::size_t>(i)], b = T[f][static_cast<std::size_t>((i + 1) % 3)],
                            c = T[f][static_cast<std::size_t>((i + 2) % 3)];
        if (curve.count(edge_key(a, b)))
            return false;
        const auto ab = common(a, b);
        if (ab.size() != 2)
            return false;
        const std::uint32_t g = ab[0] == f ? ab[1] : ab[0];
        if (part[f] != part[g])
            return false;
        const std::uint32_t d = apex_across(T[g], a, b);
        if (d == invalid_id || d == c || !common(c, d).empty())
            return false;
        if (plane_distance(V, T[f], V[d]) > tol || plane_distance(V, T[g], V[c]) > tol)
            return false;
        const Tri nf{a, d, c}, ng{d, b, c};
        if (degenerate(V, nf) || degenerate(V, ng))
            return false;
        const Vec3 n0 = normal_of(V, T[f]), n1 = normal_of(V, T[g]);
        for (const auto& t : {nf, ng})
            if (glm::dot(normal_of(V, t), n0) <= 0 || glm::dot(normal_of(V, t), n1) <= 0)
                return false;
        const double old_min = std::min(min_angle_of(V, T[f]), min_angle_of(V, T[g]));
        const double new_min = std::min(min_angle_of(V, nf), min_angle_of(V, ng));
        if (!(new_min > old_min))
            return false;
        stars.flip(T, f, g, a, b, c, d);
        changed[f] = changed[g] = 1;
        ++out.flips;
        return true;
    };
    for (int pass = 0; pass < 3; ++pass) {
        const std::size_t before = out.collapses + out.flips;
        for (std::uint32_t f = 0; f < T.size(); ++f) {
            if ((f & 4095u) == 0)
                progress.throw_if_stopped();
            if (!alive[f] || !has_new(T[f]) || !is_sliver(V, T[f]))
                continue;
            // shortest edge first: collapse one of its new ends into the other
            std::array<int, 3> order{0, 1, 2};
            auto len = [&](int i) {
                return glm::length(V[T[f][static_cast<std::size_t>(i)]] - V[T[f][static_cast<std::size_t>((i + 1) % 3)]]);
            };
            std::sort(order.begin(), order.end(), [&](int p, int q) { return len(p) < len(q); });
            bool done = false;
            for (const int i : order) {
                const auto a = T[f][static_cast<std::size_t>(i)], b = T[f][static_cast<std::size_t>((i + 1) % 3)];
                if (try_collapse(a, b) || try_collapse(b, a)) {
                    done = true;
                    break;
                }
            }
            if (!done && alive[f])
                try_flip(f, order[2]);
        }
        if (out.collapses + out.flips == before)
            break;
    }
    std::vector<Tri> kept;
    std::vector<char> subset;
    for (std::uint32_t f = 0; f < T.size(); ++f)
        if (alive[f]) {
            out.origin.push_back(f);
            kept.push_back(T[f]);
            subset.push_back(changed[f]);
        }
    bool bad = false;
    if (out.collapses + out.flips > 0) {
        for (std::size_t f = 0; f < kept.size() && !bad; ++f)
            bad = subset[f] && degenerate(V, kept[f]);
        bad = bad || !self_intersections(V, kept, &subset).empty();
    }
    if (bad) {
        T = T0;
        curve = curve0;
        out.origin.resize(T.size());
        std::iota(out.origin.begin(), out.origin.end(), 0u);
        out.collapses = out.flips = 0;
        out.reverted = true;
    } else {
        T = std::move(kept);
    }
    for (const auto& t : T)
        if (has_new(t) && is_sliver(V, t))
            ++out.slivers_after;
    return out;
}

} // namespace engine::intersect
