// The exact mesh arrangement of the whole triangle soup (Zhou, Grinspun, Zorin, Jacobson 2016,
// "Mesh arrangements for solid geometry") and the union by winding numbers. Every decision is an
// exact predicate on exact points (EPECK); only the output is rounded, by round_to_float().
#include "intersect/arrangement.h"
#include "intersect/walls.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <cmath>
#include <iterator>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

namespace engine::intersect {

namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using IK = CGAL::Exact_predicates_inexact_constructions_kernel;
using EP = EK::Point_3;
using EP2 = EK::Point_2;

struct VInfo
{
    std::uint32_t id = invalid_id; // global vertex id, once known
    std::int32_t local = -1;       // index into the facet's own 3D points
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VInfo, EK>;
using Fb = CGAL::Constrained_triangulation_face_base_2<EK>;
using TDS = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<EK, TDS, CGAL::Exact_intersections_tag>;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

struct LessXYZ
{
    bool operator()(const EP& a, const EP& b) const { return CGAL::compare_xyz(a, b) == CGAL::SMALLER; }
};

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b)
{
    a = find_root(parent, a);
    b = find_root(parent, b);
    if (a != b)
        parent[std::max(a, b)] = std::min(a, b);
}

// Session 16: thrown by Union::intersect_pairs() when the pairs that meet exceed the work bound
// (IntersectionOptions::max_pairs_per_facet), before any exact construction; arrangement_union()
// returns its input unchanged with these figures.
struct PairBoundExceeded
{
    std::size_t box_pairs = 0, pairs = 0, facets = 0, most = 0;
    std::vector<std::uint32_t> meeting; // facets of the Union's input that meet another
};

struct Constraints
{
    std::vector<EP> points;                               // isolated points
    std::vector<std::pair<EP, EP>> segments;              // intersection segments
};

// What one facet of the arrangement becomes: sub-triangles on global vertex ids.
struct SubTri
{
    std::array<std::uint32_t, 3> v;
    std::uint32_t facet;
};

struct BitsHash
{
    std::size_t operator()(const std::array<double, 3>& k) const
    {
        std::uint64_t h = 0;
        for (const double x : k) {
            std::uint64_t b = 0;
            std::memcpy(&b, &x, sizeof b);
            h = (h ^ b) * 0x9e3779b97f4a7c15ULL;
            h ^= h >> 29;
        }
        return static_cast<std::size_t>(h);
    }
};

struct KeyHash
{
    std::size_t operator()(const std::array<std::uint32_t, 3>& k) const
    {
        std::uint64_t h = (static_cast<std::uint64_t>(k[0]) << 32) ^ (static_cast<std::uint64_t>(k[1]) << 11) ^ k[2];
        h ^= h >> 33;
        h *= 0xff51afd7ed558ccdULL;
        h ^= h >> 33;
        return static_cast<std::size_t>(h);
    }
};

class Union
{
public:
    Union(const IndexedSoup& input, const IntersectionOptions& options, Progress& progress)
        : in_(input), options_(options), progress_(progress)
    {
    }

    IntersectionResult run();

private:
    void lap(const char* name)
    {
        const auto now = std::chrono::steady_clock::now();
        report().set_count(name, std::chrono::duration<double>(now - lap_).count());
        lap_ = now;
    }
    StageReport& report() { return result_.report; }
    void prepare();
    void reorient_open_shells(const std::vector<std::uint32_t>& shell, std::vector<char>& open_shell);
    void intersect_pairs();
    void add_result(std::uint32_t f, std::uint32_t g, const EK::Triangle_3& tf, const EK::Triangle_3& tg);
    void triangulate();
    std::uint32_t vertex_of(const EP& p);
    void classify();
    void build_grids();
    int cell_of(int axis, double x) const;
    int winding_front(const std::array<std::uint32_t, 3>& tri, bool& ok);
    void output();

    const IndexedSoup& in_;
    const IntersectionOptions& options_;
    Progress& progress_;
    IntersectionResult result_;
    std::chrono::steady_clock::time_point lap_ = std::chrono::steady_clock::now();

    std::vector<std::uint32_t> canon_;      // input vertex -> canonical (by coordinates)
    std::vector<Tri> tri_;                  // input facets on canonical vertices
    std::vector<std::uint32_t> group_;      // part (or shell) per input facet
    std::vector<char> active_;              // facet takes part in the arrangement
    std::vector<char> passthrough_;         // facet of an open component, copied as it is
    std::size_t input_vertices_ = 0;        // canonical ids below this are input vertices
    std::vector<EP> points_;                // exact point per global vertex id
    std::unordered_map<std::array<double, 3>, std::uint32_t, BitsHash> input_vertex_; // by coordinates
    std::map<EP, std::uint32_t, LessXYZ> id_of_point_;  // new points only
    std::vector<Constraints> constraints_;  // per input facet
    std::vector<char> cut_;                 // per input facet: got a constraint
    std::set<std::pair<std::uint32_t, std::uint32_t>> group_pairs_;
    std::size_t facet_pairs_ = 0;

    std::vector<SubTri> sub_;
    // coincident sub-triangles: one group per vertex set, signed multiplicity
    std::vector<std::array<std::uint32_t, 3>> rep_; // representative orientation
    std::vector<std::vector<std::pair<std::uint32_t, int>>> members_; // (sub, +-1)
    std::vector<int> mult_;
    std::vector<char> keep_, flip_, unresolved_;
    std::unordered_map<std::uint64_t, char> curve_edge_;
    std::vector<CGAL::Bbox_3> box_;
    CGAL::Bbox_3 all_box_;
    std::uint64_t rng_ = 0x9e3779b97f4a7c15ULL;
    int grid_n_ = 1;
    std::array<std::vector<std::vector<std::uint32_t>>, 3> grid_; // per ray axis: facets per cell
    std::vector<std::uint32_t> stamp_;
    std::uint32_t stamp_value_ = 0;
    std::size_t retries_ = 0;
};

void Union::prepare()
{
    const auto& P = in_.positions;
    const auto& T = in_.triangles;
    // Canonical vertices: equal coordinates are one point (the arrangement identifies equal
    // exact points anyway; Repair I may have split a touching vertex into copies).
    {
        canon_.resize(P.size());
        input_vertex_.reserve(2 * P.size());
        for (std::size_t v = 0; v < P.size(); ++v) {
            const std::array<double, 3> key{P[v].x + 0.0, P[v].y + 0.0, P[v].z + 0.0};
            auto [it, fresh] = input_vertex_.try_emplace(key, static_cast<std::uint32_t>(points_.size()));
            if (fresh)
                points_.emplace_back(P[v].x, P[v].y, P[v].z);
            canon_[v] = it->second;
        }
        input_vertices_ = points_.size();
    }
    tri_.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        for (int c = 0; c < 3; ++c)
            tri_[f][static_cast<std::size_t>(c)] = canon_[T[f][static_cast<std::size_t>(c)]];

    // Shells (facets sharing a vertex) and whether each is a cycle: every undirected edge used
    // as often in one direction as in the other. Only then is the winding number defined.
    std::vector<std::uint32_t> parent(points_.size());
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& t : tri_) {
        unite(parent, t[0], t[1]);
        unite(parent, t[0], t[2]);
    }
    std::vector<std::uint32_t> shell(T.size()), shell_of_root(points_.size(), invalid_id);
    std::uint32_t shells = 0;
    for (std::size_t f = 0; f < T.size(); ++f) {
        const auto r = find_root(parent, tri_[f][0]);
        if (shell_of_root[r] == invalid_id)
            shell_of_root[r] = shells++;
        shell[f] = shell_of_root[r];
    }
    report().set_count("shells", shells);
    // Balance of every undirected edge, by sorting (an unordered_map of the ~3F/2 edges took
    // 0.19 s of counter's 0.3 s preparation; session 8).
    std::vector<std::pair<std::uint64_t, std::int32_t>> uses; // (edge, +-(facet + 1))
    uses.reserve(3 * T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        for (int c = 0; c < 3; ++c) {
            const auto a = tri_[f][static_cast<std::size_t>(c)], b = tri_[f][static_cast<std::size_t>((c + 1) % 3)];
            if (a != b)
                uses.push_back({edge_key(a, b), a < b ? static_cast<std::int32_t>(f + 1) : -static_cast<std::int32_t>(f + 1)});
        }
    std::sort(uses.begin(), uses.end());
    std::vector<char> open_shell(shells, 0);
    for (std::size_t i = 0; i < uses.size();) {
        std::size_t j = i;
        int balance = 0;
        for (; j < uses.size() && uses[j].first == uses[i].first; ++j)
            balance += uses[j].second > 0 ? 1 : -1;
        if (balance != 0)
            for (std::size_t k = i; k < j; ++k)
                open_shell[shell[static_cast<std::size_t>(std::abs(uses[k].second) - 1)]] = 1;
        i = j;
    }
    uses = {};
    if (options_.reorient_open_shells)
        reorient_open_shells(shell, open_shell);
    const bool by_part = in_.part_count() > 1 || !options_.shells_as_parts;
    group_.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        group_[f] = by_part ? in_.part_of(f) : shell[f];
    report().set_count("parts", by_part ? static_cast<double>(in_.part_count()) : shells);

    active_.assign(T.size(), 0);
    passthrough_.assign(T.size(), 0);
    std::size_t degenerate = 0, open_facets = 0, open_shells = 0;
    for (std::uint32_t s = 0; s < shells; ++s)
        open_shells += open_shell[s];
    box_.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f) {
        if (open_shell[shell[f]]) {
            passthrough_[f] = 1;
            ++open_facets;
            continue;
        }
        const auto& t = tri_[f];
        const IK::Point_3 a(P[T[f][0]].x, P[T[f][0]].y, P[T[f][0]].z), b(P[T[f][1]].x, P[T[f][1]].y, P[T[f][1]].z),
            c(P[T[f][2]].x, P[T[f][2]].y, P[T[f][2]].z);
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || CGAL::collinear(a, b, c)) {
            ++degenerate; // no area: no surface lost, no winding changed
            continue;
        }
        active_[f] = 1;
        box_[f] = a.bbox() + b.bbox() + c.bbox();
        all_box_ += box_[f];
    }
    report().set_count("degenerate_dropped", static_cast<double>(degenerate));
    report().set_count("open_shells_untouched", static_cast<double>(open_shells));
    report().set_count("open_facets_untouched", static_cast<double>(open_facets));
    if (open_facets > 0)
        report().warnings.push_back(
            "intersections: " + std::to_string(open_shells) + " open shell(s) (" + std::to_string(open_facets) +
            " facets) have no inside; they are kept as they are and not intersected with the rest");
    constraints_.resize(T.size());
    cut_.assign(T.size(), 0);
}

