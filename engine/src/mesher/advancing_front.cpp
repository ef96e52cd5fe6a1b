#include "engine/mesher/advancing_front.h"
#include "intersect/arrangement.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <sstream>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "detail/angles.h"
#include "detail/bvh.h"
#include "detail/by_position.h"
#include "detail/flat_map.h"
#include "detail/level_grid.h"
#include "detail/untangle.h"
#include "engine/core/incidence.h"
#include "engine/core/error.h"
#include "core/detail/cell_index.h"

namespace engine {

void MeshSnapshot::publish(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles)
{
    std::lock_guard<std::mutex> lock(mutex_);
    mesh_.positions = positions;
    mesh_.triangles = triangles;
    ++revision_;
}

IndexedSoup MeshSnapshot::take(std::uint64_t* revision) const
{
    std::lock_guard<std::mutex> lock(mutex_);
    if (revision)
        *revision = revision_;
    return mesh_;
}

std::uint64_t MeshSnapshot::revision() const
{
    std::lock_guard<std::mutex> lock(mutex_);
    return revision_;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

inline std::uint64_t dkey(std::uint32_t a, std::uint32_t b)
{
    return (static_cast<std::uint64_t>(a) << 32) | b;
}
inline std::uint64_t ukey(std::uint32_t a, std::uint32_t b) { return a < b ? dkey(a, b) : dkey(b, a); }

// The edge defects of a meshing round, from one sort of its edge uses: folds, two triangles
// sharing an edge whose normals are nearly opposite (the angle between them within
// max_fold_degrees of 180°), a flap lying back on its neighbour, which no crossing test sees
// (they meet in their shared edge only) but TetGen stops on ("two facets nearly overlap":
// openfoam/propellerTip at diagonal/40 had 12, from corners 1e-3 apart at a 9.7° wedge that
// both patches triangulated); and the edges not shared by exactly two triangles.
// `alive` may be null (all triangles count).
struct EdgeDefects
{
    std::vector<std::pair<std::uint32_t, std::uint32_t>> folds;
    std::size_t not_two = 0;
};
EdgeDefects edge_defects(const std::vector<Vec3>& P, const std::vector<Tri>& T, const std::vector<std::uint8_t>* alive,
                         double max_fold_degrees)
{
    EdgeDefects out;
    const double c = std::cos(max_fold_degrees * 3.14159265358979323846 / 180.0);
    // The uses (edge key, triangle) in the order a sort of the pairs gives, without the sort: a
    // counting sort by the smaller vertex, then each vertex's few uses sorted (the full sort was
    // most of this function's time on 150 k triangles).
    std::size_t nv = 0;
    for (std::uint32_t t = 0; t < T.size(); ++t)
        if (!alive || (*alive)[t])
            for (const std::uint32_t v : T[t])
                nv = std::max<std::size_t>(nv, std::size_t{v} + 1);
    std::vector<std::size_t> start(nv + 1, 0);
    for (std::uint32_t t = 0; t < T.size(); ++t)
        if (!alive || (*alive)[t])
            for (int k = 0; k < 3; ++k)
                ++start[std::min(T[t][k], T[t][(k + 1) % 3]) + 1];
    for (std::size_t v = 0; v < nv; ++v)
        start[v + 1] += start[v];
    std::vector<std::pair<std::uint64_t, std::uint32_t>> uses(start[nv]);
    {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::uint32_t t = 0; t < T.size(); ++t)
            if (!alive || (*alive)[t])
                for (int k = 0; k < 3; ++k)
                {
                    const std::uint64_t key = ukey(T[t][k], T[t][(k + 1) % 3]);
                    uses[fill[key >> 32]++] = {key, t};
                }
    }
    for (std::size_t v = 0; v < nv; ++v)
        if (start[v + 1] - start[v] > 1)
            std::sort(uses.begin() + static_cast<std::ptrdiff_t>(start[v]),
                      uses.begin() + static_cast<std::ptrdiff_t>(start[v + 1]));
    for (std::size_t i = 0; i < uses.size();)
    {
        std::size_t j = i + 1;
        while (j < uses.size() && uses[j].first == uses[i].first)
            ++j;
        if (j - i != 2)
        {
            ++out.not_two; // a non-manifold edge has no fold test
            i = j;
            continue;
        }
        const Tri& a = T[uses[i].second];
        const Tri& b = T[uses[i + 1].second];
        const Vec3 na = glm::cross(P[a[1]] - P[a[0]], P[a[2]] - P[a[0]]);
        const Vec3 nb = glm::cross(P[b[1]] - P[b[0]], P[b[2]] - P[b[0]]);
        const double la = glm::length(na), lb = glm::length(nb);
        if (la > 0.0 && lb > 0.0 && glm::dot(na, nb) < -c * la * lb)
            out.folds.push_back({uses[i].second, uses[i + 1].second});
        i = j;
    }
    return out;
}

// A fold sharper than this counts as a defect of a meshing round, like a crossing pair.
constexpr double kMaxFoldDegrees = 1.0; // a CAD knife edge may be sharper than a few degrees; TetGen fails at 1e-4°

struct P2
{
    double x, y;
};
inline double cross2(const P2& o, const P2& a, const P2& b)
{
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

//! Shape measure 4√3·area / Σ l² (1 = equilateral, 0 = degenerate).
double shape_quality(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double s = glm::dot(b - a, b - a) + glm::dot(c - b, c - b) + glm::dot(a - c, a - c);
    if (!(s > 0.0))
        return 0.0;
    return 2.0 * std::sqrt(3.0) * glm::length(glm::cross(b - a, c - a)) / s;
}

using detail::min_angle; // smallest angle of a triangle, in radians

//! Cosine of the smallest angle of a triangle (in [0.5, 1]; 1 for a degenerate one): a larger
//! value is a worse triangle. No acos: for comparisons in the smoothing loop.
double min_angle_cos(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double la = glm::dot(b - c, b - c), lb = glm::dot(c - a, c - a), lc = glm::dot(a - b, a - b);
    if (!(la > 0) || !(lb > 0) || !(lc > 0))
        return 1.0;
    double s0 = la, s1 = lb, s2 = lc;
    if (s1 < s0)
        std::swap(s0, s1);
    if (s2 < s0)
        std::swap(s0, s2);
    return std::clamp((s1 + s2 - s0) / (2.0 * std::sqrt(s1 * s2)), -1.0, 1.0);
}

//! Closest point on the facets of \p bvh to \p p, knowing that \p on_surface is on them (or
//! very near): the search is bounded by that distance, which prunes most of the tree; an
//! unbounded search is the fallback.
detail::ClosestHit closest_near(const detail::TriangleBvh& bvh, const Vec3& p, const Vec3& on_surface)
{
    const double r2 = glm::dot(p - on_surface, p - on_surface);
    const detail::ClosestHit hit = bvh.closest(p, r2 * (1.0 + 1e-6) + 1e-30);
    return hit.facet != invalid_id ? hit : bvh.closest(p);
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 d = b - a;
    const double dd = glm::dot(d, d);
    const double t = dd > 0.0 ? std::clamp(glm::dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * d));
}

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const Vec3 n = glm::cross(b - a, c - a);
    const double l = glm::length(n);
    return l > 0.0 ? n / l : Vec3(0.0);
}

struct Curve
{
    std::vector<std::uint32_t> nodes; // output vertex ids in curve order (ends included)
    std::vector<std::uint32_t> seg;   // background segment index of each node
    std::vector<double> arc;          // arc length of each node
    std::vector<double> cum;          // arc length at each background vertex of the polyline
};

struct Side
{
    std::uint32_t curve;
    bool forward;
};

// Smaller sizes around the places where a previous meshing round left crossing triangles
// (run() meshes again with them): a plateau of size h around each spot, graded back to the
// field at the size field's gradation. Looked up in a hash grid whose cell is the largest reach.
class Refinement
{
public:
    struct Spot
    {
        Vec3 c;
        double h, plateau;
    };
    bool empty() const { return spots_.empty(); }
    const std::vector<Spot>& spots() const { return spots_; }
    bool built() const { return built_; }
    std::size_t size() const { return spots_.size(); }
    double min_h() const { return min_h_; }
    void add(const Vec3& c, double h, double plateau)
    {
        spots_.push_back({c, h, plateau});
        built_ = false;
    }
    //! Builds the lookup grid; a spot whose cone lies above one already kept is dropped (a
    //! crossing is two triangles, and neighbouring pairs give nearly the same spot).
    void build(double h_max, double gradation)
    {
        gradation_ = std::max(gradation, 1e-3);
        std::sort(spots_.begin(), spots_.end(), [](const Spot& x, const Spot& y) { return x.h < y.h; });
        double cell = 0.0;
        for (const Spot& sp : spots_)
            cell = std::max(cell, sp.plateau + std::max(0.0, h_max - sp.h) / gradation_);
        cell_ = cell > 0.0 ? cell : 1.0;
        cells_.clear();
        std::vector<Spot> kept;
        reach_.clear();
        min_h_ = 1e300;
        for (const Spot& sp : spots_)
        {
            bool dominated = false;
            for (const std::uint32_t i : lookup(sp.c))
                dominated = dominated ||
                            glm::length(sp.c - kept[i].c) <= kept[i].plateau - sp.plateau + (sp.h - kept[i].h) / gradation_;
            if (dominated)
                continue;
            const double r = sp.plateau + std::max(0.0, h_max - sp.h) / gradation_;
            const auto i = static_cast<std::uint32_t>(kept.size());
            kept.push_back(sp);
            reach_.push_back(r);
            min_h_ = std::min(min_h_, sp.h);
            const Vec3 lo = (sp.c - Vec3(r)) / cell_, hi = (sp.c + Vec3(r)) / cell_;
            for (auto x = ::engine::detail::cell_floor(lo.x); x <= ::engine::detail::cell_floor(hi.x); ++x)
                for (auto y = ::engine::detail::cell_floor(lo.y); y <= ::engine::detail::cell_floor(hi.y); ++y)
                    for (auto z = ::engine::detail::cell_floor(lo.z); z <= ::engine::detail::cell_floor(hi.z); ++z)
                        cells_[key(x, y, z)].push_back(i);
        }
        spots_.swap(kept);
        built_ = true;
    }
    //! A spot may lower h somewhere on the segment p-q (a sample at every half cell hits a cell
    //! that a spot reaches).
    bool near(const Vec3& p, const Vec3& q) const
    {
        const int n = static_cast<int>(std::min(std::ceil(2.0 * glm::length(q - p) / cell_), 4096.0));
        for (int i = 0; i <= n; ++i)
            if (!lookup(n ? glm::mix(p, q, static_cast<double>(i) / n) : p).empty())
                return true;
        return false;
    }
    //! min(h, the spots' sizes at p).
    double at(const Vec3& p, double h) const
    {
        for (const std::uint32_t i : lookup(p))
        {
            const Spot& s = spots_[i];
            const double d = glm::length(p - s.c);
            if (d < reach_[i])
                h = std::min(h, s.h + gradation_ * std::max(0.0, d - s.plateau));
        }
        return h;
    }

private:
    static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z)
    {
        const auto m = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1fffffu; };
        return (m(x) << 42) | (m(y) << 21) | m(z);
    }
    const std::vector<std::uint32_t>& lookup(const Vec3& p) const
    {
        static const std::vector<std::uint32_t> none;
        if (cells_.empty())
            return none;
        const auto it = cells_.find(key(::engine::detail::cell_floor(p.x / cell_),
                                        ::engine::detail::cell_floor(p.y / cell_),
                                        ::engine::detail::cell_floor(p.z / cell_)));
        return it == cells_.end() ? none : it->second;
    }
    std::vector<Spot> spots_;
    std::vector<double> reach_;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
    double cell_ = 1.0, gradation_ = 0.3, min_h_ = 1e300;
    bool built_ = false;
};

// CPU time of the calling thread in seconds (the mesher runs on one thread): the safety net of
// a retry round's budget below.
double thread_cpu_seconds()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A mesh round's Progress: the caller's, plus a count of the mesher's stop checks (it asks at
// fixed points of its loops: every front step, every 64 ear-clipping steps, every patch, ...)
// and, for a retry round, a stop once that count or the thread's CPU time passes a limit.
// The count is the budget: it is the same on every run of the same input, so a retry's result
// does not depend on the load of the machine or on a sanitizer's slowdown (with CPU time as
// the budget, thingi10k/771610 failed the yardstick under load and passed alone). The CPU
// limit is only a safety net for work between the checks, set far above the count's.
class RoundProgress final : public Progress
{
public:
    //! \p max_checks 0: no limit on the checks; \p cpu_deadline in thread_cpu_seconds().
    RoundProgress(Progress& parent, std::uint64_t max_checks, double cpu_deadline)
        : parent_(parent), max_checks_(max_checks), cpu_deadline_(cpu_deadline)
    {
    }
    void begin_phase(std::string_view name, std::uint64_t total_steps) override { parent_.begin_phase(name, total_steps); }
    void advance(std::uint64_t steps = 1) override { parent_.advance(steps); }
    bool stop_requested() const noexcept override
    {
        ++checks_;
        if (parent_.stop_requested())
            return true;
        if (max_checks_ > 0 && checks_ > max_checks_)
            return true;
        return (checks_ & 63u) == 0 && thread_cpu_seconds() > cpu_deadline_;
    }
    std::uint64_t checks() const noexcept { return checks_; }

private:
    Progress& parent_;
    std::uint64_t max_checks_;
    double cpu_deadline_;
    mutable std::uint64_t checks_ = 0;
};

class Mesher
{
public:
    Mesher(const IndexedSoup& bg, const Features& f, const SizeField& sf,
           const VertexIncidence& vf, const MeshOptions& o, Progress& p, StageReport& report)
        : bg_(bg), feat_(f), size_(sf), vf_(vf), opt_(o), prog_(p), report_(report)
    {
    }
    //! Smaller sizes where an earlier round crossed (built; not owned; nullptr = none).
    void set_refinement(const Refinement* r) { ref_ = r && !r->empty() ? r : nullptr; }

    void setup();
    std::vector<std::uint8_t> border_; // per facet corner: the edge to the next corner is a patch border
    bool on_border(const detail::ClosestHit& hit) const;
    void discretize_curves();
    void mesh_patches();
    void improve();
    void finish(MeshResult& out);

private:
    // ---- background
    const IndexedSoup& bg_;
    const Features& feat_;
    const SizeField& size_;
    const VertexIncidence& vf_; // background vertex -> facet corners (shared with the size field)
    const MeshOptions& opt_;
    Progress& prog_;
    StageReport& report_;
    const Refinement* ref_ = nullptr;
    // Smaller sizes around curve segments the curve tolerance forced short (this mesher's own,
    // built in discretize_curves; MeshOptions::short_segment_factor).
    Refinement seg_ref_;
    //! \p h lowered by both refinements at \p p.
    double refined(const Vec3& p, double h) const
    {
        if (ref_)
            h = ref_->at(p, h);
        return seg_ref_.empty() ? h : seg_ref_.at(p, h);
    }
    std::vector<Vec3> bg_normal_;
    std::vector<std::uint32_t> pf_off_, pf_; // patch -> facets
    std::vector<detail::TriangleBvh> bvh_;   // per patch
    std::vector<std::vector<Side>> sides_;   // per patch: the curves bounding it

    // ---- output mesh
    std::vector<Vec3> pos_, nrm_;
    std::vector<double> vh_;
    std::vector<std::uint8_t> kind_;
    std::vector<std::uint32_t> vpatch_, vcurve_, vindex_;
    std::vector<std::uint8_t> vpinned_; // curve nodes at polyline kinks: smoothing keeps them
    std::vector<Tri> tris_;
    std::vector<std::uint32_t> tpatch_, tsrc_;
    std::vector<Vec3> tref_;
    std::vector<std::uint8_t> talive_;
    std::vector<Curve> curves_;
    std::vector<std::uint32_t> node_of_bg_vertex_;
    std::unordered_set<std::uint64_t> feature_edges_;
    std::vector<std::uint32_t> opp_; // improvement: corner across each swappable edge

    // ---- front of the current patch
    struct FrontEdge
    {
        std::uint32_t a, b, fails, gen, cell, next, prev;
        std::uint8_t level;
        bool alive;
    };
    std::vector<FrontEdge> fe_;
    std::vector<std::uint32_t> fe_free_;
    detail::FlatEdgeMap fmap_;   // directed front edge -> id
    detail::FlatEdgeMap ecount_; // mesh edge -> triangles
    struct QItem
    {
        std::uint32_t fails;
        float length;
        std::uint32_t id, gen;
        bool operator<(const QItem& o) const
        {
            return fails != o.fails ? fails > o.fails : length > o.length;
        }
    };
    std::priority_queue<QItem> queue_;
    std::size_t front_alive_ = 0;
    // Dense grids of the front-edge midpoints and of the patch's triangles (by centroid; singly
    // linked, dead ones skipped), one pair per size level: level l holds the items that reach at
    // most cell_ * 2^l from their point (the last level any farther one) in cells of that size.
    // A query looks as far as the items of each level reach, not as far as the longest item of
    // the patch: with one grid and the patch's longest edge as the reach, a patch graded from
    // h to h/100 (thingi10k/1004825 with --h-min 0.004) spent half its time in the triangle
    // test's cell scans.
    struct Grid
    {
        double cell = 1.0;
        int dim[3] = {1, 1, 1};
        double front_reach = 0.0, tri_reach = 0.0; // farthest an item of this level reaches
        std::vector<std::uint32_t> ghead, thead;
    };
    static constexpr int kGridLevels = 8;
    std::vector<Grid> grids_; // empty: no front (improvement)
    Vec3 glo_{0.0};
    double cell_ = 1.0;
    std::vector<std::uint32_t> tnext_;
    struct Ball
    {
        Vec3 c;
        double r2;
    };
    std::vector<Ball> tball_; // centroid and squared radius of each triangle (cheap reject)
    std::uint32_t patch_ = 0;
    struct Shrink
    {
        Vec3 c;
        double r2, factor;
    };
    std::vector<Shrink> shrink_;
    std::vector<std::uint32_t> patch_tris_;
    std::uint64_t stamp_ = 0;
    std::vector<std::uint64_t> vmark_;
    std::uint64_t made_ = 0, next_publish_ = 4096;
    std::size_t snapped_ = 0;
    std::size_t recoveries_ = 0, fallback_loops_ = 0, swaps_ = 0, smoothed_ = 0, recovery_stopped_ = 0, splits_ = 0,
                recovery_rolled_back_ = 0, recovery_unchanged_ = 0, curve_edges_not_followed_ = 0;
    std::size_t budget_exhausted_ = 0;
    ElementSet budget_{"front_budget_exhausted", ElementType::Edge,
                       "front edges left when a patch ran out of its step or ear-clipping budget", {}, {}};
    ElementSet stuck_{"stuck_front", ElementType::Edge, "front edges that got stuck (before recovery)", {}, {}};
    ElementSet fallback_{"fallback_fill", ElementType::Facet, "facets made by the last-resort ear clipping", {}, {}};

    // scratch for one front step
    struct NearEdge
    {
        std::uint32_t u, v;
        P2 pu, pv;
    };
    std::vector<NearEdge> near_;
    struct NearVertex
    {
        std::uint32_t v;
        P2 p;
    };
    std::vector<NearVertex> nearv_;

    std::uint32_t add_vertex(const Vec3& p, const Vec3& n, double h, std::uint8_t kind)
    {
        pos_.push_back(p);
        nrm_.push_back(n);
        vh_.push_back(h);
        kind_.push_back(kind);
        vpatch_.push_back(invalid_id);
        vcurve_.push_back(invalid_id);
        vindex_.push_back(0);
        vpinned_.push_back(0);
        vmark_.push_back(0);
        return static_cast<std::uint32_t>(pos_.size() - 1);
    }
    double local_factor(const Vec3& p) const
    {
        double f = 1.0;
        for (const Shrink& s : shrink_)
            if (glm::dot(p - s.c, p - s.c) < s.r2)
                f = std::min(f, s.factor);
        return f;
    }
    double h_at(const detail::ClosestHit& hit) const
    {
        const Tri& t = bg_.triangles[hit.facet];
        return refined(hit.point, size_.at(t, hit.u, hit.v, hit.w) * local_factor(hit.point));
    }
    //! The facet whose normal a curve node takes: \p f, the patch's facet along curve edge \p e,
    //! or, where f is a needle narrower than a tenth of h across e (a sliver strip merged into
    //! the patch, bent against the rest of it), the first facet of the same patch beyond such
    //! needles, at most 8 steps away (the widest neighbour each step). Else the frame of the
    //! front along the curve is the strip's, at a right angle to the patch (40921).
    std::uint32_t broad_facet_from(std::uint32_t f, std::uint32_t e, double h) const
    {
        const EdgeTable& et = feat_.edges;
        const std::uint32_t patch = feat_.patch_of_facet[f];
        for (int step = 0; step < 8; ++step)
        {
            const Tri& t = bg_.triangles[f];
            const Vec3 &a = bg_.positions[et.edges[e].v0], &b = bg_.positions[et.edges[e].v1];
            const double len = glm::length(b - a);
            const double area2 = glm::length(glm::cross(bg_.positions[t[1]] - bg_.positions[t[0]],
                                                        bg_.positions[t[2]] - bg_.positions[t[0]]));
            if (!(len > 0.0) || area2 / len >= 0.1 * h)
                return f;
            // Across the other two edges of f, the widest facet of the same patch.
            std::uint32_t next = invalid_id, next_e = invalid_id;
            double best = -1.0;
            for (int k = 0; k < 3; ++k)
            {
                const std::uint32_t ek = find_edge(et, t[k], t[(k + 1) % 3]);
                if (ek == invalid_id || ek == e || et.use_count(ek) != 2 || feat_.feature[ek])
                    continue;
                for (std::uint32_t u = et.offsets[ek]; u < et.offsets[ek + 1]; ++u)
                {
                    const std::uint32_t g = EdgeTable::facet(et.uses[u]);
                    if (g == f || feat_.patch_of_facet[g] != patch)
                        continue;
                    const Tri& tg = bg_.triangles[g];
                    const double ag = glm::length(glm::cross(bg_.positions[tg[1]] - bg_.positions[tg[0]],
                                                             bg_.positions[tg[2]] - bg_.positions[tg[0]]));
                    if (ag > best)
                    {
                        best = ag;
                        next = g;
                        next_e = ek;
                    }
                }
            }
            if (next == invalid_id)
                return f;
            f = next;
            e = next_e;
        }
        return f;
    }
    Vec3 corner_normal(std::uint32_t bv, std::uint32_t patch) const
    {
        Vec3 n(0.0);
        for (std::uint32_t i = vf_.begin(bv); i < vf_.end(bv); ++i)
        {
            const std::uint32_t f = VertexIncidence::facet(vf_.corners[i]);
            if (feat_.patch_of_facet[f] != patch)
                continue;
            const Tri& t = bg_.triangles[f];
            const int c = VertexIncidence::corner_index(vf_.corners[i]);
            const Vec3 e1 = bg_.positions[t[(c + 1) % 3]] - bg_.positions[bv];
            const Vec3 e2 = bg_.positions[t[(c + 2) % 3]] - bg_.positions[bv];
            const double l1 = glm::length(e1), l2 = glm::length(e2);
            if (l1 > 0 && l2 > 0)
                n += std::acos(std::clamp(glm::dot(e1, e2) / (l1 * l2), -1.0, 1.0)) * bg_normal_[f];
        }
        const double l = glm::length(n);
        return l > 0.0 ? n / l : Vec3(0.0);
    }

    // grid
    std::uint32_t cell_of(const Grid& g, const Vec3& p) const
    {
        int i[3];
        for (int k = 0; k < 3; ++k)
            i[k] = std::clamp(static_cast<int>((p[k] - glo_[k]) / g.cell), 0, g.dim[k] - 1);
        return static_cast<std::uint32_t>((i[2] * g.dim[1] + i[1]) * g.dim[0] + i[0]);
    }
    //! The level whose cells are at least \p reach (the last one for any farther reach).
    std::uint8_t level_of(double reach) const
    {
        std::uint8_t l = 0;
        for (double c = cell_; l + 1 < kGridLevels && reach > c; c *= 2.0)
            ++l;
        return l;
    }
    //! Calls f(grid, cell index) on the cells of each level within r + that level's reach
    //! (\p front: of the front-edge midpoints, else of the triangles) of p, until f is true.
    template <class F>
    bool for_cells_near(const Vec3& p, double r, bool front, F&& f) const
    {
        for (const Grid& g : grids_)
        {
            const double reach = front ? g.front_reach : g.tri_reach;
            if (front ? g.ghead.empty() : g.thead.empty())
                continue;
            if (reach < 0.0)
                continue; // nothing on this level
            const double rr = r + reach;
            int lo[3], hi[3];
            for (int k = 0; k < 3; ++k)
            {
                lo[k] = std::clamp(static_cast<int>((p[k] - rr - glo_[k]) / g.cell), 0, g.dim[k] - 1);
                hi[k] = std::clamp(static_cast<int>((p[k] + rr - glo_[k]) / g.cell), 0, g.dim[k] - 1);
            }
            for (int z = lo[2]; z <= hi[2]; ++z)
                for (int y = lo[1]; y <= hi[1]; ++y)
                    for (int x = lo[0]; x <= hi[0]; ++x)
                        if (f(g, (static_cast<std::size_t>(z) * g.dim[1] + y) * g.dim[0] + x))
                            return true;
        }
        return false;
    }
    void setup_grid(std::uint32_t patch);
    bool on_made_triangle(const Vec3& p, const Vec3& q, double tol) const;
    mutable std::uint64_t made_visits_ = 0; // triangles the two tests below looked at
    std::uint64_t made_visit_cap_ = 0;      // fallback_fill's budget of those visits
    bool crosses_made(const Tri& t, std::vector<std::uint32_t>* all = nullptr) const;
    // Triangles of the patches meshed before this one, in a multi-level hashed grid (coarsest
    // cells 2 h, detail/level_grid.h): a new triangle of this patch must not cross them (two
    // patches close together, or meeting at an acute angle).
    detail::LevelGrid other_;
    mutable std::vector<std::uint32_t> ostamp_; // per triangle: the last query that saw it
    mutable std::uint32_t onow_ = 0;
    mutable std::uint64_t other_tests_ = 0, other_refused_ = 0, other_candidates_ = 0, other_queries_ = 0;
    std::uint64_t front_work_ = 0; // gathered front edges and nodes over the front steps
    bool other_off_ = false; // the ear clipping's second try of each pass: without that test
    template <class F>
    bool without_other_check(F&& f)
    {
        const bool was = other_off_;
        other_off_ = true;
        const bool r = f();
        other_off_ = was;
        return r;
    }
    void other_insert(std::size_t first_tri);
    bool crosses_other(const Tri& t, std::vector<std::uint32_t>* all = nullptr) const;
    template <class F>
    bool for_made_near(const Vec3& p, double r, F&& f) const;
    std::uint32_t front_add(std::uint32_t a, std::uint32_t b);
    void front_remove(std::uint32_t id);
    std::uint32_t front_find(std::uint32_t a, std::uint32_t b) const
    {
        const std::uint32_t* id = fmap_.find(dkey(a, b));
        return id ? *id : invalid_id;
    }
    void push(std::uint32_t id)
    {
        const FrontEdge& e = fe_[id];
        queue_.push({e.fails, static_cast<float>(glm::length(pos_[e.b] - pos_[e.a])), id, e.gen});
    }
    bool edge_used(std::uint32_t a, std::uint32_t b) const
    {
        const std::uint32_t* n = ecount_.find(ukey(a, b));
        return n && *n > 0;
    }
    void add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, const Vec3& ref,
                      std::uint32_t src);
    void remove_triangle(std::uint32_t t);
    void gather(const Vec3& m, double radius, const Vec3& o, const Vec3& e1, const Vec3& e2,
                const Vec3& n);
    bool valid(std::uint32_t a, std::uint32_t b, std::uint32_t c, const P2& pa, const P2& pb,
               const P2& pc, bool is_new, const Vec3& cpos, const Vec3& n) const;
    bool advance(std::uint32_t id);
    //! True if the new edge x-y (not a front edge) joins two curve nodes that both have a front
    //! edge to one corner among the gathered front edges (near_): it would cut that corner off.
    bool cuts_corner(std::uint32_t x, std::uint32_t y) const
    {
        if (kind_[x] == 0 || kind_[y] == 0 || front_find(x, y) != invalid_id || front_find(y, x) != invalid_id)
            return false;
        for (const NearEdge& e : near_)
        {
            const std::uint32_t w = e.u == x ? e.v : e.v == x ? e.u : invalid_id;
            if (w != invalid_id && w != y && kind_[w] == 2 &&
                (front_find(w, y) != invalid_id || front_find(y, w) != invalid_id))
                return true;
        }
        return false;
    }
    std::uint64_t corner_chords_refused_ = 0;
    std::uint32_t curve_side_facet(std::uint32_t a, std::uint32_t b) const;
    // Debugging (SURFMEND_MESHER_DEBUG): why the last advance() and valid() failed.
    mutable int why_ = 0;
    bool debug_ = std::getenv("SURFMEND_MESHER_DEBUG") != nullptr;
    bool trace_ = std::getenv("SURFMEND_MESHER_TRACE") != nullptr;
    int trace_left_ = 20;
    std::string trace_info_;
    std::vector<std::string> tinfo_; // per triangle with SURFMEND_MESHER_TRACE: what made it
    void trace_triangle(std::uint32_t t);
    const char* op_ = "front";
    mutable std::string whys_;
    void mesh_patch(std::uint32_t patch);
    void recover(std::uint32_t patch, int round);
    void retry_front();
    double patch_mesh_area() const;
    void roll_back(std::size_t tri_mark);
    std::vector<std::uint32_t> recover_removed_; // triangles the current recovery round removed
    void fallback_fill();
    bool split_flat_loop(const std::vector<std::uint32_t>& loop);
    //! Closes \p loop with a fan from a new node at its centre on the patch. \p checked: only if
    //! every fan triangle faces like the patch there and crosses no triangle made.
    bool fan_loop(const std::vector<std::uint32_t>& loop, const Vec3& ln, bool checked = false);
    //! True if ear (a, b, c) has all three nodes on feature curves and does not face like its
    //! patch: the background of the patch nearest to the ear's centroid has a normal more than
    //! ~72° from the ear's. Such an ear spans a gap between two curves of the patch that the
    //! patch itself goes around (a ledge narrower than h between a wall above and a face below,
    //! both of one patch): it lies in the neighbour patch's plane, across its triangles.
    bool ear_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t c) const;
    //! True if the segment between curve nodes \p a and \p b runs over another patch: its
    //! midpoint lies on a facet of another patch (within a tenth of its distance to this one),
    //! and this patch is more than 5 % of the segment's length away (the same ledge: an edge
    //! from the curve on one side of it to the curve on the other).
    bool edge_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t patch) const;
    //! True if triangle (a, b, c), with a node on a feature curve, lies off its patch and on
    //! another one: the centroid is more than 5 % of the longest edge from \p patch and less
    //! than half that far from a facet of another patch (a triangle across the step between
    //! a wall and a face below it, cutting the ledge between them).
    bool tri_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t patch) const;
    //! The test both share: \p x (near node position \p from, of a segment or triangle of
    //! longest edge squared \p L2) is more than 5 % of that length from \p patch, and a facet
    //! inside another patch (not on its border) is within sqrt(\p within) of that distance.
    //! \p own and \p other are the two hits (for the trace).
    bool over_other_patch(const Vec3& x, const Vec3& from, double L2, std::uint32_t patch, double within,
                          detail::ClosestHit& own, detail::ClosestHit& other) const;
    mutable detail::TriangleBvh all_bvh_; // every background facet, built on first use
    mutable std::uint64_t off_patch_refused_ = 0; // ears, front triangles and swaps refused by the tests above
    mutable std::uint64_t off_patch_tests_ = 0;   // their queries of the patch's background
    void publish();
    void compact();
    void build_adjacency();
    void swap_pass(int pass);
    void smooth_pass();
    std::size_t snap_pass(bool strict);
    // The snap's and the insertion's shared inputs: the distance from the mesh past which a
    // background vertex counts as cut off (the curve tolerance, else 1e-4 of the diagonal), and
    // which background vertices lie on a feature edge.
    double cutoff_tolerance() const;
    std::vector<std::uint8_t> background_on_feature() const;
    // Session 15: background vertices the snap could not reach become new nodes (insert_pass),
    // each tried as a split of its triangle (or of the edge it lies near), swaps around it, and
    // undone through a journal of what the try changed unless its ring is good.
    std::size_t insert_pass(bool strict);
    //! One try: background vertex \p b into triangle \p t (\p edge: the corner of t whose edge is
    //! split, -1 = split t itself) at distance \p err from it. Returns the worst cosine of the
    //! new ring's smallest angles (lower is better), or 2 if the try is refused; undoes the try
    //! unless \p commit (and it was not refused).
    double try_insert(std::uint32_t b, std::uint32_t t, int edge, double err, bool strict, bool commit);
    struct JournalTri
    {
        std::uint32_t t;
        Tri corners;
        std::array<Vec3, 3> p; // the corners' positions then
    };
    struct JournalNode
    {
        std::uint32_t v;
        Vec3 p;
        double h;
    };
    struct Journal
    {
        std::size_t ntris = 0, npos = 0, swaps = 0;
        std::vector<JournalTri> tris;                               // old corners of changed triangles
        std::vector<std::pair<std::uint32_t, std::uint32_t>> opp;   // old opp_ entries
        std::vector<std::pair<std::uint64_t, std::uint32_t>> edges; // old ecount_ values (invalid_id: absent)
        std::vector<JournalNode> nodes;                             // old positions of moved nodes
    };
    //! The triangles around \p v, from \p t on, across swappable edges only (false: not all).
    bool ring_of(std::uint32_t v, std::uint32_t t, std::vector<std::uint32_t>& ring) const;
    Journal journal_;
    void journal_begin();
    void journal_triangle(std::uint32_t t);
    void journal_edge(std::uint64_t key);
    void journal_undo();
    std::size_t inserted_ = 0;
    bool insert_debug_ = std::getenv("SURFMEND_INSERT_DEBUG") != nullptr;
    std::vector<std::uint32_t> insert_ring_; // the triangles around the last insertion kept
    void split_pass();
    //! Splits edge a-b of t0 = (a, b, c) and t1 = (b, a, d) at the new vertex m:
    //! t0 = (a, m, c), t1 = (b, m, d) and two new (m, b, c), (m, a, d); opp_ and the mesh-edge
    //! map follow, the halves of a-b stay unswappable when \p on_curve. \p o_* are the
    //! corners across b-c, c-a, a-d and d-b before the split.
    void split_pair(std::uint32_t t0, std::uint32_t t1, std::uint32_t a, std::uint32_t b, std::uint32_t c,
                    std::uint32_t d, std::uint32_t m, std::uint32_t o_bc, std::uint32_t o_ca, std::uint32_t o_ad,
                    std::uint32_t o_db, bool on_curve, const char* info);
    Vec3 curve_point(const Curve& c, std::uint32_t curve_id, double arc, std::uint32_t& seg) const;
    // improvement (quality6)
    void apply_swap(std::uint32_t t0, std::uint32_t k0, std::uint32_t t1, std::uint32_t k1);
    bool swap_keeps_surface(std::uint32_t t0, std::uint32_t t1, std::uint32_t a, std::uint32_t b, std::uint32_t c,
                            std::uint32_t d) const;
    std::size_t collapse_pass();
    std::size_t curve_split_pass();
    std::size_t curve_splits_ = 0, collapses_ = 0, curve_slides_ = 0;
    bool cleanup_ = false; // in the clean-up rounds: smoothing searches curve nodes along their curve
    std::vector<std::uint8_t> focus_; // clean-up rounds: the nodes near triangles below 30° (the only ones smoothed)
    std::size_t mark_focus();
    bool below_30(std::uint32_t t) const
    {
        const Tri& T = tris_[t];
        return min_angle_cos(pos_[T[0]], pos_[T[1]], pos_[T[2]]) > 0.8660254037844386;
    }
    bool qstat_ = std::getenv("SURFMEND_MESHER_QSTAT") != nullptr;
    void quality_stats(const char* when) const;

    // The improvement's crossing guard (session 12): the live triangles in a hashed grid of the
    // cells their boxes overlap (stale entries after a move are harmless: every candidate's box
    // is tested again; a moved triangle is inserted again). A swap, smoothing move, split or
    // collapse is kept only if its new triangles cross (exact test) no more of the others than
    // the triangles they replace did.
    struct CrossGuard
    {
        double cell = 0.0;
        Vec3 lo{0.0};
        // cell key -> its last entry + 1 in ent (0: none); ent: (triangle, next entry + 1). A
        // flat map and one entry pool (session 22: a map of vectors made guard_insert 7 % of
        // the Artillery-x1 bed's run).
        detail::FlatEdgeMap head;
        std::vector<std::pair<std::uint32_t, std::uint32_t>> ent;
        std::vector<std::uint32_t> big; // boxes over more than 4 cells on an axis: met by every query
        std::vector<std::uint32_t> stamp;
        std::uint32_t now = 0;
        std::vector<std::array<std::int64_t, 6>> range; // per triangle: the cells it was last put in
    };
    CrossGuard guard_;
    // Where the guard runs: near these spots (centre, radius) of the fronts' trouble (a refused
    // triangle, a front step without the other-patch test, a recovery or retry spot, a fallback
    // fill), the vertices flagged in risk_ (built with the guard).
    std::vector<std::pair<Vec3, double>> risk_seeds_;
    std::vector<std::uint8_t> risk_;
    bool risky(std::uint32_t v) const { return v >= risk_.size() || risk_[v]; }
    void add_risk(std::uint32_t a, std::uint32_t b, std::uint32_t c, double s)
    {
        if (opt_.check_improvement)
            risk_seeds_.emplace_back((pos_[a] + pos_[b] + pos_[c]) / 3.0, 2.0 * s);
    }
    std::vector<Tri> guard_scratch_;
    mutable std::vector<Vec3> guard_pts_;
    bool guard_on_ = false;
    std::uint64_t guard_tests_ = 0, guard_refused_ = 0;
    void guard_build();
    void guard_insert(std::uint32_t t);
    //! A cheap proof (doubles with a margin) that triangles \p T and \p U meet at most in what they
    //! share: two triangles that share an edge, traverse it in opposite directions and are not
    //! nearly opposite in normal meet only on that edge (two planes meet in one line); or one
    //! triangle's unshared corners are strictly on one side of the other's plane. False: ask the
    //! exact test.
    bool guard_apart(const Tri& T, const Tri& U) const;
    //! The exact test on the positions the round is judged on: rounded to float32 when
    //! MeshOptions::round_to_float (a swap that is clean in double can cross once written).
    bool guard_cross(const Tri& T, const Tri& U) const;
    //! Pairs (candidate, live triangle not in \p skip) that cross, over the \p n candidates.
    std::size_t guard_count(const Tri* cand, std::size_t n, const std::uint32_t* skip, std::size_t nskip);
    //! True if the candidates (replacing the triangles \p skip) cross no more triangles than
    //! the old ones (the triangles \p skip as they are now, or \p old if given) did.
    bool guard_ok(const Tri* cand, std::size_t n, const std::uint32_t* skip, std::size_t nskip,
                  const Tri* old = nullptr, std::size_t nold = 0);
    //! Smoothing: the ring \p ring (n triangles) of \p v with v moved to \p p against the ring as
    //! it is; true if the move may be kept (the caller then inserts the ring again).
    bool guard_moves(std::uint32_t v, const Vec3& p, const std::uint32_t* ring, std::size_t n);
    //! A split of edge a-b (t0 = a b c, t1 = b a d) at M, as the clean-up's interior and curve
    //! splits judge it: the four triangles face like the old ones (tref_), their smallest angle
    //! is not below min(before, 20°), and near the fronts' trouble spots the guard accepts them.
    bool split_ok(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d, std::uint32_t t0,
                  std::uint32_t t1, const Vec3& M);
    template <class F>
    void guard_cells(const Vec3& blo, const Vec3& bhi, F&& f) const
    {
        std::int64_t a[3], b[3];
        for (int k = 0; k < 3; ++k)
        {
            a[k] = ::engine::detail::cell_floor((blo[k] - guard_.lo[k]) / guard_.cell);
            b[k] = ::engine::detail::cell_floor((bhi[k] - guard_.lo[k]) / guard_.cell);
        }
        for (std::int64_t i = a[0]; i <= b[0]; ++i)
            for (std::int64_t j = a[1]; j <= b[1]; ++j)
                for (std::int64_t k = a[2]; k <= b[2]; ++k)
                    f(::engine::detail::cell_key(i, j, k));
    }
    bool guard_spans_many(const Vec3& blo, const Vec3& bhi) const
    {
        for (int k = 0; k < 3; ++k)
            if (std::floor((bhi[k] - guard_.lo[k]) / guard_.cell) - std::floor((blo[k] - guard_.lo[k]) / guard_.cell) > 3.0)
                return true;
        return false;
    }
};

