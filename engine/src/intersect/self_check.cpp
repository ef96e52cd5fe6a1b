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
#include <unordered_map>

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

} // namespace engine::intersect