// Session 8. A shell whose edges do not balance may still be a cycle once oriented: Repair I
// orients across edges of two facets, and where manifold patches meet only at edges of three or
// more facets (a wall meeting a fin, sheets touching along an edge) it cannot tell which way a
// patch goes (common3d/beetle: 5 inconsistent edges, one open shell of 2 654 facets). Here each
// patch (facets joined across edges of exactly two facets, made consistent across them) gets a
// sign, chosen so that every other edge balances; a local search flips one patch at a time while
// that lowers the number of unbalanced edges. Only an assignment that balances every edge of the
// shell is used, and of its two global signs the one that keeps the larger area as Repair I
// oriented it. The shell is then a cycle and is united like the others; otherwise it stays open.
void Union::reorient_open_shells(const std::vector<std::uint32_t>& shell, std::vector<char>& open_shell)
{
    const auto& P = in_.positions;
    const auto& T = in_.triangles;
    const auto F = static_cast<std::uint32_t>(T.size());
    if (std::find(open_shell.begin(), open_shell.end(), char(1)) == open_shell.end())
        return;
    struct Use
    {
        std::uint64_t key;
        std::uint32_t facet;
        int dir;
    };
    std::vector<Use> uses;
    for (std::uint32_t f = 0; f < F; ++f) {
        if (!open_shell[shell[f]])
            continue;
        for (int c = 0; c < 3; ++c) {
            const auto a = tri_[f][static_cast<std::size_t>(c)], b = tri_[f][static_cast<std::size_t>((c + 1) % 3)];
            if (a != b)
                uses.push_back({edge_key(a, b), f, a < b ? 1 : -1});
        }
    }
    std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) { return x.key < y.key; });
    // Facets joined across two-facet edges, with the parity of each facet against its root.
    std::vector<std::uint32_t> parent(F);
    std::iota(parent.begin(), parent.end(), 0u);
    std::vector<signed char> parity(F, 1);
    const auto root = [&](std::uint32_t f, int& sign) {
        sign = 1;
        std::uint32_t r = f;
        while (parent[r] != r) {
            sign *= parity[r];
            r = parent[r];
        }
        // path compression with the parities composed
        int s = sign;
        while (parent[f] != r) {
            const auto next = parent[f];
            const int ps = parity[f];
            parent[f] = r;
            parity[f] = static_cast<signed char>(s);
            s *= ps;
            f = next;
        }
        return r;
    };
    std::vector<char> bad_shell(open_shell.size(), 0);
    std::vector<std::pair<std::size_t, std::size_t>> other; // ranges of uses: edges not of two facets
    for (std::size_t i = 0; i < uses.size();) {
        std::size_t j = i + 1;
        while (j < uses.size() && uses[j].key == uses[i].key)
            ++j;
        if (j - i == 2) {
            // s_f d_f + s_g d_g = 0
            const auto f = uses[i].facet, g = uses[i + 1].facet;
            const int want = -uses[i].dir * uses[i + 1].dir; // s_g / s_f
            int sf = 1, sg = 1;
            const auto rf = root(f, sf), rg = root(g, sg);
            if (rf == rg) {
                if (sf * sg != want)
                    bad_shell[shell[f]] = 1; // not orientable across its manifold edges
            } else {
                parent[rg] = rf;
                parity[rg] = static_cast<signed char>(sf * sg * want);
            }
        } else {
            other.push_back({i, j});
        }
        i = j;
    }
    // Patch signs, first as the majority (by area) of each patch has it.
    std::vector<double> area(F, 0.0), towards(F, 0.0);
    std::vector<int> face_sign(F, 1);
    for (std::uint32_t f = 0; f < F; ++f) {
        if (!open_shell[shell[f]])
            continue;
        int s = 1;
        const auto r = root(f, s);
        face_sign[f] = s;
        area[f] = 0.5 * glm::length(glm::cross(P[T[f][1]] - P[T[f][0]], P[T[f][2]] - P[T[f][0]]));
        towards[r] += s * area[f];
    }
    std::vector<int> patch_sign(F, 1);
    for (std::uint32_t f = 0; f < F; ++f)
        if (parent[f] == f && towards[f] < 0.0)
            patch_sign[f] = -1;
    // Constraints: each other edge's balance as a sum of patch signs.
    struct Term
    {
        std::uint32_t patch;
        int coef;
    };
    std::vector<std::vector<Term>> cons(other.size());
    std::vector<std::vector<std::uint32_t>> cons_of(F);
    for (std::size_t e = 0; e < other.size(); ++e) {
        auto& c = cons[e];
        for (std::size_t i = other[e].first; i < other[e].second; ++i) {
            const auto f = uses[i].facet;
            int s = 1;
            const auto r = root(f, s);
            const int coef = s * uses[i].dir;
            auto it = std::find_if(c.begin(), c.end(), [&](const Term& t) { return t.patch == r; });
            if (it == c.end())
                c.push_back({r, coef});
            else
                it->coef += coef;
        }
        for (const auto& t : c)
            cons_of[t.patch].push_back(static_cast<std::uint32_t>(e));
    }
    const auto unbalanced = [&](std::size_t e) {
        int b = 0;
        for (const auto& t : cons[e])
            b += t.coef * patch_sign[t.patch];
        return b != 0;
    };
    std::vector<std::size_t> left(open_shell.size(), 0);
    for (std::size_t e = 0; e < cons.size(); ++e)
        if (unbalanced(e))
            ++left[shell[uses[other[e].first].facet]];
    // Small patches first: Repair I orients the large ones from the outside; what it cannot
    // settle are the few facets between non-manifold edges.
    std::vector<double> patch_area(F, 0.0);
    std::vector<std::uint32_t> order;
    for (std::uint32_t f = 0; f < F; ++f)
        if (open_shell[shell[f]]) {
            int dummy = 1;
            patch_area[root(f, dummy)] += area[f];
        }
    for (std::uint32_t p = 0; p < F; ++p)
        if (parent[p] == p && !cons_of[p].empty() && open_shell[shell[p]] && !bad_shell[shell[p]])
            order.push_back(p);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return patch_area[a] < patch_area[b]; });
    for (int pass = 0; pass < 64; ++pass) {
        bool improved = false;
        for (const auto p : order) {
            if (left[shell[p]] == 0)
                continue;
            int before = 0, after = 0;
            for (const auto e : cons_of[p])
                before += unbalanced(e);
            patch_sign[p] = -patch_sign[p];
            for (const auto e : cons_of[p])
                after += unbalanced(e);
            if (after < before) {
                left[shell[p]] -= static_cast<std::size_t>(before - after);
                improved = true;
            } else {
                patch_sign[p] = -patch_sign[p];
            }
        }
        if (!improved)
            break;
    }
    // Shells that balance now: flip what the signs say (or the complement, if that keeps more).
    std::vector<double> flipped_area(open_shell.size(), 0.0), shell_area(open_shell.size(), 0.0);
    for (std::uint32_t f = 0; f < F; ++f) {
        const auto s = shell[f];
        if (!open_shell[s] || bad_shell[s] || left[s] != 0)
            continue;
        int dummy = 1;
        const auto r = root(f, dummy);
        shell_area[s] += area[f];
        if (face_sign[f] * patch_sign[r] < 0)
            flipped_area[s] += area[f];
    }
    std::size_t shells = 0, facets = 0;
    for (std::uint32_t f = 0; f < F; ++f) {
        const auto s = shell[f];
        if (!open_shell[s] || bad_shell[s] || left[s] != 0)
            continue;
        int dummy = 1;
        const auto r = root(f, dummy);
        const bool complement = flipped_area[s] > 0.5 * shell_area[s];
        if ((face_sign[f] * patch_sign[r] < 0) != complement) {
            std::swap(tri_[f][1], tri_[f][2]);
            ++facets;
        }
    }
    for (std::size_t s = 0; s < open_shell.size(); ++s)
        if (open_shell[s] && !bad_shell[s] && left[s] == 0) {
            open_shell[s] = 0;
            ++shells;
        }
    report().set_count("open_shells_reoriented", static_cast<double>(shells));
    report().set_count("facets_reoriented", static_cast<double>(facets));
    if (shells > 0)
        report().warnings.push_back("intersections: " + std::to_string(shells) +
                                    " shell(s) oriented across their non-manifold edges (" + std::to_string(facets) +
                                    " facets flipped) so that every edge balances; united as closed shells");
}

void Union::add_result(std::uint32_t f, std::uint32_t g, const EK::Triangle_3& tf, const EK::Triangle_3& tg)
{
    const auto r = CGAL::intersection(tf, tg);
    if (!r)
        return;
    std::vector<std::pair<EP, EP>> segs;
    std::vector<EP> pts;
    if (const EP* p = boost::get<EP>(&*r))
        pts.push_back(*p);
    else if (const EK::Segment_3* s = boost::get<EK::Segment_3>(&*r))
        segs.emplace_back(s->source(), s->target());
    else if (const EK::Triangle_3* t = boost::get<EK::Triangle_3>(&*r))
        for (int i = 0; i < 3; ++i)
            segs.emplace_back(t->vertex(i), t->vertex(i + 1));
    else if (const std::vector<EP>* poly = boost::get<std::vector<EP>>(&*r))
        for (std::size_t i = 0; i < poly->size(); ++i)
            segs.emplace_back((*poly)[i], (*poly)[(i + 1) % poly->size()]);
    // A result that is only shared corners or a shared edge changes nothing.
    auto is_corner = [&](const EP& p, const Tri& t) {
        return p == points_[t[0]] || p == points_[t[1]] || p == points_[t[2]];
    };
    bool trivial = true;
    for (const auto& p : pts)
        trivial = trivial && is_corner(p, tri_[f]) && is_corner(p, tri_[g]);
    for (const auto& [a, b] : segs)
        trivial = trivial && is_corner(a, tri_[f]) && is_corner(a, tri_[g]) && is_corner(b, tri_[f]) &&
                  is_corner(b, tri_[g]);
    if (trivial)
        return;
    ++facet_pairs_;
    for (const auto h : {f, g}) {
        auto& c = constraints_[h];
        c.points.insert(c.points.end(), pts.begin(), pts.end());
        c.segments.insert(c.segments.end(), segs.begin(), segs.end());
        cut_[h] = 1;
    }
    if (group_[f] != group_[g])
        group_pairs_.insert({std::min(group_[f], group_[g]), std::max(group_[f], group_[g])});
}

void Union::intersect_pairs()
{
    const auto& P = in_.positions;
    const auto& T = in_.triangles;
    std::vector<Box> boxes;
    for (std::uint32_t f = 0; f < T.size(); ++f)
        if (active_[f])
            boxes.emplace_back(box_[f], f);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
        pairs.emplace_back(a.info(), b.info());
    });
    report().set_count("box_pairs", static_cast<double>(pairs.size()));
    progress_.begin_phase("intersections: facet pairs", pairs.size());
    auto ip = [&](std::uint32_t f, int c) {
        const Vec3& p = P[T[f][static_cast<std::size_t>(c)]];
        return IK::Point_3(p.x, p.y, p.z);
    };
    auto et = [&](std::uint32_t f) {
        return EK::Triangle_3(points_[tri_[f][0]], points_[tri_[f][1]], points_[tri_[f][2]]);
    };
    std::size_t done = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> hits; // pairs that meet: exact constructions next
    for (const auto& [f, g] : pairs) {
        if ((++done & 4095u) == 0) {
            progress_.advance(4096);
            progress_.throw_if_stopped();
        }
        const auto &a = tri_[f], &b = tri_[g];
        int common = 0, ia = -1, ib = -1, ja = -1, jb = -1;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                if (a[static_cast<std::size_t>(i)] == b[static_cast<std::size_t>(j)]) {
                    (common == 0 ? ia : ja) = i;
                    (common == 0 ? ib : jb) = j;
                    ++common;
                }
        if (common > 0 && group_[f] != group_[g]) // parts touching in a vertex, an edge, a facet
            group_pairs_.insert({std::min(group_[f], group_[g]), std::max(group_[f], group_[g])});
        if (common == 3)
            continue; // the same triangle: both get the same constraints from everyone else
        if (common == 2) {
            // Only a coplanar fold (the other corners on the same side of the edge) overlaps.
            const IK::Point_3 p = ip(f, ia), q = ip(f, ja), r = ip(f, 3 - ia - ja), s = ip(g, 3 - ib - jb);
            if (!CGAL::coplanar(p, q, r, s) || CGAL::coplanar_orientation(p, q, r, s) != CGAL::POSITIVE)
                continue;
        } else if (common == 1) {
            // The other two corners of one facet strictly on one side of the other's plane:
            // they meet in the shared vertex only (most neighbours of a curved surface).
            const IK::Point_3 f0 = ip(f, 0), f1 = ip(f, 1), f2 = ip(f, 2), g0 = ip(g, 0), g1 = ip(g, 1), g2 = ip(g, 2);
            const auto og1 = CGAL::orientation(f0, f1, f2, ip(g, (ib + 1) % 3));
            if (og1 != CGAL::COPLANAR && og1 == CGAL::orientation(f0, f1, f2, ip(g, (ib + 2) % 3)))
                continue;
            const auto of1 = CGAL::orientation(g0, g1, g2, ip(f, (ia + 1) % 3));
            if (of1 != CGAL::COPLANAR && of1 == CGAL::orientation(g0, g1, g2, ip(f, (ia + 2) % 3)))
                continue;
            const IK::Triangle_3 tf(f0, f1, f2), tg(g0, g1, g2);
            const IK::Segment_3 sf(ip(f, (ia + 1) % 3), ip(f, (ia + 2) % 3)), sg(ip(g, (ib + 1) % 3), ip(g, (ib + 2) % 3));
            if (!CGAL::do_intersect(tf, sg) && !CGAL::do_intersect(tg, sf))
                continue; // they meet in the shared vertex only
        } else {
            const IK::Triangle_3 tf(ip(f, 0), ip(f, 1), ip(f, 2)), tg(ip(g, 0), ip(g, 1), ip(g, 2));
            if (!CGAL::do_intersect(tf, tg))
                continue;
        }
        hits.emplace_back(f, g);
    }
    pairs = {};
    // Session 16: facets of an assembly meet along curves (corpus: at most 5 pairs per facet);
    // a scrambled soup's long facets cross hundreds of others each, and cutting them costs
    // minutes to hours (the constraint segments on a facet cross each other). Only the cheap
    // tests have run so far.
    const auto facets = static_cast<std::size_t>(std::count(active_.begin(), active_.end(), char{1}));
    if (options_.max_pairs_per_facet > 0.0 &&
        static_cast<double>(hits.size()) > options_.max_pairs_per_facet * static_cast<double>(facets)) {
        PairBoundExceeded b{static_cast<std::size_t>(report().count("box_pairs")), hits.size(), facets, 0, {}};
        std::vector<std::uint32_t> k(T.size(), 0);
        for (const auto& [f, g] : hits) {
            ++k[f];
            ++k[g];
        }
        for (std::uint32_t f = 0; f < T.size(); ++f)
            if (k[f] > 0) {
                b.meeting.push_back(f);
                b.most = std::max<std::size_t>(b.most, k[f]);
            }
        throw b;
    }
    report().set_count("pairs_per_facet", facets > 0 ? static_cast<double>(hits.size()) / static_cast<double>(facets) : 0.0);
    for (const auto& [f, g] : hits)
        add_result(f, g, et(f), et(g));
    report().set_count("intersecting_facet_pairs", static_cast<double>(facet_pairs_));
    report().set_count("intersecting_pairs", static_cast<double>(group_pairs_.size()));
}