// ------------------------------------------------------------------------------ setup
void Mesher::setup()
{
    const std::size_t nf = bg_.facet_count(), nv = bg_.vertex_count();
    bg_normal_.resize(nf);
    for (std::size_t f = 0; f < nf; ++f)
    {
        const Tri& t = bg_.triangles[f];
        bg_normal_[f] = unit_normal(bg_.positions[t[0]], bg_.positions[t[1]], bg_.positions[t[2]]);
    }
    const std::size_t np = feat_.patch_count;
    pf_off_.assign(np + 1, 0);
    for (std::uint32_t f = 0; f < nf; ++f)
        ++pf_off_[feat_.patch_of_facet[f] + 1];
    for (std::size_t p = 0; p < np; ++p)
        pf_off_[p + 1] += pf_off_[p];
    pf_.resize(nf);
    {
        std::vector<std::uint32_t> fill(pf_off_.begin(), pf_off_.end() - 1);
        for (std::uint32_t f = 0; f < nf; ++f)
            pf_[fill[feat_.patch_of_facet[f]]++] = f;
    }
    bvh_.resize(np);
    for (std::size_t p = 0; p < np; ++p)
    {
        bvh_[p].build(bg_.positions, bg_.triangles,
                      std::vector<std::uint32_t>(pf_.begin() + pf_off_[p], pf_.begin() + pf_off_[p + 1]));
        if ((p & 63u) == 0)
            prog_.throw_if_stopped();
    }
    sides_.assign(np, {});
    node_of_bg_vertex_.assign(nv, invalid_id);
    // Facet edges on a patch border (a feature, an open or non-manifold edge, or a change of
    // patch): border_[3 f + c] for the edge from corner c to corner c + 1 of facet f.
    border_.assign(3 * nf, 0);
    const EdgeTable& et = feat_.edges;
    for (std::uint32_t e = 0; e < et.size(); ++e)
    {
        bool border = et.use_count(e) != 2 || feat_.feature[e];
        if (!border)
            border = feat_.patch_of_facet[EdgeTable::facet(et.uses[et.offsets[e]])] !=
                     feat_.patch_of_facet[EdgeTable::facet(et.uses[et.offsets[e] + 1])];
        if (border)
            for (std::uint32_t u = et.offsets[e]; u < et.offsets[e + 1]; ++u)
                border_[3 * EdgeTable::facet(et.uses[u]) + static_cast<std::uint32_t>(EdgeTable::corner(et.uses[u]))] = 1;
    }
}

bool Mesher::on_border(const detail::ClosestHit& hit) const
{
    // The closest point lies on an edge of its facet (barycentric weight of the opposite
    // corner ~0) that is a patch border: the projected point was outside the patch.
    const double w[3] = {hit.u, hit.v, hit.w};
    for (std::uint32_t k = 0; k < 3; ++k)
        if (w[k] < 1e-9 && border_[3 * hit.facet + (k + 1) % 3])
            return true;
    return false;
}

// ------------------------------------------------------------------------------ curves
void Mesher::discretize_curves()
{
    const auto& P = bg_.positions;
    const auto& H = size_.vertex_h;
    const auto curve_h = [&](const Vec3& p, double h) { return refined(p, h); };
    prog_.begin_phase("curves", feat_.curves.size());
    // Curves sharing both end nodes need >= 2 segments each, or they would give one edge twice.
    std::unordered_map<std::uint64_t, int> ends;
    for (const FeatureCurve& c : feat_.curves)
        ++ends[ukey(c.vertices.front(), c.vertices.back())];
    curves_.resize(feat_.curves.size());
    std::size_t pinned_nodes = 0;
    // Curves far shorter than the size there (under kTinyCurveFraction of it: a CAD export's
    // corners 1e-5 apart, thingi10k/61459; six curves 0.003 long, 1.4 % of h_min, at two
    // corners of thingi10k/61460) cannot be meshed with good triangles and hold no shape at
    // this size: their end corners become one node (union-find over the background vertices),
    // and the curve is left out. 1 % left 61460 at 99.39 % of its triangles >= 30 deg, 2 % too;
    // 5 % gives 99.65 %.
    constexpr double kTinyCurveFraction = 0.05;
    std::unordered_map<std::uint32_t, std::uint32_t> merged; // background vertex -> its representative
    auto rep = [&](std::uint32_t v)
    {
        for (auto it = merged.find(v); it != merged.end() && it->second != v; it = merged.find(v))
            v = it->second;
        return v;
    };
    std::vector<std::uint8_t> tiny(feat_.curves.size(), 0);
    for (std::uint32_t ci = 0; ci < feat_.curves.size(); ++ci)
    {
        const FeatureCurve& fc = feat_.curves[ci];
        double len = 0.0;
        for (std::size_t i = 0; i + 1 < fc.vertices.size(); ++i)
            len += glm::length(P[fc.vertices[i + 1]] - P[fc.vertices[i]]);
        const double hh = std::min(H[fc.vertices.front()], H[fc.vertices.back()]);
        if (!(len < kTinyCurveFraction * hh))
            continue;
        tiny[ci] = 1;
        const std::uint32_t a = rep(fc.vertices.front()), b = rep(fc.vertices.back());
        if (a != b)
            merged[std::max(a, b)] = std::min(a, b);
    }
    std::size_t tiny_curves = 0;
    for (const std::uint8_t t : tiny)
        tiny_curves += t;
    if (tiny_curves > 0)
    {
        ends.clear();
        for (std::uint32_t ci = 0; ci < feat_.curves.size(); ++ci)
            if (!tiny[ci])
                ++ends[ukey(rep(feat_.curves[ci].vertices.front()), rep(feat_.curves[ci].vertices.back()))];
    }
    // Which patches a curve bounds, and in which direction their fronts run.
    auto add_sides = [&](std::uint32_t ci)
    {
        const FeatureCurve& fc = feat_.curves[ci];
        const std::uint32_t e = fc.edges.front();
        const EdgeTable& et = feat_.edges;
        for (std::uint32_t u = et.offsets[e]; u < et.offsets[e + 1]; ++u)
        {
            const std::uint32_t use = et.uses[u];
            const std::uint32_t f = EdgeTable::facet(use);
            const bool fwd = bg_.triangles[f][EdgeTable::corner(use)] == fc.vertices[0];
            auto& list = sides_[feat_.patch_of_facet[f]];
            const bool dup = std::any_of(list.begin(), list.end(), [&](const Side& s)
                                         { return s.curve == ci && s.forward == fwd; });
            if (!dup)
                list.push_back({ci, fwd});
        }
    };
    auto end_node = [&](std::uint32_t bv)
    {
        bv = rep(bv);
        if (node_of_bg_vertex_[bv] == invalid_id)
            node_of_bg_vertex_[bv] = add_vertex(P[bv], Vec3(0.0), curve_h(P[bv], H[bv]), 2);
        return node_of_bg_vertex_[bv];
    };
    struct Node
    {
        Vec3 p;
        double h, arc;
        std::size_t seg;
        bool pinned;
    };
    // Nodes of curve ci at equal ∫ds/h between pinned polyline vertices (first the two ends).
    // Where a chord leaves the polyline by more than the tolerance, its farthest polyline
    // vertex is pinned and the pieces are redistributed: the curve is followed to within tol.
    // Fills c.cum; returns the number of pins (the two ends included).
    const auto place = [&](std::uint32_t ci, std::vector<Node>& nodes) -> std::size_t
    {
        const FeatureCurve& fc = feat_.curves[ci];
        Curve& c = curves_[ci];
        const std::size_t m = fc.vertices.size();
        c.cum.assign(m, 0.0);
        std::vector<double> integral(m, 0.0);
        for (std::size_t i = 0; i + 1 < m; ++i)
        {
            const Vec3 &p0 = P[fc.vertices[i]], &p1 = P[fc.vertices[i + 1]];
            const double len = glm::length(p1 - p0);
            c.cum[i + 1] = c.cum[i] + len;
            const bool seg_near = !seg_ref_.empty() && seg_ref_.near(p0, p1);
            if (!ref_ && !seg_near)
            {
                integral[i + 1] = integral[i] + 0.5 * len * (1.0 / H[fc.vertices[i]] + 1.0 / H[fc.vertices[i + 1]]);
                continue;
            }
            // Refined round: midpoint samples no farther apart than half the smallest spot size.
            const double spot_h =
                std::min(ref_ ? ref_->min_h() : 1e300, seg_near ? seg_ref_.min_h() : 1e300);
            const int ns = static_cast<int>(std::clamp(std::ceil(len / (0.5 * spot_h)), 1.0, 64.0));
            double sum = 0.0;
            for (int j = 0; j < ns; ++j)
            {
                const double t = (j + 0.5) / ns;
                sum += 1.0 / refined(glm::mix(p0, p1, t), (1 - t) * H[fc.vertices[i]] + t * H[fc.vertices[i + 1]]);
            }
            integral[i + 1] = integral[i] + len * sum / ns;
        }
        const bool loop = rep(fc.vertices.front()) == rep(fc.vertices.back());
        const int nmin_curve = loop ? 3 : (ends[ukey(rep(fc.vertices.front()), rep(fc.vertices.back()))] > 1 ? 2 : 1);
        std::vector<std::size_t> pins{0, m - 1};
        const double tol = size_.curve_tolerance;
        for (int round = 0; round < 64; ++round)
        {
            nodes.clear();
            for (std::size_t q = 0; q + 1 < pins.size(); ++q)
            {
                const std::size_t p0 = pins[q], p1 = pins[q + 1];
                const double i0 = integral[p0], i1 = integral[p1];
                int n = static_cast<int>(std::lround(i1 - i0));
                const int nmin = pins.size() == 2 ? nmin_curve : (loop && pins.size() == 3 ? 2 : 1);
                n = std::clamp(n, nmin, 1 << 24);
                nodes.push_back({P[fc.vertices[p0]], curve_h(P[fc.vertices[p0]], H[fc.vertices[p0]]), c.cum[p0],
                                 std::min(p0, m - 2), true});
                std::size_t i = p0;
                for (int k = 1; k < n; ++k)
                {
                    const double target = i0 + (i1 - i0) * k / n;
                    while (i + 1 < p1 && integral[i + 1] < target)
                        ++i;
                    const double span = integral[i + 1] - integral[i];
                    const double t = span > 0.0 ? std::clamp((target - integral[i]) / span, 0.0, 1.0) : 0.5;
                    const Vec3 at = glm::mix(P[fc.vertices[i]], P[fc.vertices[i + 1]], t);
                    nodes.push_back({at, curve_h(at, (1 - t) * H[fc.vertices[i]] + t * H[fc.vertices[i + 1]]),
                                     c.cum[i] + t * (c.cum[i + 1] - c.cum[i]), i, false});
                }
            }
            nodes.push_back({P[fc.vertices[m - 1]], curve_h(P[fc.vertices[m - 1]], H[fc.vertices[m - 1]]), c.cum[m - 1],
                             m - 2, true});
            if (!(tol > 0.0) || m <= 2)
                break;
            // Polyline vertices strictly inside each chord: seg(j)+1 .. seg(j+1) (a node at a
            // polyline vertex is on it, so the test is conservative at most).
            std::vector<std::size_t> extra;
            for (std::size_t j = 0; j + 1 < nodes.size(); ++j)
            {
                double worst = tol;
                std::size_t at = 0;
                const std::size_t hi = nodes[j + 1].pinned ? nodes[j + 1].seg + (j + 2 == nodes.size() ? 1 : 0)
                                                           : nodes[j + 1].seg;
                for (std::size_t v = nodes[j].seg + 1; v <= hi && v + 1 < m; ++v)
                {
                    const double dist = segment_distance(P[fc.vertices[v]], nodes[j].p, nodes[j + 1].p);
                    if (dist > worst)
                        worst = dist, at = v;
                }
                if (at > 0 && !std::binary_search(pins.begin(), pins.end(), at))
                    extra.push_back(at);
            }
            if (extra.empty())
                break;
            pins.insert(pins.end(), extra.begin(), extra.end());
            std::sort(pins.begin(), pins.end());
            pins.erase(std::unique(pins.begin(), pins.end()), pins.end());
        }
        return pins.size();
    };
    // Segments between two fixed nodes (ends, pins) shorter than short_segment_factor × h at
    // them: the size around each is lowered to its length (a spot of seg_ref_), and every curve
    // is then discretised with it. Checked on a first discretisation with the plain field.
    std::size_t short_segments = 0;
    if (opt_.short_segment_factor > 0.0 && !(size_.h_min <= 0.0))
    {
        std::vector<Node> nodes;
        for (std::uint32_t ci = 0; ci < feat_.curves.size(); ++ci)
        {
            if (tiny[ci])
                continue;
            place(ci, nodes);
            for (std::size_t j = 0; j + 1 < nodes.size(); ++j)
            {
                const Node &x = nodes[j], &y = nodes[j + 1];
                if (!x.pinned || !y.pinned)
                    continue;
                const double len = glm::length(y.p - x.p);
                if (len < 0.25 * size_.h_min || !(len < opt_.short_segment_factor * std::min(x.h, y.h)))
                    continue;
                seg_ref_.add(0.5 * (x.p + y.p), len, 0.5 * len);
                ++short_segments;
            }
            if ((ci & 255u) == 0)
                prog_.throw_if_stopped();
        }
        if (short_segments > 0)
            seg_ref_.build(size_.h_max, opt_.short_segment_gradation);
    }
    report_.set_count("short_curve_segments", static_cast<double>(short_segments));
    for (std::uint32_t ci = 0; ci < feat_.curves.size(); ++ci)
    {
        const FeatureCurve& fc = feat_.curves[ci];
        Curve& c = curves_[ci];
        const std::size_t m = fc.vertices.size();
        if (tiny[ci])
        {
            // One node at both ends: no front edge, no feature edge (its patches' fronts skip it).
            c.cum.assign(m, 0.0);
            for (std::size_t i = 0; i + 1 < m; ++i)
                c.cum[i + 1] = c.cum[i] + glm::length(P[fc.vertices[i + 1]] - P[fc.vertices[i]]);
            const std::uint32_t v = end_node(fc.vertices.front());
            c.nodes = {v, v};
            c.seg = {0, static_cast<std::uint32_t>(m - 2)};
            c.arc = {0.0, c.cum.back()};
            add_sides(ci);
            prog_.advance();
            continue;
        }
        std::vector<Node> nodes;
        const std::size_t npins = place(ci, nodes);
        c.nodes.push_back(end_node(fc.vertices.front()));
        c.seg.push_back(0);
        c.arc.push_back(0.0);
        for (std::size_t j = 1; j + 1 < nodes.size(); ++j)
        {
            const Node& nd = nodes[j];
            const std::uint32_t v = add_vertex(nd.p, Vec3(0.0), nd.h, 1);
            vcurve_[v] = ci;
            vpinned_[v] = nd.pinned ? 1 : 0;
            vindex_[v] = static_cast<std::uint32_t>(c.nodes.size());
            c.nodes.push_back(v);
            c.seg.push_back(static_cast<std::uint32_t>(nd.seg));
            c.arc.push_back(nd.arc);
        }
        pinned_nodes += npins - 2;
        if (debug_ && nodes.size() > 8)
            std::fprintf(stderr, "curve %u: %zu polyline vertices, length %.4g, %zu nodes, %zu pins\n", ci, m,
                         c.cum.back(), nodes.size(), npins);
        c.nodes.push_back(end_node(fc.vertices.back()));
        c.seg.push_back(static_cast<std::uint32_t>(m - 2));
        c.arc.push_back(c.cum.back());
        for (std::size_t k = 0; k + 1 < c.nodes.size(); ++k)
            feature_edges_.insert(ukey(c.nodes[k], c.nodes[k + 1]));
        add_sides(ci);
        prog_.advance();
        if ((ci & 255u) == 0)
            prog_.throw_if_stopped();
    }
    report_.set_count("curve_nodes", static_cast<double>(pos_.size()));
    report_.set_count("curve_pinned_nodes", static_cast<double>(pinned_nodes));
    report_.set_count("tiny_curves_merged", static_cast<double>(tiny_curves));
}

// ------------------------------------------------------------------------------ front
void Mesher::setup_grid(std::uint32_t patch)
{
    Vec3 lo(1e300), hi(-1e300);
    double hsum = 0.0;
    std::size_t hn = 0;
    for (std::uint32_t i = pf_off_[patch]; i < pf_off_[patch + 1]; ++i)
        for (const std::uint32_t v : bg_.triangles[pf_[i]])
        {
            lo = glm::min(lo, bg_.positions[v]);
            hi = glm::max(hi, bg_.positions[v]);
            hsum += size_.vertex_h[v];
            ++hn;
        }
    const double havg = hn ? hsum / static_cast<double>(hn) : size_.h;
    const Vec3 ext = hi - lo;
    cell_ = std::max(1.5 * havg, 1e-12);
    // At most ~2 M cells: coarser cells on huge patches, never an unbounded allocation.
    for (;;)
    {
        double cells = 1.0;
        for (int k = 0; k < 3; ++k)
            cells *= std::floor(ext[k] / cell_) + 1.0;
        if (cells <= 2e6)
            break;
        cell_ *= 1.26;
    }
    const double pad = 0.5 * cell_;
    glo_ = lo - Vec3(pad);
    grids_.resize(kGridLevels);
    double c = cell_;
    for (Grid& g : grids_)
    {
        g.cell = c;
        for (int k = 0; k < 3; ++k)
            g.dim[k] = ::engine::detail::cell_floor_int((ext[k] + 2 * pad) / c) + 1;
        g.ghead.assign(static_cast<std::size_t>(g.dim[0]) * g.dim[1] * g.dim[2], invalid_id);
        g.thead.assign(g.ghead.size(), invalid_id);
        g.front_reach = g.tri_reach = -1.0;
        c *= 2.0;
    }
}

void Mesher::other_insert(std::size_t first_tri)
{
    if (!other_.enabled())
        return;
    for (std::size_t t = first_tri; t < tris_.size(); ++t)
    {
        if (!talive_[t])
            continue;
        Vec3 lo = pos_[tris_[t][0]], hi = lo;
        for (int k = 1; k < 3; ++k)
        {
            lo = glm::min(lo, pos_[tris_[t][k]]);
            hi = glm::max(hi, pos_[tris_[t][k]]);
        }
        other_.insert(static_cast<std::uint32_t>(t), lo, hi);
    }
}

bool Mesher::crosses_other(const Tri& t, std::vector<std::uint32_t>* all) const
{
    // Exact: the triangle t crosses a live triangle of a patch meshed before this one.
    if (other_off_ || other_.empty())
        return false;
    ++other_queries_;
    // The grid may hand a triangle over more than once (it lies in several cells): test it once.
    if (ostamp_.size() < tris_.size())
        ostamp_.resize(tris_.size() + tris_.size() / 2 + 16, 0);
    if (++onow_ == 0)
    {
        std::fill(ostamp_.begin(), ostamp_.end(), 0);
        onow_ = 1;
    }
    Vec3 lo = pos_[t[0]], hi = lo;
    for (int k = 1; k < 3; ++k)
    {
        lo = glm::min(lo, pos_[t[k]]);
        hi = glm::max(hi, pos_[t[k]]);
    }
    auto test = [&](std::uint32_t u)
    {
        ++made_visits_; // counts against the ear clipping's budget of these visits
        ++other_candidates_;
        if (ostamp_[u] == onow_)
            return false;
        ostamp_[u] = onow_;
        if (!talive_[u] || tpatch_[u] == patch_)
            return false;
        const Tri& v = tris_[u];
        for (int k = 0; k < 3; ++k)
        {
            const double a = std::min({pos_[v[0]][k], pos_[v[1]][k], pos_[v[2]][k]});
            const double b = std::max({pos_[v[0]][k], pos_[v[1]][k], pos_[v[2]][k]});
            if (b < lo[k] || a > hi[k])
                return false;
        }
        ++other_tests_;
        if (!intersect::triangles_cross(pos_, t, v))
            return false;
        if (debug_ && other_refused_ < 40)
        {
            std::fprintf(stderr, "patch %u: triangle %u %u %u crosses %u (patch %u, kinds %d%d%d):", patch_, t[0], t[1], t[2], u,
                         tpatch_[u], kind_[v[0]], kind_[v[1]], kind_[v[2]]);
            for (int k = 0; k < 3; ++k)
                std::fprintf(stderr, " (%.5g %.5g %.5g)", pos_[t[k]].x, pos_[t[k]].y, pos_[t[k]].z);
            std::fprintf(stderr, " x");
            for (int k = 0; k < 3; ++k)
                std::fprintf(stderr, " (%.5g %.5g %.5g)", pos_[v[k]].x, pos_[v[k]].y, pos_[v[k]].z);
            std::fprintf(stderr, "\n");
        }
        if (all)
            all->push_back(u);
        return !all;
    };
    if (other_.query(lo, hi, test))
        return true;
    return all && !all->empty();
}

bool Mesher::crosses_made(const Tri& t, std::vector<std::uint32_t>* all) const
{
    // Exact: the triangle t (its corners in pos_) crosses a live triangle of this patch, or
    // of a patch meshed before it.
    if (crosses_other(t, all) && !all)
        return true;
    if (grids_.empty())
        return all && !all->empty();
    const Vec3 g = (pos_[t[0]] + pos_[t[1]] + pos_[t[2]]) / 3.0;
    const double r = std::max({glm::length(pos_[t[0]] - g), glm::length(pos_[t[1]] - g), glm::length(pos_[t[2]] - g)});
    return for_made_near(g, r, [&](std::uint32_t u)
    {
        if (!intersect::triangles_cross(pos_, t, tris_[u]))
            return false;
        if (all)
            all->push_back(u);
        return !all; // with a list, go on collecting
    }) || (all && !all->empty());
}

template <class F>
bool Mesher::for_made_near(const Vec3& p, double r, F&& f) const
{
    // Calls f on the live triangles of the patch that may come within r of p (their centroid
    // cell within r + their reach: a box of cells per level), until f returns true.
    return for_cells_near(p, r, false, [&](const Grid& g, std::size_t cell)
    {
        for (std::uint32_t t = g.thead[cell]; t != invalid_id; t = tnext_[t])
            if (++made_visits_, talive_[t] && f(t))
                return true;
        return false;
    });
}

bool Mesher::on_made_triangle(const Vec3& p, const Vec3& q, double tol) const
{
    // True if p or q lies on a live triangle of this patch, well inside it (barycentric margin)
    // and within tol of its plane: the front would mesh that area a second time. The front
    // tests see only front edges; where the front is folded over (a sharp bend that is no
    // feature curve), a new point or a whole triangle can land on the meshed side behind it.
    if (grids_.empty())
        return false; // no front (improvement): nothing to test against
    return for_made_near(p, glm::length(q - p), [&](std::uint32_t t)
    {
        const Ball& ball = tball_[t];
        if (glm::dot(p - ball.c, p - ball.c) > ball.r2 && glm::dot(q - ball.c, q - ball.c) > ball.r2)
            return false;
        const Vec3& t0 = pos_[tris_[t][0]];
        const Vec3& t1 = pos_[tris_[t][1]];
        const Vec3& t2 = pos_[tris_[t][2]];
        const Vec3 nn = glm::cross(t1 - t0, t2 - t0);
        const double a2 = glm::dot(nn, nn);
        if (!(a2 > 0.0))
            return false;
        for (const Vec3* pt : {&p, &q})
        {
            const double dz = glm::dot(*pt - t0, nn);
            if (dz * dz > tol * tol * a2)
                continue;
            // barycentrics of the projection, each at least 10 % inside
            const double w0 = glm::dot(glm::cross(t1 - *pt, t2 - *pt), nn) / a2;
            const double w1 = glm::dot(glm::cross(t2 - *pt, t0 - *pt), nn) / a2;
            if (w0 > 0.1 && w1 > 0.1 && 1.0 - w0 - w1 > 0.1)
                return true;
        }
        return false;
    });
}

std::uint32_t Mesher::front_add(std::uint32_t a, std::uint32_t b)
{
    std::uint32_t id;
    if (!fe_free_.empty())
    {
        id = fe_free_.back();
        fe_free_.pop_back();
        fe_[id].gen++;
    }
    else
    {
        id = static_cast<std::uint32_t>(fe_.size());
        fe_.push_back({});
        fe_[id].gen = 0;
    }
    FrontEdge& e = fe_[id];
    e.a = a;
    e.b = b;
    e.fails = 0;
    e.alive = true;
    const Vec3 m = 0.5 * (pos_[a] + pos_[b]);
    e.prev = e.next = e.cell = invalid_id;
    e.level = 0;
    if (!grids_.empty()) // none after the fronts (compact()): the edge is in no grid
    {
        const double reach = 0.5 * glm::length(pos_[b] - pos_[a]);
        e.level = level_of(reach);
        Grid& g = grids_[e.level];
        g.front_reach = std::max(g.front_reach, reach);
        e.cell = cell_of(g, m);
        e.next = g.ghead[e.cell];
        if (e.next != invalid_id)
            fe_[e.next].prev = id;
        g.ghead[e.cell] = id;
    }
    fmap_[dkey(a, b)] = id;
    ++front_alive_;
    return id;
}

void Mesher::front_remove(std::uint32_t id)
{
    FrontEdge& e = fe_[id];
    if (!e.alive)
        return;
    e.alive = false;
    if (e.prev != invalid_id)
        fe_[e.prev].next = e.next;
    else
    {
        if (!grids_.empty() && e.cell != invalid_id)
            grids_[e.level].ghead[e.cell] = e.next;
    }
    if (e.next != invalid_id)
        fe_[e.next].prev = e.prev;
    fmap_.erase(dkey(e.a, e.b));
    fe_free_.push_back(id);
    --front_alive_;
}

