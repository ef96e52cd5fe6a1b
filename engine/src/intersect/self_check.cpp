// Exact self-intersection check on double coordinates and the float32 rounding of the union's
// new vertices. EPICK predicates are exact on double input, so "clean here" means clean in the
// file that stores these doubles (and, after round_to_float, in a float32 STL).
#include "intersect/arrangement.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace engine::intersect {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

P3 pt(const Vec3& v) { return {v.x, v.y, v.z}; }

// The definition of ../shared/tools/selfx.cpp: sharing an edge, only a coplanar fold counts;
// sharing a vertex, an opposite edge through the other facet; else any common point.
bool facets_intersect(const std::vector<Vec3>& V, const Tri& a, const Tri& b)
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
    if (common == 2) {
        const int oa = 3 - ia - ja, ob = 3 - ib - jb;
        const P3 p = A(ia), q = A(ja), r = A(oa), s = B(ob);
        return CGAL::coplanar(p, q, r, s) && CGAL::coplanar_orientation(p, q, r, s) == CGAL::POSITIVE;
    }
    const K::Triangle_3 ta(A(0), A(1), A(2)), tb(B(0), B(1), B(2));
    if (common == 1) {
        const K::Segment_3 sa(A(ia + 1), A(ia + 2)), sb(B(ib + 1), B(ib + 2));
        return CGAL::do_intersect(ta, sb) || CGAL::do_intersect(tb, sa);
    }
    return CGAL::do_intersect(ta, tb);
}

CGAL::Bbox_3 box_of(const std::vector<Vec3>& V, const Tri& t)
{
    return pt(V[t[0]]).bbox() + pt(V[t[1]]).bbox() + pt(V[t[2]]).bbox();
}

} // namespace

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
        if (facets_intersect(V, T[f], T[g]))
            out.emplace_back(std::min(f, g), std::max(f, g));
    };
    if (subset)
        CGAL::box_intersection_d(sub.begin(), sub.end(), all.begin(), all.end(), cb);
    else
        CGAL::box_self_intersection_d(all.begin(), all.end(), cb);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

RoundingOutcome round_to_float(std::vector<Vec3>& V, const std::vector<Tri>& T,
                               const std::vector<char>& movable, bool check, Progress& progress)
{
    RoundingOutcome out;
    const std::vector<Vec3> original = V;
    for (std::size_t v = 0; v < V.size(); ++v)
        if (movable[v]) {
            const Vec3 r{float_value(V[v].x), float_value(V[v].y), float_value(V[v].z)};
            if (r != V[v])
                ++out.rounded;
            V[v] = r;
        }
    if (!check)
        return out;
    progress.throw_if_stopped();
    // Facets around moved vertices are the only ones rounding can have spoilt.
    std::vector<std::vector<std::uint32_t>> star(V.size());
    std::vector<char> touched(T.size(), 0);
    for (std::uint32_t f = 0; f < T.size(); ++f)
        for (const auto v : T[f])
            if (movable[v]) {
                star[v].push_back(f);
                touched[f] = 1;
            }
    auto bad_vertices = [&](const std::vector<char>& facets) {
        std::vector<char> bad(T.size(), 0);
        for (std::uint32_t f = 0; f < T.size(); ++f)
            if (facets[f] && degenerate(V, T[f]))
                bad[f] = 1;
        for (const auto& [f, g] : self_intersections(V, T, &facets))
            bad[f] = bad[g] = 1;
        std::vector<std::uint32_t> verts;
        for (std::uint32_t f = 0; f < T.size(); ++f)
            if (bad[f])
                for (const auto v : T[f])
                    if (movable[v])
                        verts.push_back(v);
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        return std::make_pair(verts, bad);
    };
    auto star_clean = [&](std::uint32_t v) {
        std::vector<char> mine(T.size(), 0);
        for (const auto f : star[v])
            mine[f] = 1;
        for (const auto f : star[v])
            if (degenerate(V, T[f]))
                return false;
        return self_intersections(V, T, &mine).empty();
    };
    // Local snap search: the 8 floats around the exact value, nearest first, each tried against
    // the facets near the vertex star. A star can be spoilt by a neighbour not yet snapped, so
    // the search runs in passes over what is still bad.
    std::vector<char> settled(V.size(), 0);
    for (int pass = 0; pass < 4; ++pass) {
        const auto suspects = bad_vertices(touched).first;
        if (suspects.empty())
            break;
        for (const auto v : suspects) {
            const Vec3 exact = original[v];
            float lo[3], hi[3];
            for (int k = 0; k < 3; ++k) {
                const float f = static_cast<float>(float_value(exact[k]));
                lo[k] = static_cast<double>(f) <= exact[k] ? f : std::nextafter(f, -std::numeric_limits<float>::infinity());
                hi[k] = static_cast<double>(f) >= exact[k] ? f : std::nextafter(f, std::numeric_limits<float>::infinity());
            }
            std::vector<Vec3> options;
            for (int m = 0; m < 8; ++m)
                options.push_back({m & 1 ? hi[0] : lo[0], m & 2 ? hi[1] : lo[1], m & 4 ? hi[2] : lo[2]});
            std::sort(options.begin(), options.end(), [&](const Vec3& a, const Vec3& b) {
                return glm::length(a - exact) < glm::length(b - exact);
            });
            const bool last = pass == 3;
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
    auto [left, bad1] = bad_vertices(touched);
    (void)left;
    for (std::uint32_t f = 0; f < T.size(); ++f)
        if (bad1[f])
            out.bad_facets.push_back(f);
    return out;
}

} // namespace engine::intersect