std::uint32_t Union::vertex_of(const EP& p)
{
    // A new point may be an input vertex (a curve through a corner): then its exact coordinates
    // are doubles, and it is found by them.
    const auto& e = CGAL::exact(p);
    std::array<double, 3> c{};
    bool doubles = true;
    for (int k = 0; k < 3 && doubles; ++k) {
        const auto iv = CGAL::to_interval(e[k]);
        doubles = iv.first == iv.second;
        c[static_cast<std::size_t>(k)] = iv.first + 0.0;
    }
    if (doubles) {
        const auto it = input_vertex_.find(c);
        if (it != input_vertex_.end())
            return it->second;
    }
    auto [it, fresh] = id_of_point_.try_emplace(p, static_cast<std::uint32_t>(points_.size()));
    if (fresh)
        points_.push_back(p);
    return it->second;
}

void Union::triangulate()
{
    const auto& T = in_.triangles;
    progress_.begin_phase("intersections: triangulate", T.size());
    std::size_t facets_cut = 0;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        // Every cut facet: one with hundreds of crossing constraints takes seconds on its own.
        if ((f & 1023u) == 0 || cut_[f])
            progress_.throw_if_stopped();
        if (!active_[f])
            continue;
        const auto& t = tri_[f];
        if (!cut_[f]) {
            sub_.push_back({t, f});
            continue;
        }
        // Copies, not references: vertex_of() below appends to points_, which can reallocate it
        // while lift() still reads a (a heap-use-after-free under ASan otherwise).
        const EP a = points_[t[0]], b = points_[t[1]], c = points_[t[2]];
        const EK::Vector_3 n = CGAL::cross_product(b - a, c - a);
        int k = 0;
        for (int i = 1; i < 3; ++i)
            if (CGAL::compare(CGAL::abs(n[i]), CGAL::abs(n[k])) == CGAL::LARGER)
                k = i;
        // Drop axis k, keeping the cyclic order (so orientation is kept when n[k] > 0).
        const int i0 = (k + 1) % 3, i1 = (k + 2) % 3;
        auto project = [&](const EP& p) { return EP2(p[i0], p[i1]); };
        auto lift = [&](const EP2& q) {
            EK::FT x[3];
            x[i0] = q.x();
            x[i1] = q.y();
            x[k] = a[k] - (n[i0] * (q.x() - a[i0]) + n[i1] * (q.y() - a[i1])) / n[k];
            return EP(x[0], x[1], x[2]);
        };
        CDT cdt;
        std::vector<EP> local;
        for (int i = 0; i < 3; ++i) {
            const auto vh = cdt.insert(project(points_[t[static_cast<std::size_t>(i)]]));
            vh->info().id = t[static_cast<std::size_t>(i)];
        }
        auto insert = [&](const EP& p) {
            const auto vh = cdt.insert(project(p));
            if (vh->info().id == invalid_id && vh->info().local < 0) {
                vh->info().local = static_cast<std::int32_t>(local.size());
                local.push_back(p);
            }
            return vh;
        };
        const auto& cons = constraints_[f];
        for (const auto& p : cons.points)
            insert(p);
        for (const auto& [p, q] : cons.segments) {
            const auto vp = insert(p), vq = insert(q);
            if (vp != vq)
                cdt.insert_constraint(vp, vq);
        }
        const bool flipped = CGAL::is_negative(n[k]);
        std::size_t pieces = 0;
        for (auto fh = cdt.finite_faces_begin(); fh != cdt.finite_faces_end(); ++fh) {
            std::array<std::uint32_t, 3> v{};
            for (int i = 0; i < 3; ++i) {
                auto& info = fh->vertex(i)->info();
                if (info.id == invalid_id)
                    info.id = vertex_of(info.local >= 0 ? local[static_cast<std::size_t>(info.local)]
                                                        : lift(fh->vertex(i)->point()));
                v[static_cast<std::size_t>(i)] = info.id;
            }
            if (flipped)
                std::swap(v[1], v[2]);
            sub_.push_back({v, f});
            ++pieces;
        }
        if (pieces > 1)
            ++facets_cut;
        else
            cut_[f] = 0; // only touched in its corners or along its edges
    }
    report().set_count("facets_cut", static_cast<double>(facets_cut));
    report().set_count("new_vertices", static_cast<double>(points_.size() - input_vertices_));
}

void Union::build_grids()
{
    const auto& T = in_.triangles;
    std::size_t n_active = 0;
    for (std::uint32_t f = 0; f < T.size(); ++f)
        n_active += active_[f];
    grid_n_ = static_cast<int>(std::clamp(std::sqrt(static_cast<double>(n_active) / 4.0), 1.0, 256.0));
    for (int k = 0; k < 3; ++k) {
        auto& cells = grid_[k];
        cells.assign(static_cast<std::size_t>(grid_n_ * grid_n_), {});
        for (std::uint32_t f = 0; f < T.size(); ++f) {
            if (!active_[f])
                continue;
            int lo[2], hi[2];
            for (int j = 0; j < 2; ++j) {
                const int a = (k + 1 + j) % 3;
                lo[j] = cell_of(a, box_[f].min(a));
                hi[j] = cell_of(a, box_[f].max(a));
            }
            for (int u = lo[0]; u <= hi[0]; ++u)
                for (int v = lo[1]; v <= hi[1]; ++v)
                    cells[static_cast<std::size_t>(u * grid_n_ + v)].push_back(f);
        }
    }
    stamp_.assign(T.size(), 0);
}

int Union::cell_of(int axis, double x) const
{
    const double lo = all_box_.min(axis), hi = all_box_.max(axis);
    const double t = hi > lo ? (x - lo) / (hi - lo) : 0.0;
    return std::clamp(static_cast<int>(t * grid_n_), 0, grid_n_ - 1);
}

// Signed count of the input facets crossed by a ray from the centroid of \p tri to its front
// side: the winding number of the input just in front of the triangle. The ray runs close to
// the axis of the triangle's dominant normal component, so a grid over the other two axes
// gives the few facets it can meet. A ray through an edge, a vertex or within a facet's plane
// is replaced by another (ok = false after many tries).
int Union::winding_front(const std::array<std::uint32_t, 3>& tri, bool& ok)
{
    const EP &A = points_[tri[0]], &B = points_[tri[1]], &C = points_[tri[2]];
    const EP q = CGAL::centroid(A, B, C);
    const auto qb = q.bbox();
    const double o[3] = {0.5 * (qb.xmin() + qb.xmax()), 0.5 * (qb.ymin() + qb.ymax()), 0.5 * (qb.zmin() + qb.zmax())};
    double diag = 1.0;
    for (int k = 0; k < 3; ++k)
        diag += all_box_.max(k) - all_box_.min(k);
    // Dominant axis of the normal and its sign, exactly: a sub-triangle between intersection
    // points a hair apart has a double normal of the wrong sign or none, and then every ray
    // points to its back and the patch stays unresolved (openfoam/buildings: 14 patches).
    const EK::Vector_3 N = CGAL::cross_product(B - A, C - A);
    int k = 0;
    for (int i = 1; i < 3; ++i)
        if (CGAL::abs(N.cartesian(i)) > CGAL::abs(N.cartesian(k)))
            k = i;
    const double sign = CGAL::sign(N.cartesian(k)) == CGAL::NEGATIVE ? -1.0 : 1.0;
    for (int attempt = 0; attempt < 32; ++attempt) {
        double d[3];
        for (auto& x : d) {
            rng_ = rng_ * 6364136223846793005ULL + 1442695040888963407ULL;
            x = (static_cast<double>(rng_ >> 11) / 9007199254740992.0 * 2.0 - 1.0) * (attempt < 16 ? 0.01 : 0.3);
        }
        d[k] = sign;
        const double reach = (sign > 0 ? all_box_.max(k) - o[k] : o[k] - all_box_.min(k)) + 0.01 * diag + 1.0;
        const double e[3] = {d[0] * reach, d[1] * reach, d[2] * reach};
        const EP r(o[0] + e[0], o[1] + e[1], o[2] + e[2]);
        if (CGAL::orientation(A, B, C, r) != CGAL::POSITIVE)
            continue; // not towards the front side: another direction
        // the facets whose boxes the ray's (u, v) shadow can meet
        ++stamp_value_;
        std::vector<std::uint32_t> cand;
        {
            int lo[2], hi[2];
            for (int j = 0; j < 2; ++j) {
                const int a = (k + 1 + j) % 3;
                const double m = 1e-9 * diag;
                lo[j] = cell_of(a, std::min(o[a], o[a] + e[a]) - m);
                hi[j] = cell_of(a, std::max(o[a], o[a] + e[a]) + m);
            }
            for (int u = lo[0]; u <= hi[0]; ++u)
                for (int v = lo[1]; v <= hi[1]; ++v)
                    for (const auto f : grid_[k][static_cast<std::size_t>(u * grid_n_ + v)])
                        if (stamp_[f] != stamp_value_) {
                            stamp_[f] = stamp_value_;
                            cand.push_back(f);
                        }
        }
        const double margin = 1e-9 * diag + 1e-300;
        int w = 0;
        bool degenerate = false;
        for (const auto f : cand) {
            const auto& bx = box_[f];
            double t0 = 0.0, t1 = 1.0;
            bool miss = false;
            for (int a = 0; a < 3 && !miss; ++a) {
                const double lo = bx.min(a) - margin, hi = bx.max(a) + margin;
                if (std::abs(e[a]) < 1e-300) {
                    miss = o[a] < lo || o[a] > hi;
                    continue;
                }
                double a0 = (lo - o[a]) / e[a], a1 = (hi - o[a]) / e[a];
                if (a0 > a1)
                    std::swap(a0, a1);
                t0 = std::max(t0, a0 - 1e-9);
                t1 = std::min(t1, a1 + 1e-9);
                miss = t0 > t1;
            }
            if (miss)
                continue;
            const EP &a = points_[tri_[f][0]], &b = points_[tri_[f][1]], &c = points_[tri_[f][2]];
            const auto oq = CGAL::orientation(a, b, c, q);
            const auto orr = CGAL::orientation(a, b, c, r);
            if (oq == CGAL::COPLANAR) {
                if (orr == CGAL::COPLANAR) {
                    degenerate = true; // the ray lies in the facet's plane
                    break;
                }
                continue; // leaves the plane at q, which is not inside this facet
            }
            if (orr == oq || orr == CGAL::COPLANAR)
                continue;
            const auto s1 = CGAL::orientation(q, r, a, b), s2 = CGAL::orientation(q, r, b, c),
                       s3 = CGAL::orientation(q, r, c, a);
            const int pos = (s1 == CGAL::POSITIVE) + (s2 == CGAL::POSITIVE) + (s3 == CGAL::POSITIVE);
            const int neg = (s1 == CGAL::NEGATIVE) + (s2 == CGAL::NEGATIVE) + (s3 == CGAL::NEGATIVE);
            if (pos > 0 && neg > 0)
                continue; // misses the facet
            if (pos + neg < 3) {
                degenerate = true; // through an edge or a vertex
                break;
            }
            w += oq == CGAL::NEGATIVE ? 1 : -1; // leaving through the front: was inside
        }
        if (!degenerate) {
            ok = true;
            return w;
        }
        ++retries_;
    }
    ok = false;
    return 0;
}