void Mesher::add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, const Vec3& ref,
                          std::uint32_t src)
{
    const std::uint32_t t = static_cast<std::uint32_t>(tris_.size());
    tris_.push_back({a, b, c});
    tpatch_.push_back(patch_);
    tsrc_.push_back(src);
    tref_.push_back(ref);
    talive_.push_back(1);
    patch_tris_.push_back(t);
    {
        const Vec3 g = (pos_[a] + pos_[b] + pos_[c]) / 3.0;
        const double r2 = std::max({glm::dot(pos_[a] - g, pos_[a] - g), glm::dot(pos_[b] - g, pos_[b] - g),
                                    glm::dot(pos_[c] - g, pos_[c] - g)});
        tball_.push_back({g, r2});
        if (grids_.empty())
            tnext_.push_back(invalid_id);
        else
        {
            const double reach = std::sqrt(r2);
            Grid& grid = grids_[level_of(reach)];
            grid.tri_reach = std::max(grid.tri_reach, reach);
            const std::uint32_t cell = cell_of(grid, g);
            tnext_.push_back(grid.thead[cell]);
            grid.thead[cell] = t;
        }
    }
    const std::uint32_t v[3] = {a, b, c};
    for (int k = 0; k < 3; ++k)
    {
        const std::uint32_t x = v[k], y = v[(k + 1) % 3];
        if (++ecount_[ukey(x, y)] > 2 && debug_)
            std::fprintf(stderr, "patch %u: edge %u-%u gets a third facet (%s)\n", patch_, x, y, op_);
        const std::uint32_t id = front_find(x, y);
        if (id != invalid_id)
            front_remove(id);
        else
            push(front_add(y, x));
    }
    ++made_;
    if (trace_)
    {
        tinfo_.push_back(std::string(op_) + ": " + trace_info_);
        if (trace_left_ > 0)
            trace_triangle(t);
    }
}

void Mesher::trace_triangle(std::uint32_t t)
{
    // SURFMEND_MESHER_TRACE: test each new triangle exactly against the live triangles of its
    // patch near it and print the first ones that cross (for debugging only).
    std::vector<std::uint32_t> crossed;
    talive_[t] = 0;
    crosses_made(tris_[t], &crossed);
    talive_[t] = 1;
    if (crossed.empty())
        return;
    --trace_left_;
    auto pr = [&](std::uint32_t x)
    {
        const Tri& v = tris_[x];
        std::fprintf(stderr, "   tri %u [%u %u %u] src %u kinds %d%d%d", x, v[0], v[1], v[2], tsrc_[x], kind_[v[0]], kind_[v[1]],
                     kind_[v[2]]);
        for (int k = 0; k < 3; ++k)
            std::fprintf(stderr, " (%.5g %.5g %.5g)", pos_[v[k]].x, pos_[v[k]].y, pos_[v[k]].z);
        std::fprintf(stderr, "\n");
    };
    std::fprintf(stderr, "TRACE patch %u: new triangle %u (%s: %s) crosses %zu:\n", patch_, t, op_, trace_info_.c_str(),
                 crossed.size());
    trace_info_.clear();
    pr(t);
    for (const std::uint32_t u : crossed)
        pr(u);
}

void Mesher::remove_triangle(std::uint32_t t)
{
    if (!talive_[t])
        return;
    talive_[t] = 0;
    const Tri& v = tris_[t];
    for (int k = 0; k < 3; ++k)
    {
        const std::uint32_t x = v[k], y = v[(k + 1) % 3];
        std::uint32_t* n = ecount_.find(ukey(x, y));
        if (n && --*n == 0)
            ecount_.erase(ukey(x, y));
        const std::uint32_t id = front_find(y, x);
        if (id != invalid_id)
            front_remove(id);
        else
            push(front_add(x, y));
    }
}

void Mesher::gather(const Vec3& m, double radius, const Vec3& o, const Vec3& e1, const Vec3& e2,
                    const Vec3& n)
{
    near_.clear();
    nearv_.clear();
    ++stamp_;
    const double zlim = std::max(radius, 1e-300);
    auto to2 = [&](const Vec3& p) { return P2{glm::dot(p - o, e1), glm::dot(p - o, e2)}; };
    for_cells_near(m, radius, true, [&](const Grid& g, std::size_t cell)
    {
        for (std::uint32_t id = g.ghead[cell]; id != invalid_id; id = fe_[id].next)
        {
            const FrontEdge& e = fe_[id];
            const Vec3& pu = pos_[e.a];
            const Vec3& pv = pos_[e.b];
            // Another sheet (the far side of a thin wall) is not part of this front.
            const double zu = glm::dot(pu - o, n), zv = glm::dot(pv - o, n);
            if (std::abs(zu) > zlim && std::abs(zv) > zlim)
                continue;
            if (glm::dot(nrm_[e.a], n) < 0.3 && glm::dot(nrm_[e.b], n) < 0.3)
                continue;
            const P2 qu = to2(pu), qv = to2(pv);
            near_.push_back({e.a, e.b, qu, qv});
            for (const auto& [w, q] : {std::pair{e.a, qu}, std::pair{e.b, qv}})
                if (vmark_[w] != stamp_)
                {
                    vmark_[w] = stamp_;
                    nearv_.push_back({w, q});
                }
        }
        return false;
    });
}

namespace {
bool segments_cross(const P2& p1, const P2& p2, const P2& q1, const P2& q2, double eps)
{
    const double d1 = cross2(q1, q2, p1), d2 = cross2(q1, q2, p2);
    const double d3 = cross2(p1, p2, q1), d4 = cross2(p1, p2, q2);
    return ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) &&
           ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps));
}
// True if direction d lies in the angle swept counter-clockwise from u to v (< 180°).
bool in_wedge(const P2& u, const P2& v, const P2& d, double eps)
{
    const P2 o{0, 0};
    return cross2(o, u, d) > eps && cross2(o, d, v) > eps;
}
// True if direction d runs along u (collinear, same way): two edges from one node overlap.
bool along(const P2& u, const P2& d)
{
    const double dot = u.x * d.x + u.y * d.y;
    const double cr = u.x * d.y - u.y * d.x;
    return dot > 0.0 && std::abs(cr) <= 1e-7 * dot;
}
// d points into the wedge from u to v, or along one of its sides.
bool in_closed_wedge(const P2& u, const P2& v, const P2& d)
{
    return in_wedge(u, v, d, 0.0) || along(u, d) || along(v, d);
}
} // namespace

bool Mesher::valid(std::uint32_t a, std::uint32_t b, std::uint32_t c, const P2& pa, const P2& pb,
                   const P2& pc, bool is_new, const Vec3& cpos, const Vec3& n) const
{
    const double area2 = cross2(pa, pb, pc);
    const double l2 = (pb.x - pa.x) * (pb.x - pa.x) + (pb.y - pa.y) * (pb.y - pa.y);
    if (!(area2 > 1e-3 * l2))
        return why_ = 1, false;
    const Vec3 nt = unit_normal(pos_[a], pos_[b], cpos);
    if (glm::dot(nt, n) < 0.3)
        return why_ = 2, false;
    if (!is_new)
    {
        if (glm::dot(nt, nrm_[c]) < 0.0)
            return why_ = 3, false;
        // Topology: each new edge either closes a front edge or is new to the mesh.
        const std::uint32_t e[2][2] = {{b, c}, {c, a}};
        for (const auto& xy : e)
        {
            if (front_find(xy[0], xy[1]) != invalid_id)
                continue;
            if (front_find(xy[1], xy[0]) != invalid_id || edge_used(xy[0], xy[1]))
                return why_ = 4, false;
        }
    }
    const double eps = 1e-9 * l2;
    const double cin = -1e-7 * l2; // containment tolerance (a vertex on an edge blocks it)
    for (const NearEdge& e : near_)
    {
        if (!(e.u == b || e.v == b || e.u == c || e.v == c) && segments_cross(pb, pc, e.pu, e.pv, eps))
            return why_ = 5, false;
        if (!(e.u == c || e.v == c || e.u == a || e.v == a) && segments_cross(pc, pa, e.pu, e.pv, eps))
            return why_ = 5, false;
        // Front edges leaving a corner of the triangle must not point into it.
        const std::uint32_t ends[2] = {e.u, e.v};
        const P2 pe[2] = {e.pu, e.pv};
        for (int k = 0; k < 2; ++k)
        {
            const std::uint32_t o = ends[k], w = ends[1 - k];
            if (w == a || w == b || w == c)
                continue;
            const P2& po = pe[k];
            const P2 d{pe[1 - k].x - po.x, pe[1 - k].y - po.y};
            // Along a side counts as inside: an edge overlapping a side collinearly is crossed by
            // no test, and the front would pass the border there.
            if (o == a && in_closed_wedge({pb.x - pa.x, pb.y - pa.y}, {pc.x - pa.x, pc.y - pa.y}, d))
                return why_ = 6, false;
            if (o == b && in_closed_wedge({pc.x - pb.x, pc.y - pb.y}, {pa.x - pb.x, pa.y - pb.y}, d))
                return why_ = 6, false;
            if (o == c && in_closed_wedge({pa.x - pc.x, pa.y - pc.y}, {pb.x - pc.x, pb.y - pc.y}, d))
                return why_ = 6, false;
        }
    }
    for (const NearVertex& w : nearv_)
    {
        if (w.v == a || w.v == b || w.v == c)
            continue;
        if (cross2(pa, pb, w.p) >= cin && cross2(pb, pc, w.p) >= cin && cross2(pc, pa, w.p) >= cin)
            return why_ = 7, false;
    }
    return true;
}

std::uint32_t Mesher::curve_side_facet(std::uint32_t a, std::uint32_t b) const
{
    // The background facet of this patch on the left of the front edge a->b when a-b is a
    // segment of a feature curve, else invalid_id. A curve that ends inside its patch (a crease
    // fading out) has this patch on both sides, and its nodes' single normal belongs to one
    // side only: the front along the other side must take its frame from this facet.
    std::uint32_t ci = invalid_id;
    if (kind_[a] == 1)
        ci = vcurve_[a];
    else if (kind_[b] == 1)
        ci = vcurve_[b];
    if (ci == invalid_id)
        return invalid_id;
    const Curve& c = curves_[ci];
    const std::size_t last = c.nodes.size() - 1;
    auto index = [&](std::uint32_t v, std::uint32_t other_index) -> std::int64_t
    {
        if (kind_[v] == 1)
            return vcurve_[v] == ci ? static_cast<std::int64_t>(vindex_[v]) : -1;
        if (v == c.nodes.front() && v == c.nodes.back())
            return other_index <= 1 ? 0 : static_cast<std::int64_t>(last);
        if (v == c.nodes.front())
            return 0;
        if (v == c.nodes.back())
            return static_cast<std::int64_t>(last);
        return -1;
    };
    const std::int64_t ka = kind_[a] == 1 ? vindex_[a] : index(a, vindex_[b]);
    const std::int64_t kb = kind_[b] == 1 ? vindex_[b] : index(b, vindex_[a]);
    if (ka < 0 || kb < 0 || (ka != kb + 1 && kb != ka + 1))
        return invalid_id;
    const bool forward = kb == ka + 1;
    const std::size_t k0 = static_cast<std::size_t>(std::min(ka, kb));
    const FeatureCurve& fc = feat_.curves[ci];
    const std::uint32_t seg = c.seg[k0];
    if (seg >= fc.edges.size())
        return invalid_id;
    const EdgeTable& et = feat_.edges;
    const std::uint32_t e = fc.edges[seg];
    for (std::uint32_t u = et.offsets[e]; u < et.offsets[e + 1]; ++u)
    {
        const std::uint32_t f = EdgeTable::facet(et.uses[u]);
        if (feat_.patch_of_facet[f] != patch_)
            continue;
        const bool runs_forward = bg_.triangles[f][EdgeTable::corner(et.uses[u])] == fc.vertices[seg];
        if (runs_forward == forward)
            return f;
    }
    return invalid_id;
}

bool Mesher::advance(std::uint32_t id)
{
    const std::uint32_t a = fe_[id].a, b = fe_[id].b;
    const Vec3 A = pos_[a], B = pos_[b];
    const Vec3 m = 0.5 * (A + B);
    const double L = glm::length(B - A);
    if (!(L > 0.0))
        return false;
    // The first two tries of an edge refuse triangles that cross another patch's; the later
    // ones do not (two patches that touch along a line, thingi10k/96582: a refusal there only
    // leaves the front stuck, and the ear clipping fills it worse).
    const bool check_other = fe_[id].fails < 2;
    Vec3 n = nrm_[a] + nrm_[b];
    if (glm::dot(n, n) < 1e-12)
        n = nrm_[a];
    n = glm::normalize(n);
    if (kind_[a] != 0 && kind_[b] != 0)
        if (const std::uint32_t sf = curve_side_facet(a, b); sf != invalid_id && glm::dot(bg_normal_[sf], n) < 0.9)
            n = bg_normal_[sf];
    Vec3 e1 = (B - A) - glm::dot(B - A, n) * n;
    if (glm::dot(e1, e1) < 1e-24 * L * L)
        return false;
    e1 = glm::normalize(e1);
    Vec3 e2 = glm::cross(n, e1);

    // Ideal point at the target size, then onto the background facets of this patch.
    double h = 0.5 * (vh_[a] + vh_[b]) * local_factor(m);
    const detail::TriangleBvh& bvh = bvh_[patch_];
    detail::ClosestHit hit;
    Vec3 ideal{0.0};
    double s = 0.0;
    for (int iter = 0; iter < 2; ++iter)
    {
        s = std::clamp(h, 0.6 * L, 1.6 * L);
        const double d = std::sqrt(std::max(s * s - 0.25 * L * L, 0.01 * L * L));
        ideal = m + d * e2;
        hit = closest_near(bvh, ideal, glm::dot(ideal - A, ideal - A) < glm::dot(ideal - B, ideal - B) ? A : B);
        if (hit.facet == invalid_id)
            return false;
        const double hh = h_at(hit);
        if (iter == 0 && std::abs(hh - h) > 0.15 * h)
            h = 0.5 * (h + hh);
        else
            break;
    }
    // Use the background normal there to refine the frame (curved patches).
    const Vec3 nf = bg_normal_[hit.facet];
    if (glm::dot(nf, n) > 0.5)
    {
        n = glm::normalize(n + nf);
        e1 = glm::normalize((B - A) - glm::dot(B - A, n) * n);
        e2 = glm::cross(n, e1);
    }
    const Vec3 newp = hit.point;
    const double reach = std::max(2.3 * s, 1.2 * L);
    gather(m, reach, m, e1, e2, n);
    // What the validity tests will look at: bounded per patch (front_work_), so fronts crowded
    // with gathered edges (Generic_Twin: 1-thick walls meshed at h 42) cannot run for hours.
    front_work_ += 16 + near_.size() + nearv_.size();
    auto to2 = [&](const Vec3& p) { return P2{glm::dot(p - m, e1), glm::dot(p - m, e2)}; };
    const P2 pa = to2(A), pb = to2(B), pnew = to2(newp);

    // The new point is usable if it is on the right sheet and not too close to the front.
    bool new_ok = glm::dot(nf, n) > 0.3 && pnew.y > 0.2 * L;
    // An ideal point beyond the patch projects onto its border: a node there (not a curve
    // node) lines up with the others the front puts there and leaves flat slits. Where the
    // projection moved the point sideways by much, use an existing node (or fail and recover).
    {
        const Vec3 off = newp - ideal;
        const Vec3 side = off - glm::dot(off, n) * n;
        if (glm::dot(side, side) > 0.16 * s * s)
            new_ok = false;
        // Nor on the border at all, once the projection moved it in the plane: a node on an
        // already meshed border edge lies on that edge's triangle, which no crossing test
        // sees (a strip 0.4 high of the PLA symbol: its triangles overlapped by 17 %).
        if (new_ok && glm::dot(side, side) > 1e-6 * s * s && on_border(hit))
            new_ok = false;
    }
    if (new_ok)
    {
        const double close2 = 0.25 * s * s; // 0.5 s
        for (const NearVertex& w : nearv_)
            if (w.v != a && w.v != b && glm::dot(pos_[w.v] - newp, pos_[w.v] - newp) < close2)
            {
                new_ok = false;
                break;
            }
    }
    if (new_ok)
    {
        // Front edges that share a or b count too (except a-b itself): a new point on the
        // front edge leaving b (the front angle at b about as wide as the triangle's) makes
        // that edge overlap the new edge c-b collinearly. No crossing test sees an overlap,
        // and the next triangle on c-b then meshes the far side of the border (gear wheel:
        // 2.2 times the area of its flat faces). The neighbour w closes that angle instead.
        const double close = 0.3 * s;
        for (const NearEdge& e : near_)
        {
            if ((e.u == a || e.u == b) && (e.v == a || e.v == b))
                continue;
            const P2 d{e.pv.x - e.pu.x, e.pv.y - e.pu.y};
            const double dd = d.x * d.x + d.y * d.y;
            double t = dd > 0 ? ((pnew.x - e.pu.x) * d.x + (pnew.y - e.pu.y) * d.y) / dd : 0.0;
            t = std::clamp(t, 0.0, 1.0);
            const double dx = e.pu.x + t * d.x - pnew.x, dy = e.pu.y + t * d.y - pnew.y;
            if (dx * dx + dy * dy < close * close)
            {
                new_ok = false;
                break;
            }
        }
    }
    const double q_new = new_ok ? shape_quality(A, B, newp) : 0.0;
    const bool debug = !whys_.empty();
    if (debug)
    {
        const Vec3 off = newp - ideal;
        const Vec3 sd = off - glm::dot(off, n) * n;
        whys_ = "s " + std::to_string(s) + " L " + std::to_string(L) + " nf.n " + std::to_string(glm::dot(nf, n)) +
                " pnew.y/L " + std::to_string(pnew.y / L) + " side/s " + std::to_string(glm::length(sd) / s) +
                " new_ok " + std::to_string(new_ok) + " near " + std::to_string(near_.size()) + "/" +
                std::to_string(nearv_.size()) + ":";
    }

    // Existing front nodes near the ideal point (or front neighbours of a and b).
    struct Cand
    {
        std::uint32_t v;
        P2 p;
        double q;   // ordering key (front neighbours get a bonus)
        double raw; // shape quality
        double min_angle;
        double front_angle; // angle the front makes at a or b towards this neighbour (else pi)
    };
    Cand cands[64];
    int nc = 0;
    const double r2 = 0.8 * 0.8 * s * s;
    for (const NearVertex& w : nearv_)
    {
        if (w.v == a || w.v == b || w.p.y <= 0.05 * L)
            continue;
        const Vec3& pw = pos_[w.v];
        // Everything the validity test must see lies within `reach` of m: keep candidates
        // well inside it (a far candidate could cross front edges that were not gathered).
        // Tested first: it is cheap and drops most gathered nodes before the map look-ups.
        if (glm::dot(pw - m, pw - m) > 2.0 * 2.0 * s * s)
            continue;
        const bool at_a = front_find(w.v, a) != invalid_id, at_b = front_find(b, w.v) != invalid_id;
        const bool neighbour = at_a || at_b;
        if (!neighbour && glm::dot(pw - newp, pw - newp) > r2)
            continue;
        const double q = shape_quality(A, B, pw);
        // A front neighbour may close a poorer triangle: the alternative is a sliver later.
        const bool closes_loop = at_a && at_b; // a->b->w->a: the last triangle of a loop
        if (q < (closes_loop ? 0.01 : neighbour ? 0.1 : 0.2) || nc == 64)
            continue;
        double fang = 3.14159265358979323846;
        if (at_a)
            fang = std::min(fang, std::atan2(w.p.y, w.p.x - pa.x));
        if (at_b)
            fang = std::min(fang, std::atan2(w.p.y, pb.x - w.p.x));
        if (closes_loop)
            fang = 0.0;
        cands[nc++] = {w.v, w.p, closes_loop ? 1e9 : neighbour ? q * 1.15 : q, q, min_angle(A, B, pw), fang};
    }
    std::sort(cands, cands + nc, [](const Cand& x, const Cand& y) { return x.q > y.q; });
    const Vec3 ref = n;
    bool new_tried = false;
    for (int i = 0; i <= nc; ++i)
    {
        // An existing node goes before the new point only if its triangle is comparable on
        // its own merit (no neighbour bonus) and not below the 30° the quality target counts.
        // A front neighbour closing a sharp front angle (< 75°) always goes first: a new point
        // there would leave a sliver between the two front edges.
        const double min_pref = opt_.prefer_existing_min_angle_degrees * 3.14159265358979323846 / 180.0;
        if (new_ok && !new_tried &&
            (i == nc || ((cands[i].q < 0.8 * q_new || cands[i].min_angle < min_pref) &&
                         cands[i].front_angle > 75.0 * 3.14159265358979323846 / 180.0)))
        {
            new_tried = true;
            why_ = 0;
            // Nor on (or a triangle over) the part of the patch that is meshed already.
            bool ok = valid(a, b, invalid_id, pa, pb, pnew, true, newp, n) &&
                      !on_made_triangle(newp, (A + B + newp) / 3.0, 0.1 * s);
            if (ok && check_other && !other_.empty())
            {
                pos_.push_back(newp);
                const bool crossing = crosses_other({a, b, static_cast<std::uint32_t>(pos_.size() - 1)});
                pos_.pop_back();
                if (crossing)
                {
                    ok = false, why_ = 8, ++other_refused_;
                    pos_.push_back(newp);
                    add_risk(a, b, static_cast<std::uint32_t>(pos_.size() - 1), s);
                    pos_.pop_back();
                }
            }
            if (debug)
                whys_ += " new:" + std::to_string(why_);
            if (ok)
            {
                const std::uint32_t v = add_vertex(newp, bg_normal_[hit.facet], h_at(hit), 0);
                vpatch_[v] = patch_;
                if (trace_)
                    trace_info_ = "new point on base " + std::to_string(a) + "-" + std::to_string(b);
                if (!check_other)
                    add_risk(a, b, v, s);
                add_triangle(a, b, v, ref, hit.facet);
                return true;
            }
        }
        if (i == nc)
            break;
        const Cand& c = cands[i];
        why_ = 0;
        bool ok = valid(a, b, c.v, pa, pb, c.p, false, pos_[c.v], n) &&
                  !on_made_triangle((A + B + pos_[c.v]) / 3.0, (A + B + pos_[c.v]) / 3.0, 0.1 * s);
        if (ok && check_other && crosses_other({a, b, c.v}))
            ok = false, why_ = 8, ++other_refused_;
        // Optionally (MeshOptions::refuse_corner_chords, off), on an edge's first two tries, not
        // across a corner: a new edge between two curve nodes that are both front neighbours of
        // one corner (session 12: fewer crossing pairs on suzanne, more triangles on CAD parts).
        if (ok && check_other && opt_.refuse_corner_chords && kind_[c.v] != 0 &&
            (cuts_corner(b, c.v) || cuts_corner(c.v, a)))
            ok = false, why_ = 10, ++corner_chords_refused_;
        // A new edge between two curve nodes must not run over another patch (see
        // edge_off_patch): the front reaches across a ledge narrower than h otherwise.
        if (ok && kind_[c.v] != 0 &&
            ((kind_[b] != 0 && front_find(b, c.v) == invalid_id && edge_off_patch(b, c.v, patch_)) ||
             (kind_[a] != 0 && front_find(c.v, a) == invalid_id && edge_off_patch(c.v, a, patch_))))
            ok = false, why_ = 9, ++off_patch_refused_;
        if (ok && tri_off_patch(a, b, c.v, patch_))
            ok = false, why_ = 9, ++off_patch_refused_;
        if (!ok && (why_ == 8 || why_ == 9 || why_ == 10))
            add_risk(a, b, c.v, s);
        if (debug)
            whys_ += " " + std::to_string(c.v) + "(q" + std::to_string(c.q).substr(0, 4) + "):" + std::to_string(why_);
        if (ok)
        {
            if (trace_)
                trace_info_ = "node " + std::to_string(c.v) + " on base " + std::to_string(a) + "-" + std::to_string(b) +
                              " q " + std::to_string(c.raw) + (new_ok ? " (new ok)" : " (new refused)");
            if (!check_other)
                add_risk(a, b, c.v, s);
            add_triangle(a, b, c.v, ref, hit.facet);
            return true;
        }
    }
    return false;
}

void Mesher::publish()
{
    if (!opt_.snapshot || made_ < next_publish_)
        return;
    next_publish_ *= 2;
    std::vector<Tri> alive;
    alive.reserve(tris_.size());
    for (std::size_t t = 0; t < tris_.size(); ++t)
        if (talive_[t])
            alive.push_back(tris_[t]);
    opt_.snapshot->publish(pos_, alive);
}

void Mesher::recover(std::uint32_t, int round)
{
    // Remove the triangles around each stuck front edge and make h smaller there, then retry.
    std::vector<std::pair<Vec3, double>> spots;
    for (std::uint32_t id = 0; id < fe_.size() && spots.size() < 64; ++id)
        if (fe_[id].alive)
        {
            const Vec3 m = 0.5 * (pos_[fe_[id].a] + pos_[fe_[id].b]);
            const double r = 1.5 * std::max(glm::length(pos_[fe_[id].b] - pos_[fe_[id].a]),
                                            0.5 * (vh_[fe_[id].a] + vh_[fe_[id].b]));
            bool covered = false;
            for (const auto& [c, rr] : spots)
                covered = covered || glm::dot(c - m, c - m) < 0.25 * rr * rr;
            if (!covered)
                spots.push_back({m, r});
            stuck_.ids.push_back(fe_[id].a);
            stuck_.ids.push_back(fe_[id].b);
        }
    if (debug_)
    {
        std::fprintf(stderr, "recover patch %u round %d: %zu front edges alive, %zu spots, %zu tris\n",
                     patch_, round, front_alive_, spots.size(), patch_tris_.size());
        int shown = 0;
        for (std::uint32_t id = 0; id < fe_.size() && shown < 6; ++id)
            if (fe_[id].alive)
            {
                const Vec3 a = pos_[fe_[id].a], b = pos_[fe_[id].b];
                std::fprintf(stderr, "  edge %u-%u (%.4g %.4g %.4g)-(%.4g %.4g %.4g) L %.4g h %.4g/%.4g kinds %d%d\n",
                             fe_[id].a, fe_[id].b, a.x, a.y, a.z, b.x, b.y, b.z, glm::length(b - a),
                             vh_[fe_[id].a], vh_[fe_[id].b], kind_[fe_[id].a], kind_[fe_[id].b]);
                whys_ = "?";
                const std::size_t before = tris_.size();
                const bool made = advance(id);
                std::fprintf(stderr, "    advance %s: %s\n", made ? "MADE" : "failed", whys_.c_str());
                whys_.clear();
                if (made || tris_.size() != before)
                    break;
                ++shown;
            }
    }
    for (const auto& [c, r] : spots)
    {
        prog_.throw_if_stopped();
        for (const std::uint32_t t : patch_tris_)
        {
            if (!talive_[t])
                continue;
            for (const std::uint32_t v : tris_[t])
                if (glm::dot(pos_[v] - c, pos_[v] - c) < r * r)
                {
                    remove_triangle(t);
                    recover_removed_.push_back(t);
                    break;
                }
        }
        // Overlapping spots do not compound: each round lowers h there to 0.8^round.
        if (shrink_.size() < 1024)
            shrink_.push_back({c, r * r, std::pow(0.8, static_cast<double>(round + 1))});
    }
    ++recoveries_;
    retry_front();
}

double Mesher::patch_mesh_area() const
{
    double a = 0.0;
    for (const std::uint32_t t : patch_tris_)
        if (talive_[t])
            a += 0.5 * glm::length(glm::cross(pos_[tris_[t][1]] - pos_[tris_[t][0]], pos_[tris_[t][2]] - pos_[tris_[t][0]]));
    return a;
}

void Mesher::roll_back(std::size_t tri_mark)
{
    // Undo a recovery round: remove what it made (newest first), then put back what it removed.
    // The front is the border of the live triangles, so it comes back as it was. The nodes the
    // round made stay unreferenced (dropped at the end, like those of removed triangles).
    for (std::size_t t = tris_.size(); t-- > tri_mark;)
        remove_triangle(static_cast<std::uint32_t>(t));
    const std::vector<std::uint32_t> removed = recover_removed_;
    recover_removed_.clear();
    for (auto it = removed.rbegin(); it != removed.rend(); ++it)
    {
        const Tri t = tris_[*it];
        add_triangle(t[0], t[1], t[2], tref_[*it], tsrc_[*it]);
    }
    while (!queue_.empty())
        queue_.pop();
}

void Mesher::retry_front()
{
    // Everything on the front gets a fresh start.
    while (!queue_.empty())
        queue_.pop();
    for (std::uint32_t id = 0; id < fe_.size(); ++id)
        if (fe_[id].alive)
        {
            fe_[id].fails = 0;
            fe_[id].gen++;
            push(id);
        }
}

bool Mesher::split_flat_loop(const std::vector<std::uint32_t>& loop)
{
    // A front loop with (numerically) no area: every node lies on its longest edge u->w, in
    // order from w back to u (a slit left along a straight curve). It encloses nothing; the
    // meshed triangle on the other side of the long edge is split into a fan at those nodes,
    // which closes the loop with proper triangles instead of zero-area ones.
    const std::size_t k = loop.size();
    if (k < 3)
        return false;
    std::size_t lk = 0;
    double best = -1.0;
    for (std::size_t i = 0; i < k; ++i)
    {
        const double d = glm::length(pos_[loop[(i + 1) % k]] - pos_[loop[i]]);
        if (d > best)
            best = d, lk = i;
    }
    if (!(best > 0.0))
        return false;
    const std::uint32_t u = loop[lk], w = loop[(lk + 1) % k];
    const Vec3 dir = (pos_[w] - pos_[u]) / best;
    // The chain w, m1, ..., mj, u must run monotonically back along the edge, on it.
    std::vector<std::uint32_t> chain;
    double last = best;
    for (std::size_t j = 1; j < k; ++j)
    {
        const std::uint32_t v = loop[(lk + 1 + j) % k];
        if (v == u)
            break;
        const Vec3 d = pos_[v] - pos_[u];
        const double t = glm::dot(d, dir);
        if (!(t > 0.0 && t < last) || glm::length(d - t * dir) > 1e-6 * best)
            return false;
        last = t;
        chain.push_back(v);
    }
    if (chain.size() + 2 != k)
        return false;
    for (const std::uint32_t t : patch_tris_)
    {
        if (!talive_[t])
            continue;
        const Tri tr = tris_[t];
        for (int c = 0; c < 3; ++c)
            if (tr[c] == w && tr[(c + 1) % 3] == u)
            {
                const std::uint32_t o = tr[(c + 2) % 3];
                if (std::find(chain.begin(), chain.end(), o) != chain.end())
                    return false;
                for (const std::uint32_t m : chain)
                    if (edge_used(m, o)) // the fan would give an edge a third facet
                    {
                        if (debug_)
                        {
                            std::fprintf(stderr, "flat loop of %zu: o %u (%.5g %.5g %.5g) kind %d used with %u; loop:", k, o,
                                         pos_[o].x, pos_[o].y, pos_[o].z, kind_[o], m);
                            for (const std::uint32_t v : loop)
                                std::fprintf(stderr, " %u(%.4g,%.4g,%.4g k%d)", v, pos_[v].x, pos_[v].y, pos_[v].z, kind_[v]);
                            std::fprintf(stderr, "\n");
                        }
                        return false;
                    }
                const Vec3 ref = tref_[t];
                const std::uint32_t src = tsrc_[t];
                remove_triangle(t);
                op_ = "flat";
                std::uint32_t prev = w;
                for (const std::uint32_t m : chain)
                {
                    add_triangle(prev, m, o, ref, src);
                    prev = m;
                }
                add_triangle(prev, u, o, ref, src);
                return true;
            }
    }
    return false;
}

bool Mesher::fan_loop(const std::vector<std::uint32_t>& loop, const Vec3& ln, bool checked)
{
    const std::size_t k = loop.size();
    if (debug_)
        std::fprintf(stderr, "patch %u: fan loop of %zu\n", patch_, k);
    if (k < 3)
        return false;
    std::vector<std::uint32_t> sorted(loop);
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
        return false; // a node twice: the fan would repeat an edge
    Vec3 g(0.0);
    for (std::size_t i = 0; i < k; ++i)
    {
        if (front_find(loop[i], loop[(i + 1) % k]) == invalid_id)
        {
            if (debug_)
                std::fprintf(stderr, "  no front edge %u-%u\n", loop[i], loop[(i + 1) % k]);
            return false;
        }
        g += pos_[loop[i]];
    }
    g /= static_cast<double>(k);
    const detail::ClosestHit hit = closest_near(bvh_[patch_], g, pos_[loop[0]]);
    if (hit.facet == invalid_id)
        return false;
    if (checked)
    {
        // Every fan triangle must face like the node normals around it and cross nothing made
        // (tested on the positions: the centre node is only added once the fan is accepted).
        const Vec3 cn = bg_normal_[hit.facet];
        for (std::size_t i = 0; i < k; ++i)
        {
            const Vec3 &a = pos_[loop[i]], &b = pos_[loop[(i + 1) % k]];
            const Vec3 nt = unit_normal(a, b, hit.point);
            const Vec3 en = nrm_[loop[i]] + nrm_[loop[(i + 1) % k]] + cn;
            if (!(glm::dot(nt, en) > 0.3 * glm::length(en)) || !(shape_quality(a, b, hit.point) > 0.05))
                return false;
        }
        pos_.push_back(hit.point);
        const auto c = static_cast<std::uint32_t>(pos_.size() - 1);
        bool crossing = false;
        for (std::size_t i = 0; i < k && !crossing && made_visits_ < made_visit_cap_; ++i)
            crossing = crosses_made({loop[i], loop[(i + 1) % k], c});
        pos_.pop_back();
        if (crossing || made_visits_ >= made_visit_cap_)
            return false;
    }
    const std::uint32_t c = add_vertex(hit.point, bg_normal_[hit.facet], h_at(hit), 0);
    vpatch_[c] = patch_;
    op_ = "fan";
    for (std::size_t i = 0; i < k; ++i)
    {
        fallback_.ids.push_back(static_cast<std::uint32_t>(tris_.size()));
        add_triangle(loop[i], loop[(i + 1) % k], c, ln, hit.facet);
    }
    return true;
}