void Union::classify()
{
    progress_.begin_phase("intersections: classify", 0);
    // Coincident sub-triangles (coplanar overlaps, duplicate facets) are one group; its signed
    // multiplicity is the jump of the winding number across it.
    std::unordered_map<std::array<std::uint32_t, 3>, std::uint32_t, KeyHash> group_of;
    group_of.reserve(sub_.size() * 2);
    for (std::uint32_t s = 0; s < sub_.size(); ++s) {
        auto key = sub_[s].v;
        std::sort(key.begin(), key.end());
        auto [it, fresh] = group_of.try_emplace(key, static_cast<std::uint32_t>(rep_.size()));
        if (fresh) {
            rep_.push_back(sub_[s].v);
            members_.push_back({});
            mult_.push_back(0);
        }
        const auto g = it->second;
        const auto& r = rep_[g];
        const auto& v = sub_[s].v;
        const bool same = (v[0] == r[0] && v[1] == r[1]) || (v[0] == r[1] && v[1] == r[2]) ||
                          (v[0] == r[2] && v[1] == r[0]);
        members_[g].push_back({s, same ? 1 : -1});
        mult_[g] += same ? 1 : -1;
    }
    const auto G = static_cast<std::uint32_t>(rep_.size());
    report().set_count("coincident_groups", static_cast<double>(
        std::count_if(members_.begin(), members_.end(), [](const auto& m) { return m.size() > 1; })));

    // Patches: groups joined across edges that exactly two single groups use, in opposite
    // directions. No other surface passes there, so the winding number is the same on both.
    struct EdgeUse
    {
        std::uint64_t key;
        std::uint32_t group;
        bool forward;
    };
    std::vector<EdgeUse> uses;
    uses.reserve(3 * G);
    for (std::uint32_t g = 0; g < G; ++g)
        for (int c = 0; c < 3; ++c) {
            const auto a = rep_[g][static_cast<std::size_t>(c)], b = rep_[g][static_cast<std::size_t>((c + 1) % 3)];
            uses.push_back({edge_key(a, b), g, a < b});
        }
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) { return x.key < y.key; });
    std::vector<std::uint32_t> parent(G);
    std::iota(parent.begin(), parent.end(), 0u);
    for (std::size_t i = 0; i < uses.size();) {
        std::size_t j = i + 1;
        while (j < uses.size() && uses[j].key == uses[i].key)
            ++j;
        const bool joins = j - i == 2 && members_[uses[i].group].size() == 1 &&
                           members_[uses[i + 1].group].size() == 1 && uses[i].forward != uses[i + 1].forward;
        if (joins)
            unite(parent, uses[i].group, uses[i + 1].group);
        else
            curve_edge_[uses[i].key] = 1;
        i = j;
    }
    std::vector<std::uint32_t> seed(G, invalid_id);
    std::vector<std::uint32_t> patch_of(G);
    std::size_t patches = 0;
    for (std::uint32_t g = 0; g < G; ++g) {
        const auto r = find_root(parent, g);
        if (seed[r] == invalid_id) {
            seed[r] = g;
            ++patches;
        }
        patch_of[g] = r;
    }
    report().set_count("patches", static_cast<double>(patches));
    // One ray per patch, from its seed group.
    build_grids();
    std::vector<signed char> decision(G, 0); // per root: 1 keep, -1 keep flipped, 0 drop, 2 unresolved
    std::size_t unresolved = 0;
    for (std::uint32_t g = 0; g < G; ++g) {
        if (seed[g] == invalid_id)
            continue;
        progress_.throw_if_stopped();
        const auto s = seed[g];
        bool ok = false;
        const int wf = winding_front(rep_[s], ok);
        if (!ok) {
            decision[g] = 2;
            ++unresolved;
            continue;
        }
        const int wb = wf + mult_[s];
        if (wf <= 0 && wb > 0)
            decision[g] = 1;
        else if (wb <= 0 && wf > 0)
            decision[g] = -1;
    }
    report().set_count("ray_retries", static_cast<double>(retries_));
    report().set_count("unresolved_patches", static_cast<double>(unresolved));
    keep_.assign(G, 0);
    flip_.assign(G, 0);
    unresolved_.assign(G, 0);
    std::size_t removed = 0;
    for (std::uint32_t g = 0; g < G; ++g) {
        const auto d = decision[patch_of[g]];
        if (d == 2) {
            // Never delete what cannot be classified: keep it as its majority facet had it.
            keep_[g] = mult_[g] != 0;
            flip_[g] = mult_[g] < 0;
            unresolved_[g] = 1;
        } else {
            keep_[g] = d != 0;
            flip_[g] = d < 0;
        }
        if (!keep_[g])
            removed += members_[g].size();
    }
    report().set_count("pieces_removed_inside", static_cast<double>(removed));
    // Shells that no curve touches and that went as a whole.
    std::vector<char> patch_cut(G, 0), patch_kept(G, 0);
    for (std::uint32_t g = 0; g < G; ++g) {
        for (const auto& [s, sign] : members_[g])
            if (cut_[sub_[s].facet] || members_[g].size() > 1)
                patch_cut[patch_of[g]] = 1;
        if (keep_[g])
            patch_kept[patch_of[g]] = 1;
    }
    std::size_t shells_removed = 0;
    for (std::uint32_t g = 0; g < G; ++g)
        if (seed[g] != invalid_id && !patch_cut[g] && !patch_kept[g])
            ++shells_removed;
    report().set_count("shells_removed_inside", static_cast<double>(shells_removed));
}

void Union::output()
{
    progress_.begin_phase("intersections: output", 0);
    IndexedSoup& out = result_.surface;
    out.part_names = in_.part_names;
    std::vector<std::uint32_t> out_vertex(points_.size(), invalid_id);
    std::vector<char> movable, cut_new;
    auto vid = [&](std::uint32_t v) {
        if (out_vertex[v] == invalid_id) {
            out_vertex[v] = static_cast<std::uint32_t>(out.positions.size());
            const EP& p = points_[v];
            const Vec3 q{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
            out.positions.push_back(q);
            // Rounded and checked: the points the cut created and, for a float32 output, every
            // point that float32 cannot hold (a double input, or points earlier stages made).
            const bool not_float = float_value(q.x) != q.x || float_value(q.y) != q.y || float_value(q.z) != q.z;
            movable.push_back(v >= input_vertices_ || (options_.round_to_float && options_.round_inputs_to_float && not_float) ? 1 : 0);
            cut_new.push_back(v >= input_vertices_ ? 1 : 0);
        }
        return out_vertex[v];
    };
    std::vector<std::uint32_t> unresolved_out;
    for (std::uint32_t g = 0; g < rep_.size(); ++g) {
        if (!keep_[g])
            continue;
        auto t = rep_[g];
        if (flip_[g])
            std::swap(t[1], t[2]);
        const auto f = sub_[members_[g].front().first].facet;
        if (unresolved_[g])
            unresolved_out.push_back(static_cast<std::uint32_t>(out.triangles.size()));
        out.triangles.push_back({vid(t[0]), vid(t[1]), vid(t[2])});
        out.part.push_back(in_.part_of(f));
        out.source_facet.push_back(in_.source_of(f));
        result_.input_facet.push_back(f);
    }
    const auto& T = in_.triangles;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        if (!passthrough_[f])
            continue;
        out.triangles.push_back({vid(tri_[f][0]), vid(tri_[f][1]), vid(tri_[f][2])});
        out.part.push_back(in_.part_of(f));
        out.source_facet.push_back(in_.source_of(f));
        result_.input_facet.push_back(f);
    }
    report().set_count("output_facets", static_cast<double>(out.triangles.size()));
    lap("seconds_output");

    // Rounding: new points to float32 values, checked exactly; where rounding spoils a facet,
    // neighbouring float values are tried. Where the input is float32 itself (every STL), or the
    // output will be float32 (round_inputs_to_float: then every point float32 cannot hold is
    // rounded). Float32 points of the input never move. Otherwise the new points stay exact
    // doubles (on the input surface to 1e-16), checked the same way.
    bool float_input = true;
    for (const auto& p : in_.positions)
        for (int k = 0; k < 3; ++k)
            float_input = float_input && float_value(p[k]) == p[k];
    report().set_count("float_input", float_input ? 1 : 0);
    const bool to_float = options_.round_to_float && (float_input || options_.round_inputs_to_float);
    auto rounding = round_to_float(out.positions, out.triangles, movable, to_float, progress_);
    for (const auto& [f, n] : rounding.took_attributes_of) {
        out.part[f] = out.part[n];
        out.source_facet[f] = out.source_facet[n];
        result_.input_facet[f] = result_.input_facet[n];
    }
    // Distinct exact points that round to the same coordinates (closer than the rounding step):
    // one vertex, and the facets between them, of no area once rounded, go. This collapses
    // edges shorter than the rounding only; the check is then redone on the whole output.
    std::size_t collapsed = 0, rounding_rounds = 1, near_merges = 0;
    int near_pass = 0; // merges of near vertices tried: 0, 1 (two float steps), 2 (wide)
    for (bool again = true; again;) {
        again = false;
        std::unordered_map<std::array<double, 3>, std::uint32_t, BitsHash> at;
        std::vector<std::uint32_t> rep(out.positions.size());
        bool any = false;
        std::vector<char> used(out.positions.size(), 0);
        for (const auto& t : out.triangles)
            for (const auto v : t)
                used[v] = 1;
        for (std::uint32_t v = 0; v < out.positions.size(); ++v) {
            rep[v] = v;
            if (!used[v])
                continue; // collapsed away in an earlier round
            const auto& p = out.positions[v];
            rep[v] = at.try_emplace(std::array<double, 3>{p.x + 0.0, p.y + 0.0, p.z + 0.0}, v).first->second;
            any = any || rep[v] != v;
        }
        // A new vertex that no float value nearby makes clean, within two float steps of a
        // neighbour it shares an edge with (an intersection curve passing a hair from an input
        // vertex, or two curve points a hair apart): merged into that neighbour, as the collapse
        // above merges points that round to the same value. Input vertices never move; the link
        // condition keeps the surface manifold; the check below sees the result.
        // A second pass (session 6), only where bad facets are still left after the first and
        // the snap rounds: merges within 1e-5 of the diagonal, the distance separate_touching
        // moves solids apart by, and never one that turns a facet around v over
        // (openfoam/buildings: a cluster of cut facets 1e-4 to 1e-2 across, 7 to 700 float steps,
        // folded by the rounding of its corners).
        if (!any && near_pass < 2 && to_float && !rounding.bad_facets.empty()) {
            const bool wide = near_pass == 1;
            ++near_pass;
            double big = 0;
            Vec3 lo_box(1e300), hi_box(-1e300);
            for (const auto& p : out.positions) {
                big = std::max({big, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
                lo_box = glm::min(lo_box, p);
                hi_box = glm::max(hi_box, p);
            }
            const double near = wide ? std::max(std::ldexp(big, -22), 1e-5 * glm::length(hi_box - lo_box))
                                     : std::ldexp(big, -22);
            std::vector<std::vector<std::uint32_t>> around(out.positions.size());
            for (std::uint32_t f = 0; f < out.triangles.size(); ++f)
                for (const auto v : out.triangles[f])
                    around[v].push_back(f);
            std::vector<char> taken(out.positions.size(), 0);
            auto neighbours = [&](std::uint32_t v) {
                std::vector<std::uint32_t> n;
                for (const auto f : around[v])
                    for (const auto x : out.triangles[f])
                        if (x != v)
                            n.push_back(x);
                std::sort(n.begin(), n.end());
                n.erase(std::unique(n.begin(), n.end()), n.end());
                return n;
            };
            // Every edge at v and w used by exactly two facets, before and after v goes into w.
            auto manifold_after = [&](std::uint32_t v, std::uint32_t w) {
                std::map<std::uint32_t, int> before, after;
                for (const auto x : {v, w})
                    for (const auto f : around[x])
                        for (const auto y : out.triangles[f])
                            if (y != x)
                                ++before[(x == v ? 0x80000000u : 0u) | y];
                for (const auto& [k, n] : before)
                    if (n != 2)
                        return false;
                for (const auto x : {v, w})
                    for (const auto f : around[x]) {
                        const auto& t = out.triangles[f];
                        const bool both = (t[0] == v || t[1] == v || t[2] == v) && (t[0] == w || t[1] == w || t[2] == w);
                        if (both || (x == w && (t[0] == v || t[1] == v || t[2] == v)))
                            continue; // collapses, or counted from v's side
                        for (const auto y : t)
                            if (y != v && y != w)
                                ++after[y];
                    }
                for (const auto& [y, n] : after)
                    if (n != 2)
                        return false;
                return true;
            };
            for (const auto bf : rounding.bad_facets)
                for (const auto v : out.triangles[bf]) {
                    if (!movable[v] || taken[v] || rep[v] != v)
                        continue;
                    std::uint32_t best = invalid_id;
                    double best_d = near;
                    const auto nv = neighbours(v);
                    for (const auto w : nv) {
                        if (taken[w] || rep[w] != w)
                            continue;
                        const double d = glm::length(out.positions[w] - out.positions[v]);
                        if (d > best_d)
                            continue;
                        // link condition: the common neighbours are the facets' third corners
                        std::vector<std::uint32_t> third;
                        for (const auto f : around[v]) {
                            const auto& t = out.triangles[f];
                            if (t[0] == w || t[1] == w || t[2] == w)
                                for (const auto x : t)
                                    if (x != v && x != w)
                                        third.push_back(x);
                        }
                        std::sort(third.begin(), third.end());
                        const auto nw = neighbours(w);
                        std::vector<std::uint32_t> common;
                        std::set_intersection(nv.begin(), nv.end(), nw.begin(), nw.end(), std::back_inserter(common));
                        if (third.size() != 2 || common != third || !manifold_after(v, w))
                            continue;
                        if (wide) { // no facet around v turned over (or flattened) by the move
                            bool turns = false;
                            for (const auto f : around[v]) {
                                const auto& t = out.triangles[f];
                                if (t[0] == w || t[1] == w || t[2] == w)
                                    continue;
                                Tri nt = t;
                                for (auto& x : nt)
                                    if (x == v)
                                        x = w;
                                const auto& P = out.positions;
                                const Vec3 n0 = glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
                                const Vec3 n1 = glm::cross(P[nt[1]] - P[nt[0]], P[nt[2]] - P[nt[0]]);
                                turns = turns || !(glm::dot(n0, n1) > 0.0);
                            }
                            if (turns)
                                continue;
                        }
                        best = w;
                        best_d = d;
                    }
                    if (best == invalid_id)
                        continue;
                    rep[v] = best;
                    taken[v] = taken[best] = 1;
                    any = true;
                    ++near_merges;
                }
            if (!any && near_pass == 1)
                again = true; // nothing within two float steps: the wide pass next
        }
        if (any) {
            std::vector<std::uint32_t> new_index(out.triangles.size(), invalid_id);
            std::size_t w = 0;
            for (std::size_t f = 0; f < out.triangles.size(); ++f) {
                Tri t = out.triangles[f];
                for (auto& v : t)
                    v = rep[v];
                if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
                    ++collapsed;
                    continue;
                }
                out.triangles[w] = t;
                out.part[w] = out.part[f];
                out.source_facet[w] = out.source_facet[f];
                result_.input_facet[w] = result_.input_facet[f];
                new_index[f] = static_cast<std::uint32_t>(w++);
            }
            out.triangles.resize(w);
            out.part.resize(w);
            out.source_facet.resize(w);
            result_.input_facet.resize(w);
            std::vector<std::uint32_t> still;
            for (const auto f : unresolved_out)
                if (new_index[f] != invalid_id)
                    still.push_back(new_index[f]);
            unresolved_out = still;
            std::set<std::uint32_t> bad;
            for (const auto& [f, g] : self_intersections(out.positions, out.triangles)) {
                bad.insert(f);
                bad.insert(g);
            }
            for (std::uint32_t f = 0; f < out.triangles.size(); ++f)
                if (degenerate(out.positions, out.triangles[f]))
                    bad.insert(f);
            rounding.bad_facets.assign(bad.begin(), bad.end());
            report().set_count("output_facets", static_cast<double>(out.triangles.size()));
            // The collapse moves the facets around a merged vertex: where that made them meet
            // others, the snap search runs again on the collapsed output (from the rounded
            // values), then the collapse and the check once more (at most three rounds).
            if (!bad.empty() && to_float && rounding_rounds < 3) {
                ++rounding_rounds;
                // Only the vertices of bad facets are searched (the search moves nothing else
                // either); a bad facet with no movable vertex stays bad.
                std::vector<char> suspect(out.positions.size(), 0);
                std::vector<std::uint32_t> fixed_bad;
                for (const auto f : bad) {
                    bool any_movable = false;
                    for (const auto v : out.triangles[f])
                        if (movable[v]) {
                            suspect[v] = 1;
                            any_movable = true;
                        }
                    if (!any_movable)
                        fixed_bad.push_back(f);
                }
                auto again_out = round_to_float(out.positions, out.triangles, suspect, to_float, progress_);
                if (!fixed_bad.empty()) { // still bad once their partners moved?
                    std::vector<char> subset(out.triangles.size(), 0);
                    for (const auto f : fixed_bad)
                        subset[f] = 1;
                    for (const auto& [f, g] : self_intersections(out.positions, out.triangles, &subset))
                        for (const auto h : {f, g})
                            again_out.bad_facets.push_back(h);
                    for (const auto f : fixed_bad)
                        if (degenerate(out.positions, out.triangles[f]))
                            again_out.bad_facets.push_back(f);
                }
                std::sort(again_out.bad_facets.begin(), again_out.bad_facets.end());
                again_out.bad_facets.erase(std::unique(again_out.bad_facets.begin(), again_out.bad_facets.end()),
                                           again_out.bad_facets.end());
                for (const auto& [f, n] : again_out.took_attributes_of) {
                    out.part[f] = out.part[n];
                    out.source_facet[f] = out.source_facet[n];
                    result_.input_facet[f] = result_.input_facet[n];
                }
                rounding.rounded += again_out.rounded;
                rounding.snapped_elsewhere += again_out.snapped_elsewhere;
                rounding.needles_split += again_out.needles_split;
                rounding.kept_double = std::move(again_out.kept_double);
                rounding.bad_facets = std::move(again_out.bad_facets);
                again = true;
            } else if (!bad.empty() && to_float && near_pass < 2) {
                again = true; // one more round, for the merges of near vertices below
            }
        }
    }
    report().set_count("rounding_rounds", static_cast<double>(rounding_rounds));
    report().set_count("rounding_near_merges", static_cast<double>(near_merges));
    report().set_count("needles_split", static_cast<double>(rounding.needles_split));
    report().set_count("collapsed_facets", static_cast<double>(collapsed));
    // Intersection-curve edges, on output vertex ids (kept up to date by the step below).
    std::set<std::uint64_t> curve_out;
    {
        std::vector<std::uint32_t> global_of(out.positions.size());
        for (std::uint32_t v = 0; v < out_vertex.size(); ++v)
            if (out_vertex[v] != invalid_id)
                global_of[out_vertex[v]] = v;
        for (const auto& t : out.triangles)
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                if (curve_edge_.count(edge_key(global_of[a], global_of[b])))
                    curve_out.insert(edge_key(a, b));
            }
    }
    // Paper step 6: stretched facets the cut created, removed where that moves nothing (by more
    // than the output's own precision) and keeps the curves; only on a clean result.
    if (options_.improve_cut_facets && unresolved_out.empty() && rounding.bad_facets.empty() &&
        !out.triangles.empty()) {
        Vec3 lo = out.positions.front(), hi = lo;
        double big = 0;
        for (const auto& p : out.positions) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
            big = std::max({big, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
        }
        const double tol = to_float ? std::ldexp(big, -23) : 1e-12 * glm::length(hi - lo);
        auto imp = improve_cut_facets(out.positions, out.triangles, cut_new, out.part, curve_out, tol, progress_);
        if (imp.collapses + imp.flips > 0) {
            std::vector<std::uint32_t> part;
            std::vector<std::uint32_t> src, inf;
            for (const auto f : imp.origin) {
                part.push_back(out.part[f]);
                src.push_back(out.source_facet[f]);
                inf.push_back(result_.input_facet[f]);
            }
            out.part = std::move(part);
            out.source_facet = std::move(src);
            result_.input_facet = std::move(inf);
            // drop the vertices collapsed away
            std::vector<std::uint32_t> remap(out.positions.size(), invalid_id);
            std::vector<Vec3> pos;
            for (auto& t : out.triangles)
                for (auto& v : t) {
                    if (remap[v] == invalid_id) {
                        remap[v] = static_cast<std::uint32_t>(pos.size());
                        pos.push_back(out.positions[v]);
                    }
                    v = remap[v];
                }
            out.positions = std::move(pos);
            std::set<std::uint64_t> c2;
            for (const auto k : curve_out) {
                const auto a = remap[static_cast<std::uint32_t>(k >> 32)], b = remap[static_cast<std::uint32_t>(k)];
                c2.insert(edge_key(a, b));
            }
            curve_out = std::move(c2);
        }
        report().set_count("step6_slivers_before", static_cast<double>(imp.slivers_before));
        report().set_count("step6_slivers_after", static_cast<double>(imp.slivers_after));
        report().set_count("step6_collapses", static_cast<double>(imp.collapses));
        report().set_count("step6_flips", static_cast<double>(imp.flips));
        report().set_count("step6_reverted", imp.reverted ? 1 : 0);
        report().set_count("output_facets", static_cast<double>(out.triangles.size()));
    }
    if (options_.verify_output) {
        // The whole output, exactly, on the coordinates as they will be written (the check
        // above already covers every facet with a new vertex, which is all that can be wrong).
        std::set<std::uint32_t> bad(rounding.bad_facets.begin(), rounding.bad_facets.end());
        for (const auto& [f, g] : self_intersections(out.positions, out.triangles)) {
            bad.insert(f);
            bad.insert(g);
        }
        for (std::uint32_t f = 0; f < out.triangles.size(); ++f)
            if (degenerate(out.positions, out.triangles[f]))
                bad.insert(f);
        rounding.bad_facets.assign(bad.begin(), bad.end());
    }
    report().set_count("rounded_to_float", static_cast<double>(rounding.rounded));
    report().set_count("rounded_to_other_float", static_cast<double>(rounding.snapped_elsewhere));
    report().set_count("kept_double", static_cast<double>(rounding.kept_double.size()));
    if (!rounding.kept_double.empty())
        report().warnings.push_back("intersections: " + std::to_string(rounding.kept_double.size()) +
                                    " new vertices keep their double value (every float32 value near "
                                    "them makes a facet intersect or collapse): a float32 STL will not "
                                    "be free of intersections there");
    lap("seconds_rounding");

    // Intersection curves: arrangement edges where patches meet, between kept facets.
    std::map<std::uint32_t, std::vector<std::uint32_t>> adjacency;
    {
        // Edge uses by sorting, not an unordered_map (0.12-0.3 s on counter; session 8).
        std::set<std::uint64_t> seen;
        std::vector<std::uint64_t> uses;
        uses.reserve(3 * out.triangles.size());
        for (const auto& t : out.triangles)
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                uses.push_back(edge_key(a, b));
                if (!curve_out.count(edge_key(a, b)) ||
                    !seen.insert(edge_key(a, b)).second)
                    continue;
                adjacency[a].push_back(b);
                adjacency[b].push_back(a);
            }
        std::sort(uses.begin(), uses.end());
        std::size_t nm = 0;
        for (std::size_t i = 0; i < uses.size();) {
            std::size_t j = i + 1;
            while (j < uses.size() && uses[j] == uses[i])
                ++j;
            nm += j - i > 2;
            i = j;
        }
        report().set_count("nonmanifold_edges_by_contact", static_cast<double>(nm));
        if (nm > 0)
            report().warnings.push_back("intersections: " + std::to_string(nm) +
                                        " edges of the union are non-manifold: solids touch there along "
                                        "an edge (geometry, not moved)");
        report().set_count("intersection_edges", static_cast<double>(seen.size()));
    }
    ElementSet curves = intersection_curves(adjacency);
    report().set_count("curves", static_cast<double>(curves.offsets.size() - 1));
    report().flagged.push_back(std::move(curves));
    ElementSet part_pairs{"part_pair", ElementType::Part,
                          "pairs of parts whose surfaces intersect or touch (shell ids when the input has one part)",
                          {}, {}};
    for (const auto& [p1, p2] : group_pairs_) {
        part_pairs.ids.push_back(p1);
        part_pairs.ids.push_back(p2);
    }
    report().flagged.push_back(std::move(part_pairs));
    ElementSet cut_set{"cut_facet", ElementType::Facet,
                       "output facets that are pieces of an input facet cut by an intersection", {}, {}};
    for (std::uint32_t f = 0; f < result_.input_facet.size(); ++f)
        if (cut_[result_.input_facet[f]])
            cut_set.ids.push_back(f);
    report().changed.push_back(std::move(cut_set));

    // Issue #4 item 4, where it cannot be resolved: an open shell has no inside, so its own
    // folds and crossings (and those with the solids) stay; they are reported pair by pair.
    // The collapses and step 6 renumber the facets: pass-through ones are known by their input
    // facet.
    {
        std::vector<char> open_facet(out.triangles.size(), 0);
        bool any_open = false;
        for (std::uint32_t f = 0; f < out.triangles.size(); ++f) {
            const auto g = result_.input_facet[f];
            open_facet[f] = g < passthrough_.size() && passthrough_[g] ? 1 : 0;
            any_open = any_open || open_facet[f];
        }
        ElementSet open_pairs{"open_shell_crossing", ElementType::Facet,
                              "pairs of facets that cross where one is in an open shell (no inside: not "
                              "resolved), two ids per pair",
                              {}, {}};
        if (any_open)
            for (const auto& [f, g] : self_intersections(out.positions, out.triangles, &open_facet)) {
                open_pairs.ids.push_back(f);
                open_pairs.ids.push_back(g);
            }
        const auto n = open_pairs.ids.size() / 2;
        report().set_count("open_shell_crossing_pairs", static_cast<double>(n));
        if (n > 0) {
            report().warnings.push_back("intersections: " + std::to_string(n) +
                                        " crossing facet pairs involve an open shell and are left as they are");
            report().flagged.push_back(std::move(open_pairs));
        }
    }
    std::set<std::uint32_t> bad(unresolved_out.begin(), unresolved_out.end());
    bad.insert(rounding.bad_facets.begin(), rounding.bad_facets.end());
    if (!bad.empty()) {
        result_.all_fixed = false;
        ElementSet u{"unresolved_facet", ElementType::Facet,
                     "facets that still intersect after the union, or could not be classified", {}, {}};
        u.ids.assign(bad.begin(), bad.end());
        report().flagged.push_back(std::move(u));
        report().warnings.push_back("intersections: some intersections could not be resolved (" +
                                    std::to_string(bad.size()) + " facets flagged)");
    }
    report().set_count("unresolved_facets", static_cast<double>(bad.size()));
    lap("seconds_report");
}

IntersectionResult Union::run()
{
    const auto t0 = std::chrono::steady_clock::now();
    report().stage = "intersections";
    report().set_count("input_facets", static_cast<double>(in_.triangles.size()));
    report().set_count("method_arrangement", 1);
    progress_.throw_if_stopped();
    prepare();
    lap("seconds_prepare");
    intersect_pairs();
    lap("seconds_intersect");
    triangulate();
    lap("seconds_refine");
    classify();
    lap("seconds_classify");
    output();
    report().set_count("flips", 0); // the CGAL method's flips; step 6 here: step6_*
    report().set_count("part_by_part", 0);
    report().set_count("all_fixed", result_.all_fixed ? 1.0 : 0.0);
    report().seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return std::move(result_);
}

} // namespace