bool Mesher::ear_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t c) const
{
    if (!opt_.check_off_patch || kind_[a] == 0 || kind_[b] == 0 || kind_[c] == 0)
        return false; // an interior node was projected onto the patch: the ear touches it
    const Vec3 nt = unit_normal(pos_[a], pos_[b], pos_[c]);
    if (!(glm::dot(nt, nt) > 0.0))
        return false;
    const Vec3 g = (pos_[a] + pos_[b] + pos_[c]) / 3.0;
    ++off_patch_tests_;
    const detail::ClosestHit hit = closest_near(bvh_[patch_], g, pos_[a]);
    if (hit.facet == invalid_id)
        return false;
    const Vec3& nb = bg_normal_[hit.facet];
    const bool off = glm::dot(nb, nb) > 0.0 && glm::dot(nt, nb) < 0.3;
    if (off && trace_)
        std::fprintf(stderr, "TRACE patch %u: ear %u %u %u faces away from the patch (cos %.3f) at (%.6g %.6g %.6g)\n",
                     patch_, a, b, c, glm::dot(nt, nb), g.x, g.y, g.z);
    return off;
}

bool Mesher::over_other_patch(const Vec3& x, const Vec3& from, double L2, std::uint32_t patch, double within,
                              detail::ClosestHit& own, detail::ClosestHit& other) const
{
    ++off_patch_tests_;
    own = closest_near(bvh_[patch], x, from);
    if (own.facet == invalid_id || !(own.distance2 > 2.5e-3 * L2))
        return false;
    if (all_bvh_.empty())
        all_bvh_.build(bg_.positions, bg_.triangles);
    other = all_bvh_.closest(x, within * own.distance2);
    return other.facet != invalid_id && feat_.patch_of_facet[other.facet] != patch && !on_border(other);
}

bool Mesher::edge_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t patch) const
{
    if (!opt_.check_off_patch || kind_[a] == 0 || kind_[b] == 0)
        return false;
    const Vec3 m = 0.5 * (pos_[a] + pos_[b]);
    const double L2 = glm::dot(pos_[b] - pos_[a], pos_[b] - pos_[a]);
    // Within a tenth of the distance to this patch, any facet found is another patch's.
    detail::ClosestHit own, any;
    const bool off = over_other_patch(m, pos_[a], L2, patch, 0.01, own, any);
    if (off && trace_)
        std::fprintf(stderr, "TRACE patch %u: edge %u-%u off the patch: midpoint (%.6g %.6g %.6g) %.3g from it, "
                             "%.3g from patch %u (length %.3g)\n",
                     patch, a, b, m.x, m.y, m.z, std::sqrt(own.distance2), std::sqrt(any.distance2),
                     feat_.patch_of_facet[any.facet], std::sqrt(L2));
    return off;
}

bool Mesher::tri_off_patch(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t patch) const
{
    if (!opt_.check_off_patch || (kind_[a] == 0 && kind_[b] == 0 && kind_[c] == 0))
        return false;
    const Vec3 &A = pos_[a], &B = pos_[b], &C = pos_[c];
    const double L2 = std::max({glm::dot(B - A, B - A), glm::dot(C - B, C - B), glm::dot(A - C, A - C)});
    const Vec3 g = (A + B + C) / 3.0;
    // Over the other patch: its nearest point is inside it, not on its border. (Near a crease
    // of a curved surface the centroid of a flat triangle is below its patch and nearest to the
    // crease, which is the other patch's border too: Offset1 had 17 719 such refusals.)
    detail::ClosestHit own, any;
    const bool off = over_other_patch(g, A, L2, patch, 0.25, own, any);
    if (off && trace_)
        std::fprintf(stderr, "TRACE patch %u: triangle %u %u %u off the patch: centroid (%.6g %.6g %.6g) %.3g from it, "
                             "%.3g from patch %u (longest edge %.3g)\n",
                     patch, a, b, c, g.x, g.y, g.z, std::sqrt(own.distance2), std::sqrt(any.distance2),
                     feat_.patch_of_facet[any.facet], std::sqrt(L2));
    return off;
}

void Mesher::fallback_fill()
{
    // Last resort: ear clipping of each remaining front loop (best shape first), so the patch
    // is closed even where the front could not finish. Every facet made here is reported.
    std::size_t guard = 0;
    const std::size_t max_guard = 4 * front_alive_ + 16;
    // Work budget of the ear scans (candidates tried + containment tests; ~k² per ear on a loop
    // of k nodes, k³ for the loop): enough for a full clip of fronts up to ~1500 edges, at least
    // quadratic in the front size beyond, so thousands of stuck edges cannot run for hours (what
    // is left is reported below).
    const double fa = static_cast<double>(front_alive_);
    const double work_budget = std::min(std::max(64.0 * fa * fa + 1e7, std::min(fa * fa * fa, 4e9)), 2e9);
    double work = 0.0;
    bool work_exhausted = false;
    // The made-triangle tests of the ears have their own budget (~10 s at most: TriLAB's bed
    // left 4 276 front edges, and testing every ear candidate ran for over 10 minutes).
    const std::uint64_t visit_limit = made_visits_ + 50'000'000;
    made_visit_cap_ = visit_limit;
    // Rounds: an ear can close against a front edge that is not in its loop's list (the front
    // touches itself), and freed front slots are reused by the edges clipping makes, so every
    // round re-reads the whole front; a round that makes no triangle ends it.
    for (bool progress = true; progress && front_alive_ > 0 && guard < max_guard && !work_exhausted;)
    {
        progress = false;
        // Each round reads the whole front array: that counts against the work budget too
        // (a patch's front array can hold millions of dead slots; Generic_Twin ran for minutes).
        work += static_cast<double>(fe_.size());
        if (work > work_budget)
        {
            work_exhausted = true;
            break;
        }
        std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> out;
        for (std::uint32_t id = 0; id < fe_.size(); ++id)
            if (fe_[id].alive)
                out[fe_[id].a].push_back(id);
        std::vector<std::uint8_t> walked(fe_.size(), 0);
        for (std::uint32_t start = 0; start < fe_.size() && guard < max_guard && !work_exhausted; ++start)
        {
            if (start >= walked.size() || !fe_[start].alive || walked[start])
                continue;
            // Walk one loop. Where the front touches itself (a node with several outgoing
            // edges) take the outgoing edge with the smallest clockwise turn from the way back:
            // the one bounding the same unmeshed wedge, so each loop is simple.
            std::vector<std::uint32_t> loop;
            std::uint32_t id = start;
            bool closed = false;
            while (id != invalid_id && !walked[id] && loop.size() <= front_alive_)
            {
                walked[id] = 1;
                work += 1.0;
                const std::uint32_t a = fe_[id].a, nb = fe_[id].b;
                loop.push_back(a);
                if (nb == fe_[start].a)
                {
                    closed = true;
                    break;
                }
                std::uint32_t next = invalid_id;
                auto it = out.find(nb);
                if (it != out.end())
                {
                    const Vec3 back = pos_[a] - pos_[nb];
                    const Vec3& nn = nrm_[nb];
                    double best_turn = 1e300;
                    for (const std::uint32_t cand : it->second)
                    {
                        if (!fe_[cand].alive || walked[cand])
                            continue;
                        const Vec3 d = pos_[fe_[cand].b] - pos_[nb];
                        double turn = std::atan2(-glm::dot(nn, glm::cross(back, d)), glm::dot(back, d));
                        if (turn <= 0.0)
                            turn += 2.0 * 3.14159265358979323846;
                        if (turn < best_turn)
                        {
                            best_turn = turn;
                            next = cand;
                        }
                    }
                }
                id = next;
            }
            if (!closed)
                continue;
            ++fallback_loops_;
            if (loop.size() == 2)
            {
                // A two-edge loop encloses nothing when both sides are meshed. With no triangle
                // on the edge it is the front on both sides of a curve inside its patch, where
                // neither side could advance: dropping it left that part of the patch unmeshed
                // with no front edge to say so (a needle 8192 long at h = 2: 11 679 such loops,
                // the mesh closed below z = 505, Hausdorff 94 %). It stays, and is reported as
                // front that could not be closed.
                //
                // Session 16: unless nothing else of the front touches either end. Then the
                // triangles on both sides were made around the curve edge without it (its nodes
                // inside their fans or swept over): no hole, the curve is just not followed there
                // (propellerTip at diagonal/40: four such loops, each reported as a hole in a
                // closed, clean mesh, exit 1). It is dropped and counted, as before session 15.
                const std::uint32_t x = front_find(loop[0], loop[1]), y = front_find(loop[1], loop[0]);
                if (x != invalid_id && y != invalid_id && !edge_used(loop[0], loop[1]))
                {
                    const auto alive_out = [&](std::uint32_t v)
                    {
                        std::size_t n = 0;
                        if (const auto it = out.find(v); it != out.end())
                            for (const std::uint32_t c : it->second)
                                n += fe_[c].alive && fe_[c].a == v ? 1 : 0; // slots are reused
                        return n;
                    };
                    // The map is this round's: edges the round's clips made are not in it, so a
                    // candidate is confirmed on the whole front (counted against the budget).
                    bool alone = alive_out(loop[0]) == 1 && alive_out(loop[1]) == 1;
                    if (alone)
                    {
                        work += static_cast<double>(fe_.size());
                        for (std::uint32_t o = 0; o < fe_.size() && alone; ++o)
                            if (fe_[o].alive && o != x && o != y &&
                                (fe_[o].a == loop[0] || fe_[o].b == loop[0] || fe_[o].a == loop[1] || fe_[o].b == loop[1]))
                                alone = false;
                    }
                    if (!alone)
                        continue;
                    ++curve_edges_not_followed_;
                    front_remove(x);
                    front_remove(y);
                    progress = true;
                    continue;
                }
                if (x != invalid_id && y != invalid_id)
                {
                    front_remove(x);
                    front_remove(y);
                    progress = true;
                    continue;
                }
            }
            Vec3 nsum(0.0);
            for (const std::uint32_t v : loop)
                nsum += nrm_[v];
            const Vec3 ln = glm::length(nsum) > 0 ? glm::normalize(nsum) : Vec3(0, 0, 1);
            while (loop.size() >= 3 && guard < max_guard)
            {
                ++guard;
                const std::size_t k = loop.size();
                if (work > work_budget)
                {
                    work_exhausted = true;
                    break;
                }
                if ((guard & 63u) == 0)
                    prog_.throw_if_stopped();
                int best = -1;
                double bestq = -1.0;
                // Pass 0 tests orientation and containment against the loop's mean normal,
                // pass 1 against the ear's own node normals (a loop around a curved patch is
                // not planar) and only nearby nodes, pass 2 takes the best-shaped ear that does
                // not lie on or cross the triangles made, pass 3 the best-shaped ear left.
                int best_pass = -1, off_best = -1;
                double off_q = -1.0;
                bool fanned = false;
                // Passes 0-2 go twice: first refusing ears that cross another patch's
                // triangles, then (other_off_) as before that test existed.
                for (int step = 0; step < 7 && best < 0 && !fanned && !work_exhausted; ++step)
                {
                    const int pass = step < 3 ? step : step < 6 ? step - 3 : 3;
                    other_off_ = step >= 3 && step < 6;
                    // Before an unchecked ear: a checked fan from the loop's centre, first
                    // refusing to cross the other patches, then not.
                    if (pass == 3 && (fan_loop(loop, ln, true) || without_other_check([&] { return fan_loop(loop, ln, true); })))
                    {
                        fanned = true;
                        break;
                    }
                    off_best = -1;
                    off_q = -1.0;
                    for (std::size_t i = 0; i < k && !work_exhausted; ++i)
                    {
                        work += 1.0;
                        // Checked inside the scan: one scan of a loop of k nodes costs up to
                        // k² (81 k front edges on a needle at h = 0.2: 6.6e9 units, 3x the
                        // whole budget, before the check at the next ear).
                        if (work > work_budget)
                        {
                            work_exhausted = true;
                            break;
                        }
                        const std::uint32_t p = loop[(i + k - 1) % k], v = loop[i], nx = loop[(i + 1) % k];
                        if (p == nx || front_find(p, v) == invalid_id || front_find(v, nx) == invalid_id)
                            continue;
                        // The ear's new edge nx->p must be new to the mesh or close a front
                        // edge nx->p; a front edge p->nx has its open side away from the ear
                        // (cutting it would duplicate that front edge: a third facet later).
                        if (front_find(nx, p) == invalid_id &&
                            (edge_used(p, nx) || front_find(p, nx) != invalid_id))
                            continue;
                        const Vec3 nt = unit_normal(pos_[p], pos_[v], pos_[nx]);
                        Vec3 refn = ln;
                        if (pass == 1)
                        {
                            const Vec3 en = nrm_[p] + nrm_[v] + nrm_[nx];
                            if (!(glm::dot(en, en) > 1e-24))
                                continue;
                            refn = glm::normalize(en);
                        }
                        if (pass < 2 && glm::dot(nt, refn) <= 0.0)
                            continue;
                        bool blocked = false;
                        if (pass < 2)
                        {
                            const Vec3 g = (pos_[p] + pos_[v] + pos_[nx]) / 3.0;
                            const double r = std::max({glm::length(pos_[v] - pos_[p]), glm::length(pos_[nx] - pos_[v]),
                                                       glm::length(pos_[p] - pos_[nx])});
                            for (std::size_t j = 0; j < k && !blocked; ++j)
                            {
                                work += 1.0;
                                const std::uint32_t w = loop[j];
                                if (w == p || w == v || w == nx)
                                    continue;
                                const Vec3 x = pos_[w];
                                if (pass == 1 && glm::dot(x - g, x - g) > r * r)
                                    continue;
                                blocked = glm::dot(glm::cross(pos_[v] - pos_[p], x - pos_[p]), refn) > 0 &&
                                          glm::dot(glm::cross(pos_[nx] - pos_[v], x - pos_[v]), refn) > 0 &&
                                          glm::dot(glm::cross(pos_[p] - pos_[nx], x - pos_[nx]), refn) > 0;
                            }
                        }
                        if (blocked)
                            continue;
                        const double q = shape_quality(pos_[p], pos_[v], pos_[nx]);
                        // An ear off the patch's surface, over a neighbour patch (facing away
                        // from the patch, or its new edge or its centroid on the neighbour):
                        // pass 3 takes one only if no other ear is left (or only a zero-area one).
                        if (q > bestq && (ear_off_patch(p, v, nx) || edge_off_patch(nx, p, patch_) ||
                                          tri_off_patch(p, v, nx, patch_)))
                        {
                            ++off_patch_refused_;
                            if (q > off_q)
                            {
                                off_q = q;
                                off_best = static_cast<int>(i);
                            }
                            continue;
                        }
                        if (q > bestq && pass < 3 && made_visits_ < visit_limit)
                        {
                            // Nor over the meshed part of the patch (a loop that wraps a
                            // fold: the ear would lie on triangles already there).
                            const double r = std::max({glm::length(pos_[v] - pos_[p]), glm::length(pos_[nx] - pos_[v]),
                                                       glm::length(pos_[p] - pos_[nx])});
                            const Vec3 g = (pos_[p] + pos_[v] + pos_[nx]) / 3.0;
                            if (on_made_triangle(g, g, 0.1 * r) ||
                                crosses_made({p, v, nx}))
                                continue;
                        }
                        if (q > bestq)
                        {
                            bestq = q;
                            best = static_cast<int>(i);
                            best_pass = pass;
                        }
                    }
                    // An ear off the patch still beats a zero-area one (a degenerate facet, as
                    // the ear clipping chose before these tests when nothing else was left):
                    // passes 0-2 leave such a choice to the later passes, pass 3 takes the
                    // off-patch ear over it (thingi10k/73342).
                    if (pass == 3 && off_best >= 0 && (best < 0 || (!(bestq > 1e-6) && off_q > bestq)))
                    {
                        best = off_best;
                        bestq = off_q;
                        best_pass = pass;
                    }
                    else if (pass < 3 && best >= 0 && !(bestq > 1e-6) && off_q > 1e-6)
                    {
                        best = -1;
                        bestq = -1.0;
                        best_pass = -1;
                    }
                }
                other_off_ = false;
                if (fanned)
                {
                    progress = true;
                    break;
                }
                if (work_exhausted)
                    break;
                if (best < 0)
                {
                    // No ear can be cut without giving an edge a third facet (every diagonal
                    // is already a mesh edge: the mesh folds around this loop). A new node at
                    // the loop's centre, on the patch, closes it with edges that are all new.
                    if (fan_loop(loop, ln))
                        progress = true;
                    break;
                }
                const std::size_t i = static_cast<std::size_t>(best);
                const std::uint32_t p = loop[(i + k - 1) % k], v = loop[i], nx = loop[(i + 1) % k];
                if (!(bestq > 1e-6) && (split_flat_loop(loop) || fan_loop(loop, ln)))
                {
                    // Only zero-area ears are left: either the loop encloses nothing (see
                    // split_flat_loop) or a node at its centre closes it with proper facets.
                    progress = true;
                    break;
                }
                if (debug_ && !(bestq > 1e-6))
                    std::fprintf(stderr, "patch %u: zero-area ear %u %u %u (q %.3g) in a loop of %zu\n", patch_, p, v,
                                 nx, bestq, k);
                fallback_.ids.push_back(static_cast<std::uint32_t>(tris_.size()));
                op_ = "ear";
                if (trace_)
                    trace_info_ = "loop of " + std::to_string(k) + ", q " + std::to_string(bestq) + ", pass " + std::to_string(best_pass);
                add_triangle(p, v, nx, ln, pf_[pf_off_[patch_]]);
                op_ = "front";
                progress = true;
                loop.erase(loop.begin() + static_cast<std::ptrdiff_t>(i));
                if (loop.size() == 2)
                    break;
            }
        }
    }
    // Whatever is left cannot be closed: drop it from the front and say so.
    std::size_t left = 0;
    if (debug_)
        std::fprintf(stderr, "patch %u: ear clipping work %.3g of %.3g\n", patch_, work, work_budget);
    if (work_exhausted)
    {
        ++budget_exhausted_;
        report_.warnings.push_back("patch " + std::to_string(patch_) +
                                   ": ear-clipping budget exhausted with " + std::to_string(front_alive_) +
                                   " front edges left");
    }
    for (std::uint32_t id = 0; id < fe_.size(); ++id)
        if (fe_[id].alive)
        {
            if (debug_)
            {
                const Vec3 a = pos_[fe_[id].a], b = pos_[fe_[id].b];
                std::fprintf(stderr, "  left %u-%u (%.5g %.5g %.5g)-(%.5g %.5g %.5g) used %d/%d\n", fe_[id].a,
                             fe_[id].b, a.x, a.y, a.z, b.x, b.y, b.z, int(edge_used(fe_[id].a, fe_[id].b)),
                             int(front_find(fe_[id].b, fe_[id].a) != invalid_id));
            }
            ++left;
            if (work_exhausted)
            {
                budget_.ids.push_back(fe_[id].a);
                budget_.ids.push_back(fe_[id].b);
            }
            front_remove(id);
        }
    if (left)
        report_.warnings.push_back("patch " + std::to_string(patch_) + ": " + std::to_string(left) +
                                   " front edges could not be closed (the mesh has a hole there)");
}

void Mesher::mesh_patch(std::uint32_t patch)
{
    patch_ = patch;
    setup_grid(patch);
    fe_.clear();
    fe_free_.clear();
    fmap_.clear();
    front_alive_ = 0;
    shrink_.clear();
    patch_tris_.clear();
    while (!queue_.empty())
        queue_.pop();

    // Per-patch normals of the curve nodes: from the facet of this patch along their segment.
    const EdgeTable& et = feat_.edges;
    for (const Side& side : sides_[patch])
    {
        const Curve& c = curves_[side.curve];
        const FeatureCurve& fc = feat_.curves[side.curve];
        for (std::size_t k = 0; k < c.nodes.size(); ++k)
        {
            const std::uint32_t v = c.nodes[k];
            if (kind_[v] == 2)
            {
                nrm_[v] = corner_normal(fc.vertices[k == 0 ? 0 : fc.vertices.size() - 1], patch);
                continue;
            }
            const std::uint32_t e = fc.edges[c.seg[k]];
            for (std::uint32_t u = et.offsets[e]; u < et.offsets[e + 1]; ++u)
            {
                std::uint32_t f = EdgeTable::facet(et.uses[u]);
                if (feat_.patch_of_facet[f] == patch)
                {
                    nrm_[v] = bg_normal_[broad_facet_from(f, e, vh_[v])];
                    break;
                }
            }
        }
    }
    std::size_t initial = 0;
    for (const Side& side : sides_[patch])
    {
        const Curve& c = curves_[side.curve];
        for (std::size_t k = 0; k + 1 < c.nodes.size(); ++k)
        {
            std::uint32_t a = c.nodes[k], b = c.nodes[k + 1];
            if (!side.forward)
                std::swap(a, b);
            if (a == b || front_find(a, b) != invalid_id)
                continue;
            push(front_add(a, b));
            ++initial;
        }
    }
    double area = 0.0;
    for (std::uint32_t i = pf_off_[patch]; i < pf_off_[patch + 1]; ++i)
    {
        const Tri& t = bg_.triangles[pf_[i]];
        area += 0.5 * glm::length(glm::cross(bg_.positions[t[1]] - bg_.positions[t[0]],
                                             bg_.positions[t[2]] - bg_.positions[t[0]]));
    }
    if (initial == 0 && !sides_[patch].empty())
        return; // bounded only by curves merged into corners (tiny_curves_merged): no area to mesh
    if (initial == 0)
    {
        // A closed smooth patch (sphere, torus): seed it with one triangle of the target size
        // on its largest facet.
        std::uint32_t best = pf_[pf_off_[patch]];
        double best_area = -1.0;
        for (std::uint32_t i = pf_off_[patch]; i < pf_off_[patch + 1]; ++i)
        {
            const Tri& t = bg_.triangles[pf_[i]];
            const double ar = glm::length(glm::cross(bg_.positions[t[1]] - bg_.positions[t[0]],
                                                     bg_.positions[t[2]] - bg_.positions[t[0]]));
            if (ar > best_area)
                best_area = ar, best = pf_[i];
        }
        if (!(best_area > 0.0))
            return;
        const Tri& t = bg_.triangles[best];
        const Vec3 g = (bg_.positions[t[0]] + bg_.positions[t[1]] + bg_.positions[t[2]]) / 3.0;
        const Vec3 n = bg_normal_[best];
        const Vec3 e1 = glm::normalize(bg_.positions[t[1]] - bg_.positions[t[0]]);
        const Vec3 e2 = glm::cross(n, e1);
        const double h = size_.at(t, 1.0 / 3, 1.0 / 3, 1.0 / 3);
        std::uint32_t v[3];
        for (int k = 0; k < 3; ++k)
        {
            const double ang = 2.0 * 3.14159265358979323846 * k / 3.0;
            const Vec3 p = g + (h / std::sqrt(3.0)) * (std::cos(ang) * e1 + std::sin(ang) * e2);
            const detail::ClosestHit hit = bvh_[patch].closest(p);
            v[k] = add_vertex(hit.point, bg_normal_[hit.facet], h_at(hit), 0);
            vpatch_[v[k]] = patch;
        }
        add_triangle(v[0], v[1], v[2], n, best);
    }
    // Budget of front steps: proportional to the triangles this patch should get (its facets'
    // area over the local h², h lowered by the recovery factor) plus its initial front. A step
    // either makes a triangle or counts a failure, and failures per edge are bounded, so a
    // correct run needs a few steps per triangle; the factor leaves room for recoveries and
    // retry rounds. Running out ends the patch with a report entry (where, why): never a hang.
    double expected = 0.0;
    const double hfloor = std::max(size_.h_min, 1e-300);
    for (std::uint32_t i = pf_off_[patch]; i < pf_off_[patch + 1]; ++i)
    {
        const Tri& t = bg_.triangles[pf_[i]];
        const double fa = 0.5 * glm::length(glm::cross(bg_.positions[t[1]] - bg_.positions[t[0]],
                                                       bg_.positions[t[2]] - bg_.positions[t[0]]));
        double hf = std::max(std::min({size_.vertex_h[t[0]], size_.vertex_h[t[1]], size_.vertex_h[t[2]]}), hfloor);
        if (ref_ || !seg_ref_.empty())
            hf = std::max(refined((bg_.positions[t[0]] + bg_.positions[t[1]] + bg_.positions[t[2]]) / 3.0, hf), 1e-300);
        expected += fa / (0.433 * hf * hf);
    }
    const double hmin =
        std::max(std::min({size_.h_min, ref_ ? ref_->min_h() : 1e300, seg_ref_.empty() ? 1e300 : seg_ref_.min_h()}) * 0.5,
                 1e-300);
    const double old_limit = 20.0 * area / (0.433 * hmin * hmin);
    const double fb = std::max(opt_.front_budget, 0.0);
    const double budget = fb * (expected + static_cast<double>(initial)) + 64.0 * fb + 16.0;
    const std::uint64_t limit = static_cast<std::uint64_t>(std::min({1e9, old_limit + 20.0 * initial + 1000.0, budget}));
    // Triangles made in this patch: a front that keeps making them far beyond the expected
    // count overlaps itself (folded or self-intersecting input); stop it.
    const std::uint64_t made_start = made_;
    const std::uint64_t made_limit =
        static_cast<std::uint64_t>(std::min(1e9, 16.0 * expected + 4.0 * static_cast<double>(initial) + 1024.0));
    // And what the steps gather (front edges and nodes near each base edge): ~150 per expected
    // triangle on plate_holes and fandisk; Generic_Twin_left's 1-thick walls at h 42 gathered
    // ~1 500 per step and made a triangle every 300 steps (a retry round after each one), and
    // ran for over 7 minutes.
    const std::uint64_t work_start = front_work_;
    const std::uint64_t work_limit =
        static_cast<std::uint64_t>(std::min(1e13, 2000.0 * (expected + static_cast<double>(initial)) + 1e7));
    bool made_exhausted = false;
    std::uint64_t iterations = 0;
    int rounds = 0;
    std::uint64_t made_at_retry = made_, made_at_recover = made_;
    std::size_t stuck_before = 0;
    double area_before = 0.0;
    std::size_t tri_mark = tris_.size();
    auto debug_overlap = [&](const char* when)
    {
        if (!debug_)
            return;
        double abs_area = 0.0, signed_area = 0.0;
        std::size_t inverted = 0;
        std::vector<Tri> pt;
        for (const std::uint32_t t : patch_tris_)
        {
            if (!talive_[t])
                continue;
            const Vec3 c = glm::cross(pos_[tris_[t][1]] - pos_[tris_[t][0]], pos_[tris_[t][2]] - pos_[tris_[t][0]]);
            const double s = 0.5 * glm::dot(c, bg_normal_[tsrc_[t]]);
            abs_area += 0.5 * glm::length(c);
            signed_area += s;
            inverted += s < 0.0;
            pt.push_back(tris_[t]);
        }
        const std::size_t crossing = intersect::self_intersections(pos_, pt).size();
        std::fprintf(stderr, "patch %u %s: area %.6g of %.6g, signed %.6g, %zu inverted, %zu front edges, %zu crossing pairs\n", patch,
                     when, abs_area, area, signed_area, inverted, front_alive_, crossing);
    };
    for (;;)
    {
        while (!queue_.empty())
        {
            const QItem item = queue_.top();
            queue_.pop();
            FrontEdge& e = fe_[item.id];
            if (!e.alive || e.gen != item.gen || e.fails != item.fails)
                continue;
            if ((++iterations & 63u) == 0)
                prog_.throw_if_stopped();
            if ((iterations & 255u) == 0)
            {
                prog_.advance(256);
                publish();
            }
            if (iterations > limit)
                break;
            if (made_ - made_start > made_limit || front_work_ - work_start > work_limit)
            {
                made_exhausted = true;
                break;
            }
            if (!advance(item.id))
            {
                if (++fe_[item.id].fails <= 3)
                    push(item.id);
            }
        }
        debug_overlap(rounds == 0 ? "fronts" : "after recovery");
        // A recovery round that made the patch overlap itself (its triangles cover more than
        // the background patch: a front that escaped over the border or around a tight fold)
        // is rolled back, closed or not, and the ear clipping closes the front the round started
        // from (1004825: a four-edge loop at a tight fold became 36 edges and twice the area).
        // A round that is stopped (below) and whose triangles cross the patch's triangles is
        // rolled back too (exact test of the round's triangles only: 1004825, once the front's
        // made-triangle test let such a round through).
        auto round_crosses = [&]
        {
            for (std::size_t t = tri_mark; t < tris_.size(); ++t)
                if (talive_[t] && crosses_made(tris_[t]))
                    return true;
            return false;
        };
        if (const double covered = rounds > 0 ? patch_mesh_area() : 0.0;
            rounds > 0 && covered > 1.1 * area && covered > area_before)
        {
            ++recovery_stopped_;
            ++recovery_rolled_back_;
            if (debug_)
                std::fprintf(stderr, "patch %u: recovery round %d covers %g of %g (before %g), rolled back\n", patch,
                             rounds, covered, area, area_before);
            roll_back(tri_mark);
            debug_overlap("rolled back");
            break;
        }
        if (front_alive_ == 0 || iterations > limit || made_exhausted)
            break;
        // Edges that failed were given up while the front around them moved on; closing in on
        // them often gives them candidates they lacked. Retry them all while that helps (every
        // retry round must make a triangle, so this ends), then recover.
        if (made_ > made_at_retry)
        {
            made_at_retry = made_;
            retry_front();
            continue;
        }
        // Recovery that leaves more stuck front than before does not converge: stop it (the
        // ear clipping below closes what it can; what stays open is a warning there).
        if (rounds > 0 && front_alive_ > stuck_before)
        {
            ++recovery_stopped_;
            const bool crossed = round_crosses();
            if (debug_)
                std::fprintf(stderr, "patch %u: recovery round %d left %zu stuck front edges (before %zu), stopped%s\n",
                             patch, rounds, front_alive_, stuck_before, crossed ? " and rolled back (crossing)" : "");
            if (crossed)
            {
                ++recovery_rolled_back_;
                roll_back(tri_mark);
            }
            break;
        }
        // A round that removed no triangle and made none left the front as it found it: the
        // stuck edges have no triangle on either side (a patch narrower than a triangle: the
        // fuzz campaign's needle, 80 k edges retried in six identical rounds). The next round
        // would pick the same spots; stop.
        if (rounds > 0 && recover_removed_.empty() && made_ == made_at_recover && front_alive_ == stuck_before)
        {
            ++recovery_stopped_;
            ++recovery_unchanged_;
            if (debug_)
                std::fprintf(stderr, "patch %u: recovery round %d changed nothing (%zu stuck front edges), stopped\n",
                             patch, rounds, front_alive_);
            break;
        }
        stuck_before = front_alive_;
        if (rounds++ >= opt_.max_recoveries)
            break;
        area_before = patch_mesh_area();
        tri_mark = tris_.size();
        recover_removed_.clear();
        recover(patch, rounds - 1);
        made_at_retry = made_;
        made_at_recover = made_;
    }
    if (iterations > limit || made_exhausted)
    {
        ++budget_exhausted_;
        for (std::uint32_t id = 0; id < fe_.size(); ++id)
            if (fe_[id].alive)
            {
                budget_.ids.push_back(fe_[id].a);
                budget_.ids.push_back(fe_[id].b);
            }
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "patch %u: front budget exhausted (%s: %llu steps of %llu, %llu triangles of %llu, "
                      "%zu front edges left, %d recovery rounds); closed by ear clipping",
                      patch,
                      made_exhausted ? (front_work_ - work_start > work_limit ? "too much front work" : "too many triangles")
                                     : "too many steps",
                      static_cast<unsigned long long>(iterations), static_cast<unsigned long long>(limit),
                      static_cast<unsigned long long>(made_ - made_start),
                      static_cast<unsigned long long>(made_limit), front_alive_, rounds);
        report_.warnings.push_back(buf);
    }
    if (front_alive_ > 0)
    {
        fallback_fill();
        debug_overlap("after ear clipping");
    }
}