namespace {

// Session 9: stacked layers (thingi10k/42722, 49220, 55581). A CAD export that glues one body
// onto another sometimes drops the contact face of one of them and does not split the other's
// face where the first one ends: the shell then has edges used an odd number of times, no
// orientation balances them and the union passed the shell through as open. Before the union,
// where (and only where) edges are odd:
// - T-junctions: an odd edge with a vertex of another odd edge on it (exactly, or within
//   1e-6 of the diagonal of the line) is split there: every facet on the edge becomes two, on
//   the existing vertex (no point moves; the facet's edge is snapped onto the vertex).
// - caps: what is left of the odd edges forms cycles (every vertex has an even number of odd
//   edges). A cycle component that is planar within 2e-4 of the diagonal is the rim of a body
//   whose contact face is missing: it is closed by the constrained triangulation of its rim
//   (existing vertices only, even-odd inside), oriented to balance the rim. The cap lies on the
//   face the body was glued to; the union then removes both as a wall of multiplicity 0.
// - walls (session 11): a rim left after both that bounds, mod 2, a set of existing facets
//   lying inside the solid the rest closes (fin faces and floor strips kept between glued
//   bodies whose own contact faces are gone) loses those facets (find_internal_walls()).
// A shell without odd edges is not touched, so clean models are unchanged.
struct LayerClosing
{
    IndexedSoup soup;
    std::vector<std::uint32_t> origin; // facet of soup -> facet of the input
    std::size_t splits = 0, snapped = 0, caps = 0, cap_facets = 0, odd_before = 0, odd_after = 0;
    std::size_t walls = 0, wall_facets = 0, walls_refused = 0;
    double wall_area = 0.0;
    std::vector<Vec3> wall_rims;                 // rim points of each wall removed, grouped
    std::vector<std::uint32_t> wall_rim_offsets; // walls + 1 entries, or empty
    bool changed = false;
};

LayerClosing close_layers(const IndexedSoup& in, bool remove_walls)
{
    LayerClosing r;
    const auto& P = in.positions;
    // Fast exit on the ids as they are: identifying equal points only adds even counts together,
    // so a soup whose edges are all even on its own ids is even on the canonical ones too.
    {
        std::vector<std::uint64_t> keys;
        keys.reserve(3 * in.triangles.size());
        for (const auto& t : in.triangles)
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                if (a != b)
                    keys.push_back(edge_key(a, b));
            }
        std::sort(keys.begin(), keys.end());
        bool all_even = true;
        for (std::size_t i = 0; i < keys.size() && all_even;) {
            std::size_t j = i;
            while (j < keys.size() && keys[j] == keys[i])
                ++j;
            all_even = (j - i) % 2 == 0;
            i = j;
        }
        if (all_even)
            return r;
    }
    std::unordered_map<std::array<double, 3>, std::uint32_t, BitsHash> at;
    std::vector<std::uint32_t> canon(P.size());
    for (std::uint32_t v = 0; v < P.size(); ++v)
        canon[v] = at.try_emplace(std::array<double, 3>{P[v].x + 0.0, P[v].y + 0.0, P[v].z + 0.0}, v).first->second;
    std::vector<Tri> tris(in.triangles.size());
    for (std::size_t f = 0; f < tris.size(); ++f)
        for (int c = 0; c < 3; ++c)
            tris[f][static_cast<std::size_t>(c)] = canon[in.triangles[f][static_cast<std::size_t>(c)]];
    std::vector<std::uint32_t> origin(tris.size());
    std::iota(origin.begin(), origin.end(), 0u);
    const std::size_t n0 = tris.size();
    // Per facet added (index - n0): the T-junction plan it comes from (>= 0), or -(cap + 1).
    std::vector<std::int64_t> tag;
    std::vector<char> plan_exact;
    std::vector<char> dead; // per facet of tris: taken out as part of an internal wall
    // Odd edges (undirected use count), by sorting.
    auto odd_edges = [&]() {
        std::vector<std::uint64_t> keys;
        keys.reserve(3 * tris.size());
        for (std::size_t f = 0; f < tris.size(); ++f) {
            if (f < dead.size() && dead[f])
                continue;
            const auto& t = tris[f];
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                if (a != b)
                    keys.push_back(edge_key(a, b));
            }
        }
        std::sort(keys.begin(), keys.end());
        std::vector<std::uint64_t> odd;
        for (std::size_t i = 0; i < keys.size();) {
            std::size_t j = i;
            while (j < keys.size() && keys[j] == keys[i])
                ++j;
            if ((j - i) % 2 == 1)
                odd.push_back(keys[i]);
            i = j;
        }
        return odd;
    };
    auto odd = odd_edges();
    r.odd_before = odd.size();
    if (odd.empty() || odd.size() > 4096)
        return r; // nothing to close, or not a few layers but a broken soup
    const double diag = bounding_box(P).diagonal();
    const double eps_line = 1e-6 * diag, eps_plane = 2e-4 * diag;
    const auto ip = [&](std::uint32_t v) { return IK::Point_3(P[v].x, P[v].y, P[v].z); };

    // T-junctions: per pass, each odd edge is split at the vertex of another odd edge nearest
    // to its first end that lies on it; a facet takes at most one split per pass.
    for (int pass = 0; pass < 64 && !odd.empty(); ++pass) {
        std::vector<std::pair<double, std::uint32_t>> verts; // by x
        for (const auto k : odd) {
            verts.push_back({P[k >> 32].x, static_cast<std::uint32_t>(k >> 32)});
            verts.push_back({P[k & 0xffffffffu].x, static_cast<std::uint32_t>(k & 0xffffffffu)});
        }
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        struct Plan
        {
            std::uint32_t a, b, v;
            bool exact;
        };
        std::vector<Plan> plans;
        for (const auto k : odd) {
            const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
            const Vec3 d = P[b] - P[a];
            const double len2 = glm::dot(d, d);
            std::uint32_t best = invalid_id;
            double best_t = 2.0;
            bool exact = false;
            const double lo = std::min(P[a].x, P[b].x) - eps_line, hi = std::max(P[a].x, P[b].x) + eps_line;
            for (auto it = std::lower_bound(verts.begin(), verts.end(), std::make_pair(lo, std::uint32_t{0}));
                 it != verts.end() && it->first <= hi; ++it) {
                const auto v = it->second;
                if (v == a || v == b)
                    continue;
                const double t = glm::dot(P[v] - P[a], d) / len2;
                const bool on_line = CGAL::collinear(ip(a), ip(v), ip(b));
                if (on_line ? !CGAL::collinear_are_strictly_ordered_along_line(ip(a), ip(v), ip(b))
                            : !(t > 0.0 && t < 1.0))
                    continue;
                const double off = glm::length(P[v] - (P[a] + t * d));
                const double along = std::sqrt(len2) * std::min(t, 1.0 - t);
                if (!on_line && (off > eps_line || along <= eps_line))
                    continue;
                if (t < best_t) {
                    best_t = t;
                    best = v;
                    exact = on_line;
                }
            }
            if (best != invalid_id)
                plans.push_back({a, b, best, exact});
        }
        if (plans.empty())
            break;
        std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> on_edge;
        for (const auto& pl : plans)
            on_edge[edge_key(pl.a, pl.b)];
        for (std::uint32_t f = 0; f < tris.size(); ++f)
            for (int c = 0; c < 3; ++c) {
                const auto it = on_edge.find(edge_key(tris[f][static_cast<std::size_t>(c)], tris[f][static_cast<std::size_t>((c + 1) % 3)]));
                if (it != on_edge.end())
                    it->second.push_back(f);
            }
        std::vector<char> touched(tris.size(), 0);
        bool split = false;
        for (const auto& pl : plans) {
            const auto& fs = on_edge[edge_key(pl.a, pl.b)];
            if (std::any_of(fs.begin(), fs.end(), [&](std::uint32_t f) { return touched[f] != 0; }))
                continue; // next pass
            const auto plan_id = static_cast<std::int64_t>(plan_exact.size());
            plan_exact.push_back(pl.exact ? 1 : 0);
            for (const auto f : fs) {
                touched[f] = 1;
                Tri t1 = tris[f], t2 = tris[f];
                for (std::size_t c = 0; c < 3; ++c) {
                    if (t1[c] == pl.b)
                        t1[c] = pl.v;
                    if (t2[c] == pl.a)
                        t2[c] = pl.v;
                }
                tris[f] = t1;
                tris.push_back(t2);
                origin.push_back(origin[f]);
                tag.push_back(plan_id);
            }
            split = true;
        }
        if (!split)
            break;
        odd = odd_edges();
    }

    // Caps over planar cycles of odd edges.
    std::map<std::uint32_t, std::vector<std::uint32_t>> adj;
    for (const auto k : odd) {
        const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
        adj[a].push_back(b);
        adj[b].push_back(a);
    }
    std::set<std::uint32_t> seen;
    std::vector<Tri> caps;
    std::vector<std::uint32_t> cap_origin;
    std::vector<std::int64_t> cap_tag;
    std::size_t cap_count = 0;
    struct RimId
    {
        std::uint32_t v = 0; // vertex + 1; 0 = not a rim vertex
    };
    using CB = CGAL::Constrained_triangulation_face_base_2<IK, CGAL::Triangulation_face_base_with_info_2<int, IK>>;
    using VB = CGAL::Triangulation_vertex_base_with_info_2<RimId, IK>;
    using CTDS = CGAL::Triangulation_data_structure_2<VB, CB>;
    using CapCDT = CGAL::Constrained_Delaunay_triangulation_2<IK, CTDS, CGAL::No_constraint_intersection_tag>;
    for (const auto& [start, unused] : adj) {
        (void)unused;
        if (seen.count(start))
            continue;
        std::vector<std::uint32_t> comp{start};
        seen.insert(start);
        for (std::size_t i = 0; i < comp.size(); ++i)
            for (const auto w : adj[comp[i]])
                if (seen.insert(w).second)
                    comp.push_back(w);
        bool even = true;
        for (const auto v : comp)
            even = even && adj[v].size() % 2 == 0;
        if (!even || comp.size() < 3 || comp.size() > 4096)
            continue;
        // Plane: the largest cross product from the first point.
        Vec3 normal{0.0};
        for (std::size_t i = 1; i < comp.size(); ++i)
            for (std::size_t j = i + 1; j < comp.size(); ++j) {
                const Vec3 n = glm::cross(P[comp[i]] - P[comp[0]], P[comp[j]] - P[comp[0]]);
                if (glm::dot(n, n) > glm::dot(normal, normal))
                    normal = n;
            }
        if (glm::dot(normal, normal) == 0.0)
            continue;
        normal = glm::normalize(normal);
        bool planar = true;
        for (const auto v : comp)
            planar = planar && std::abs(glm::dot(P[v] - P[comp[0]], normal)) <= eps_plane;
        if (!planar)
            continue;
        // A body must meet the rim: some facet on a rim edge leaves the plane. The free edge of a
        // flat sheet (stl-models/broken/singleFace: one triangle) is not a missing contact face;
        // capping it would cancel the sheet.
        std::set<std::uint64_t> rim_keys;
        for (const auto v : comp)
            for (const auto x : adj[v])
                rim_keys.insert(edge_key(v, x));
        bool attached = false;
        for (std::size_t f = 0; f < tris.size() && !attached; ++f) {
            const auto& t = tris[f];
            if (!rim_keys.count(edge_key(t[0], t[1])) && !rim_keys.count(edge_key(t[1], t[2])) &&
                !rim_keys.count(edge_key(t[2], t[0])))
                continue;
            const Vec3 n = glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
            const double l = glm::length(n);
            attached = l > 0.0 && std::abs(glm::dot(n, normal)) < 0.999 * l;
        }
        if (!attached)
            continue;
        int axis = 0;
        for (int k = 1; k < 3; ++k)
            if (std::abs(normal[k]) > std::abs(normal[axis]))
                axis = k;
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;
        CapCDT cdt;
        std::unordered_map<std::uint32_t, CapCDT::Vertex_handle> vh;
        bool ok = true;
        for (const auto v : comp) {
            const auto h = cdt.insert(IK::Point_2(P[v][u], P[v][w]));
            if (h->info().v != 0 && h->info().v != v + 1) {
                ok = false; // two rim points project onto one
                break;
            }
            h->info().v = v + 1;
            vh[v] = h;
        }
        if (!ok)
            continue;
        try {
            for (const auto v : comp)
                for (const auto x : adj[v])
                    if (v < x)
                        cdt.insert_constraint(vh[v], vh[x]);
        } catch (const std::exception&) {
            continue; // rim edges cross in projection: not a simple planar rim
        }
        if (cdt.number_of_vertices() != comp.size())
            continue;
        // Even-odd inside: levels by flood fill, +1 across each rim edge.
        for (auto fh = cdt.all_faces_begin(); fh != cdt.all_faces_end(); ++fh)
            fh->info() = -1;
        std::deque<std::pair<CapCDT::Face_handle, int>> border{{cdt.infinite_face(), 0}};
        while (!border.empty()) {
            const auto [f0, lv] = border.front();
            border.pop_front();
            if (f0->info() >= 0)
                continue;
            f0->info() = lv;
            std::vector<CapCDT::Face_handle> st{f0};
            while (!st.empty()) {
                const auto fh = st.back();
                st.pop_back();
                for (int i = 0; i < 3; ++i) {
                    const auto nb = fh->neighbor(i);
                    if (nb->info() >= 0)
                        continue;
                    if (cdt.is_constrained(CapCDT::Edge(fh, i))) {
                        border.push_back({nb, lv + 1});
                    } else {
                        nb->info() = lv;
                        st.push_back(nb);
                    }
                }
            }
        }
        std::vector<Tri> cap;
        for (auto fh = cdt.finite_faces_begin(); fh != cdt.finite_faces_end(); ++fh)
            if (fh->info() % 2 == 1)
                cap.push_back({fh->vertex(0)->info().v - 1, fh->vertex(1)->info().v - 1, fh->vertex(2)->info().v - 1});
        // The cap's rim must be exactly the odd edges of this component, each once.
        std::map<std::uint64_t, int> rim;
        for (const auto& t : cap)
            for (int c = 0; c < 3; ++c)
                rim[edge_key(t[static_cast<std::size_t>(c)], t[static_cast<std::size_t>((c + 1) % 3)])] += 1;
        std::size_t once = 0, comp_edges = 0;
        for (const auto v : comp)
            comp_edges += adj[v].size();
        comp_edges /= 2;
        for (const auto& [k, n] : rim) {
            const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
            const bool on_rim = std::find(adj[a].begin(), adj[a].end(), b) != adj[a].end();
            if (n == 1 && on_rim)
                ++once;
            else if (n != 2 || on_rim)
                ok = false;
        }
        if (!ok || once != comp_edges || cap.empty())
            continue;
        // Only a rim on other surface is a missing contact face: every cap facet's centroid must
        // lie on an existing facet parallel to the cap (within eps_plane). A hole whose area
        // nothing covers is Repair I's (gaps), not filled here.
        if (static_cast<double>(cap.size()) * static_cast<double>(tris.size()) > 5e7)
            continue;
        const auto covered = [&](const Vec3& q) {
            for (const auto& t : tris) {
                const Vec3 a = P[t[0]], b = P[t[1]], c = P[t[2]];
                Vec3 n = glm::cross(b - a, c - a);
                const double l = glm::length(n);
                if (l == 0.0)
                    continue;
                n /= l;
                if (std::abs(glm::dot(n, normal)) < 0.999 || std::abs(glm::dot(q - a, n)) > eps_plane)
                    continue;
                // inside, by the signs of the sub-areas (a little slack for points on an edge)
                const double slack = -1e-9 * l;
                if (glm::dot(glm::cross(b - a, q - a), n) >= slack && glm::dot(glm::cross(c - b, q - b), n) >= slack &&
                    glm::dot(glm::cross(a - c, q - c), n) >= slack)
                    return true;
            }
            return false;
        };
        if (!std::all_of(cap.begin(), cap.end(), [&](const Tri& t) { return covered((P[t[0]] + P[t[1]] + P[t[2]]) / 3.0); }))
            continue;
        // Orientation: the one that lowers the directed imbalance of the rim edges.
        std::map<std::uint64_t, int> balance;
        for (const auto& [k, n] : rim)
            if (n == 1)
                balance[k] = 0;
        for (const auto& t : tris)
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                const auto it = balance.find(edge_key(a, b));
                if (it != balance.end())
                    it->second += a < b ? 1 : -1;
            }
        int plus = 0, minus = 0;
        for (const auto& t : cap)
            for (int c = 0; c < 3; ++c) {
                const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
                const auto it = balance.find(edge_key(a, b));
                if (it == balance.end())
                    continue;
                const int d = a < b ? 1 : -1;
                plus += std::abs(it->second + d) - std::abs(it->second);
                minus += std::abs(it->second - d) - std::abs(it->second);
            }
        // The facet the cap takes its part and provenance from: one on its rim.
        std::uint32_t donor = invalid_id;
        for (std::size_t f = 0; f < tris.size() && donor == invalid_id; ++f)
            for (int c = 0; c < 3; ++c)
                if (balance.count(edge_key(tris[f][static_cast<std::size_t>(c)], tris[f][static_cast<std::size_t>((c + 1) % 3)])))
                    donor = origin[f];
        for (auto t : cap) {
            if (minus < plus)
                std::swap(t[1], t[2]);
            caps.push_back(t);
            cap_origin.push_back(donor);
            cap_tag.push_back(-static_cast<std::int64_t>(cap_count + 1));
        }
        ++cap_count;
    }
    tris.insert(tris.end(), caps.begin(), caps.end());
    origin.insert(origin.end(), cap_origin.begin(), cap_origin.end());
    tag.insert(tag.end(), cap_tag.begin(), cap_tag.end());
    // Internal walls: rims the splits and caps left, closed by taking out facets inside.
    WallSearch ws;
    if (remove_walls) {
        const auto left = odd_edges();
        if (!left.empty()) {
            ws = find_internal_walls(P, tris, {}, left, diag);
            dead.assign(tris.size(), 0);
            for (const auto f : ws.facets)
                dead[f] = 1;
            r.walls_refused = ws.refused;
        }
    }
    if (tris.size() == n0 && ws.facets.empty())
        return r;
    // Only components that are even everywhere now keep what was done to them; the others
    // (motorBike: one cap in a shell of 2 619 odd edges) are left exactly as they came.
    {
        std::vector<std::uint32_t> parent(P.size());
        std::iota(parent.begin(), parent.end(), 0u);
        for (const auto& t : tris) {
            unite(parent, t[0], t[1]);
            unite(parent, t[0], t[2]);
        }
        std::vector<char> bad(P.size(), 0);
        for (const auto k : odd_edges())
            bad[find_root(parent, static_cast<std::uint32_t>(k >> 32))] = 1;
        std::vector<Tri> kept;
        std::vector<std::uint32_t> kept_origin;
        std::set<std::int64_t> plans_kept, caps_kept;
        for (std::size_t f = 0; f < tris.size(); ++f) {
            const bool undo = bad[find_root(parent, tris[f][0])] != 0;
            const bool wall = !undo && f < dead.size() && dead[f];
            if (wall) {
                ++r.wall_facets;
                r.wall_area += 0.5 * glm::length(glm::cross(P[tris[f][1]] - P[tris[f][0]], P[tris[f][2]] - P[tris[f][0]]));
                if (f < n0)
                    continue;
            }
            if (f < n0) {
                kept.push_back(undo ? Tri{canon[in.triangles[f][0]], canon[in.triangles[f][1]], canon[in.triangles[f][2]]} : tris[f]);
                kept_origin.push_back(origin[f]);
                continue;
            }
            if (undo)
                continue;
            const auto g = tag[f - n0];
            if (g >= 0)
                plans_kept.insert(g); // a piece of a split facet, taken out with a wall
            if (wall)
                continue;
            kept.push_back(tris[f]);
            kept_origin.push_back(origin[f]);
            if (g >= 0) {
                ++r.splits;
            } else {
                ++r.cap_facets;
                caps_kept.insert(g);
            }
        }
        for (const auto g : plans_kept)
            r.snapped += plan_exact[static_cast<std::size_t>(g)] ? 0 : 1;
        r.caps = caps_kept.size();
        // Walls whose component closed: their rims, as points (the union renumbers vertices).
        for (std::size_t i = 0; i + 1 < ws.rim_offsets.size(); ++i) {
            if (bad[find_root(parent, ws.rim_vertices[ws.rim_offsets[i]])] != 0)
                continue;
            if (r.wall_rim_offsets.empty())
                r.wall_rim_offsets.push_back(0);
            for (std::uint32_t j = ws.rim_offsets[i]; j < ws.rim_offsets[i + 1]; ++j)
                r.wall_rims.push_back(P[ws.rim_vertices[j]]);
            r.wall_rim_offsets.push_back(static_cast<std::uint32_t>(r.wall_rims.size()));
            ++r.walls;
        }
        tris = std::move(kept);
        origin = std::move(kept_origin);
        dead.clear();
    }
    r.odd_after = odd_edges().size();
    if (r.splits == 0 && r.caps == 0 && r.walls == 0) {
        r.odd_after = r.odd_before;
        return r;
    }
    r.changed = true;
    r.soup.positions = P;
    r.soup.part_names = in.part_names;
    r.soup.triangles.reserve(tris.size());
    for (std::size_t f = 0; f < tris.size(); ++f) {
        // Unchanged facets keep their own vertex ids.
        const bool same = f < in.triangles.size() && tris[f][0] == canon[in.triangles[f][0]] &&
                          tris[f][1] == canon[in.triangles[f][1]] && tris[f][2] == canon[in.triangles[f][2]];
        r.soup.triangles.push_back(same ? in.triangles[f] : tris[f]);
        r.soup.part.push_back(in.part_of(origin[f]));
        r.soup.source_facet.push_back(in.source_of(origin[f]));
    }
    r.origin = std::move(origin);
    return r;
}

} // namespace

namespace {

// Facets of pass 1 (\p first) are the input of pass 2 (\p second): the result in terms of the
// stage's input. Report: pass 1's, with what pass 2 found and left (curves of pass 1 carried over
// by vertex position, which pass 2 keeps for every vertex it did not create).
// Session 13: the last pass, on the output as it will be written (after the rounding passes):
// slivers' long edges flipped where the facet across is coplanar (flip_slivers). The curves are
// the report's polylines, so a reunion's curves of both passes are kept; facets still flagged as
// crossing are not touched.
void flip_slivers_of(IntersectionResult& r, const IntersectionOptions& options, Progress& progress)
{
    IndexedSoup& s = r.surface;
    if (s.triangles.empty())
        return;
    Vec3 lo = s.positions[s.triangles[0][0]], hi = lo;
    for (const auto& t : s.triangles)
        for (const auto v : t) {
            lo = glm::min(lo, s.positions[v]);
            hi = glm::max(hi, s.positions[v]);
        }
    const double diag = glm::length(hi - lo);
    std::set<std::uint64_t> curve;
    std::vector<char> frozen(s.triangles.size(), 0);
    for (const auto& es : r.report.flagged) {
        if (es.kind == "intersection_curve")
            for (std::size_t i = 0; i + 1 < es.offsets.size(); ++i)
                for (auto j = es.offsets[i]; j + 1 < es.offsets[i + 1]; ++j) {
                    const auto a = es.ids[j], b = es.ids[j + 1];
                    curve.insert(edge_key(a, b));
                }
        if (es.kind == "unresolved_facet" || es.kind == "open_shell_crossing")
            for (const auto f : es.ids)
                if (f < frozen.size())
                    frozen[f] = 1;
    }
    std::vector<std::uint32_t> part = s.part;
    part.resize(s.triangles.size(), 0);
    const auto t0 = std::chrono::steady_clock::now();
    const SliverFlipOutcome o = flip_slivers(s.positions, s.triangles, part, curve, frozen, options.sliver_height * diag,
                                             options.sliver_plane_tolerance * diag, 16, progress);
    r.report.set_count("sliver_flip_slivers_before", static_cast<double>(o.slivers_before));
    r.report.set_count("sliver_flip_slivers_after", static_cast<double>(o.slivers_after));
    r.report.set_count("sliver_flips", static_cast<double>(o.flips));
    r.report.set_count("sliver_flip_passes", static_cast<double>(o.passes));
    r.report.set_count("sliver_flip_retries", static_cast<double>(o.retries));
    r.report.set_count("sliver_flip_reverted", o.reverted ? 1 : 0);
    r.report.set_count("sliver_flip_refused_crease", static_cast<double>(o.refused_crease));
    r.report.set_count("sliver_flip_refused_curve", static_cast<double>(o.refused_curve));
    r.report.set_count("sliver_flip_refused_other", static_cast<double>(o.refused_other));
    r.report.set_count("seconds_sliver_flips",
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (o.flips > 0) {
        ElementSet es{"sliver_flip", ElementType::Facet,
                      "facet pairs whose common edge was flipped to remove a sliver (coplanar, no point moved)", {}, {0}};
        for (std::size_t k = 0; k + 1 < o.flipped.size(); k += 2) {
            es.ids.push_back(o.flipped[k]);
            es.ids.push_back(o.flipped[k + 1]);
            es.offsets.push_back(static_cast<std::uint32_t>(es.ids.size()));
        }
        r.report.changed.push_back(std::move(es));
    }
}

IntersectionResult compose_passes(IntersectionResult first, IntersectionResult second)
{
    IntersectionResult r;
    r.surface = std::move(second.surface);
    r.all_fixed = second.all_fixed;
    r.input_facet.reserve(second.input_facet.size());
    for (const auto f : second.input_facet)
        r.input_facet.push_back(first.input_facet[f]);
    StageReport& rep = r.report;
    rep = first.report;
    const StageReport& b = second.report;
    for (const char* k : {"intersecting_facet_pairs", "facets_cut", "new_vertices", "pieces_removed_inside",
                          "shells_removed_inside", "coincident_groups", "ray_retries", "rounded_to_float",
                          "rounded_to_other_float", "collapsed_facets", "needles_split", "rounding_near_merges"})
        rep.set_count(k, rep.count(k) + b.count(k));
    for (const char* k : {"unresolved_patches", "unresolved_facets", "output_facets", "kept_double",
                          "nonmanifold_edges_by_contact", "all_fixed", "open_shell_crossing_pairs", "step6_slivers_before", "step6_slivers_after",
                          "step6_collapses", "step6_flips", "step6_reverted"})
        rep.set_count(k, b.count(k));
    for (const auto& [k, v] : b.counts)
        if (k.rfind("seconds_", 0) == 0)
            rep.set_count(k, rep.count(k) + v);
    rep.seconds += b.seconds;
    // Warnings about what is left come from the last pass.
    auto about_result = [](const std::string& w) {
        return w.find("could not be resolved") != std::string::npos || w.find("non-manifold") != std::string::npos ||
               w.find("involve an open shell") != std::string::npos ||
               w.find("keep their double value") != std::string::npos;
    };
    rep.warnings.erase(std::remove_if(rep.warnings.begin(), rep.warnings.end(), about_result), rep.warnings.end());
    for (const auto& w : b.warnings)
        if (about_result(w) && std::find(rep.warnings.begin(), rep.warnings.end(), w) == rep.warnings.end())
            rep.warnings.push_back(w);
    // Vertex ids of pass 1 -> pass 2, by position.
    std::unordered_map<std::array<double, 3>, std::uint32_t, BitsHash> at;
    for (std::uint32_t v = 0; v < r.surface.positions.size(); ++v) {
        const auto& p = r.surface.positions[v];
        at.try_emplace(std::array<double, 3>{p.x + 0.0, p.y + 0.0, p.z + 0.0}, v);
    }
    const auto& P1 = first.surface.positions;
    auto find_set = [](std::vector<ElementSet>& sets, const std::string& kind) -> ElementSet* {
        for (auto& e : sets)
            if (e.kind == kind)
                return &e;
        return nullptr;
    };
    std::vector<ElementSet> flagged;
    if (ElementSet* c1 = find_set(first.report.flagged, "intersection_curve")) {
        ElementSet c = *c1;
        c.ids.clear();
        c.offsets = {0};
        auto close = [&] {
            if (c.ids.size() - c.offsets.back() >= 2)
                c.offsets.push_back(static_cast<std::uint32_t>(c.ids.size()));
            else
                c.ids.resize(c.offsets.back());
        };
        for (std::size_t i = 0; i + 1 < c1->offsets.size(); ++i) {
            for (auto j = c1->offsets[i]; j < c1->offsets[i + 1]; ++j) {
                const auto& p = P1[c1->ids[j]];
                const auto it = at.find(std::array<double, 3>{p.x + 0.0, p.y + 0.0, p.z + 0.0});
                if (it == at.end()) {
                    close(); // removed with a piece inside: the curve is cut there
                    continue;
                }
                c.ids.push_back(it->second);
            }
            close();
        }
        if (const ElementSet* c2 = find_set(second.report.flagged, "intersection_curve"))
            for (std::size_t i = 0; i + 1 < c2->offsets.size(); ++i) {
                c.ids.insert(c.ids.end(), c2->ids.begin() + c2->offsets[i], c2->ids.begin() + c2->offsets[i + 1]);
                c.offsets.push_back(static_cast<std::uint32_t>(c.ids.size()));
            }
        rep.set_count("curves", static_cast<double>(c.offsets.size() - 1));
        flagged.push_back(std::move(c));
    }
    if (ElementSet* pp = find_set(first.report.flagged, "part_pair"))
        flagged.push_back(*pp);
    if (ElementSet* u = find_set(second.report.flagged, "unresolved_facet"))
        flagged.push_back(*u);
    if (ElementSet* o = find_set(second.report.flagged, "open_shell_crossing"))
        flagged.push_back(*o);
    rep.flagged = std::move(flagged);
    // Cut facets: pieces of a facet pass 1 cut, or pass 2 did.
    std::vector<char> cut1(first.surface.triangles.size(), 0), cut2(r.surface.triangles.size(), 0);
    if (ElementSet* c = find_set(first.report.changed, "cut_facet"))
        for (const auto f : c->ids)
            cut1[f] = 1;
    if (ElementSet* c = find_set(second.report.changed, "cut_facet"))
        for (const auto f : c->ids)
            cut2[f] = 1;
    for (auto& e : rep.changed)
        if (e.kind == "cut_facet") {
            e.ids.clear();
            for (std::uint32_t f = 0; f < cut2.size(); ++f)
                if (cut2[f] || cut1[second.input_facet[f]])
                    e.ids.push_back(f);
        }
    return r;
}

// The input unchanged when the work bound is exceeded, reported as run_repair reports a union
// child that died (failed, a warning ending "passed through unchanged"), with the figures.
// \p origin maps the Union's facets to the input's when the layer closing changed the soup.
IntersectionResult pair_bound_exceeded(const IndexedSoup& input, const IntersectionOptions& options,
                                       const PairBoundExceeded& b, const std::vector<std::uint32_t>* origin)
{
    IntersectionResult r;
    r.surface = input;
    r.all_fixed = false;
    r.input_facet.resize(input.facet_count());
    std::iota(r.input_facet.begin(), r.input_facet.end(), 0u);
    auto& rep = r.report;
    rep.stage = "intersections";
    const double per_facet = static_cast<double>(b.pairs) / static_cast<double>(std::max<std::size_t>(b.facets, 1));
    rep.set_count("input_facets", static_cast<double>(input.facet_count()));
    rep.set_count("failed", 1);
    rep.set_count("pair_bound_exceeded", 1);
    rep.set_count("box_pairs", static_cast<double>(b.box_pairs));
    rep.set_count("meeting_pairs", static_cast<double>(b.pairs));
    rep.set_count("arrangement_facets", static_cast<double>(b.facets));
    rep.set_count("pairs_per_facet", per_facet);
    rep.set_count("most_pairs_of_a_facet", static_cast<double>(b.most));
    rep.set_count("max_pairs_per_facet", options.max_pairs_per_facet);
    rep.set_count("output_facets", static_cast<double>(input.facet_count()));
    rep.set_count("all_fixed", 0);
    ElementSet es{"unresolved_facet", ElementType::Facet, "facets that meet another (the union was not attempted)", {}, {}};
    for (const auto f : b.meeting)
        es.ids.push_back(origin ? (*origin)[f] : f);
    std::sort(es.ids.begin(), es.ids.end());
    es.ids.erase(std::unique(es.ids.begin(), es.ids.end()), es.ids.end());
    rep.flagged.push_back(std::move(es));
    char figures[320];
    std::snprintf(figures, sizeof figures,
                  "%zu facets meet in %zu pairs, %.1f per facet, up to %zu on one facet (bound: max_pairs_per_facet "
                  "%g; the facets of solids meet along curves, a few pairs per facet)",
                  b.facets, b.pairs, per_facet, b.most, options.max_pairs_per_facet);
    rep.warnings.push_back(std::string("intersections: ") + figures +
                           ": a scrambled soup, not solids to unite; the union was not attempted; the surface is "
                           "passed through unchanged");
    return r;
}

} // namespace

IntersectionResult arrangement_union(const IndexedSoup& input, const IntersectionOptions& options, Progress& progress)
{
    auto t_release = std::chrono::steady_clock::now();
    IntersectionResult r;
    LayerClosing layers;
    double layer_seconds = 0.0;
    if (options.close_layers) {
        const auto t0 = std::chrono::steady_clock::now();
        layers = close_layers(input, options.remove_internal_walls);
        layer_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    try {
        Union u(layers.changed ? layers.soup : input, options, progress);
        r = u.run();
        t_release = std::chrono::steady_clock::now();
    } catch (const PairBoundExceeded& b) {
        r = pair_bound_exceeded(input, options, b, layers.changed ? &layers.origin : nullptr);
        r.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_release).count();
        return r;
    }
    // The work bound is the first pass's: the second cap orientation has the same pairs, and a
    // re-union of the rounded surface only cuts what the first pass left.
    IntersectionOptions later = options;
    later.max_pairs_per_facet = 0.0;
    if (layers.caps > 0) {
        // A cap balances its rim either way once the patches around it are re-oriented to it
        // (thingi10k/49220: both give a closed union). The right one lies opposite the face the
        // body was glued to, so that the union removes both (a wall of multiplicity 0); the other
        // keeps the cap and that face as a sliver solid between them. Both are tried; the one
        // with less surface is kept (ties: the first).
        const auto area = [](const IndexedSoup& s) {
            double a = 0.0;
            for (const auto& t : s.triangles)
                a += 0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]));
            return a;
        };
        IndexedSoup turned = layers.soup;
        for (std::size_t f = turned.triangles.size() - layers.cap_facets; f < turned.triangles.size(); ++f)
            std::swap(turned.triangles[f][1], turned.triangles[f][2]);
        IntersectionResult other;
        {
            Union u(turned, later, progress);
            other = u.run();
            t_release = std::chrono::steady_clock::now();
        }
        const double a0 = area(r.surface), a1 = area(other.surface);
        const bool take = a1 < a0 * (1.0 - 1e-9) && other.report.count("open_shells_untouched") <= r.report.count("open_shells_untouched");
        if (take)
            r = std::move(other);
        r.report.set_count("layer_caps_turned", take ? 1.0 : 0.0);
    }
    if (layers.changed) {
        for (auto& f : r.input_facet)
            f = layers.origin[f];
        r.report.set_count("input_facets", static_cast<double>(input.triangles.size()));
        std::string walls;
        if (layers.walls > 0) {
            char area[32];
            std::snprintf(area, sizeof area, "%.6g", layers.wall_area);
            walls = ", " + std::to_string(layers.walls) + " internal wall(s) of " + std::to_string(layers.wall_facets) +
                    " facets (area " + area + ") taken out";
        }
        r.report.warnings.push_back(
            "intersections: " + std::to_string(layers.odd_before) + " edges of an odd number of facets (layers glued "
            "without their contact face): " + std::to_string(layers.splits) + " facets split at T-junctions, " +
            std::to_string(layers.caps) + " rim(s) capped with " + std::to_string(layers.cap_facets) + " facets" + walls +
            " before the union");
    }
    if (layers.odd_before > 0) {
        r.report.set_count("layer_odd_edges_before", static_cast<double>(layers.odd_before));
        r.report.set_count("layer_odd_edges_after", static_cast<double>(layers.changed ? layers.odd_after : layers.odd_before));
        r.report.set_count("layer_tjunction_splits", static_cast<double>(layers.splits));
        r.report.set_count("layer_edges_snapped", static_cast<double>(layers.snapped));
        r.report.set_count("layer_caps", static_cast<double>(layers.caps));
        r.report.set_count("layer_cap_facets", static_cast<double>(layers.cap_facets));
        r.report.set_count("layer_walls", static_cast<double>(layers.walls));
        r.report.set_count("layer_wall_facets", static_cast<double>(layers.wall_facets));
        r.report.set_count("layer_wall_area", layers.wall_area);
        r.report.set_count("layer_walls_refused", static_cast<double>(layers.walls_refused));
    }
    r.report.set_count("seconds_layers", layer_seconds);
    r.report.set_count("seconds_release",
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t_release).count());
    // Session 7: where the float32 rounding left facets crossing (a fold the rounding of nearby
    // curve points made, manifold/Offset1), the union is taken once more, of the rounded
    // surface itself: its points are float32 now and never move, the new crossings are cut and
    // the pieces inside go, and only the few new points are rounded. A pass is kept only if it
    // leaves fewer bad facets (at most two more passes; on openscad-nonmanifold-crash a third
    // pass made more).
    // Judged on the whole output (crossing pairs and degenerate facets, exactly), open shells
    // included: the stage's own count covers only facets with a movable vertex, and there are
    // fewer of those in a second pass.
    auto defects = [](const IndexedSoup& s) {
        std::size_t n = self_intersections(s.positions, s.triangles).size();
        for (const auto& t : s.triangles)
            n += degenerate(s.positions, t) ? 1 : 0;
        return n;
    };
    const bool to_float = options.round_to_float && r.report.count("float_input") + (options.round_inputs_to_float ? 1 : 0) > 0;
    std::size_t bad = 0;
    for (int pass = 0; pass < options.rounding_reunions && to_float; ++pass) {
        if (r.report.count("unresolved_facets") == 0 || r.report.count("unresolved_patches") > 0)
            break;
        if (pass == 0)
            bad = defects(r.surface);
        IntersectionResult again;
        {
            Union u(r.surface, later, progress);
            again = u.run();
        }
        const std::size_t bad_again = defects(again.surface);
        if (!(bad_again < bad))
            break;
        bad = bad_again;
        const double passes = r.report.count("rounding_reunions") + 1;
        r = compose_passes(std::move(r), std::move(again));
        r.report.set_count("rounding_reunions", passes);
    }
    if (layers.changed && layers.walls > 0) {
        // The rims of the walls taken out, in output vertex ids (rim points are input points:
        // the union keeps them, float32 rounding aside).
        std::unordered_map<std::array<double, 3>, std::uint32_t, BitsHash> at;
        const auto& Q = r.surface.positions;
        for (std::uint32_t v = 0; v < Q.size(); ++v)
            at.try_emplace(std::array<double, 3>{Q[v].x + 0.0, Q[v].y + 0.0, Q[v].z + 0.0}, v);
        ElementSet es{"internal_wall_removed", ElementType::Vertex,
                      "rim of each internal wall taken out before the union (facets with solid on both sides)", {}, {0}};
        for (std::size_t i = 0; i + 1 < layers.wall_rim_offsets.size(); ++i) {
            for (auto j = layers.wall_rim_offsets[i]; j < layers.wall_rim_offsets[i + 1]; ++j) {
                const Vec3& p = layers.wall_rims[j];
                auto it = at.find({p.x + 0.0, p.y + 0.0, p.z + 0.0});
                if (it == at.end())
                    it = at.find({float_value(p.x) + 0.0, float_value(p.y) + 0.0, float_value(p.z) + 0.0});
                if (it != at.end())
                    es.ids.push_back(it->second);
            }
            es.offsets.push_back(static_cast<std::uint32_t>(es.ids.size()));
        }
        r.report.changed.push_back(std::move(es));
    }
    if (options.flip_slivers)
        flip_slivers_of(r, options, progress);
    return r;
}

} // namespace engine::intersect