void Mesher::mesh_patches()
{
    prog_.begin_phase("fronts", 0);
    ecount_.reserve(4 * pos_.size() + 1024);
    // The other patches' grid: coarsest cells twice the target size, at least a thousandth of
    // the model's extent (its finest level is 1/1024 of that; indices past the 21-bit keys
    // there only share lists, detail/level_grid.h).
    double ocell = 0.0;
    if (opt_.check_other_patches)
    {
        Vec3 lo(1e300), hi(-1e300);
        for (const Vec3& p : bg_.positions)
        {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        const double ext = bg_.positions.empty() ? 0.0 : std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
        ocell = std::max({2.0 * size_.h, 1e-3 * ext, 1e-300});
        if (!std::isfinite(ocell) || !(ext / ocell < 1e6))
            ocell = 0.0;
    }
    other_.reset(ocell);
    for (std::uint32_t p = 0; p < feat_.patch_count; ++p)
    {
        prog_.throw_if_stopped();
        const std::size_t first = tris_.size();
        mesh_patch(p);
        other_insert(first);
    }
    report_.set_count("other_patch_queries", static_cast<double>(other_queries_));
    report_.set_count("other_patch_candidates", static_cast<double>(other_candidates_));
    report_.set_count("other_patch_tests", static_cast<double>(other_tests_));
    report_.set_count("other_patch_refusals", static_cast<double>(other_refused_));
}

// ------------------------------------------------------------------------------ improvement
void Mesher::compact()
{
    std::vector<std::uint32_t> keep;
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
        if (talive_[t])
            keep.push_back(t);
    std::vector<std::uint32_t> fb_new;
    {
        std::vector<std::uint32_t> remap(tris_.size(), invalid_id);
        for (std::uint32_t i = 0; i < keep.size(); ++i)
            remap[keep[i]] = i;
        for (const std::uint32_t t : fallback_.ids)
            if (remap[t] != invalid_id)
                fb_new.push_back(remap[t]);
    }
    fallback_.ids = fb_new;
    std::vector<Tri> t2;
    std::vector<std::uint32_t> p2, s2;
    std::vector<Vec3> r2;
    for (const std::uint32_t t : keep)
    {
        t2.push_back(tris_[t]);
        p2.push_back(tpatch_[t]);
        s2.push_back(tsrc_[t]);
        r2.push_back(tref_[t]);
    }
    if (trace_)
    {
        std::vector<std::string> i2;
        for (const std::uint32_t t : keep)
            i2.push_back(tinfo_[t]);
        tinfo_.swap(i2);
    }
    tris_.swap(t2);
    tpatch_.swap(p2);
    tsrc_.swap(s2);
    tref_.swap(r2);
    talive_.assign(tris_.size(), 1);
    grids_.clear(); // the front's grids are done with
    tnext_.assign(tris_.size(), invalid_id);
    tball_.assign(tris_.size(), Ball{Vec3(0.0), 0.0});
}

void Mesher::build_adjacency()
{
    // Once per improvement phase: the corner across each swappable edge. Curve edges, patch
    // borders, boundary, non-manifold and inconsistently oriented edges stay invalid_id, so a
    // swap never touches them; swaps keep this table up to date locally (no rebuilds).
    const EdgeTable et = build_edge_table(tris_, pos_.size());
    opp_.assign(3 * tris_.size(), invalid_id);
    for (std::uint32_t e = 0; e < et.size(); ++e)
    {
        if (et.use_count(e) != 2)
            continue;
        const std::uint32_t u0 = et.uses[et.offsets[e]], u1 = et.uses[et.offsets[e] + 1];
        const std::uint32_t t0 = EdgeTable::facet(u0), t1 = EdgeTable::facet(u1);
        if (tpatch_[t0] != tpatch_[t1] || feature_edges_.count(ukey(et.edges[e].v0, et.edges[e].v1)))
            continue;
        const int k0 = EdgeTable::corner(u0), k1 = EdgeTable::corner(u1);
        if (tris_[t1][k1] != tris_[t0][(k0 + 1) % 3] || tris_[t1][(k1 + 1) % 3] != tris_[t0][k0])
            continue; // inconsistent pair: leave it
        opp_[3 * t0 + static_cast<std::uint32_t>(k0)] = 3 * t1 + static_cast<std::uint32_t>(k1);
        opp_[3 * t1 + static_cast<std::uint32_t>(k1)] = 3 * t0 + static_cast<std::uint32_t>(k0);
    }
}

void Mesher::swap_pass(int)
{
    const std::uint32_t nt = static_cast<std::uint32_t>(tris_.size());
    std::vector<std::uint8_t> touched(nt, 0);
    for (std::uint32_t t0 = 0; t0 < nt; ++t0)
    {
        if ((t0 & 511u) == 0)
            prog_.throw_if_stopped();
        for (std::uint32_t k0 = 0; k0 < 3 && !touched[t0]; ++k0)
        {
            const std::uint32_t cj = opp_[3 * t0 + k0];
            if (cj == invalid_id || cj < 3 * t0 + k0)
                continue; // fixed edge, or seen from the other side
            const std::uint32_t t1 = cj / 3, k1 = cj % 3;
            if (touched[t1])
                continue;
            // t0 = (a, b, c), t1 = (b, a, d).
            const Tri T0 = tris_[t0];
            const std::uint32_t a = T0[k0], b = T0[(k0 + 1) % 3], c = T0[(k0 + 2) % 3];
            const std::uint32_t d = tris_[t1][(k1 + 2) % 3];
            if (c == d || (cleanup_ && !focus_[a] && !focus_[b] && !focus_[c] && !focus_[d]))
                continue;
            const Vec3 &A = pos_[a], &B = pos_[b], &C = pos_[c], &D = pos_[d];
            // min(acos x, acos y) = acos max(x, y): two acos instead of four, and none where the
            // swap's worst cosine is not smaller (acos is decreasing: no gain; most edges).
            const double cos_before = std::max(min_angle_cos(A, B, C), min_angle_cos(B, A, D));
            const double cos_after = std::max(min_angle_cos(A, D, C), min_angle_cos(D, B, C));
            if (cos_after >= cos_before || std::acos(cos_after) <= std::acos(cos_before) + 1e-3)
                continue;
            if (!swap_keeps_surface(t0, t1, a, b, c, d))
                continue;
            if (guard_on_ && (risky(a) || risky(b) || risky(c) || risky(d)))
            {
                const Tri cand[2] = {Tri{a, d, c}, Tri{d, b, c}};
                const std::uint32_t skip[2] = {t0, t1};
                if (!guard_ok(cand, 2, skip, 2))
                    continue;
            }
            apply_swap(t0, k0, t1, k1);
            guard_insert(t0);
            guard_insert(t1);
            touched[t0] = touched[t1] = 1;
        }
    }
}

void Mesher::split_pass()
{
    // A triangle below 30° whose longest edge is much longer than h there or than its shortest
    // edge (typically a row next to a feature curve discretised finer than the patch), or any
    // triangle whose longest edge exceeds split_long_factor·h, gets that edge split at its
    // midpoint, re-projected onto the patch; the swaps and smoothing that follow turn the four
    // triangles into good ones. Only swappable edges (same patch, no curve, manifold).
    const double bad = 30.0 * 3.14159265358979323846 / 180.0;
    const std::uint32_t nt0 = static_cast<std::uint32_t>(tris_.size());
    std::vector<std::uint8_t> touched(nt0, 0);
    for (std::uint32_t t0 = 0; t0 < nt0; ++t0)
    {
        if ((t0 & 511u) == 0)
            prog_.throw_if_stopped();
        if (touched[t0])
            continue;
        const Tri T0 = tris_[t0];
        std::uint32_t k0 = 0;
        double longest = -1.0, shortest = 1e300;
        for (std::uint32_t k = 0; k < 3; ++k)
        {
            const double l = glm::length(pos_[T0[(k + 1) % 3]] - pos_[T0[k]]);
            if (l > longest)
                longest = l, k0 = k;
            shortest = std::min(shortest, l);
        }
        // Also a good triangle whose longest edge is far beyond h there (a front that took an
        // existing node two sizes away): on a curved patch its chord leaves the surface by
        // L²/8R, four times what h allows at 2h (plate_holes h = 2: 3.5 on a hole wall where
        // h is 1.9 gave the model's Hausdorff distance).
        const bool too_long = opt_.split_long_factor > 0.0 &&
                              longest > opt_.split_long_factor * 0.5 * (vh_[T0[k0]] + vh_[T0[(k0 + 1) % 3]]);
        if (!too_long && min_angle(pos_[T0[0]], pos_[T0[1]], pos_[T0[2]]) >= bad)
            continue;
        const std::uint32_t cj = opp_[3 * t0 + k0];
        if (cj == invalid_id)
            continue;
        const std::uint32_t t1 = cj / 3, k1 = cj % 3;
        if (t1 >= nt0 || touched[t1])
            continue;
        const std::uint32_t a = T0[k0], b = T0[(k0 + 1) % 3], c = T0[(k0 + 2) % 3];
        const std::uint32_t d = tris_[t1][(k1 + 2) % 3];
        // Long against h, or against the triangle's own short edge (a curve discretised finer
        // than the patch's h next to it: slender isosceles triangles over the short edges).
        if (c == d || !(longest > 1.3 * 0.5 * (vh_[a] + vh_[b]) || longest > 1.5 * shortest))
            continue;
        const std::uint32_t patch = tpatch_[t0];
        const detail::ClosestHit hit = closest_near(bvh_[patch], 0.5 * (pos_[a] + pos_[b]), pos_[a]);
        if (hit.facet == invalid_id)
            continue;
        const Vec3 M = hit.point;
        if (!split_ok(a, b, c, d, t0, t1, M))
            continue;
        const std::uint32_t o_bc = opp_[3 * t0 + (k0 + 1) % 3], o_ca = opp_[3 * t0 + (k0 + 2) % 3];
        const std::uint32_t o_ad = opp_[3 * t1 + (k1 + 1) % 3], o_db = opp_[3 * t1 + (k1 + 2) % 3];
        const std::uint32_t m = add_vertex(M, bg_normal_[hit.facet],
                                           size_.at(bg_.triangles[hit.facet], hit.u, hit.v, hit.w), 0);
        vpatch_[m] = patch;
        split_pair(t0, t1, a, b, c, d, m, o_bc, o_ca, o_ad, o_db, false, "split");
        for (const std::uint32_t t : {t0, t1, static_cast<std::uint32_t>(tris_.size() - 2), static_cast<std::uint32_t>(tris_.size() - 1)})
            guard_insert(t);
        touched[t0] = touched[t1] = 1;
        ++splits_;
    }
}

void Mesher::split_pair(std::uint32_t t0, std::uint32_t t1, std::uint32_t a, std::uint32_t b, std::uint32_t c,
                        std::uint32_t d, std::uint32_t m, std::uint32_t o_bc, std::uint32_t o_ca, std::uint32_t o_ad,
                        std::uint32_t o_db, bool on_curve, const char* info)
{
    auto link = [&](std::uint32_t x, std::uint32_t y)
    {
        opp_[x] = y;
        if (y != invalid_id)
            opp_[y] = x;
    };
    const std::uint32_t t2 = static_cast<std::uint32_t>(tris_.size()), t3 = t2 + 1;
    tris_[t0] = {a, m, c};
    tris_[t1] = {b, m, d};
    tris_.push_back({m, b, c});
    tris_.push_back({m, a, d});
    for (const std::uint32_t src : {t0, t1})
    {
        tpatch_.push_back(tpatch_[src]);
        tsrc_.push_back(tsrc_[src]);
        tref_.push_back(tref_[src]);
        talive_.push_back(1);
        if (trace_)
            tinfo_.push_back(info);
    }
    opp_.resize(3 * tris_.size(), invalid_id);
    // The halves of a-b: across each other inside a patch, unswappable on a curve.
    link(3 * t0 + 0, on_curve ? invalid_id : 3 * t3 + 0); // a-m
    link(3 * t0 + 1, 3 * t2 + 2);                         // m-c
    link(3 * t0 + 2, o_ca);
    link(3 * t2 + 0, on_curve ? invalid_id : 3 * t1 + 0); // m-b
    link(3 * t2 + 1, o_bc);
    if (on_curve)
    {
        link(3 * t1 + 0, invalid_id); // b-m
        link(3 * t3 + 0, invalid_id); // m-a
    }
    link(3 * t1 + 1, 3 * t3 + 2); // m-d
    link(3 * t1 + 2, o_db);
    link(3 * t3 + 1, o_ad);
    ecount_.erase(ukey(a, b));
    for (const std::uint32_t x : {a, b, c, d})
        ecount_[ukey(m, x)] = 2;
}

Vec3 Mesher::curve_point(const Curve& c, std::uint32_t curve_id, double arc, std::uint32_t& seg) const
{
    const FeatureCurve& fc = feat_.curves[curve_id];
    const auto it = std::upper_bound(c.cum.begin(), c.cum.end(), arc);
    std::size_t i = it == c.cum.begin() ? 0 : static_cast<std::size_t>(it - c.cum.begin()) - 1;
    i = std::min(i, c.cum.size() - 2);
    const double span = c.cum[i + 1] - c.cum[i];
    const double t = span > 0 ? std::clamp((arc - c.cum[i]) / span, 0.0, 1.0) : 0.0;
    seg = static_cast<std::uint32_t>(i);
    return glm::mix(bg_.positions[fc.vertices[i]], bg_.positions[fc.vertices[i + 1]], t);
}

void Mesher::smooth_pass()
{
    const std::size_t nv = pos_.size();
    // Rings from the current triangles (swaps change them): one O(n) counting pass.
    const VertexIncidence ring = build_vertex_incidence(tris_, nv);
    const std::vector<std::uint32_t>& off = ring.offsets;
    std::vector<std::uint32_t> inc(ring.corners.size());
    for (std::size_t i = 0; i < inc.size(); ++i)
        inc[i] = VertexIncidence::facet(ring.corners[i]);
    // Quality of the ring of v with v at p: minus the cosine of its smallest angle (larger is
    // better; -2 if a normal turns away from the reference).
    auto worst = [&](std::uint32_t v, const Vec3& p, bool check_normals)
    {
        double q = -1.0;
        int nbad = 0;
        for (std::uint32_t i = off[v]; i < off[v + 1]; ++i)
        {
            const Tri& t = tris_[inc[i]];
            Vec3 c[3];
            for (int k = 0; k < 3; ++k)
                c[k] = t[k] == v ? p : pos_[t[k]];
            if (check_normals && glm::dot(unit_normal(c[0], c[1], c[2]), tref_[inc[i]]) < 0.5)
                return cleanup_ ? -1e9 : -2.0;
            const double cs = min_angle_cos(c[0], c[1], c[2]);
            q = std::max(q, cs);
            nbad += (cs > 0.8660254037844386) + 2 * (cs > 0.9659258262890683);
        }
        // Clean-up rounds: fewer ring triangles below 30° first, then the worst angle.
        return cleanup_ ? -q - 4.0 * nbad : -q;
    };
    for (std::uint32_t v = 0; v < nv; ++v)
    {
        if ((v & 255u) == 0)
            prog_.throw_if_stopped();
        if (off[v] == off[v + 1] || kind_[v] == 2 || vpinned_[v] || (cleanup_ && !focus_[v]))
            continue;
        Vec3 target(0.0);
        if (kind_[v] == 0)
        {
            // Area-weighted centroid of the surrounding triangles' centroids.
            Vec3 sum(0.0);
            double w = 0.0;
            for (std::uint32_t i = off[v]; i < off[v + 1]; ++i)
            {
                const Tri& t = tris_[inc[i]];
                const double ar = glm::length(glm::cross(pos_[t[1]] - pos_[t[0]], pos_[t[2]] - pos_[t[0]]));
                sum += ar * (pos_[t[0]] + pos_[t[1]] + pos_[t[2]]) / 3.0;
                w += ar;
            }
            if (!(w > 0.0))
                continue;
            const double before = worst(v, pos_[v], false);
            double best_q = before;
            Vec3 best_p = pos_[v];
            std::uint32_t best_f = invalid_id;
            detail::ClosestHit best_hit;
            const Vec3 g = sum / w;
            // Second candidate: the mean of the apexes that would make each ring triangle
            // equilateral over its edge opposite v (pulls v away from the short edges that the
            // centroid leaves it near; better for the worst angle next to feature curves). It
            // costs a second projection: only where the ring has an angle below 40° (cos 0.766).
            Vec3 apex(0.0), worst_apex(0.0);
            int napex = 0;
            double worst_cos = -1.0;
            for (std::uint32_t i = off[v]; i < off[v + 1] && (cleanup_ || -before > 0.766); ++i)
            {
                const Tri& t = tris_[inc[i]];
                const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
                const Vec3& P = pos_[t[(k + 1) % 3]];
                const Vec3& Q = pos_[t[(k + 2) % 3]];
                const Vec3 pq = Q - P;
                const Vec3 nn = tref_[inc[i]];
                Vec3 out = glm::cross(nn, pq); // in the plane, towards v for a ccw (v, P, Q)
                const double lo = glm::length(out);
                if (!(lo > 0.0))
                    continue;
                const Vec3 ideal = 0.5 * (P + Q) + (0.8660254037844386 * glm::length(pq) / lo) * out;
                apex += ideal;
                ++napex;
                const double cs = min_angle_cos(pos_[v], P, Q);
                if (cs > worst_cos)
                    worst_cos = cs, worst_apex = ideal;
            }
            // Clean-up rounds: also the apex that makes the worst ring triangle equilateral, and
            // halfway towards each of the three (a short line search).
            Vec3 aims[6];
            int ncand = 0;
            aims[ncand++] = g;
            if (napex > 0)
                aims[ncand++] = apex / static_cast<double>(napex);
            if (cleanup_ && napex > 0)
            {
                aims[ncand++] = worst_apex;
                for (int j = 0, n0 = ncand; j < n0; ++j)
                    aims[ncand++] = 0.5 * (pos_[v] + aims[j]);
            }
            for (int cand = 0; cand < ncand; ++cand)
            {
                const Vec3 aim = aims[cand];
                const detail::ClosestHit hit = closest_near(bvh_[vpatch_[v]], aim, pos_[v]);
                if (hit.facet == invalid_id)
                    continue;
                const double after = worst(v, hit.point, true);
                if (after > best_q)
                {
                    best_q = after;
                    best_p = hit.point;
                    best_f = hit.facet;
                    best_hit = hit;
                }
            }
            if (best_f != invalid_id && guard_on_ && risky(v) && !guard_moves(v, best_p, &inc[off[v]], off[v + 1] - off[v]))
                best_f = invalid_id;
            if (best_f != invalid_id)
            {
                pos_[v] = best_p;
                if (guard_on_)
                    for (std::uint32_t i = off[v]; i < off[v + 1]; ++i)
                        guard_insert(inc[i]);
                vh_[v] = size_.at(bg_.triangles[best_f], best_hit.u, best_hit.v, best_hit.w);
                ++smoothed_;
            }
        }
        else
        {
            // Slide along the curve towards the middle of its two neighbours.
            Curve& c = curves_[vcurve_[v]];
            const std::uint32_t k = vindex_[v];
            if (k == 0 || k + 1 >= c.nodes.size())
                continue;
            const double mid = 0.5 * (c.arc[k - 1] + c.arc[k + 1]);
            double arc = 0.5 * (c.arc[k] + mid);
            std::uint32_t seg;
            target = curve_point(c, vcurve_[v], arc, seg);
            const double before = worst(v, pos_[v], false);
            double after = worst(v, target, true);
            if (cleanup_)
            {
                // Clean-up rounds, a ring angle below 30°: search along the curve, towards each
                // neighbour in steps of 1/8 of the way (a node across a narrow strip from
                // another curve wants to sit between that curve's nodes, not in the middle of
                // its own neighbours).
                for (const double f : {-0.375, -0.25, -0.125, 0.125, 0.25, 0.375})
                {
                    const double a2 = c.arc[k] + std::fabs(f) * ((f < 0 ? c.arc[k - 1] : c.arc[k + 1]) - c.arc[k]);
                    std::uint32_t s2;
                    const Vec3 p2 = curve_point(c, vcurve_[v], a2, s2);
                    const double q2 = worst(v, p2, true);
                    if (q2 > after)
                        after = q2, arc = a2, seg = s2, target = p2;
                }
            }
            if (after > before && (!guard_on_ || !risky(v) || guard_moves(v, target, &inc[off[v]], off[v + 1] - off[v])))
            {
                pos_[v] = target;
                if (guard_on_)
                    for (std::uint32_t i = off[v]; i < off[v + 1]; ++i)
                        guard_insert(inc[i]);
                c.arc[k] = arc;
                c.seg[k] = seg;
                ++smoothed_;
                curve_slides_ += cleanup_;
            }
        }
    }
}

void Mesher::apply_swap(std::uint32_t t0, std::uint32_t k0, std::uint32_t t1, std::uint32_t k1)
{
    // t0 = (a, b, c), t1 = (b, a, d) → (a, d, c), (d, b, c); opp_ and the mesh-edge map follow.
    auto link = [&](std::uint32_t x, std::uint32_t y)
    {
        opp_[x] = y;
        if (y != invalid_id)
            opp_[y] = x;
    };
    const Tri T0 = tris_[t0];
    const std::uint32_t a = T0[k0], b = T0[(k0 + 1) % 3], c = T0[(k0 + 2) % 3];
    const std::uint32_t d = tris_[t1][(k1 + 2) % 3];
    const std::uint32_t o_bc = opp_[3 * t0 + (k0 + 1) % 3], o_ca = opp_[3 * t0 + (k0 + 2) % 3];
    const std::uint32_t o_ad = opp_[3 * t1 + (k1 + 1) % 3], o_db = opp_[3 * t1 + (k1 + 2) % 3];
    tris_[t0] = {a, d, c}; // corners: a→d, d→c (diagonal), c→a
    tris_[t1] = {d, b, c}; // corners: d→b, b→c, c→d (diagonal)
    link(3 * t0 + 0, o_ad);
    link(3 * t0 + 1, 3 * t1 + 2);
    link(3 * t0 + 2, o_ca);
    link(3 * t1 + 0, o_db);
    link(3 * t1 + 1, o_bc);
    ecount_.erase(ukey(a, b));
    ecount_[ukey(c, d)] = 2;
    ++swaps_;
}

bool Mesher::swap_keeps_surface(std::uint32_t t0, std::uint32_t t1, std::uint32_t a, std::uint32_t b, std::uint32_t c,
                                std::uint32_t d) const
{
    // The two new triangles face like the old ones (within 60° of their reference normal), the
    // fold between them is not worse than before (or stays within 25°), and the new diagonal
    // is not an edge elsewhere already (the swap would make it non-manifold).
    const Vec3 &A = pos_[a], &B = pos_[b], &C = pos_[c], &D = pos_[d];
    const Vec3 ref = glm::normalize(tref_[t0] + tref_[t1]);
    const Vec3 n0 = unit_normal(A, D, C), n1 = unit_normal(D, B, C);
    if (glm::dot(n0, ref) < 0.5 || glm::dot(n1, ref) < 0.5)
        return false;
    const double dot_before = glm::dot(unit_normal(A, B, C), unit_normal(B, A, D));
    if (glm::dot(n0, n1) < std::min(dot_before, 0.9))
        return false;
    if (edge_used(c, d))
        return false;
    // Nor a new diagonal between two curve nodes over another patch (edge_off_patch).
    if (edge_off_patch(c, d, tpatch_[t0]))
        return ++off_patch_refused_, false;
    return true;
}

std::size_t Mesher::collapse_pass()
{
    // Needles and caps: every swappable edge (same patch, not on a curve) of a triangle below
    // 30° is a candidate; its free end (an interior node, never a curve node, corner or pinned
    // node) goes onto the other end, or both free ends onto the re-projected midpoint. The best
    // candidate is kept when the two rings get fewer bad triangles (below 15° counts 3, below
    // 30° 1) or as many and a better worst angle, every new triangle faces its reference within
    // 60° (or no worse than the old one), and the rings share exactly the two nodes across the
    // edge (link condition: stays manifold). Returns the collapses; the dead triangles stay in
    // tris_ (talive_ 0) until compact().
    const double bad = 30.0 * 3.14159265358979323846 / 180.0;
    const std::uint32_t nt = static_cast<std::uint32_t>(tris_.size());
    const VertexIncidence ring = build_vertex_incidence(tris_, pos_.size());
    std::vector<std::uint8_t> touched(nt, 0);
    std::vector<std::uint32_t> nr, nk;
    std::size_t done = 0;
    auto fan_ok = [&](std::uint32_t x, std::uint32_t patch)
    {
        // x has a closed manifold fan of swappable edges in one patch, nothing touched yet.
        for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
        {
            const std::uint32_t t = VertexIncidence::facet(ring.corners[i]);
            const std::uint32_t k = static_cast<std::uint32_t>(VertexIncidence::corner_index(ring.corners[i]));
            if (touched[t] || !talive_[t] || tpatch_[t] != patch || opp_[3 * t + k] == invalid_id ||
                opp_[3 * t + (k + 2) % 3] == invalid_id)
                return false;
        }
        return true;
    };
    auto neighbours = [&](std::uint32_t x, std::vector<std::uint32_t>& out)
    {
        out.clear();
        for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
            for (const std::uint32_t y : tris_[VertexIncidence::facet(ring.corners[i])])
                if (y != x)
                    out.push_back(y);
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
    };
    for (std::uint32_t t = 0; t < nt; ++t)
    {
        if ((t & 511u) == 0)
            prog_.throw_if_stopped();
        if (touched[t] || !talive_[t])
            continue;
        if (!below_30(t))
            continue;
        const Tri T = tris_[t];
        // Candidates: (removed, kept, kept's new position) on each swappable edge of t.
        struct Cand
        {
            std::uint32_t r, k;
            Vec3 p;
            bool moves;
        };
        Cand cand[9];
        int nc = 0;
        const std::uint32_t patch = tpatch_[t];
        for (std::uint32_t e = 0; e < 3; ++e)
        {
            if (opp_[3 * t + e] == invalid_id)
                continue; // a curve, border or boundary edge: never collapsed
            const std::uint32_t v = T[e], w = T[(e + 1) % 3];
            const bool fv = kind_[v] == 0 && !vpinned_[v], fw = kind_[w] == 0 && !vpinned_[w];
            if (fv)
                cand[nc++] = {v, w, pos_[w], false};
            if (fw)
                cand[nc++] = {w, v, pos_[v], false};
            if (fv && fw)
            {
                const detail::ClosestHit hit = closest_near(bvh_[patch], 0.5 * (pos_[v] + pos_[w]), pos_[v]);
                if (hit.facet != invalid_id)
                    cand[nc++] = {v, w, hit.point, true};
            }
        }
        if (nc == 0)
            continue;
        int best = -1;
        double best_q = 0.0;
        for (int ci = 0; ci < nc; ++ci)
        {
            const Cand& C = cand[ci];
            if (!fan_ok(C.r, patch) || (C.moves && !fan_ok(C.k, patch)))
                continue;
            // Every triangle of the kept node's ring must be untouched too.
            bool clean = true;
            for (std::uint32_t i = ring.begin(C.k); i < ring.end(C.k) && clean; ++i)
                clean = !touched[VertexIncidence::facet(ring.corners[i])] &&
                        talive_[VertexIncidence::facet(ring.corners[i])];
            if (!clean)
                continue;
            neighbours(C.r, nr);
            neighbours(C.k, nk);
            std::size_t common = 0;
            for (std::size_t i = 0, j = 0; i < nr.size() && j < nk.size();)
            {
                if (nr[i] < nk[j])
                    ++i;
                else if (nk[j] < nr[i])
                    ++j;
                else
                    ++common, ++i, ++j;
            }
            if (common != 2)
                continue;
            // Fewer triangles below 30° in the two rings first, then a better worst angle.
            double before = 4.0;
            int bad_before = 0, bad_after = 0;
            for (const std::uint32_t x : {C.r, C.k})
                for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
                {
                    const Tri& R = tris_[VertexIncidence::facet(ring.corners[i])];
                    if (x == C.k && (R[0] == C.r || R[1] == C.r || R[2] == C.r))
                        continue; // counted from r
                    const double ma = min_angle(pos_[R[0]], pos_[R[1]], pos_[R[2]]);
                    before = std::min(before, ma);
                    bad_before += (ma < bad) + 2 * (ma < 0.5 * bad);
                }
            before -= 4.0 * bad_before;
            double q = 4.0;
            bool ok = true;
            for (const std::uint32_t x : {C.r, C.k})
                for (std::uint32_t i = ring.begin(x); i < ring.end(x) && ok; ++i)
                {
                    const std::uint32_t f = VertexIncidence::facet(ring.corners[i]);
                    const Tri& R = tris_[f];
                    const bool has_r = R[0] == C.r || R[1] == C.r || R[2] == C.r;
                    const bool has_k = R[0] == C.k || R[1] == C.k || R[2] == C.k;
                    if (has_r && has_k)
                        continue; // dies
                    if (x == C.k && has_r)
                        continue; // seen from r
                    Vec3 P[3];
                    for (int k = 0; k < 3; ++k)
                        P[k] = (R[k] == C.r || R[k] == C.k) ? C.p : pos_[R[k]];
                    const Vec3 n = unit_normal(P[0], P[1], P[2]);
                    const Vec3 n_old = unit_normal(pos_[R[0]], pos_[R[1]], pos_[R[2]]);
                    // Within 60° of the reference, or not further from it than before (in a
                    // region already folded, e.g. common3d/teapot's spout, every ring has such
                    // a triangle and nothing could be collapsed at all).
                    if (glm::dot(n, tref_[f]) < std::min(0.5, glm::dot(n_old, tref_[f])))
                        ok = false;
                    const double ma = min_angle(P[0], P[1], P[2]);
                    q = std::min(q, ma);
                    bad_after += (ma < bad) + 2 * (ma < 0.5 * bad);
                }
            q -= 4.0 * bad_after;
            if (ok && q > before + 1e-3 && (best < 0 || q > best_q))
                best_q = q, best = ci;
        }
        if (best < 0)
            continue;
        const Cand C = cand[best];
        if (guard_on_ && (risky(C.r) || risky(C.k)))
        {
            // The surviving triangles of the two rings, r replaced by k (at its new place).
            std::vector<std::uint32_t> skip;
            std::vector<Tri>& nt_tris = guard_scratch_;
            nt_tris.clear();
            std::vector<Tri> old;
            for (const std::uint32_t x : {C.r, C.k})
                for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
                {
                    const std::uint32_t f = VertexIncidence::facet(ring.corners[i]);
                    const Tri& R = tris_[f];
                    const bool has_r = R[0] == C.r || R[1] == C.r || R[2] == C.r;
                    const bool has_k = R[0] == C.k || R[1] == C.k || R[2] == C.k;
                    if (x == C.k && has_r)
                        continue; // seen from r
                    skip.push_back(f);
                    old.push_back(R);
                    if (has_r && has_k)
                        continue; // dies
                    Tri N = R;
                    for (auto& w : N)
                        if (w == C.r)
                            w = C.k;
                    nt_tris.push_back(N);
                }
            const Vec3 was = pos_[C.k];
            pos_[C.k] = C.p;
            const std::size_t after = guard_count(nt_tris.data(), nt_tris.size(), skip.data(), skip.size());
            pos_[C.k] = was;
            if (after > 0 && after > guard_count(old.data(), old.size(), skip.data(), skip.size()))
            {
                ++guard_refused_;
                continue;
            }
        }
        neighbours(C.r, nr);
        // The two triangles on the edge die; their outer neighbours meet.
        for (std::uint32_t i = ring.begin(C.r); i < ring.end(C.r); ++i)
        {
            const std::uint32_t f = VertexIncidence::facet(ring.corners[i]);
            const Tri& R = tris_[f];
            if (R[0] != C.k && R[1] != C.k && R[2] != C.k)
                continue;
            const std::uint32_t kr = static_cast<std::uint32_t>(VertexIncidence::corner_index(ring.corners[i]));
            // Corner kr: edge r→next; corner kr+2: edge prev→r. One of next/prev is k.
            // Corner kr is the edge r→next, kr+1 the edge between k and the third node x (stays),
            // kr+2 the edge prev→r; the one of those two between x and r merges with k–x.
            const bool next_is_k = R[(kr + 1) % 3] == C.k;
            const std::uint32_t o_kx = opp_[3 * f + (kr + 1) % 3];
            const std::uint32_t o_xr = next_is_k ? opp_[3 * f + (kr + 2) % 3] : opp_[3 * f + kr];
            if (o_kx != invalid_id)
                opp_[o_kx] = o_xr;
            if (o_xr != invalid_id)
                opp_[o_xr] = o_kx;
            for (std::uint32_t k = 0; k < 3; ++k)
                opp_[3 * f + k] = invalid_id;
            talive_[f] = 0;
        }
        for (const std::uint32_t x : {C.r, C.k})
            for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
                touched[VertexIncidence::facet(ring.corners[i])] = 1;
        for (std::uint32_t i = ring.begin(C.r); i < ring.end(C.r); ++i)
        {
            const std::uint32_t f = VertexIncidence::facet(ring.corners[i]);
            if (talive_[f])
                tris_[f][static_cast<std::size_t>(VertexIncidence::corner_index(ring.corners[i]))] = C.k;
        }
        for (const std::uint32_t x : nr)
        {
            ecount_.erase(ukey(C.r, x));
            if (x != C.k && !edge_used(C.k, x))
                ecount_[ukey(C.k, x)] = 2;
        }
        if (C.moves)
        {
            const detail::ClosestHit hit = closest_near(bvh_[patch], C.p, C.p);
            pos_[C.k] = C.p;
            if (hit.facet != invalid_id)
                vh_[C.k] = size_.at(bg_.triangles[hit.facet], hit.u, hit.v, hit.w);
        }
        if (guard_on_)
            for (const std::uint32_t x : {C.r, C.k})
                for (std::uint32_t i = ring.begin(x); i < ring.end(x); ++i)
                    if (const std::uint32_t f = VertexIncidence::facet(ring.corners[i]); talive_[f])
                        guard_insert(f);
        ++done;
    }
    collapses_ += done;
    return done;
}

std::size_t Mesher::curve_split_pass()
{
    // Caps and strips on feature curves: a triangle below 30° whose longest edge is a curve edge
    // at least 1.5 times as long as the triangle's height over it (a strip between two curves
    // narrower than the curves' node spacing, or an interior node close to a long curve
    // segment) gets that edge split at its arc-length midpoint, on the curve's polyline; the
    // triangle on the other side of the curve (any patch) is split with it, so the mesh stays
    // conforming. Curve nodes never move off their curve and the new one is a curve node
    // (it slides along the curve in smoothing). Refused when a new triangle would face away
    // from its reference or get a smaller angle than min(the two old ones, 20°).
    const std::uint32_t nt0 = static_cast<std::uint32_t>(tris_.size());
    // Vertex rings of the triangles as they are now. A split moves two edges into its new
    // triangles (b–c and a–d below); those wait for the next round, so every other edge still
    // has all its triangles in the rings (checked by their corners: changed ones no longer match).
    const VertexIncidence ring = build_vertex_incidence(tris_, pos_.size());
    std::vector<std::uint8_t> touched(nt0, 0);
    std::unordered_set<std::uint64_t> moved;
    std::size_t done = 0;
    for (std::uint32_t t0 = 0; t0 < nt0; ++t0)
    {
        if ((t0 & 511u) == 0)
            prog_.throw_if_stopped();
        if (touched[t0] || !talive_[t0])
            continue;
        if (!below_30(t0))
            continue;
        const Tri T0 = tris_[t0];
        double l[3];
        for (int k = 0; k < 3; ++k)
            l[k] = glm::length(pos_[T0[(k + 1) % 3]] - pos_[T0[k]]);
        const std::uint32_t k0 = static_cast<std::uint32_t>(std::max_element(l, l + 3) - l);
        const std::uint32_t a = T0[k0], b = T0[(k0 + 1) % 3], c = T0[(k0 + 2) % 3];
        if (!feature_edges_.count(ukey(a, b)) || moved.count(ukey(a, b)))
            continue;
        const double height = glm::length(glm::cross(pos_[b] - pos_[a], pos_[c] - pos_[a])) / l[k0];
        if (!(l[k0] > 1.5 * height) || l[k0] > opt_.cleanup_split_ratio * height)
            continue; // (a strip much narrower than the node spacing gets no better from one split)
        // The other triangle on the curve edge, traversing it b → a; exactly one (a curve
        // edge with more triangles, or one traversed the same way twice, is left alone).
        std::uint32_t t1 = invalid_id, k1 = 0, uses = 0;
        for (std::uint32_t i = ring.begin(a); i < ring.end(a); ++i)
        {
            const std::uint32_t f = VertexIncidence::facet(ring.corners[i]);
            if (f == t0)
                continue;
            for (std::uint32_t k = 0; k < 3; ++k)
                if ((tris_[f][k] == a && tris_[f][(k + 1) % 3] == b) || (tris_[f][k] == b && tris_[f][(k + 1) % 3] == a))
                {
                    ++uses;
                    if (tris_[f][k] == b)
                        t1 = f, k1 = k;
                }
        }
        if (uses != 1 || t1 == invalid_id || t1 >= nt0 || touched[t1] || !talive_[t1])
            continue;
        const std::uint32_t d = tris_[t1][(k1 + 2) % 3];
        if (c == d)
            continue;
        // Which curve, and where on it: a and b are consecutive nodes of one curve.
        const std::uint32_t cv = kind_[a] == 1 ? a : (kind_[b] == 1 ? b : invalid_id);
        if (cv == invalid_id)
            continue; // two corners (a one-segment curve): not found cheaply, left alone
        const std::uint32_t ci = vcurve_[cv];
        Curve& cu = curves_[ci];
        const std::uint32_t kc = vindex_[cv], other = cv == a ? b : a;
        std::uint32_t lo;
        if (kc + 1 < cu.nodes.size() && cu.nodes[kc + 1] == other)
            lo = kc;
        else if (kc > 0 && cu.nodes[kc - 1] == other)
            lo = kc - 1;
        else
            continue;
        std::uint32_t seg;
        const double arc = 0.5 * (cu.arc[lo] + cu.arc[lo + 1]);
        const Vec3 M = curve_point(cu, ci, arc, seg);
        if (!split_ok(a, b, c, d, t0, t1, M))
            continue;
        const std::uint32_t o_bc = opp_[3 * t0 + (k0 + 1) % 3], o_ca = opp_[3 * t0 + (k0 + 2) % 3];
        const std::uint32_t o_ad = opp_[3 * t1 + (k1 + 1) % 3], o_db = opp_[3 * t1 + (k1 + 2) % 3];
        const std::uint32_t m = add_vertex(M, Vec3(0.0), 0.5 * (vh_[a] + vh_[b]), 1);
        vcurve_[m] = ci;
        cu.nodes.insert(cu.nodes.begin() + lo + 1, m);
        cu.arc.insert(cu.arc.begin() + lo + 1, arc);
        cu.seg.insert(cu.seg.begin() + lo + 1, seg);
        for (std::size_t j = lo + 1; j < cu.nodes.size(); ++j)
            if (kind_[cu.nodes[j]] == 1)
                vindex_[cu.nodes[j]] = static_cast<std::uint32_t>(j);
        feature_edges_.erase(ukey(a, b));
        feature_edges_.insert(ukey(a, m));
        feature_edges_.insert(ukey(m, b));
        split_pair(t0, t1, a, b, c, d, m, o_bc, o_ca, o_ad, o_db, true, "curve split");
        for (const std::uint32_t t : {t0, t1, static_cast<std::uint32_t>(tris_.size() - 2), static_cast<std::uint32_t>(tris_.size() - 1)})
            guard_insert(t);
        touched[t0] = touched[t1] = 1;
        moved.insert(ukey(b, c));
        moved.insert(ukey(a, d));
        ++done;
    }
    curve_splits_ += done;
    return done;
}

std::size_t Mesher::mark_focus()
{
    // The corners of the triangles below 30° and their neighbours (one ring); returns how many
    // triangles are below 30°.
    std::vector<std::uint8_t> seed(pos_.size(), 0);
    std::size_t n = 0;
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
        if (talive_[t] && below_30(t))
        {
            ++n;
            for (const std::uint32_t v : tris_[t])
                seed[v] = 1;
        }
    focus_.assign(pos_.size(), 0);
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
        if (talive_[t] && (seed[tris_[t][0]] || seed[tris_[t][1]] || seed[tris_[t][2]]))
            for (const std::uint32_t v : tris_[t])
                focus_[v] = 1;
    return n;
}

void Mesher::guard_build()
{
    guard_ = CrossGuard{};
    risk_.clear();
    // Only near the fronts' trouble (risk_seeds_, recovery and retry spots, fallback fills): a
    // front that closed a patch by itself leaves nothing there that the local checks of the
    // improvement miss (no pair on the regression set), and the exact checks everywhere would
    // cost the improvement phase ~3 times its time.
    std::vector<std::pair<Vec3, double>> seeds = risk_seeds_;
    for (const std::uint32_t t : fallback_.ids)
        if (t < tris_.size() && talive_[t])
        {
            const Tri& T = tris_[t];
            const Vec3 g = (pos_[T[0]] + pos_[T[1]] + pos_[T[2]]) / 3.0;
            double r = 0.0;
            for (int k = 0; k < 3; ++k)
                r = std::max(r, glm::length(pos_[T[k]] - g));
            seeds.emplace_back(g, 3.0 * r);
        }
    for (const Shrink& sh : shrink_)
        seeds.emplace_back(sh.c, std::sqrt(sh.r2));
    if (ref_)
        for (const Refinement::Spot& sp : ref_->spots())
            seeds.emplace_back(sp.c, sp.plateau + 3.0 * sp.h);
    guard_on_ = opt_.check_improvement && !tris_.empty() && !seeds.empty();
    if (!guard_on_)
        return;
    std::vector<double> len;
    len.reserve(tris_.size());
    Vec3 lo(1e300);
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
    {
        if (!talive_[t])
            continue;
        double l = 0.0;
        for (int k = 0; k < 3; ++k)
        {
            l = std::max(l, glm::length(pos_[tris_[t][k]] - pos_[tris_[t][(k + 1) % 3]]));
            lo = glm::min(lo, pos_[tris_[t][k]]);
        }
        len.push_back(l);
    }
    if (len.empty())
    {
        guard_on_ = false;
        return;
    }
    const std::size_t q = len.size() * 9 / 10; // most triangles in at most 2 cells per axis
    std::nth_element(len.begin(), len.begin() + static_cast<std::ptrdiff_t>(q), len.end());
    guard_.cell = len[q];
    guard_.lo = lo;
    if (!(guard_.cell > 0.0) || !std::isfinite(guard_.cell))
    {
        guard_on_ = false;
        return;
    }
    // The vertices within a seed's radius: seeds in a hashed grid of cells of the median radius.
    std::vector<double> radii;
    for (const auto& sd : seeds)
        radii.push_back(sd.second);
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
    const double scell = std::max(radii[radii.size() / 2], 1e-9 * (1.0 + glm::length(lo)));
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> sgrid;
    std::vector<std::uint32_t> sbig;
    auto scoord = [&](double x, int k) { return ::engine::detail::cell_floor((x - lo[k]) / scell); };
    for (std::uint32_t i = 0; i < seeds.size(); ++i)
    {
        const Vec3& c = seeds[i].first;
        const double r = seeds[i].second;
        std::int64_t a[3], b[3];
        for (int k = 0; k < 3; ++k)
            a[k] = scoord(c[k] - r, k), b[k] = scoord(c[k] + r, k);
        if ((b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1) > 512)
        {
            sbig.push_back(i);
            continue;
        }
        for (std::int64_t x = a[0]; x <= b[0]; ++x)
            for (std::int64_t y = a[1]; y <= b[1]; ++y)
                for (std::int64_t z = a[2]; z <= b[2]; ++z)
                    sgrid[::engine::detail::cell_key(x, y, z)].push_back(i);
    }
    risk_.assign(pos_.size(), 0);
    std::size_t nrisk = 0;
    for (std::uint32_t v = 0; v < pos_.size(); ++v)
    {
        const Vec3& p = pos_[v];
        auto near = [&](std::uint32_t i)
        {
            const Vec3 d = p - seeds[i].first;
            return glm::dot(d, d) <= seeds[i].second * seeds[i].second;
        };
        bool r = false;
        for (const std::uint32_t i : sbig)
            if ((r = near(i)))
                break;
        if (!r)
            if (const auto it = sgrid.find(::engine::detail::cell_key(scoord(p.x, 0), scoord(p.y, 1), scoord(p.z, 2))); it != sgrid.end())
                for (const std::uint32_t i : it->second)
                    if ((r = near(i)))
                        break;
        risk_[v] = r;
        nrisk += r;
    }
    if (nrisk == 0)
    {
        guard_on_ = false;
        return;
    }
    guard_.head.reserve(2 * len.size());
    guard_.ent.reserve(4 * len.size());
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
        if (talive_[t])
            guard_insert(t);
}

void Mesher::guard_insert(std::uint32_t t)
{
    if (!guard_on_)
        return;
    const Tri& T = tris_[t];
    const Vec3 blo = glm::min(glm::min(pos_[T[0]], pos_[T[1]]), pos_[T[2]]);
    const Vec3 bhi = glm::max(glm::max(pos_[T[0]], pos_[T[1]]), pos_[T[2]]);
    // Already in these cells (a small move, or the same corners): nothing to add.
    std::array<std::int64_t, 6> r;
    for (int k = 0; k < 3; ++k)
    {
        r[k] = ::engine::detail::cell_floor((blo[k] - guard_.lo[k]) / guard_.cell);
        r[k + 3] = ::engine::detail::cell_floor((bhi[k] - guard_.lo[k]) / guard_.cell);
    }
    if (guard_.range.size() <= t)
        guard_.range.resize(tris_.size() + tris_.size() / 2 + 16, {1, 1, 1, 0, 0, 0});
    bool inside = true;
    for (int k = 0; k < 3; ++k)
        inside = inside && r[k] >= guard_.range[t][k] && r[k + 3] <= guard_.range[t][k + 3];
    if (inside)
        return;
    guard_.range[t] = r;
    if (guard_spans_many(blo, bhi))
        guard_.big.push_back(t);
    else
        guard_cells(blo, bhi, [&](std::uint64_t key)
        {
            std::uint32_t& h = guard_.head[key];
            guard_.ent.push_back({t, h});
            h = static_cast<std::uint32_t>(guard_.ent.size());
        });
}

bool Mesher::guard_apart(const Tri& T, const Tri& U) const
{
    int shared = 0, ti[3] = {-1, -1, -1};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (T[i] == U[j])
            {
                ++shared;
                ti[i] = j;
            }
    if (shared >= 3)
        return false;
    const Vec3 nT = glm::cross(pos_[T[1]] - pos_[T[0]], pos_[T[2]] - pos_[T[0]]);
    const Vec3 nU = glm::cross(pos_[U[1]] - pos_[U[0]], pos_[U[2]] - pos_[U[0]]);
    const double lT = glm::length(nT), lU = glm::length(nU);
    if (!(lT > 0.0) || !(lU > 0.0))
        return false;
    if (shared == 2)
    {
        // The shared edge T[i] -> T[i+1] must run the other way in U (U[j+1] -> U[j]).
        for (int i = 0; i < 3; ++i)
            if (ti[i] >= 0 && ti[(i + 1) % 3] >= 0)
                return ti[i] == (ti[(i + 1) % 3] + 1) % 3 && glm::dot(nT, nU) > -0.5 * lT * lU;
        return false;
    }
    // A separating plane: one triangle's unshared corners strictly on one side of the other's.
    auto one_side = [&](const Tri& A, const Vec3& nA, double lA, const Tri& B)
    {
        const Vec3& o = pos_[A[0]];
        double scale = 0.0;
        for (int k = 0; k < 3; ++k)
            scale = std::max(scale, glm::length(pos_[B[k]] - o));
        // A margin for the float32 rounding of the positions (each coordinate by up to 2^-24 of
        // itself) when the round is judged on the rounded mesh.
        double mag = 0.0;
        if (opt_.round_to_float)
            for (const Tri* X : {&A, &B})
                for (int k = 0; k < 3; ++k)
                {
                    const Vec3& p = pos_[(*X)[k]];
                    mag = std::max({mag, std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
                }
        const double tol = (1e-9 * scale + 4.0 * 5.96e-8 * mag) * lA;
        int pos = 0, neg = 0, free = 0;
        for (int k = 0; k < 3; ++k)
        {
            if (B[k] == A[0] || B[k] == A[1] || B[k] == A[2])
                continue;
            ++free;
            const double d = glm::dot(nA, pos_[B[k]] - o);
            pos += d > tol;
            neg += d < -tol;
        }
        return free > 0 && (pos == free || neg == free);
    };
    return one_side(T, nT, lT, U) || one_side(U, nU, lU, T);
}

bool Mesher::guard_cross(const Tri& T, const Tri& U) const
{
    if (!opt_.round_to_float)
        return !intersect::degenerate(pos_, U) && intersect::triangles_cross(pos_, T, U);
    // The (up to 6) corners, shared ones once, rounded.
    std::vector<Vec3>& pts = guard_pts_;
    pts.clear();
    std::uint32_t ids[6];
    Tri a{}, b{};
    auto local = [&](std::uint32_t v)
    {
        for (std::uint32_t i = 0; i < pts.size(); ++i)
            if (ids[i] == v)
                return i;
        ids[pts.size()] = v;
        const Vec3& p = pos_[v];
        pts.emplace_back(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
        return static_cast<std::uint32_t>(pts.size() - 1);
    };
    for (int k = 0; k < 3; ++k)
        a[k] = local(T[k]);
    for (int k = 0; k < 3; ++k)
        b[k] = local(U[k]);
    if (intersect::degenerate(pts, a) || intersect::degenerate(pts, b))
        return false;
    return intersect::triangles_cross(pts, a, b);
}

std::size_t Mesher::guard_count(const Tri* cand, std::size_t n, const std::uint32_t* skip, std::size_t nskip)
{
    std::size_t hits = 0;
    if (guard_.stamp.size() < tris_.size())
        guard_.stamp.resize(tris_.size() + tris_.size() / 2 + 16, 0);
    for (std::size_t i = 0; i < n; ++i)
    {
        const Tri& T = cand[i];
        if (intersect::degenerate(pos_, T))
            continue;
        if (++guard_.now == 0)
        {
            std::fill(guard_.stamp.begin(), guard_.stamp.end(), 0);
            guard_.now = 1;
        }
        for (std::size_t j = 0; j < nskip; ++j)
            guard_.stamp[skip[j]] = guard_.now;
        const Vec3 blo = glm::min(glm::min(pos_[T[0]], pos_[T[1]]), pos_[T[2]]);
        const Vec3 bhi = glm::max(glm::max(pos_[T[0]], pos_[T[1]]), pos_[T[2]]);
        auto test = [&](std::uint32_t u)
        {
            if (guard_.stamp[u] == guard_.now || !talive_[u])
                return;
            guard_.stamp[u] = guard_.now;
            const Tri& U = tris_[u];
            const Vec3 ulo = glm::min(glm::min(pos_[U[0]], pos_[U[1]]), pos_[U[2]]);
            const Vec3 uhi = glm::max(glm::max(pos_[U[0]], pos_[U[1]]), pos_[U[2]]);
            if (ulo.x > bhi.x || ulo.y > bhi.y || ulo.z > bhi.z || blo.x > uhi.x || blo.y > uhi.y || blo.z > uhi.z)
                return;
            ++guard_tests_;
            if (!guard_apart(T, U) && guard_cross(T, U))
                ++hits;
        };
        for (const std::uint32_t u : guard_.big)
            test(u);
        double ncells = 1.0;
        for (int k = 0; k < 3; ++k)
            ncells *= std::floor((bhi[k] - guard_.lo[k]) / guard_.cell) - std::floor((blo[k] - guard_.lo[k]) / guard_.cell) + 1.0;
        if (!(ncells <= 4096.0) || ncells > double(guard_.head.size()))
        {
            for (const auto& [u, next] : guard_.ent)
                test(u);
            continue;
        }
        guard_cells(blo, bhi, [&](std::uint64_t key)
        {
            const std::uint32_t* h = guard_.head.find(key);
            for (std::uint32_t e = h ? *h : 0; e != 0; e = guard_.ent[e - 1].second)
                test(guard_.ent[e - 1].first);
        });
    }
    return hits;
}

bool Mesher::guard_moves(std::uint32_t v, const Vec3& p, const std::uint32_t* ring, std::size_t n)
{
    const Vec3 was = pos_[v];
    std::vector<Tri>& cand = guard_scratch_;
    cand.clear();
    for (std::size_t i = 0; i < n; ++i)
        cand.push_back(tris_[ring[i]]);
    pos_[v] = p;
    const std::size_t after = guard_count(cand.data(), n, ring, n);
    pos_[v] = was;
    if (after > 0 && after > guard_count(cand.data(), n, ring, n))
    {
        ++guard_refused_;
        return false;
    }
    return true;
}

bool Mesher::split_ok(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d, std::uint32_t t0,
                      std::uint32_t t1, const Vec3& M)
{
    const Vec3 &A = pos_[a], &B = pos_[b], &C = pos_[c], &D = pos_[d];
    const Vec3 r0 = tref_[t0], r1 = tref_[t1];
    if (glm::dot(unit_normal(A, M, C), r0) < 0.5 || glm::dot(unit_normal(M, B, C), r0) < 0.5 ||
        glm::dot(unit_normal(B, M, D), r1) < 0.5 || glm::dot(unit_normal(M, A, D), r1) < 0.5)
        return false;
    // A split often makes one angle smaller at first (the swaps and smoothing after it make the
    // four triangles good); never below 20° or below what was there.
    const double before = std::min(min_angle(A, B, C), min_angle(B, A, D));
    const double after = std::min({min_angle(A, M, C), min_angle(M, B, C), min_angle(B, M, D), min_angle(M, A, D)});
    if (after < std::min(before, 20.0 * 3.14159265358979323846 / 180.0))
        return false;
    if (!guard_on_ || !(risky(a) || risky(b) || risky(c) || risky(d)))
        return true;
    const std::uint32_t mm = static_cast<std::uint32_t>(pos_.size());
    pos_.push_back(M);
    const Tri cand[4] = {Tri{a, mm, c}, Tri{mm, b, c}, Tri{b, mm, d}, Tri{mm, a, d}};
    const std::uint32_t skip[2] = {t0, t1};
    const bool ok = guard_ok(cand, 4, skip, 2);
    pos_.pop_back();
    return ok;
}

bool Mesher::guard_ok(const Tri* cand, std::size_t n, const std::uint32_t* skip, std::size_t nskip, const Tri* old,
                      std::size_t nold)
{
    if (!guard_on_)
        return true;
    const std::size_t after = guard_count(cand, n, skip, nskip);
    if (after == 0)
        return true;
    std::vector<Tri> was;
    if (!old)
    {
        for (std::size_t j = 0; j < nskip; ++j)
            was.push_back(tris_[skip[j]]);
        old = was.data();
        nold = was.size();
    }
    if (after <= guard_count(old, nold, skip, nskip))
        return true;
    ++guard_refused_;
    return false;
}

void Mesher::improve()
{
    compact();
    build_adjacency();
    guard_build();
    auto debug_crossing = [&](const char* when)
    {
        if (!trace_)
            return;
        const auto pairs = intersect::self_intersections(pos_, tris_);
        const auto folds = edge_defects(pos_, tris_, &talive_, kMaxFoldDegrees).folds;
        if (std::string(when) == "after the fronts")
            for (std::size_t i = 0; i < folds.size() && i < 3; ++i)
                for (const std::uint32_t u : {folds[i].first, folds[i].second})
                {
                    std::fprintf(stderr, "   fold tri %u patch %u kinds %d%d%d made by %s\n     ", u, tpatch_[u], kind_[tris_[u][0]],
                                 kind_[tris_[u][1]], kind_[tris_[u][2]], u < tinfo_.size() ? tinfo_[u].c_str() : "?");
                    for (const std::uint32_t v : tris_[u])
                        std::fprintf(stderr, " %u (%.6g %.6g %.6g)", v, pos_[v].x, pos_[v].y, pos_[v].z);
                    std::fprintf(stderr, "\n");
                }
        // And on the float32 positions a binary STL holds (what the round is judged on when
        // MeshOptions::round_to_float): a mesh clean in double can cross once rounded.
        std::vector<Vec3> rounded(pos_);
        for (Vec3& p : rounded)
            p = Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
        std::vector<Tri> alive;
        for (std::uint32_t t = 0; t < tris_.size(); ++t)
            if (talive_[t])
                alive.push_back(tris_[t]);
        std::fprintf(stderr, "crossing pairs %s: %zu (float32: %zu), folds %zu\n", when, pairs.size(),
                     intersect::self_intersections(rounded, alive).size(), folds.size());
        {
            // What made the triangles of the pairs: same or other patch, and the maker (front,
            // ear pass, fan, flat) of each side.
            std::map<std::string, int> tally;
            auto maker = [&](std::uint32_t t) -> std::string
            {
                if (t >= tinfo_.size())
                    return "?";
                const std::string& s = tinfo_[t];
                const auto colon = s.find(':');
                std::string m = s.substr(0, colon);
                const auto pass = s.find("pass ");
                if (m == "ear" && pass != std::string::npos)
                    m += s.substr(pass + 5, 1);
                return m;
            };
            for (const auto& [a, b] : pairs)
            {
                std::string ma = maker(a), mb = maker(b);
                if (mb < ma)
                    std::swap(ma, mb);
                ++tally[std::string(tpatch_[a] == tpatch_[b] ? "same " : "other ") + ma + "+" + mb];
            }
            for (std::uint32_t t = 0; t < tris_.size(); ++t)
                if (talive_[t] && intersect::degenerate(pos_, tris_[t]))
                    ++tally["degenerate " + maker(t)];
                else if (talive_[t] && min_angle_cos(pos_[tris_[t][0]], pos_[tris_[t][1]], pos_[tris_[t][2]]) > 0.99985)
                    ++tally["below 1 degree " + maker(t) + " kinds " + std::to_string(kind_[tris_[t][0]]) +
                            std::to_string(kind_[tris_[t][1]]) + std::to_string(kind_[tris_[t][2]])];
            for (const auto& [k, n] : tally)
                std::fprintf(stderr, "   %s: %d\n", k.c_str(), n);
        }
        if (std::string(when) == "after the fronts")
            for (std::size_t i = 0; i < pairs.size() && i < 10; ++i)
                for (const std::uint32_t t : {pairs[i].first, pairs[i].second})
                {
                    std::fprintf(stderr, "   tri %u patch %u kinds %d%d%d src %u made by %s\n     ", t, tpatch_[t], kind_[tris_[t][0]],
                                 kind_[tris_[t][1]], kind_[tris_[t][2]], tsrc_[t], t < tinfo_.size() ? tinfo_[t].c_str() : "?");
                    for (const std::uint32_t v : tris_[t])
                        std::fprintf(stderr, " %u (%.6g %.6g %.6g)", v, pos_[v].x, pos_[v].y, pos_[v].z);
                    std::fprintf(stderr, "\n");
                }
    };
    debug_crossing("after the fronts");
    if (qstat_)
        quality_stats("after the fronts");
    prog_.begin_phase("improvement", static_cast<std::uint64_t>(opt_.swap_passes + opt_.smoothing_passes));
    const int passes = std::max(opt_.swap_passes, opt_.smoothing_passes);
    for (int i = 0; i < passes; ++i)
    {
        if (i == 1 || i == 2)
        {
            split_pass();
            debug_crossing("after a split pass");
        }
        if (i < opt_.swap_passes)
        {
            swap_pass(i);
            prog_.advance();
            debug_crossing("after a swap pass");
        }
        if (i < opt_.smoothing_passes)
        {
            smooth_pass();
            prog_.advance();
            debug_crossing("after a smoothing pass");
        }
    }
    if (opt_.swap_passes > 0)
        swap_pass(passes);
    debug_crossing("after the last swap pass");
    // Clean-up rounds (session 6) for the triangles still below 30°: most of them have two or
    // three curve nodes (strips between curves, caps on curve segments), where the passes
    // above cannot reach. Needles lose their short edge, curve nodes search along their curve,
    // then swaps and smoothing as before.
    if (opt_.snap_reach > 0.0)
    {
        snapped_ += snap_pass(false);
        debug_crossing("after the first snap pass");
    }
    if (opt_.insert_background_vertices)
    {
        inserted_ += insert_pass(false);
        debug_crossing("after the first insertion pass");
    }
    for (int r = 0; r < opt_.cleanup_passes; ++r)
    {
        if (mark_focus() == 0)
            break;
        curve_split_pass();
        debug_crossing("after a curve split pass");
        if (collapse_pass() > 0)
        {
            compact();
            build_adjacency();
            guard_build();
        }
        debug_crossing("after a collapse pass");
        mark_focus();
        cleanup_ = true;
        swap_pass(passes + 1 + r);
        smooth_pass();
        swap_pass(passes + 1 + r);
        cleanup_ = false;
        debug_crossing("after a clean-up round");
    }
    if (opt_.snap_reach > 0.0)
    {
        snapped_ += snap_pass(true);
        debug_crossing("after the last snap pass");
    }
    if (opt_.insert_background_vertices)
    {
        inserted_ += insert_pass(true);
        debug_crossing("after the last insertion pass");
    }
    if (qstat_)
        quality_stats("after the improvement");
}

double Mesher::cutoff_tolerance() const
{
    return size_.curve_tolerance > 0.0 ? size_.curve_tolerance : 1e-4 * bounding_box(bg_.positions).diagonal();
}

std::vector<std::uint8_t> Mesher::background_on_feature() const
{
    std::vector<std::uint8_t> on_feature(bg_.vertex_count(), 0);
    for (std::uint32_t e = 0; e < feat_.edges.size(); ++e)
        if (feat_.feature[e])
            on_feature[feat_.edges.edges[e].v0] = on_feature[feat_.edges.edges[e].v1] = 1;
    return on_feature;
}

std::size_t Mesher::snap_pass(bool strict)
{
    // Background vertices on no feature, each with the patch of its facets.
    const std::size_t nb = bg_.vertex_count(), nv = pos_.size();
    const double tol = cutoff_tolerance();
    const std::vector<std::uint8_t> on_feature = background_on_feature();
    const VertexIncidence ring = build_vertex_incidence(tris_, nv);
    const double reach = opt_.snap_reach;
    // Mesh nodes that may move, in a hashed grid of cell h.
    const double cell = std::max(size_.h_max, 1e-300);
    auto key = [&](const Vec3& p, int dx, int dy, int dz)
    {
        const auto i = [&](double x, int d)
        { return static_cast<std::uint64_t>((::engine::detail::cell_floor(x / cell) + d) & 0x1fffff); };
        return (i(p.x, dx) << 42) | (i(p.y, dy) << 21) | i(p.z, dz);
    };
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    for (std::uint32_t v = 0; v < nv; ++v)
        if (kind_[v] == 0 && !vpinned_[v] && ring.begin(v) != ring.end(v))
            grid[key(pos_[v], 0, 0, 0)].push_back(v);
    // Distance from x to the ring triangles of v (v at p).
    auto ring_distance = [&](std::uint32_t v, const Vec3& x)
    {
        double best = 1e300;
        for (std::uint32_t i = ring.begin(v); i < ring.end(v); ++i)
        {
            const std::uint32_t t = VertexIncidence::facet(ring.corners[i]);
            if (!talive_[t])
                continue;
            double u, w, z;
            const Vec3 q = detail::closest_on_triangle(x, pos_[tris_[t][0]], pos_[tris_[t][1]], pos_[tris_[t][2]], u, w, z);
            best = std::min(best, glm::length(x - q));
        }
        return best;
    };
    struct Want
    {
        double err;
        std::uint32_t b, v;
    };
    std::vector<Want> wants;
    for (std::uint32_t b = 0; b < nb; ++b)
    {
        if ((b & 1023u) == 0)
            prog_.throw_if_stopped();
        if (on_feature[b] || vf_.begin(b) == vf_.end(b))
            continue;
        const std::uint32_t patch = feat_.patch_of_facet[VertexIncidence::facet(vf_.corners[vf_.begin(b)])];
        const Vec3& x = bg_.positions[b];
        std::uint32_t best = invalid_id;
        double best_d = 1e300;
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                {
                    const auto it = grid.find(key(x, dx, dy, dz));
                    if (it == grid.end())
                        continue;
                    for (const std::uint32_t v : it->second)
                    {
                        const double d = glm::length(pos_[v] - x);
                        if (vpatch_[v] == patch && d < reach * vh_[v] && d < best_d)
                            best = v, best_d = d;
                    }
                }
        if (best == invalid_id || best_d <= tol)
            continue;
        const double err = ring_distance(best, x);
        if (err > tol)
            wants.push_back({err, b, best});
    }
    std::sort(wants.begin(), wants.end(), [](const Want& p, const Want& q) { return p.err > q.err || (p.err == q.err && p.b < q.b); });
    const double cos30 = 0.8660254037844386;
    std::vector<std::uint8_t> moved(nv, 0);
    std::vector<double> here_error(nv, -1.0);
    std::size_t done = 0;
    for (const Want& w : wants)
    {
        if (moved[w.v])
            continue;
        const Vec3& x = bg_.positions[w.b];
        double worst_before = -1.0, worst_after = -1.0;
        int bad_before = 0, bad_after = 0;
        bool ok = true;
        for (std::uint32_t i = ring.begin(w.v); i < ring.end(w.v) && ok; ++i)
        {
            const std::uint32_t t = VertexIncidence::facet(ring.corners[i]);
            if (!talive_[t])
                continue;
            Vec3 c[3], d[3];
            for (int k = 0; k < 3; ++k)
            {
                c[k] = pos_[tris_[t][k]];
                d[k] = tris_[t][k] == w.v ? x : c[k];
            }
            ok = glm::dot(unit_normal(d[0], d[1], d[2]), tref_[t]) >= 0.5;
            const double cb = min_angle_cos(c[0], c[1], c[2]), ca = min_angle_cos(d[0], d[1], d[2]);
            worst_before = std::max(worst_before, cb);
            worst_after = std::max(worst_after, ca);
            bad_before += cb > cos30;
            bad_after += ca > cos30;
        }
        // Before the clean-up rounds (which then work on its ring, the node pinned) a snap may
        // leave angles down to 25°; at the end none below 30° that was not there. (Tested
        // first: the tests below query the background, and most candidates fail this one.)
        if (!ok || (strict && (bad_after > bad_before || worst_after > std::max(worst_before, cos30))) ||
            (!strict && worst_after > std::max(worst_before, 0.9063077870366499)))
            continue;
        // The way from v to x must stay on the surface (not jump across a thin fold).
        const Vec3 mid = 0.5 * (pos_[w.v] + x);
        if (closest_near(bvh_[vpatch_[w.v]], mid, x).distance2 > 0.01 * glm::dot(x - pos_[w.v], x - pos_[w.v]))
            continue;
        // The ring must follow the surface better with v at x: its centroids and the midpoints
        // of its edges at v (samples of the mesh-to-surface side) against the patch, and x.
        auto ring_error = [&](const Vec3& p)
        {
            double e = 0.0;
            for (std::uint32_t i = ring.begin(w.v); i < ring.end(w.v); ++i)
            {
                const std::uint32_t t = VertexIncidence::facet(ring.corners[i]);
                if (!talive_[t])
                    continue;
                Vec3 c[3];
                int k0 = 0;
                for (int k = 0; k < 3; ++k)
                {
                    c[k] = tris_[t][k] == w.v ? p : pos_[tris_[t][k]];
                    k0 = tris_[t][k] == w.v ? k : k0;
                }
                for (const Vec3& q : {(c[0] + c[1] + c[2]) / 3.0, 0.5 * (c[k0] + c[(k0 + 1) % 3]), 0.5 * (c[k0] + c[(k0 + 2) % 3])})
                    e = std::max(e, std::sqrt(closest_near(bvh_[vpatch_[w.v]], q, p).distance2));
            }
            return e;
        };
        // The ring's error with v where it is: the same for every candidate of v until v or a
        // neighbour moves (cached; the cache of a moved node's ring is dropped below).
        if (!(here_error[w.v] >= 0.0))
            here_error[w.v] = ring_error(pos_[w.v]);
        if (!(ring_error(x) < std::max(w.err, here_error[w.v])))
            continue;
        pos_[w.v] = x;
        for (std::uint32_t i = ring.begin(w.v); i < ring.end(w.v); ++i)
            for (const std::uint32_t u : tris_[VertexIncidence::facet(ring.corners[i])])
                here_error[u] = -1.0;
        vpinned_[w.v] = 1;
        vh_[w.v] = size_.vertex_h[w.b];
        moved[w.v] = 1;
        ++done;
    }
    return done;
}

void Mesher::journal_begin()
{
    journal_.ntris = tris_.size();
    journal_.npos = pos_.size();
    journal_.swaps = swaps_;
    journal_.tris.clear();
    journal_.opp.clear();
    journal_.edges.clear();
    journal_.nodes.clear();
}

void Mesher::journal_triangle(std::uint32_t t)
{
    // Its corners (with their positions) and opp_ entries (an old triangle), and the entries of
    // its neighbours that point at it (a link() on one of its edges rewrites both sides).
    const std::size_t nt = journal_.ntris;
    if (t < nt)
    {
        const Tri& T = tris_[t];
        journal_.tris.push_back({t, T, {pos_[T[0]], pos_[T[1]], pos_[T[2]]}});
        for (std::uint32_t k = 0; k < 3; ++k)
            journal_.opp.emplace_back(3 * t + k, opp_[3 * t + k]);
    }
    for (std::uint32_t k = 0; k < 3; ++k)
    {
        const std::uint32_t y = opp_[3 * t + k];
        if (y != invalid_id && y < 3 * nt)
            journal_.opp.emplace_back(y, opp_[y]);
    }
}

void Mesher::journal_edge(std::uint64_t key)
{
    const std::uint32_t* n = ecount_.find(key);
    journal_.edges.emplace_back(key, n ? *n : invalid_id);
}

void Mesher::journal_undo()
{
    for (std::size_t i = journal_.opp.size(); i-- > 0;)
        opp_[journal_.opp[i].first] = journal_.opp[i].second;
    for (std::size_t i = journal_.tris.size(); i-- > 0;)
        tris_[journal_.tris[i].t] = journal_.tris[i].corners;
    for (std::size_t i = journal_.edges.size(); i-- > 0;)
    {
        const auto& [key, n] = journal_.edges[i];
        if (n == invalid_id)
            ecount_.erase(key);
        else
            ecount_[key] = n;
    }
    for (std::size_t i = journal_.nodes.size(); i-- > 0;)
    {
        const auto& nd = journal_.nodes[i];
        pos_[nd.v] = nd.p;
        vh_[nd.v] = nd.h;
    }
    const std::size_t nt = journal_.ntris, nv = journal_.npos;
    tris_.resize(nt);
    tpatch_.resize(nt);
    tsrc_.resize(nt);
    tref_.resize(nt);
    talive_.resize(nt);
    opp_.resize(3 * nt);
    if (trace_)
        tinfo_.resize(nt);
    pos_.resize(nv);
    nrm_.resize(nv);
    vh_.resize(nv);
    kind_.resize(nv);
    vpatch_.resize(nv);
    vcurve_.resize(nv);
    vindex_.resize(nv);
    vpinned_.resize(nv);
    vmark_.resize(nv);
    swaps_ = journal_.swaps;
}

bool Mesher::ring_of(std::uint32_t v, std::uint32_t t, std::vector<std::uint32_t>& ring) const
{
    // Around v from triangle t across the swappable edges at v (opp_); false where one is not.
    ring.clear();
    std::uint32_t u = t;
    for (int step = 0; step < 32; ++step)
    {
        const Tri& U = tris_[u];
        const std::uint32_t j = U[0] == v ? 0 : U[1] == v ? 1 : U[2] == v ? 2 : 3;
        if (j == 3)
            return false;
        ring.push_back(u);
        const std::uint32_t cj = opp_[3 * u + j]; // across edge v -> U[j + 1]
        if (cj == invalid_id)
            return false;
        u = cj / 3;
        if (u == t)
            return true;
    }
    return false;
}

double Mesher::try_insert(std::uint32_t b, std::uint32_t t, int edge, double err, bool strict, bool commit)
{
    constexpr double refused = 2.0;
    const double cos30 = 0.8660254037844386, cos25 = 0.9063077870366499;
    const Vec3 x = bg_.positions[b];
    const std::uint32_t patch = tpatch_[t];
    const Tri T = tris_[t];
    std::uint32_t t1 = invalid_id, k1 = 0;
    if (edge >= 0)
    {
        const std::uint32_t cj = opp_[3 * t + static_cast<std::uint32_t>(edge)];
        if (cj == invalid_id)
            return refused;
        t1 = cj / 3;
        k1 = cj % 3;
        if (tris_[t1][(k1 + 2) % 3] == T[(static_cast<std::uint32_t>(edge) + 2) % 3])
            return refused;
    }
    journal_begin();
    const std::uint32_t m = add_vertex(x, corner_normal(b, patch), size_.vertex_h[b], 0);
    vpatch_[m] = patch;
    vpinned_[m] = 1;
    std::vector<std::uint32_t> ring; // the triangles at m
    if (edge < 0)
    {
        // (p, q, r) -> (p, q, m), (q, r, m), (r, p, m).
        journal_triangle(t);
        for (const std::uint32_t v : T)
            journal_edge(ukey(m, v));
        const std::uint32_t o_qr = opp_[3 * t + 1], o_rp = opp_[3 * t + 2];
        const std::uint32_t t2 = static_cast<std::uint32_t>(tris_.size()), t3 = t2 + 1;
        tris_[t] = {T[0], T[1], m};
        tris_.push_back({T[1], T[2], m});
        tris_.push_back({T[2], T[0], m});
        for (int i = 0; i < 2; ++i)
        {
            tpatch_.push_back(tpatch_[t]);
            tsrc_.push_back(tsrc_[t]);
            tref_.push_back(tref_[t]);
            talive_.push_back(1);
            if (trace_)
                tinfo_.push_back("insert");
        }
        opp_.resize(3 * tris_.size(), invalid_id);
        auto link = [&](std::uint32_t p, std::uint32_t q)
        {
            opp_[p] = q;
            if (q != invalid_id)
                opp_[q] = p;
        };
        link(3 * t + 1, 3 * t2 + 2);
        link(3 * t + 2, 3 * t3 + 1);
        link(3 * t2 + 0, o_qr);
        link(3 * t2 + 1, 3 * t3 + 2);
        link(3 * t3 + 0, o_rp);
        for (const std::uint32_t v : T)
            ecount_[ukey(m, v)] = 2;
        ring = {t, t2, t3};
    }
    else
    {
        const std::uint32_t k0 = static_cast<std::uint32_t>(edge);
        const std::uint32_t a = T[k0], bb = T[(k0 + 1) % 3], c = T[(k0 + 2) % 3], d = tris_[t1][(k1 + 2) % 3];
        journal_triangle(t);
        journal_triangle(t1);
        journal_edge(ukey(a, bb));
        for (const std::uint32_t v : {a, bb, c, d})
            journal_edge(ukey(m, v));
        const std::uint32_t o_bc = opp_[3 * t + (k0 + 1) % 3], o_ca = opp_[3 * t + (k0 + 2) % 3];
        const std::uint32_t o_ad = opp_[3 * t1 + (k1 + 1) % 3], o_db = opp_[3 * t1 + (k1 + 2) % 3];
        split_pair(t, t1, a, bb, c, d, m, o_bc, o_ca, o_ad, o_db, false, "insert");
        ring = {t, t1, static_cast<std::uint32_t>(tris_.size() - 2), static_cast<std::uint32_t>(tris_.size() - 1)};
    }
    auto facing = [&](std::uint32_t u)
    {
        const Tri& U = tris_[u];
        return glm::dot(unit_normal(pos_[U[0]], pos_[U[1]], pos_[U[2]]), tref_[u]) >= 0.5;
    };
    bool ok = std::all_of(ring.begin(), ring.end(), facing);
    // The ring by edge swaps (max-min angle, as swap_pass), on the edges opposite m only.
    auto swap_ring = [&]()
    {
        for (int round = 0; round < 16 && ring.size() < 24; ++round)
        {
            bool any = false;
            for (std::size_t i = 0; i < ring.size() && ring.size() < 24; ++i)
            {
                const std::uint32_t t0 = ring[i];
                const Tri T0 = tris_[t0];
                const std::uint32_t k0 = T0[0] == m ? 1 : T0[1] == m ? 2 : 0; // the edge opposite m
                const std::uint32_t cj = opp_[3 * t0 + k0];
                if (cj == invalid_id)
                    continue;
                const std::uint32_t u1 = cj / 3, l1 = cj % 3;
                const std::uint32_t a = T0[k0], bb = T0[(k0 + 1) % 3], c = T0[(k0 + 2) % 3], d = tris_[u1][(l1 + 2) % 3];
                if (c == d || d == m)
                    continue;
                const Vec3 &A = pos_[a], &B = pos_[bb], &C = pos_[c], &D = pos_[d];
                const double before = std::acos(std::max(min_angle_cos(A, B, C), min_angle_cos(B, A, D)));
                const double after = std::acos(std::max(min_angle_cos(A, D, C), min_angle_cos(D, B, C)));
                if (after <= before + 1e-3 || !swap_keeps_surface(t0, u1, a, bb, c, d))
                    continue;
                journal_triangle(t0);
                journal_triangle(u1);
                journal_edge(ukey(a, bb));
                journal_edge(ukey(c, d));
                apply_swap(t0, k0, u1, l1);
                ring.push_back(u1);
                any = true;
            }
            if (!any)
                break;
        }
    };
    if (ok)
        swap_ring();
    // Then the free nodes around m (interior, not pinned) towards the centroid of their ring,
    // on the patch, where their ring's worst angle gets better, and the swaps again.
    std::vector<std::uint32_t> nring;
    for (int it = 0; ok && it < opt_.insert_smoothing; ++it)
    {
        std::vector<std::uint32_t> link;
        for (const std::uint32_t u : ring)
            for (const std::uint32_t v : tris_[u])
                if (v != m && kind_[v] == 0 && !vpinned_[v] && std::find(link.begin(), link.end(), v) == link.end())
                    link.push_back(v);
        bool moved = false;
        for (const std::uint32_t v : link)
        {
            std::uint32_t start = invalid_id;
            for (const std::uint32_t u : ring)
                if (tris_[u][0] == v || tris_[u][1] == v || tris_[u][2] == v)
                    start = u;
            if (start == invalid_id || !ring_of(v, start, nring))
                continue;
            auto worst = [&](const Vec3& p, bool check)
            {
                double q = -1.0;
                for (const std::uint32_t u : nring)
                {
                    Vec3 c[3];
                    for (int k = 0; k < 3; ++k)
                        c[k] = tris_[u][k] == v ? p : pos_[tris_[u][k]];
                    if (check && glm::dot(unit_normal(c[0], c[1], c[2]), tref_[u]) < 0.5)
                        return 2.0;
                    q = std::max(q, min_angle_cos(c[0], c[1], c[2]));
                }
                return q;
            };
            Vec3 sum(0.0);
            double w = 0.0;
            for (const std::uint32_t u : nring)
            {
                const Tri& U = tris_[u];
                const double ar = glm::length(glm::cross(pos_[U[1]] - pos_[U[0]], pos_[U[2]] - pos_[U[0]]));
                sum += ar * (pos_[U[0]] + pos_[U[1]] + pos_[U[2]]) / 3.0;
                w += ar;
            }
            if (!(w > 0.0))
                continue;
            const detail::ClosestHit hit = closest_near(bvh_[vpatch_[v]], sum / w, pos_[v]);
            if (hit.facet == invalid_id || !(worst(hit.point, true) < worst(pos_[v], false) - 1e-9))
                continue;
            for (const std::uint32_t u : nring)
                journal_triangle(u);
            journal_.nodes.push_back({v, pos_[v], vh_[v]});
            pos_[v] = hit.point;
            vh_[v] = size_.at(bg_.triangles[hit.facet], hit.u, hit.v, hit.w);
            for (const std::uint32_t u : nring)
                if (std::find(ring.begin(), ring.end(), u) == ring.end())
                    ring.push_back(u); // not at m: judged with the rest, never swapped
            moved = true;
        }
        if (!moved)
            break;
        // Only the triangles at m are swapped: keep the others out of swap_ring's list.
        std::vector<std::uint32_t> at_m, rest;
        for (const std::uint32_t u : ring)
            (tris_[u][0] == m || tris_[u][1] == m || tris_[u][2] == m ? at_m : rest).push_back(u);
        ring = at_m;
        swap_ring();
        for (const std::uint32_t u : rest)
            if (std::find(ring.begin(), ring.end(), u) == ring.end())
                ring.push_back(u);
    }
    // Every triangle changed: the old ones recorded (their first record: corners and positions
    // before the try) and the new ones.
    std::vector<std::uint32_t> changed;
    std::vector<Tri> old;
    std::vector<std::array<Vec3, 3>> old_pos;
    for (const JournalTri& jt : journal_.tris)
        if (std::find(changed.begin(), changed.end(), jt.t) == changed.end())
        {
            changed.push_back(jt.t);
            old.push_back(jt.corners);
            old_pos.push_back(jt.p);
        }
    for (std::uint32_t u = static_cast<std::uint32_t>(journal_.ntris); u < tris_.size(); ++u)
        changed.push_back(u);
    double worst_before = -1.0, worst_after = -1.0;
    int bad_before = 0, bad_after = 0;
    double e_before = err, e_after = 0.0;
    const detail::TriangleBvh& pb = bvh_[patch];
    for (const auto& P : old_pos)
    {
        const double cs = min_angle_cos(P[0], P[1], P[2]);
        worst_before = std::max(worst_before, cs);
        bad_before += cs > cos30;
        e_before = std::max(e_before, std::sqrt(closest_near(pb, (P[0] + P[1] + P[2]) / 3.0, P[0]).distance2));
    }
    std::vector<Tri> now;
    for (const std::uint32_t u : changed)
    {
        const Tri& U = tris_[u];
        now.push_back(U);
        ok = ok && facing(u);
        const double cs = min_angle_cos(pos_[U[0]], pos_[U[1]], pos_[U[2]]);
        worst_after = std::max(worst_after, cs);
        bad_after += cs > cos30;
        // The centroids and the midpoints of the edges at m against the patch.
        const Vec3 g = (pos_[U[0]] + pos_[U[1]] + pos_[U[2]]) / 3.0;
        e_after = std::max(e_after, std::sqrt(closest_near(pb, g, pos_[U[0]]).distance2));
        const int km = U[0] == m ? 0 : U[1] == m ? 1 : U[2] == m ? 2 : -1;
        if (km >= 0)
            for (const Vec3& q : {0.5 * (x + pos_[U[(km + 1) % 3]]), 0.5 * (x + pos_[U[(km + 2) % 3]])})
                e_after = std::max(e_after, std::sqrt(closest_near(pb, q, x).distance2));
    }
    if (strict)
        ok = ok && bad_after <= bad_before && worst_after <= std::max(worst_before, cos30);
    else
        ok = ok && worst_after <= std::max(worst_before, cos25);
    ok = ok && e_after < e_before;
    if (ok && guard_on_)
    {
        // The changed triangles cross no more of the others than the old ones did (those on the
        // positions before the try).
        const std::size_t after = guard_count(now.data(), now.size(), changed.data(), changed.size());
        if (after > 0)
        {
            std::vector<Vec3> cur;
            for (const auto& nd : journal_.nodes)
                cur.push_back(pos_[nd.v]);
            for (std::size_t i = journal_.nodes.size(); i-- > 0;)
                pos_[journal_.nodes[i].v] = journal_.nodes[i].p;
            const std::size_t before = guard_count(old.data(), old.size(), changed.data(), changed.size());
            for (std::size_t i = 0; i < journal_.nodes.size(); ++i)
                pos_[journal_.nodes[i].v] = cur[i];
            if (after > before)
            {
                ++guard_refused_;
                ok = false;
            }
        }
    }
    if (insert_debug_ && !commit)
        std::fprintf(stderr, "insert b %u (%.6g %.6g %.6g) err %.4g edge %d changed %zu moved %zu: worst %.1f (before %.1f) bad %d/%d e %.3g/%.3g %s\n",
                     b, x.x, x.y, x.z, err, edge, changed.size(), journal_.nodes.size(),
                     std::acos(std::min(worst_after, 1.0)) * 180 / 3.14159265358979323846,
                     std::acos(std::min(worst_before, 1.0)) * 180 / 3.14159265358979323846, bad_after, bad_before, e_after, e_before,
                     ok ? "ok" : "refused");
    if (!ok || !commit)
    {
        journal_undo();
        return ok ? worst_after : refused;
    }
    for (const std::uint32_t u : changed)
        guard_insert(u);
    insert_ring_ = changed;
    return worst_after;
}

std::size_t Mesher::insert_pass(bool strict)
{
    const std::size_t nb = bg_.vertex_count();
    const double tol = cutoff_tolerance();
    const std::vector<std::uint8_t> on_feature = background_on_feature();
    // Candidates: vertices on no feature, inside one patch, not flat (a vertex whose facets lie
    // in one plane is no nearer to that plane's triangles than its neighbours are).
    std::vector<std::uint32_t> cand, cand_patch;
    for (std::uint32_t b = 0; b < nb; ++b)
    {
        if (on_feature[b] || vf_.begin(b) == vf_.end(b))
            continue;
        const std::uint32_t f0 = VertexIncidence::facet(vf_.corners[vf_.begin(b)]);
        const std::uint32_t patch = feat_.patch_of_facet[f0];
        bool one = true, flat = true;
        for (std::uint32_t i = vf_.begin(b); i < vf_.end(b) && one; ++i)
        {
            const std::uint32_t f = VertexIncidence::facet(vf_.corners[i]);
            one = feat_.patch_of_facet[f] == patch;
            flat = flat && glm::dot(bg_normal_[f], bg_normal_[f0]) > 1.0 - 1e-9;
        }
        if (one && !flat)
        {
            cand.push_back(b);
            cand_patch.push_back(patch);
        }
    }
    if (cand.empty())
        return 0;
    std::size_t done = 0;
    const auto t_start = Clock::now();
    const double want_err = std::max(opt_.insert_min_error, 0.0) * tol;
    // Rounds: a try changes the triangles around it, so a vertex whose triangle shares a node with
    // a changed one waits for the next round (a new tree of the triangles).
    std::vector<std::uint32_t> pending(cand.size());
    std::iota(pending.begin(), pending.end(), 0u);
    // The tree holds the triangles with a node within reach of the pending candidates only (the
    // cells of a hashed grid of cell h_max around them): a vertex farther than that from every
    // triangle is not inserted anyway.
    const double cell = std::max(size_.h_max, 1e-300);
    auto ccoord = [&](double x) { return ::engine::detail::cell_floor(x / cell); };
    for (int round = 0; round < 4 && !pending.empty(); ++round)
    {
        prog_.throw_if_stopped();
        std::unordered_set<std::uint64_t> cells;
        for (const std::uint32_t i : pending)
        {
            const Vec3& x = bg_.positions[cand[i]];
            const std::int64_t cx = ccoord(x.x), cy = ccoord(x.y), cz = ccoord(x.z);
            for (std::int64_t dx = -1; dx <= 1; ++dx)
                for (std::int64_t dy = -1; dy <= 1; ++dy)
                    for (std::int64_t dz = -1; dz <= 1; ++dz)
                        cells.insert(::engine::detail::cell_key(cx + dx, cy + dy, cz + dz));
        }
        std::vector<std::uint8_t> reach(pos_.size(), 0);
        for (std::uint32_t v = 0; v < pos_.size(); ++v)
            reach[v] = cells.count(::engine::detail::cell_key(ccoord(pos_[v].x), ccoord(pos_[v].y), ccoord(pos_[v].z))) > 0;
        std::vector<std::uint32_t> near;
        for (std::uint32_t t = 0; t < tris_.size(); ++t)
            if (talive_[t] && (reach[tris_[t][0]] || reach[tris_[t][1]] || reach[tris_[t][2]]))
                near.push_back(t);
        if (near.empty())
            break;
        detail::TriangleBvh mesh_bvh;
        mesh_bvh.build(pos_, tris_, near);
        const double t_built = since(t_start);
        struct Want
        {
            double err;
            std::uint32_t b, t, patch, i;
        };
        std::vector<Want> wants;
        std::uint32_t hint = 0;
        for (std::size_t n = 0; n < pending.size(); ++n)
        {
            if ((n & 1023u) == 0)
                prog_.throw_if_stopped();
            const std::uint32_t i = pending[n];
            const Vec3& x = bg_.positions[cand[i]];
            if (mesh_bvh.any_within(x, want_err * want_err, &hint))
                continue;
            const detail::ClosestHit hit = mesh_bvh.closest(x);
            if (hit.facet != invalid_id)
                wants.push_back({std::sqrt(hit.distance2), cand[i], hit.facet, cand_patch[i], i});
        }
        pending.clear();
        std::sort(wants.begin(), wants.end(), [](const Want& p, const Want& q) { return p.err > q.err || (p.err == q.err && p.b < q.b); });
        const double t_wants = since(t_start);
        std::vector<std::uint8_t> busy(pos_.size(), 0);
        bool deferred = false;
        std::size_t made = 0;
        for (const Want& w : wants)
        {
            const Tri T = tris_[w.t];
            if (!talive_[w.t] || tpatch_[w.t] != w.patch)
            {
                if (insert_debug_)
                    std::fprintf(stderr, "insert b %u err %.4g: nearest triangle %u on patch %u, not %u\n", w.b, w.err, w.t,
                                 tpatch_[w.t], w.patch);
                continue;
            }
            if (busy[T[0]] || busy[T[1]] || busy[T[2]])
            {
                deferred = true;
                pending.push_back(w.i);
                continue;
            }
            const Vec3& x = bg_.positions[w.b];
            // The vertex must face like the triangle (not the other side of a thin fold) and lie
            // near it against its size.
            double lmax = 0.0;
            for (int k = 0; k < 3; ++k)
                lmax = std::max(lmax, glm::length(pos_[T[(k + 1) % 3]] - pos_[T[k]]));
            if (glm::dot(corner_normal(w.b, w.patch), tref_[w.t]) < 0.5 || w.err > 0.25 * lmax)
            {
                if (insert_debug_)
                    std::fprintf(stderr, "insert b %u (%.6g %.6g %.6g) err %.4g: facing %.3f, err/edge %.3f\n", w.b, x.x, x.y, x.z,
                                 w.err, glm::dot(corner_normal(w.b, w.patch), tref_[w.t]), w.err / lmax);
                continue;
            }
            double bu, bv, bw;
            detail::closest_on_triangle(x, pos_[T[0]], pos_[T[1]], pos_[T[2]], bu, bv, bw);
            const double wt[3] = {bu, bv, bw};
            const int i_min = wt[0] <= wt[1] && wt[0] <= wt[2] ? 0 : wt[1] <= wt[2] ? 1 : 2;
            // The face itself, and the edge opposite the smallest weight when x is near it.
            int best_edge = -2;
            double best = 2.0;
            for (const int edge : {-1, (i_min + 1) % 3})
            {
                if (edge >= 0 && wt[i_min] > 0.3)
                    continue;
                const double q = try_insert(w.b, w.t, edge, w.err, strict, false);
                if (q < best)
                    best = q, best_edge = edge;
            }
            if (best_edge == -2)
                continue;
            if (!(try_insert(w.b, w.t, best_edge, w.err, strict, true) < 2.0))
                continue; // (cannot happen: the same try as above)
            busy.resize(pos_.size(), 0);
            for (const std::uint32_t u : insert_ring_)
                for (const std::uint32_t v : tris_[u])
                    busy[v] = 1;
            ++made;
        }
        done += made;
        if (insert_debug_)
            std::fprintf(stderr, "insert pass (%s) round %d: %zu candidates, %zu wanted, %zu inserted%s, %.3f s (tree %.3f, wants %.3f)\n",
                         strict ? "strict" : "first", round, cand.size(), wants.size(), made, deferred ? ", some deferred" : "",
                         since(t_start), t_built, t_wants);
        if (!deferred || made == 0)
            break;
    }
    return done;
}

void Mesher::quality_stats(const char* when) const
{
    // SURFMEND_MESHER_QSTAT: what the triangles below 30° are made of (kinds of their corners,
    // feature edges, valences), to see which improvement operation could reach them.
    const double bad = 30.0 * 3.14159265358979323846 / 180.0;
    std::vector<std::uint32_t> val(pos_.size(), 0);
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
        if (talive_[t])
            for (const std::uint32_t v : tris_[t])
                ++val[v];
    std::size_t n = 0, below15 = 0, by_fixed[4] = {0, 0, 0, 0}, with_feature = 0, short_fixed = 0, by_val[4] = {0, 0, 0, 0};
    std::size_t needle = 0, cap = 0;
    for (std::uint32_t t = 0; t < tris_.size(); ++t)
    {
        if (!talive_[t])
            continue;
        const Tri& T = tris_[t];
        const double m = min_angle(pos_[T[0]], pos_[T[1]], pos_[T[2]]);
        if (m >= bad)
            continue;
        ++n;
        below15 += m < bad / 2;
        int fixed = 0;
        std::uint32_t mv = 0;
        bool feat = false;
        double l[3];
        for (int k = 0; k < 3; ++k)
        {
            fixed += kind_[T[k]] != 0;
            mv = std::max(mv, val[T[k]]);
            feat = feat || feature_edges_.count(ukey(T[k], T[(k + 1) % 3]));
            l[k] = glm::length(pos_[T[(k + 1) % 3]] - pos_[T[k]]);
        }
        const int ks = static_cast<int>(std::min_element(l, l + 3) - l);
        short_fixed += opp_.size() > 3 * t + 2 && opp_[3 * t + static_cast<std::uint32_t>(ks)] == invalid_id;
        const double lmax = std::max({l[0], l[1], l[2]}), lmin = l[ks];
        const double mid = l[0] + l[1] + l[2] - lmax - lmin;
        needle += mid > 0.0 && lmin < 0.5 * mid; // one short edge
        cap += mid > 0.0 && lmin >= 0.5 * mid;   // a flat obtuse triangle
        ++by_fixed[fixed];
        if ((std::getenv("SURFMEND_MESHER_QSTAT")[0] == '2' && fixed >= 2 && n % 10 == 0) || std::getenv("SURFMEND_MESHER_QSTAT")[0] == '3')
        {
            std::fprintf(stderr, "  bad %u patch %u min %.2f:", t, tpatch_[t], m * 180 / 3.14159265358979323846);
            for (int k = 0; k < 3; ++k)
            {
                const Vec3 e1 = pos_[T[(k + 1) % 3]] - pos_[T[k]], e2 = pos_[T[(k + 2) % 3]] - pos_[T[k]];
                const double ang = std::acos(std::clamp(glm::dot(e1, e2) / (glm::length(e1) * glm::length(e2)), -1.0, 1.0));
                std::fprintf(stderr, " [v%u k%d c%d ang %.1f val %u h %.3g edge->next %.3g%s]", T[k], kind_[T[k]],
                             kind_[T[k]] ? static_cast<int>(vcurve_[T[k]]) : -1, ang * 180 / 3.14159265358979323846, val[T[k]], vh_[T[k]], l[k],
                             feature_edges_.count(ukey(T[k], T[(k + 1) % 3])) ? " F" : "");
            }
            std::fprintf(stderr, "\n");
        }
        with_feature += feat;
        ++by_val[mv <= 7 ? 0 : mv == 8 ? 1 : mv == 9 ? 2 : 3];
    }
    std::fprintf(stderr,
                 "qstat %s: %zu triangles, %zu below 30 (%zu below 15); fixed corners 0/1/2/3: %zu/%zu/%zu/%zu; with a curve "
                 "edge %zu; shortest edge not swappable %zu; max valence <=7/8/9/>=10: %zu/%zu/%zu/%zu; needles %zu caps %zu\n",
                 when, tris_.size(), n, below15, by_fixed[0], by_fixed[1], by_fixed[2], by_fixed[3], with_feature, short_fixed,
                 by_val[0], by_val[1], by_val[2], by_val[3], needle, cap);
}

void Mesher::finish(MeshResult& out)
{
    // Drop unreferenced vertices (removed during recovery).
    std::vector<std::uint32_t> remap(pos_.size(), invalid_id);
    IndexedSoup& s = out.surface;
    for (Tri& t : tris_)
        for (std::uint32_t& v : t)
        {
            if (remap[v] == invalid_id)
            {
                remap[v] = static_cast<std::uint32_t>(s.positions.size());
                s.positions.push_back(pos_[v]);
                out.vertex_kind.push_back(kind_[v]);
                out.vertex_h.push_back(vh_[v]);
            }
            v = remap[v];
        }
    s.triangles = tris_;
    s.part.resize(tris_.size());
    s.source_facet = tsrc_;
    s.part_names = bg_.part_names;
    for (std::size_t t = 0; t < tris_.size(); ++t)
        s.part[t] = bg_.part_of(pf_[pf_off_[tpatch_[t]]]);
    out.patch_of_facet = tpatch_;
    for (const std::uint64_t k : feature_edges_)
    {
        const std::uint32_t a = remap[static_cast<std::uint32_t>(k >> 32)];
        const std::uint32_t b = remap[static_cast<std::uint32_t>(k & 0xffffffffu)];
        if (a != invalid_id && b != invalid_id)
            out.feature_edges.push_back({std::min(a, b), std::max(a, b)});
    }
    std::sort(out.feature_edges.begin(), out.feature_edges.end());
    for (std::uint32_t& v : stuck_.ids)
        v = remap[v];
    stuck_.ids.erase(std::remove(stuck_.ids.begin(), stuck_.ids.end(), invalid_id), stuck_.ids.end());
    if (stuck_.ids.size() % 2)
        stuck_.ids.clear();
    report_.flagged.push_back(std::move(stuck_));
    for (std::uint32_t& v : budget_.ids)
        v = v < remap.size() ? remap[v] : invalid_id;
    {
        // Keep whole pairs whose both ends survived.
        std::vector<std::uint32_t> kept;
        for (std::size_t i = 0; i + 1 < budget_.ids.size(); i += 2)
            if (budget_.ids[i] != invalid_id && budget_.ids[i + 1] != invalid_id)
            {
                kept.push_back(budget_.ids[i]);
                kept.push_back(budget_.ids[i + 1]);
            }
        budget_.ids.swap(kept);
    }
    report_.flagged.push_back(std::move(budget_));
    report_.set_count("budget_exhausted_patches", static_cast<double>(budget_exhausted_));
    report_.flagged.push_back(std::move(fallback_));
    report_.set_count("recoveries", static_cast<double>(recoveries_));
    report_.set_count("recovery_stopped_patches", static_cast<double>(recovery_stopped_));
    report_.set_count("recovery_unchanged_patches", static_cast<double>(recovery_unchanged_));
    report_.set_count("curve_edges_not_followed", static_cast<double>(curve_edges_not_followed_));
    report_.set_count("recovery_rolled_back_patches", static_cast<double>(recovery_rolled_back_));
    report_.set_count("fallback_loops", static_cast<double>(fallback_loops_));
    report_.set_count("swaps", static_cast<double>(swaps_));
    report_.set_count("corner_chords_refused", static_cast<double>(corner_chords_refused_));
    report_.set_count("improvement_guard_tests", static_cast<double>(guard_tests_));
    report_.set_count("improvement_guard_refusals", static_cast<double>(guard_refused_));
    report_.set_count("splits", static_cast<double>(splits_));
    report_.set_count("smoothing_moves", static_cast<double>(smoothed_));
    report_.set_count("snapped_to_background_vertices", static_cast<double>(snapped_));
    report_.set_count("inserted_background_vertices", static_cast<double>(inserted_));
    report_.set_count("collapses", static_cast<double>(collapses_));
    report_.set_count("curve_splits", static_cast<double>(curve_splits_));
    report_.set_count("curve_slides", static_cast<double>(curve_slides_));
    report_.set_count("off_patch_tests", static_cast<double>(off_patch_tests_));
    report_.set_count("off_patch_refusals", static_cast<double>(off_patch_refused_));
    if (opt_.snapshot)
        opt_.snapshot->publish(s.positions, s.triangles);
}

// The mesh to float32, as a binary STL holds it (MeshOptions::round_to_float). Each vertex takes
// its nearest float unless that makes a triangle around it cross another or collapse; then one of
// the 26 floats around it that keeps its triangles clean (intersect::round_to_float; a needle
// left on the line of its opposite edge is split away, its slot taking the neighbour's patch).
// Only the vertices of triangles that cross or collapse at the nearest floats are looked at.
// Where no single vertex can be made clean so (two sheets closer than the float spacing: every
// node of both is off by up to half a spacing), a descent follows: each vertex of a triangle still
// bad takes, of the floats up to two spacings from its nearest one per axis (the 27 nearest
// first), the one with the fewest crossing or collapsed triangles around it, if strictly fewer
// than where it is; passes (at most 8, 4e7 exact tests) until none moves.
// Vertices whose triangles are bad in double too are left to the crossing retries. A vertex
// still bad keeps its nearest float: the file holds no double.
// Session 14: flaps lying back on their neighbour (thingi10k/96582's fins: sheets 1e-8 apart, far
// below the float spacing) are meshed clean in double (6 crossing pairs), and the plain rounding
// of every node made 293. A mesh that the nearest floats keep clean is rounded exactly as before.
// Returns true if it is (then it has no crossing pair: the caller need not check again).
// Vertices at one point in double (the nodes of a pinch's fans) are one vertex here: judged on
// the triangles by position and moved together. Before session 21 each fan touching the other
// at that point counted as a crossing, and the rounding moved one copy a float step away: a
// contact TetGen merges and then aborts on (pymeshfix/planar_mesh: three pinches so split).
bool round_mesh_to_float(MeshResult& cur, Progress& progress)
{
    auto& P = cur.surface.positions;
    const std::vector<Vec3> exact = P;
    const std::vector<std::uint32_t> cid = detail::canonical_ids(exact);
    const bool copies = detail::has_copies(cid);
    const std::vector<Tri> original = copies ? cur.surface.triangles : std::vector<Tri>{};
    std::vector<Tri> joined = copies ? detail::canonical_tris(cur.surface.triangles, cid) : std::vector<Tri>{};
    std::vector<Tri>& work = copies ? joined : cur.surface.triangles;
    const auto& T = work;
    // The needle splits kept (facet, neighbour whose patch it took): the only facets the
    // rounding changes.
    struct KeptSplit
    {
        std::uint32_t f, n, patch_before; // patch_before: f's patch before it took n's
    };
    std::vector<KeptSplit> kept_splits;
    std::size_t pinch_splits_undone = 0;
    // Back to the mesh's own ids and every copy at its class's position. A split facet's corners
    // are named by the ids of the two facets it came from (a corner at a pinch by the copy
    // those facets used); where that is not one id, the split is undone.
    auto finish_copies = [&]
    {
        if (!copies)
            return;
        std::vector<Tri> joined_out = work;
        cur.surface.triangles = original;
        for (const auto& [f, n, patch_before] : kept_splits)
        {
            bool ok = true;
            auto own = [&](std::uint32_t c)
            {
                std::uint32_t found = invalid_id;
                for (const Tri* t : {&original[f], &original[n]})
                    for (const std::uint32_t x : *t)
                        if (cid[x] == c)
                        {
                            if (found != invalid_id && found != x)
                                ok = false;
                            found = x;
                        }
                if (found == invalid_id)
                    ok = false;
                return found;
            };
            Tri a{}, b{};
            for (int k = 0; k < 3; ++k)
            {
                a[k] = own(joined_out[f][k]);
                b[k] = own(joined_out[n][k]);
            }
            if (ok)
            {
                cur.surface.triangles[f] = a;
                cur.surface.triangles[n] = b;
            }
            else
            {
                if (f < cur.patch_of_facet.size())
                    cur.patch_of_facet[f] = patch_before;
                ++pinch_splits_undone;
            }
        }
        for (std::uint32_t v = 0; v < P.size(); ++v)
            P[v] = P[cid[v]];
        cur.report.set_count("float_rounding_pinch_splits_undone", static_cast<double>(pinch_splits_undone));
    };
    // Through intersect::float_value (a volatile float): GCC 12 at -O3 folds the plain
    // double(float(x)) on glm vectors into x, and the rounding silently did nothing.
    auto nearest = [](const Vec3& x)
    { return Vec3(intersect::float_value(x.x), intersect::float_value(x.y), intersect::float_value(x.z)); };
    for (Vec3& p : P)
        p = nearest(p);
    // Clean at the nearest floats (every mesh the yardstick passes): that is the result.
    std::vector<char> movable(P.size(), 0);
    std::size_t bad_nearest = 0;
    {
        std::vector<char> bad(T.size(), 0);
        for (const auto& [a, b] : intersect::self_intersections(P, T))
            bad[a] = bad[b] = 1;
        for (std::uint32_t f = 0; f < T.size(); ++f)
        {
            if (!bad[f] && !intersect::degenerate(P, T[f]))
                continue;
            ++bad_nearest;
            for (const std::uint32_t v : T[f])
                movable[v] = 1;
        }
    }
    cur.report.set_count("float_rounding_bad_nearest", static_cast<double>(bad_nearest));
    if (bad_nearest == 0)
    {
        finish_copies();
        return true;
    }
    for (std::size_t v = 0; v < P.size(); ++v)
        if (movable[v])
            P[v] = exact[v];
    const std::vector<Tri> before = T;
    const intersect::RoundingOutcome r = intersect::round_to_float(P, work, movable, true, progress);
    for (const std::uint32_t v : r.kept_double)
        P[v] = nearest(P[v]);
    // A needle split whose new edge (between its two pieces) is an edge of the mesh already would
    // make it non-manifold: that split is undone (the needle stays, as before).
    std::size_t splits_undone = 0;
    if (!r.took_attributes_of.empty())
    {
        std::unordered_map<std::uint64_t, std::uint32_t> uses;
        for (const Tri& t : T)
            for (int k = 0; k < 3; ++k)
                ++uses[ukey(t[k], t[(k + 1) % 3])];
        for (const auto& [f, n] : r.took_attributes_of)
        {
            bool ok = f < T.size() && n < T.size();
            for (int k = 0; ok && k < 3; ++k)
                ok = uses[ukey(T[f][k], T[f][(k + 1) % 3])] <= 2;
            if (ok)
            {
                const std::uint32_t patch_before = f < cur.patch_of_facet.size() ? cur.patch_of_facet[f] : 0;
                if (f < cur.patch_of_facet.size() && n < cur.patch_of_facet.size())
                    cur.patch_of_facet[f] = cur.patch_of_facet[n];
                kept_splits.push_back({f, n, patch_before});
                continue;
            }
            if (f < T.size() && n < T.size())
            {
                work[f] = before[f];
                work[n] = before[n];
                ++splits_undone;
            }
        }
    }
    cur.report.set_count("float_rounding_needle_splits_undone", static_cast<double>(splits_undone));
    std::size_t descent_moves = 0, descent_passes = 0;
    std::uint64_t descent_tests = 0;
    if (!r.bad_facets.empty() && !T.empty())
    {
        // Facets bad in double (a crossing the front made): not the rounding's.
        std::vector<char> bad_double(T.size(), 0);
        {
            std::vector<char> subset(T.size(), 0);
            for (const std::uint32_t f : r.bad_facets)
                if (f < T.size())
                    subset[f] = 1;
            for (const auto& [a, b] : intersect::self_intersections(exact, T, &subset))
                bad_double[a] = bad_double[b] = 1;
        }
        std::vector<std::vector<std::uint32_t>> star(P.size());
        for (std::uint32_t f = 0; f < T.size(); ++f)
            for (const std::uint32_t v : T[f])
                star[v].push_back(f);
        // Boxes grown by a few float spacings (a vertex moves by at most one from its nearest
        // float), in a hash grid of cells the mean edge long.
        double mean_edge = 0.0, mag = 0.0;
        for (const Tri& t : T)
            for (int k = 0; k < 3; ++k)
                mean_edge += glm::length(P[t[k]] - P[t[(k + 1) % 3]]);
        mean_edge /= 3.0 * static_cast<double>(T.size());
        for (const Vec3& p : P)
            mag = std::max({mag, std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
        const double grow = 8.0 * 1.2e-7 * mag;
        const double cell = std::max(mean_edge, 16.0 * grow);
        struct Box
        {
            Vec3 lo, hi;
        };
        auto box_of = [&](std::uint32_t f)
        {
            Box b{P[T[f][0]], P[T[f][0]]};
            for (int k = 1; k < 3; ++k)
            {
                b.lo = glm::min(b.lo, P[T[f][k]]);
                b.hi = glm::max(b.hi, P[T[f][k]]);
            }
            b.lo -= Vec3(grow);
            b.hi += Vec3(grow);
            return b;
        };
        // Only the triangles near the bad ones go in the grid.
        std::vector<char> region(T.size(), 0);
        std::vector<std::uint32_t> suspects;
        for (const std::uint32_t f : r.bad_facets)
            if (f < T.size() && !bad_double[f])
                for (const std::uint32_t v : T[f])
                    suspects.push_back(v);
        std::sort(suspects.begin(), suspects.end());
        suspects.erase(std::unique(suspects.begin(), suspects.end()), suspects.end());
        Vec3 rlo(std::numeric_limits<double>::max()), rhi(-std::numeric_limits<double>::max());
        for (const std::uint32_t v : suspects)
            for (const std::uint32_t f : star[v])
            {
                const Box b = box_of(f);
                rlo = glm::min(rlo, b.lo);
                rhi = glm::max(rhi, b.hi);
            }
        std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
        std::vector<Box> boxes(T.size());
        auto cells = [&](const Box& b, auto&& fn)
        {
            const std::int64_t x0 = ::engine::detail::cell_floor(b.lo.x / cell),
                               x1 = ::engine::detail::cell_floor(b.hi.x / cell);
            const std::int64_t y0 = ::engine::detail::cell_floor(b.lo.y / cell),
                               y1 = ::engine::detail::cell_floor(b.hi.y / cell);
            const std::int64_t z0 = ::engine::detail::cell_floor(b.lo.z / cell),
                               z1 = ::engine::detail::cell_floor(b.hi.z / cell);
            if ((x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > 4096)
                return false;
            for (std::int64_t x = x0; x <= x1; ++x)
                for (std::int64_t y = y0; y <= y1; ++y)
                    for (std::int64_t z = z0; z <= z1; ++z)
                        fn(::engine::detail::cell_key(x, y, z));
            return true;
        };
        std::vector<std::uint32_t> big; // boxes over too many cells: checked against every query
        for (std::uint32_t f = 0; f < T.size(); ++f)
        {
            const Box b = box_of(f);
            boxes[f] = b;
            if (b.hi.x < rlo.x || b.lo.x > rhi.x || b.hi.y < rlo.y || b.lo.y > rhi.y || b.hi.z < rlo.z ||
                b.lo.z > rhi.z)
                continue;
            region[f] = 1;
            if (!cells(b, [&](std::uint64_t k) { grid[k].push_back(f); }))
                big.push_back(f);
        }
        std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> partners;
        auto partners_of = [&](std::uint32_t f) -> const std::vector<std::uint32_t>&
        {
            auto it = partners.find(f);
            if (it != partners.end())
                return it->second;
            std::vector<std::uint32_t> list;
            const Box& b = boxes[f];
            auto overlap = [&](std::uint32_t g)
            {
                const Box& c = boxes[g];
                return g != f && !(c.hi.x < b.lo.x || c.lo.x > b.hi.x || c.hi.y < b.lo.y || c.lo.y > b.hi.y ||
                                   c.hi.z < b.lo.z || c.lo.z > b.hi.z);
            };
            if (!cells(b, [&](std::uint64_t k)
                       {
                           const auto g = grid.find(k);
                           if (g != grid.end())
                               for (const std::uint32_t u : g->second)
                                   if (overlap(u))
                                       list.push_back(u);
                       }))
                for (std::uint32_t u = 0; u < T.size(); ++u)
                    if (region[u] && overlap(u))
                        list.push_back(u);
            for (const std::uint32_t u : big)
                if (overlap(u))
                    list.push_back(u);
            std::sort(list.begin(), list.end());
            list.erase(std::unique(list.begin(), list.end()), list.end());
            return partners.emplace(f, std::move(list)).first->second;
        };
        constexpr std::uint64_t kMaxTests = 40'000'000;
        auto star_bad = [&](std::uint32_t v, std::size_t stop_at)
        {
            std::size_t n = 0;
            for (const std::uint32_t f : star[v])
            {
                if (intersect::degenerate(P, T[f]))
                    n += 4;
                for (const std::uint32_t g : partners_of(f))
                {
                    ++descent_tests;
                    if (!intersect::degenerate(P, T[g]) && intersect::triangles_cross(P, T[f], T[g]))
                        ++n;
                }
                if (n >= stop_at)
                    return n;
            }
            return n;
        };
        for (int pass = 0; pass < 8 && descent_tests < kMaxTests; ++pass)
        {
            ++descent_passes;
            std::size_t moved = 0;
            for (const std::uint32_t v : suspects)
            {
                if (descent_tests >= kMaxTests)
                    break;
                const std::size_t now = star_bad(v, std::numeric_limits<std::size_t>::max());
                if (now == 0)
                    continue;
                // The floats 0, 1 and 2 spacings from the nearest one per axis: the 27 within
                // one spacing first, the 98 farther only where those leave the star bad.
                double c[3][5];
                for (int k = 0; k < 3; ++k)
                {
                    const float f = static_cast<float>(intersect::float_value(exact[v][k]));
                    c[k][2] = f;
                    c[k][1] = std::nextafter(f, -std::numeric_limits<float>::infinity());
                    c[k][0] = std::nextafter(static_cast<float>(c[k][1]), -std::numeric_limits<float>::infinity());
                    c[k][3] = std::nextafter(f, std::numeric_limits<float>::infinity());
                    c[k][4] = std::nextafter(static_cast<float>(c[k][3]), std::numeric_limits<float>::infinity());
                }
                const Vec3 here = P[v];
                Vec3 best_p = here;
                std::size_t best = now;
                for (int ring = 1; ring <= 2 && best > 0; ++ring)
                    for (int m = 0; m < 125 && best > 0; ++m)
                    {
                        const int i = m % 5, j = (m / 5) % 5, l = m / 25;
                        const int far = std::max({std::abs(i - 2), std::abs(j - 2), std::abs(l - 2)});
                        if (far != ring && !(ring == 1 && far == 0))
                            continue;
                        const Vec3 o{c[0][i], c[1][j], c[2][l]};
                        if (o == here)
                            continue;
                        P[v] = o;
                        const std::size_t n = star_bad(v, best);
                        if (n < best)
                        {
                            best = n;
                            best_p = o;
                        }
                    }
                P[v] = best_p;
                if (best < now)
                    ++moved;
            }
            descent_moves += moved;
            progress.throw_if_stopped();
            if (moved == 0)
                break;
        }
    }
    cur.report.set_count("float_rounding_snapped_elsewhere", static_cast<double>(r.snapped_elsewhere));
    cur.report.set_count("float_rounding_not_clean", static_cast<double>(r.kept_double.size()));
    cur.report.set_count("float_rounding_needles_split", static_cast<double>(r.needles_split));
    cur.report.set_count("float_rounding_bad_facets", static_cast<double>(r.bad_facets.size()));
    cur.report.set_count("float_rounding_descent_moves", static_cast<double>(descent_moves));
    cur.report.set_count("float_rounding_descent_passes", static_cast<double>(descent_passes));
    cur.report.set_count("float_rounding_descent_tests", static_cast<double>(descent_tests));
    finish_copies();
    return false;
}

// Triangles the size field asks for, on the low side (a limit must not refuse a real job): each
// facet's area over that of an equilateral triangle of the largest size at its corners (the
// smallest overstates 8 times on a box whose crease sizes reach across its big facets), plus
// one per curve node (feature edge length / size), so a surface of no area with long curves
// counts too. Not finite when a size is 0 or NaN.
double expected_output_triangles(const IndexedSoup& bg, const Features& features, const SizeField& size)
{
    const double hfloor = std::max(size.h_min, 1e-300);
    auto h_at = [&](std::uint32_t v)
    { return v < size.vertex_h.size() ? std::max(size.vertex_h[v], hfloor) : hfloor; };
    double expected = 0.0;
    for (const Tri& t : bg.triangles)
    {
        const double fa = 0.5 * glm::length(glm::cross(bg.positions[t[1]] - bg.positions[t[0]],
                                                       bg.positions[t[2]] - bg.positions[t[0]]));
        const double hf = std::max({h_at(t[0]), h_at(t[1]), h_at(t[2])});
        expected += fa / (0.4330127018922193 * hf * hf);
    }
    for (std::uint32_t e = 0; e < features.edges.size() && e < features.feature.size(); ++e)
        if (features.feature[e])
        {
            const auto& ed = features.edges.edges[e];
            expected += glm::length(bg.positions[ed.v1] - bg.positions[ed.v0]) / std::max(h_at(ed.v0), h_at(ed.v1));
        }
    return expected;
}

MeshResult run(const IndexedSoup& bg, Features features, const MeshOptions& options,
               Progress& progress)
{
    const auto t_all = Clock::now();
    for (const Tri& t : bg.triangles)
        for (const std::uint32_t v : t)
            if (v >= bg.positions.size())
                throw InvalidInput("mesh_surface: a triangle refers to a missing vertex");
    MeshResult out;
    out.report.stage = "advancing_front";
    out.features = std::move(features);
    out.report.set_count("seconds_features", out.features.report.seconds);
    auto t = Clock::now();
    const VertexIncidence incidence = build_vertex_incidence(bg.triangles, bg.vertex_count());
    out.size = compute_size_field(bg, out.features, incidence, options.size, progress);
    out.report.set_count("seconds_size_field", since(t));
    if (bg.facet_count() == 0)
        return out;
    const double expected = expected_output_triangles(bg, out.features, out.size);
    out.report.set_count("expected_triangles", expected);
    if (options.max_triangles > 0.0 && !(expected <= options.max_triangles))
    {
        std::ostringstream msg;
        msg << "mesh_surface: the sizes (down to " << out.size.h_min << " on a model of diagonal "
            << bounding_box(bg.positions).diagonal() << ") ask for about " << std::setprecision(3) << expected
            << " triangles, more than the limit of " << options.max_triangles
            << "; give a larger size or raise the limit (--max-triangles)";
        throw InvalidInput(msg.str());
    }
    // Mesh; where triangles cross (two patches close together, a fold of a fill), mesh again
    // with smaller sizes around the crossings, at most crossing_retries times, and keep the
    // round with the fewest defects (crossing pairs + edges not shared by exactly two
    // triangles). The first round is what a run without retries gives.
    Refinement refine;
    const int rounds = 1 + std::max(0, options.crossing_retries);
    std::size_t best_score = 0, first_pairs = 0, first_folds = 0, best_folds = 0;
    int best_round = -1, rounds_run = 0, timed_out = 0;
    double first_seconds = 0.0;
    std::uint64_t first_checks = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> best_pairs; // of the kept round, when checked
    const double floor_h = 0.25 * std::max(out.size.h_min, 1e-300);
    const auto base_counts = out.report.counts;
    // The round's mesh becomes the result (the features and size field stay out's own).
    auto take = [&out](MeshResult& cur)
    {
        std::swap(cur.surface, out.surface);
        std::swap(cur.patch_of_facet, out.patch_of_facet);
        std::swap(cur.vertex_kind, out.vertex_kind);
        std::swap(cur.vertex_h, out.vertex_h);
        std::swap(cur.feature_edges, out.feature_edges);
        std::swap(cur.report, out.report);
    };
    for (int round = 0; round < rounds; ++round)
    {
        MeshResult cur;
        bool clean_rounded = false; // no crossing pair at the nearest floats (checked there)
        cur.report.stage = out.report.stage;
        cur.report.counts = base_counts;
        t = Clock::now();
        const double round_cpu_start = thread_cpu_seconds();
        // A retry may make twice the first round's stop checks (at least kMinRetryChecks
        // more; ~800 checks are a second of CPU here): smaller sizes where a front was stuck
        // can make the last-resort fills far slower, and the best result so far stands. Per
        // second, retries make more checks than a first round (73338: 1.45 times the checks
        // for 1.17 times the CPU), hence twice, not the 1.5 times the CPU-time budget allowed.
        // The CPU-time net (4 times the first round's, + 2 s) only stops a round the checks
        // do not see.
        constexpr std::uint64_t kMinRetryChecks = 500;
        const std::uint64_t max_checks = round == 0 ? 0 : first_checks + std::max(first_checks, kMinRetryChecks);
        const double cpu_deadline =
            round == 0 ? std::numeric_limits<double>::infinity() : round_cpu_start + 4.0 * first_seconds + 2.0;
        RoundProgress round_progress(progress, max_checks, cpu_deadline);
        try
        {
            Mesher m(bg, out.features, out.size, incidence, options, round_progress, cur.report);
            m.set_refinement(round > 0 ? &refine : nullptr);
            m.setup();
            m.discretize_curves();
            cur.report.set_count("seconds_curves", since(t));
            t = Clock::now();
            m.mesh_patches();
            cur.report.set_count("seconds_fronts", since(t));
            t = Clock::now();
            m.improve();
            cur.report.set_count("seconds_improvement", since(t));
            m.finish(cur);
            if (options.round_to_float && options.round_to_float_search)
                clean_rounded = round_mesh_to_float(cur, round_progress);
            else if (options.round_to_float)
                // Through intersect::float_value (a volatile float): GCC 12 at -O3 folds the plain
                // double(float(x)) on glm vectors into x, and the rounding silently did nothing.
                for (Vec3& p : cur.surface.positions)
                    p = Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
        }
        catch (const Cancelled&)
        {
            if (round == 0 || progress.stop_requested())
                throw;
            ++timed_out;
            break;
        }
        if (round == 0)
        {
            first_seconds = thread_cpu_seconds() - round_cpu_start;
            first_checks = round_progress.checks();
        }
        if (std::getenv("SURFMEND_MESHER_TRACE"))
            std::fprintf(stderr, "round %d: %llu stop checks, %.3f s CPU\n", round,
                         static_cast<unsigned long long>(round_progress.checks()), thread_cpu_seconds() - round_cpu_start);
        ++rounds_run;
        if (rounds == 1)
        {
            best_round = 0;
            take(cur);
            break;
        }
        t = Clock::now();
        // By position: the fans of a pinch (one node per fan at one point) only touch there.
        const auto crossing = clean_rounded ? std::vector<std::pair<std::uint32_t, std::uint32_t>>{}
                                            : detail::crossings_by_position(cur.surface.positions, cur.surface.triangles);
        // Folds count as crossings: TetGen refuses both.
        const EdgeDefects edge = edge_defects(cur.surface.positions, cur.surface.triangles, nullptr, kMaxFoldDegrees);
        const auto& folds = edge.folds;
        auto pairs = crossing;
        pairs.insert(pairs.end(), folds.begin(), folds.end());
        const std::size_t bad_edges = edge.not_two;
        const std::size_t score = pairs.size() + bad_edges;
        const std::size_t made_tris = cur.surface.triangles.size();
        if (round == 0)
        {
            first_pairs = crossing.size();
            first_folds = folds.size();
        }
        cur.report.set_count("seconds_crossing_check", since(t));
        const bool better = best_round < 0 || score < best_score;
        if (better)
        {
            best_round = round;
            best_score = score;
            best_pairs = crossing;
            best_folds = folds.size();
            take(cur);
        }
        // Crossings everywhere (more than 2 % of the triangles) are not a matter of size: the
        // surface folds or the fronts ran over each other, and meshing again will not help.
        const double many = std::max(64.0, 0.02 * static_cast<double>(made_tris));
        if (pairs.empty() || round + 1 == rounds || static_cast<double>(pairs.size()) > many)
            break;
        // Spots for the next round: half the size the pair was meshed with (the smaller of its
        // longest edge and its nodes' target size), over a plateau as wide as that edge.
        const MeshResult& made = better ? out : cur;
        const auto& P = made.surface.positions;
        const auto& T = made.surface.triangles;
        for (const auto& [ta, tb] : pairs)
        {
            double len = 0.0, hsum = 0.0;
            for (const std::uint32_t f : {ta, tb})
                for (int k = 0; k < 3; ++k)
                {
                    len = std::max(len, glm::length(P[T[f][k]] - P[T[f][(k + 1) % 3]]));
                    hsum += made.vertex_h[T[f][k]];
                }
            // The first retry halves the pair's longest edge; the second also the target size
            // there (a pair of short-edged triangles in a coarse field: a knife edge).
            const double h_spot = std::max(0.5 * (round == 0 ? len : std::min(len, hsum / 6.0)), floor_h);
            for (const std::uint32_t f : {ta, tb})
                refine.add((P[T[f][0]] + P[T[f][1]] + P[T[f][2]]) / 3.0, h_spot, len);
        }
        refine.build(out.size.h_max > 0.0 ? out.size.h_max : out.size.h, options.size.gradation);
    }
    // Crossings left in the kept round: a local pass moves interior vertices onto the
    // background and swaps interior edges around them, each change checked exactly.
    // Not where crossings are everywhere (more than the retries' 2 %): the surface itself
    // folds there (trimesh/soup.stl: 66 k pairs, the pass ran past the yardstick's timeout).
    const double many_pairs = std::max(64.0, 0.02 * static_cast<double>(out.surface.triangles.size()));
    if (rounds > 1 && !best_pairs.empty() && static_cast<double>(best_pairs.size()) <= many_pairs && options.untangle)
    {
        t = Clock::now();
        detail::UntangleInput ui;
        ui.positions = &out.surface.positions;
        ui.triangles = &out.surface.triangles;
        ui.patch_of_facet = &out.patch_of_facet;
        ui.vertex_kind = &out.vertex_kind;
        ui.feature_edges = &out.feature_edges;
        ui.background = &bg;
        ui.background_patch = &out.features.patch_of_facet;
        ui.round_to_float = options.round_to_float;
        const detail::UntangleResult u = detail::untangle(ui, best_pairs);
        if (u.moves + u.swaps > 0)
        {
            best_pairs = detail::crossings_by_position(out.surface.positions, out.surface.triangles);
            best_folds =
                edge_defects(out.surface.positions, out.surface.triangles, nullptr, kMaxFoldDegrees).folds.size();
        }
        out.report.set_count("untangle_pairs_before", static_cast<double>(u.pairs_before));
        out.report.set_count("untangle_moves", static_cast<double>(u.moves));
        out.report.set_count("untangle_swaps", static_cast<double>(u.swaps));
        out.report.set_count("seconds_untangle", since(t));
    }
    // Defects left after all that, on a clean background: remesh the background by local
    // operations each checked exactly (remesh.h), valid by construction.
    if (rounds > 1 && options.remesh_fallback)
    {
        // Folds alone do not call for it: TetGen accepts most of them (see folded_pairs
        // below), and a mesh the yardstick passes stays as it is.
        const EdgeDefects left = edge_defects(out.surface.positions, out.surface.triangles, nullptr, kMaxFoldDegrees);
        if (!best_pairs.empty() || left.not_two > 0)
        {
            t = Clock::now();
            const EdgeDefects bg_edges = edge_defects(bg.positions, bg.triangles, nullptr, kMaxFoldDegrees);
            // Folds of the background (a knife edge) are allowed: the result keeps them along
            // its feature edges, and may have no more than the background elsewhere (a fold
            // across a smooth edge of the background stays where no operation could undo it).
            // (remesh_surface checks the background for crossings itself and returns nothing
            // if it has any.)
            const bool bg_clean = bg_edges.not_two == 0;
            out.report.set_count("remesh_background_manifold", bg_clean ? 1.0 : 0.0);
            out.report.set_count("remesh_background_folds", static_cast<double>(bg_edges.folds.size()));
            if (bg_clean)
            {
                RemeshOptions ro = options.remesh;
                ro.round_to_float = options.round_to_float;
                RemeshResult r = remesh_surface(bg, out.features, out.size, ro, progress);
                const bool clean = r.report.count("crossing_pairs", 1) == 0 && r.report.count("not_two_edges", 1) == 0 &&
                                   r.report.count("folds_off_features", 1) <= static_cast<double>(bg_edges.folds.size()) &&
                                   r.surface.facet_count() > 0;
                out.report.set_count("remesh_seconds", since(t));
                out.report.set_count("remesh_triangles", static_cast<double>(r.surface.facet_count()));
                out.report.set_count("remesh_crossing_pairs", r.report.count("crossing_pairs"));
                out.report.set_count("remesh_kept_double", r.report.count("kept_double"));
                out.report.set_count("remesh_refused_crossing", r.report.count("refused_crossing"));
                out.report.set_count("remesh_work", r.report.count("work"));
                out.report.set_count("remesh_candidates", r.report.count("candidates"));
                out.report.set_count("remesh_work_budget", r.report.count("work_budget"));
                out.report.set_count("remesh_triangle_slots", r.report.count("triangle_slots"));
                out.report.set_count("remesh_exhaustive_queries", r.report.count("exhaustive_queries"));
                out.report.set_count("remesh_expected_triangles", r.report.count("expected_triangles"));
                out.report.set_count("remesh_work_budget_exhausted", r.report.count("work_budget_exhausted"));
                out.report.set_count("remesh_triangle_cap_exhausted", r.report.count("triangle_cap_exhausted"));
                out.report.set_count("remesh_folds", r.report.count("folds"));
                out.report.set_count("remesh_folds_off_features", r.report.count("folds_off_features"));
                out.report.set_count("remesh_background_crossing_pairs", r.report.count("background_crossing_pairs"));
                if (clean)
                {
                    // Every warning so far is the front's (a stuck patch, a budget, a hole): it
                    // describes the mesh that is dropped, so it goes, and its count is kept. Left
                    // in, it made `surfmend-cli mesh` exit 1 on a clean remeshed surface.
                    const std::size_t front_warnings = out.report.warnings.size();
                    out.report.warnings.clear();
                    out.report.set_count("remesh_front_warnings_dropped", static_cast<double>(front_warnings));
                    char buf[260];
                    std::snprintf(buf, sizeof buf,
                                  "the advancing front left %zu crossing pairs, %zu folds and %zu edges not shared by "
                                  "two triangles (%zu warnings of its own); meshed by local remeshing instead",
                                  best_pairs.size(), left.folds.size(), left.not_two, front_warnings);
                    out.report.warnings.push_back(buf);
                    // The front's flagged sets name elements of the mesh that is dropped.
                    out.report.flagged.clear();
                    out.report.set_count("remesh_front_crossing_pairs", static_cast<double>(best_pairs.size()));
                    out.surface = std::move(r.surface);
                    out.patch_of_facet = std::move(r.patch_of_facet);
                    out.vertex_kind = std::move(r.vertex_kind);
                    out.vertex_h = std::move(r.vertex_h);
                    out.feature_edges = std::move(r.feature_edges);
                    best_pairs.clear();
                    best_folds = 0;
                }
                out.report.set_count("remesh_used", clean ? 1.0 : 0.0);
            }
        }
    }
    if (rounds > 1)
    {
        out.report.set_count("crossing_rounds", static_cast<double>(rounds_run));
        out.report.set_count("crossing_round_kept", static_cast<double>(best_round));
        out.report.set_count("crossing_pairs_first_round", static_cast<double>(first_pairs));
        out.report.set_count("folded_pairs_first_round", static_cast<double>(first_folds));
        out.report.set_count("folded_pairs", static_cast<double>(best_folds));
        out.report.set_count("refinement_spots", static_cast<double>(refine.size()));
        out.report.set_count("crossing_rounds_timed_out", static_cast<double>(timed_out));
        // Folds left are counted (folded_pairs), not warned about: TetGen stopped on
        // propellerTip's (1e-4°) but accepts thingi10k/375236 with 41 within 1°, and a warning
        // makes `surfmend-cli mesh` exit 1.
        // The viewer's live copy shows the kept round, not the last one tried.
        if (options.snapshot)
            options.snapshot->publish(out.surface.positions, out.surface.triangles);
    }
    const double total = since(t_all) + out.features.report.seconds;
    out.report.set_count("triangles", static_cast<double>(out.surface.facet_count()));
    out.report.set_count("vertices", static_cast<double>(out.surface.vertex_count()));
    out.report.set_count("seconds_meshing", total);
    out.report.set_count("triangles_per_second",
                         total > 0 ? static_cast<double>(out.surface.facet_count()) / total : 0.0);
    if (options.quality)
    {
        t = Clock::now();
        progress.begin_phase("quality", 0);
        QualityOptions q;
        q.vertex_h = &out.vertex_h;
        q.hausdorff = options.hausdorff;
        if (rounds > 1)
            q.known_self_intersections = &best_pairs;
        out.quality = evaluate_quality(out.surface, bg, q, progress);
        for (const auto& [name, value] : out.quality.report.counts)
            out.report.set_count("quality_" + name, value);
        for (const ElementSet& set : out.quality.report.flagged)
            out.report.flagged.push_back(set);
        out.report.set_count("seconds_quality", since(t));
        // Closed and manifold is not enough: triangles can cross each other (a volume mesher
        // refuses the surface), and a last-resort fill across a large loop can leave the
        // surface. Say so, so callers do not take such a mesh for a good one.
        if (out.quality.self_intersecting_pairs > 0)
            out.report.warnings.push_back(std::to_string(out.quality.self_intersecting_pairs) +
                                          " pairs of triangles intersect (see the self_intersecting facets): "
                                          "a volume mesher will refuse this surface");
        if (options.hausdorff && out.quality.hausdorff_relative > 0.01)
        {
            // Which side is far says where to look: mesh far from the input (a fill across a
            // loop), or input far from the mesh (a part the mesh cut off or left out).
            char buf[240];
            const bool mesh_far = out.quality.mesh_to_surface >= out.quality.surface_to_mesh;
            std::snprintf(buf, sizeof buf,
                          "the mesh leaves the input surface by %.2g %% of the diagonal (Hausdorff); %s",
                          100.0 * out.quality.hausdorff_relative,
                          mesh_far ? "see the fallback_fill facets"
                                   : "part of the input is farther than that from the mesh (cut off or left out)");
            out.report.warnings.push_back(buf);
        }
    }
    out.report.seconds = since(t_all) + out.features.report.seconds;
    return out;
}

} // namespace

MeshResult mesh_surface(const IndexedSoup& background, const MeshOptions& options, Progress& progress)
{
    Features f = detect_features(background, options.features, progress);
    return run(background, std::move(f), options, progress);
}

MeshResult mesh_surface(const IndexedSoup& background, const Features& features,
                        const MeshOptions& options, Progress& progress)
{
    if (features.patch_of_facet.size() != background.facet_count())
        throw InvalidInput("mesh_surface: the features do not belong to this surface");
    return run(background, features, options, progress);
}

} // namespace engine
