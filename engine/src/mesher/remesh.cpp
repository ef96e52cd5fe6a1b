#include "engine/mesher/remesh.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <unordered_map>

#include "engine/core/error.h"
#include "intersect/arrangement.h"
#include "detail/bvh.h"
#include "detail/by_position.h"
#include "core/detail/cell_index.h"

namespace engine {
namespace {

using Clock = std::chrono::steady_clock;
using detail::canonical_ids;
using detail::canonical_tris;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

inline std::uint64_t ukey(std::uint32_t a, std::uint32_t b)
{
    if (a > b)
        std::swap(a, b);
    return (static_cast<std::uint64_t>(a) << 32) | b;
}

// Smallest angle (degrees) of a triangle: the one opposite its shortest edge.
double min_angle(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double la = glm::length(b - c), lb = glm::length(c - a), lc = glm::length(a - b);
    double s = la, x = lb, y = lc;
    if (lb < s)
    {
        s = lb;
        x = la;
        y = lc;
    }
    if (lc < s)
    {
        s = lc;
        x = la;
        y = lb;
    }
    if (x <= 0.0 || y <= 0.0)
        return 0.0;
    const double cs = std::clamp((x * x + y * y - s * s) / (2.0 * x * y), -1.0, 1.0);
    return std::acos(cs) / kDeg;
}

Vec3 tri_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return glm::cross(b - a, c - a); }

// True if a + b is exact in double for every coordinate (TwoSum error zero): the midpoint is
// then exactly on the segment and a split changes no geometry.
bool exact_midpoint(const Vec3& a, const Vec3& b, Vec3& m)
{
    for (int i = 0; i < 3; ++i)
    {
        const double s = a[i] + b[i];
        const double bb = s - a[i];
        const double err = (a[i] - (s - bb)) + (b[i] - bb);
        if (err != 0.0 || !std::isfinite(s))
            return false;
        m[i] = 0.5 * s;
    }
    return true;
}

Vec3 to_float(const Vec3& p)
{
    return Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
}

bool is_float(const Vec3& p) { return to_float(p) == p; }


// A hierarchy of uniform grids of triangle boxes (cells 1, 4, 16, … times the finest): a
// triangle goes to the finest level where its box covers at most 64 cells, so a long triangle
// (a CAD facet before the first splits, a needle) costs a few cells at a coarser level, and a
// query looks at every level that holds any triangle.
class TriGrid
{
public:
    void reset(double cell, const Vec3& origin, std::size_t tris)
    {
        cell_ = cell;
        origin_ = origin;
        cells_.clear();
        huge_.clear();
        range_.assign(tris, {});
        level_.assign(tris, kAbsent);
        huge_pos_.assign(tris, 0);
        slot_at_.assign(tris, kNoBlock);
        slot_class_.assign(tris, 0);
        slots_.clear();
        for (auto& f : free_blocks_)
            f.clear();
        per_level_.fill(0);
    }
    template <class Box>
    void insert(std::uint32_t t, const Box& box)
    {
        assert(t >= level_.size() || level_[t] == kAbsent); // remove() first: one entry per cell
        if (t >= range_.size())
        {
            range_.resize(t + 1);
            level_.resize(t + 1, kAbsent);
            huge_pos_.resize(t + 1, 0);
            slot_at_.resize(t + 1, kNoBlock);
            slot_class_.resize(t + 1, 0);
        }
        auto& r = range_[t];
        for (int level = 0; level < kLevels; ++level)
        {
            cells_of(box.first, box.second, level, r);
            const std::int64_t n = count(r);
            if (n > kLarge)
                continue;
            level_[t] = static_cast<std::uint8_t>(level);
            ++per_level_[static_cast<std::size_t>(level)];
            std::uint32_t* slot = slots_of(t, static_cast<std::size_t>(n));
            for (int x = r[0]; x <= r[3]; ++x)
                for (int y = r[1]; y <= r[4]; ++y)
                    for (int z = r[2]; z <= r[5]; ++z)
                    {
                        auto& v = cells_[key(level, x, y, z)];
                        *slot++ = static_cast<std::uint32_t>(v.size());
                        v.push_back(t);
                    }
            return;
        }
        level_[t] = kHuge;
        huge_pos_[t] = static_cast<std::uint32_t>(huge_.size());
        huge_.push_back(t);
    }
    void remove(std::uint32_t t)
    {
        if (t >= level_.size() || level_[t] == kAbsent)
            return;
        if (level_[t] == kHuge)
        {
            const std::uint32_t at = huge_pos_[t];
            huge_[at] = huge_.back();
            huge_pos_[huge_[at]] = at;
            huge_.pop_back();
        }
        else
        {
            // Swap with the back of each cell, as a search for t would, but at the slot
            // insert() recorded; the triangle moved into it (same level, so its range holds
            // this cell) gets its slot for this cell updated.
            const int level = level_[t];
            --per_level_[static_cast<std::size_t>(level)];
            const auto& r = range_[t];
            const std::uint32_t* slot = slots_.data() + slot_at_[t];
            for (int x = r[0]; x <= r[3]; ++x)
                for (int y = r[1]; y <= r[4]; ++y)
                    for (int z = r[2]; z <= r[5]; ++z)
                    {
                        const std::uint32_t at = *slot++;
                        auto c = cells_.find(key(level, x, y, z));
                        assert(c != cells_.end() && at < c->second.size() && c->second[at] == t);
                        auto& v = c->second;
                        const std::uint32_t m = v.back();
                        v[at] = m;
                        v.pop_back();
                        if (m != t)
                            slots_[slot_at_[m] + slot_index(range_[m], x, y, z)] = at;
                    }
        }
        level_[t] = kAbsent;
    }
    //! Calls f(t) for every triangle whose cells meet the box (repeats possible); false if
    //! the box is too large to query by cells (the caller scans everything).
    template <class F>
    bool query(const Vec3& lo, const Vec3& hi, F&& f) const
    {
        std::array<int, 6> r;
        for (int level = 0; level < kLevels; ++level)
        {
            if (per_level_[static_cast<std::size_t>(level)] == 0)
                continue;
            cells_of(lo, hi, level, r);
            if (count(r) > kQueryCells)
                return false;
        }
        for (int level = 0; level < kLevels; ++level)
        {
            if (per_level_[static_cast<std::size_t>(level)] == 0)
                continue;
            cells_of(lo, hi, level, r);
            for (int x = r[0]; x <= r[3]; ++x)
                for (int y = r[1]; y <= r[4]; ++y)
                    for (int z = r[2]; z <= r[5]; ++z)
                    {
                        auto c = cells_.find(key(level, x, y, z));
                        if (c != cells_.end())
                            for (const std::uint32_t t : c->second)
                                f(t);
                    }
        }
        for (const std::uint32_t t : huge_)
            f(t);
        return true;
    }

private:
    static constexpr int kLevels = 8;
    static constexpr std::uint8_t kAbsent = 255, kHuge = 254;
    static constexpr std::int64_t kLarge = 64, kQueryCells = 4096;
    static constexpr std::uint32_t kNoBlock = 0xffffffffu;
    static constexpr std::size_t kClasses = 7; // blocks of 1, 2, 4, ... 64 slots (kLarge)
    static std::int64_t count(const std::array<int, 6>& r)
    {
        return std::int64_t(r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1);
    }
    // Index of cell (x, y, z) in the x-major order insert() walks range r in.
    static std::size_t slot_index(const std::array<int, 6>& r, int x, int y, int z)
    {
        const std::size_t ny = static_cast<std::size_t>(r[4] - r[1] + 1), nz = static_cast<std::size_t>(r[5] - r[2] + 1);
        return (static_cast<std::size_t>(x - r[0]) * ny + static_cast<std::size_t>(y - r[1])) * nz +
               static_cast<std::size_t>(z - r[2]);
    }
    // Triangle t's block of at least n slots (its own if large enough, else a free or new one
    // of the next power of two; the old one goes to its free list).
    std::uint32_t* slots_of(std::uint32_t t, std::size_t n)
    {
        std::size_t cls = 0;
        while ((std::size_t{1} << cls) < n)
            ++cls;
        if (slot_at_[t] == kNoBlock || slot_class_[t] < cls)
        {
            if (slot_at_[t] != kNoBlock)
                free_blocks_[slot_class_[t]].push_back(slot_at_[t]);
            auto& fl = free_blocks_[cls];
            if (!fl.empty())
            {
                slot_at_[t] = fl.back();
                fl.pop_back();
            }
            else
            {
                slot_at_[t] = static_cast<std::uint32_t>(slots_.size());
                slots_.resize(slots_.size() + (std::size_t{1} << cls));
            }
            slot_class_[t] = static_cast<std::uint8_t>(cls);
        }
        return slots_.data() + slot_at_[t];
    }
    void cells_of(const Vec3& lo, const Vec3& hi, int level, std::array<int, 6>& r) const
    {
        const double cell = cell_ * static_cast<double>(1 << (2 * level));
        for (int i = 0; i < 3; ++i)
        {
            const double a = std::floor((lo[i] - origin_[i]) / cell), b = std::floor((hi[i] - origin_[i]) / cell);
            r[i] = static_cast<int>(std::clamp(a, -524287.0, 524287.0));
            r[i + 3] = static_cast<int>(std::clamp(b, static_cast<double>(r[i]), 524287.0));
        }
    }
    static std::uint64_t key(int level, int x, int y, int z)
    {
        const auto u = [](int v) { return static_cast<std::uint64_t>(v + (1 << 19)) & 0xfffffu; };
        return (static_cast<std::uint64_t>(level) << 60) | (u(x) << 40) | (u(y) << 20) | u(z);
    }
    double cell_ = 1.0;
    Vec3 origin_{0.0};
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
    std::vector<std::uint32_t> huge_, huge_pos_;
    // Per triangle in the cells: its block in slots_ (kNoBlock = none yet), holding for each
    // of its cells, in slot_index() order, its position in that cell's vector; blocks are
    // kept across remove/insert and reused by size class.
    std::vector<std::uint32_t> slots_, slot_at_;
    std::vector<std::uint8_t> slot_class_;
    std::array<std::vector<std::uint32_t>, kClasses> free_blocks_;
    std::vector<std::array<int, 6>> range_;
    std::vector<std::uint8_t> level_;
    std::array<std::size_t, kLevels> per_level_{};
};

// The background's feature edges in a hash grid, for sliding curve nodes along their curve.
class SegmentGrid
{
public:
    void build(const std::vector<Vec3>& P, const Features& f, double cell)
    {
        cell_ = cell;
        for (std::size_t e = 0; e < f.edges.size(); ++e)
        {
            if (!f.is_feature(e) || f.curve_of_edge.empty() || f.curve_of_edge[e] == invalid_id)
                continue;
            const auto& ed = f.edges.edges[e];
            const auto id = static_cast<std::uint32_t>(seg_.size());
            seg_.push_back({P[ed.v0], P[ed.v1], f.curve_of_edge[e]});
            // Cells of points every half cell along the segment: a query looks one cell
            // around its point, so any segment point within half a cell is found.
            const double len = glm::length(P[ed.v1] - P[ed.v0]);
            const int n = 1 + static_cast<int>(std::ceil(2.0 * len / cell_));
            std::uint64_t last = ~0ull;
            for (int i = 0; i <= n; ++i)
            {
                const Vec3 x = P[ed.v0] + (P[ed.v1] - P[ed.v0]) * (static_cast<double>(i) / n);
                const std::uint64_t k = key(x);
                if (k != last)
                {
                    auto& c = cells_[k];
                    if (c.empty() || c.back() != id)
                        c.push_back(id);
                }
                last = k;
            }
        }
    }
    //! Closest point to q on curve `curve`, among segments within about half a cell.
    bool closest(const Vec3& q, std::uint32_t curve, Vec3& out) const
    {
        const int cx = coord(q.x), cy = coord(q.y), cz = coord(q.z);
        double best = 1e300;
        for (int x = cx - 1; x <= cx + 1; ++x)
            for (int y = cy - 1; y <= cy + 1; ++y)
                for (int z = cz - 1; z <= cz + 1; ++z)
                {
                    auto it = cells_.find(pack(x, y, z));
                    if (it == cells_.end())
                        continue;
                    for (const std::uint32_t id : it->second)
                    {
                        const Seg& sg = seg_[id];
                        if (sg.curve != curve)
                            continue;
                        const Vec3 d = sg.b - sg.a;
                        const double dd = glm::dot(d, d);
                        const double t = dd > 0.0 ? std::clamp(glm::dot(q - sg.a, d) / dd, 0.0, 1.0) : 0.0;
                        const Vec3 c = sg.a + t * d;
                        const double d2 = glm::dot(c - q, c - q);
                        if (d2 < best)
                        {
                            best = d2;
                            out = c;
                        }
                    }
                }
        return best < 1e300;
    }

private:
    struct Seg
    {
        Vec3 a, b;
        std::uint32_t curve;
    };
    int coord(double x) const { return ::engine::detail::cell_floor_int(x / cell_); }
    static std::uint64_t pack(int x, int y, int z)
    {
        const auto u = [](int v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1fffffu; };
        return (u(x) << 42) | (u(y) << 21) | u(z);
    }
    std::uint64_t key(const Vec3& p) const { return pack(coord(p.x), coord(p.y), coord(p.z)); }
    double cell_ = 1.0;
    std::vector<Seg> seg_;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

// How an operation may change the smallest angle of the triangles it touches.
enum class Rule
{
    keep_decent, // not below min(before, 15°): the main rounds
    improve,     // strictly above before
    // The clean-up (session 13): no more triangles below 30° than before, and either fewer
    // (the smallest angle not lower) or the smallest angle strictly above before. Plain
    // max-min let a move lift a fan's worst triangle while pushing a good one below 30°
    // (beetle.obj: more clean-up rounds ended with more triangles below 30°), and refused
    // every change in a fan whose smallest angle is a corner's input angle.
    improve_share,
    valid_only,  // any (the final rounding)
};

// Thrown when the remesher's work passes its budget (RemeshOptions::work_budget), or its
// splits their triangle cap (kTriangleCapFactor × the expected triangles + 65536).
struct WorkBudgetExhausted
{
};
constexpr double kTriangleCapFactor = 16.0;

class Remesher
{
public:
    Remesher(const IndexedSoup& bg, const Features& f, const SizeField& size, const RemeshOptions& o,
             Progress& progress)
        : bg_(bg), f_(f), size_(size), opt_(o), progress_(progress)
    {
    }
    void run(RemeshResult& out);
    //! The work counts (work, work_budget, exhaustive_queries, operations so far): finish() sets
    //! them, and remesh_surface when the budget stops the run before it.
    void count_work(StageReport& r) const
    {
        r.set_count("work", static_cast<double>(work_));
        r.set_count("work_budget", static_cast<double>(work_budget_));
        r.set_count("exhaustive_queries", static_cast<double>(exhaustive_));
        r.set_count("candidates", static_cast<double>(candidates_));
        r.set_count("triangle_slots", static_cast<double>(T_.size()));
        r.set_count("splits", static_cast<double>(splits_));
        r.set_count("collapses", static_cast<double>(collapses_));
        r.set_count("flips", static_cast<double>(flips_));
        r.set_count("moves", static_cast<double>(moves_));
        r.set_count("refused_crossing", static_cast<double>(refused_));
    }
    void set_work_budget(std::uint64_t n) { work_budget_ = n; }
    void set_triangle_cap(std::size_t n) { triangle_cap_ = n; }
    bool triangle_cap_hit() const { return triangle_cap_hit_; }

private:
    // --- mesh access
    void edge_tris(std::uint32_t a, std::uint32_t b, std::vector<std::uint32_t>& out) const
    {
        out.clear();
        for (const std::uint32_t t : vt_[a])
        {
            const Tri& x = T_[t];
            if (x[0] == b || x[1] == b || x[2] == b)
                out.push_back(t);
        }
    }
    // The distinct neighbours of v (unsorted).
    void ring(std::uint32_t v, std::vector<std::uint32_t>& out)
    {
        out.clear();
        if (vmark_.size() < P_.size())
            vmark_.resize(P_.size() + 1024, 0);
        const std::uint32_t s = ++vstamp_;
        for (const std::uint32_t t : vt_[v])
            for (const std::uint32_t w : T_[t])
                if (w != v && vmark_[w] != s)
                {
                    vmark_[w] = s;
                    out.push_back(w);
                }
    }
    bool has_edge(std::uint32_t a, std::uint32_t b) const
    {
        for (const std::uint32_t t : vt_[a])
            if (T_[t][0] == b || T_[t][1] == b || T_[t][2] == b)
                return true;
        return false;
    }
    Tri canon(const Tri& t) const { return {cid_[t[0]], cid_[t[1]], cid_[t[2]]}; }
    bool is_feature(std::uint32_t a, std::uint32_t b) const { return fe_.count(ukey(a, b)) != 0; }
    double target(std::uint32_t a, std::uint32_t b) const { return 0.5 * (vh_[a] + vh_[b]); }
    std::pair<Vec3, Vec3> box(const Tri& t) const
    {
        const Vec3 &a = P_[t[0]], &b = P_[t[1]], &c = P_[t[2]];
        return {glm::min(a, glm::min(b, c)), glm::max(a, glm::max(b, c))};
    }
    void tri_add(std::uint32_t t)
    {
        for (const std::uint32_t v : T_[t])
            vt_[v].push_back(t);
        if (grid_on_)
            grid_insert(t);
    }
    void vt_remove(std::uint32_t v, std::uint32_t t)
    {
        auto& l = vt_[v];
        auto it = std::find(l.begin(), l.end(), t);
        if (it != l.end())
        {
            *it = l.back();
            l.pop_back();
        }
    }
    void grid_update(std::uint32_t t)
    {
        if (!grid_on_)
            return;
        grid_.remove(t);
        if (talive_[t])
            grid_insert(t);
    }
    void grid_insert(std::uint32_t t)
    {
        if (tbox_.size() <= t)
            tbox_.resize(T_.size() + 1024);
        tbox_[t] = box(T_[t]);
        grid_.insert(t, tbox_[t]);
    }

    // --- checks
    // Stamps `ids` and `removed` in excl_ (the triangles a check leaves out); returns the stamp.
    std::uint32_t exclude(const std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& removed);
    // The new triangles (ids in `ids`, corners in `tris`; ids of removed triangles in
    // `removed`) cross no other triangle and no other new one.
    bool crossing_free(const std::vector<std::uint32_t>& ids, const std::vector<Tri>& tris,
                       const std::vector<std::uint32_t>& removed);
    // Not degenerate, normal turned by at most the limit against \p old (same index), and
    // the smallest angle as the rule asks against \p before_min.
    bool folds_ok(const std::vector<std::uint32_t>& ids, const std::vector<Tri>& tris,
                  const std::vector<std::uint32_t>& removed);
    bool shapes_ok(const std::vector<Tri>& tris, const std::vector<Vec3>& old_normals, double before_min,
                   Rule rule, double* after_min = nullptr, int before_below = 0) const;

    // --- operations
    bool split(std::uint32_t a, std::uint32_t b);
    bool collapse(std::uint32_t a, std::uint32_t b, Rule rule);
    bool flip(std::uint32_t a, std::uint32_t b, Rule rule);
    bool move(std::uint32_t v, const Vec3& q, Rule rule, double new_h);
    bool smooth_vertex(std::uint32_t v, Rule rule);
    //! A node inside one feature curve: its two neighbours on it and the curve (false for a
    //! node on no curve, at a curve's end or where curves meet).
    bool curve_neighbours(std::uint32_t v, std::uint32_t (&nb)[2], std::uint32_t& curve);
    bool slide_vertex(std::uint32_t v, Rule rule);
    bool optimize_vertex(std::uint32_t v);
    bool round_elsewhere(std::uint32_t v);
    bool move_group(const std::vector<std::uint32_t>& group, const Vec3& q);
    double fan_min_at(std::uint32_t v, const Vec3& q, int* below = nullptr);
    bool chord_ok(const Vec3& u, const Vec3& w, std::uint32_t curve) const;
    bool split_improves(std::uint32_t a, std::uint32_t b) const;

    // --- passes
    void collect_edges(std::vector<std::uint64_t>& edges) const;
    std::size_t split_pass();
    std::size_t collapse_pass();
    std::size_t flip_pass(Rule rule);
    std::size_t smooth_pass(Rule rule);
    std::size_t cleanup_pass();
    std::size_t round_pass();
    void build_grid();
    void finish(RemeshResult& out);

    const IndexedSoup& bg_;
    const Features& f_;
    const SizeField& size_;
    const RemeshOptions& opt_;
    Progress& progress_;

    std::vector<Vec3> P_;
    std::vector<std::uint32_t> cid_; // canonical_ids(); a new vertex is its own
    std::vector<char> pinched_;      // background vertices sharing their point with another
    std::vector<Tri> T_;
    std::vector<char> talive_;
    std::vector<std::uint32_t> tpatch_;
    std::vector<std::vector<std::uint32_t>> vt_;
    std::vector<std::uint8_t> kind_;
    std::vector<double> vh_;
    std::unordered_map<std::uint64_t, std::uint32_t> fe_; // feature edge -> curve id
    detail::TriangleBvh bvh_;
    TriGrid grid_;
    std::vector<std::pair<Vec3, Vec3>> tbox_; // per triangle in the grid: its box
    SegmentGrid curves_;
    double curve_cell_ = 1.0;
    bool grid_on_ = false;
    std::size_t grid_tris_ = 0; // triangles (T_.size()) when the grid was built
    std::vector<std::uint32_t> seen_, excl_, vmark_;
    // Boxes (grown by max_dev_) of the background's folded pairs: two triangles on an edge with
    // normals within 1° of opposite (see split()).
    TriGrid folds_;
    std::vector<std::pair<Vec3, Vec3>> fold_boxes_;
    std::size_t fold_count_ = 0, tight_splits_ = 0, tight_refusals_ = 0;
    void build_folds();
    bool near_fold(const std::vector<std::uint32_t>& tris) const;
    std::uint32_t vstamp_ = 0;
    std::uint32_t stamp_ = 0;
    double max_dev_ = 0.0, cos_turn_ = 0.0;
    double sec_[4] = {0, 0, 0, 0};
    std::size_t cleanup_splits_ = 0, split_budget_ = 0, split_hub_refusals_ = 0;
    static constexpr std::size_t kMaxValence = 48;
    std::size_t splits_ = 0, collapses_ = 0, flips_ = 0, moves_ = 0, refused_ = 0, exhaustive_ = 0;
    // Exact pair tests, exhaustive scans and queried triangles (at 1/16), against work_budget_
    // (RemeshOptions::work_budget).
    std::uint64_t work_ = 0, work_budget_ = 0;
    // Triangles the crossing checks' grid queries handed over (repeats included; exhaustive scans
    // not: they are charged by size); 16 cost one unit of work (carry: the remainder).
    std::uint64_t candidates_ = 0, candidate_carry_ = 0;
    // Triangles (T_.size(), dead ones included) the splits may make before the run stops as
    // if out of budget (0 = no cap); see split_pass().
    std::size_t triangle_cap_ = 0;
    bool triangle_cap_hit_ = false;
    void spend(std::uint64_t n)
    {
        work_ += n;
        if (work_budget_ > 0 && work_ > work_budget_)
        {
            if (std::getenv("SURFMEND_MESHER_TRACE"))
                std::fprintf(stderr, "remesh budget exhausted: splits %zu collapses %zu flips %zu moves %zu refused %zu tris %zu\n",
                             splits_, collapses_, flips_, moves_, refused_, T_.size());
            throw WorkBudgetExhausted{};
        }
    }
};

// Marks the triangles \p ids and \p removed with a new stamp in excl_ (sized with seen_ to the
// triangle list) and returns it: the triangles a check of the new ones leaves out.
std::uint32_t Remesher::exclude(const std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& removed)
{
    if (excl_.size() < T_.size())
    {
        seen_.resize(T_.size() + 1024, 0);
        excl_.resize(T_.size() + 1024, 0);
    }
    const std::uint32_t ex = ++stamp_;
    for (const std::uint32_t t : ids)
        excl_[t] = ex;
    for (const std::uint32_t t : removed)
        excl_[t] = ex;
    return ex;
}

bool Remesher::crossing_free(const std::vector<std::uint32_t>& ids, const std::vector<Tri>& tris,
                             const std::vector<std::uint32_t>& removed)
{
    const std::uint32_t ex = exclude(ids, removed);
    // One query over the union of the new triangles' boxes; each candidate is then tested
    // against the new triangles whose own box it meets.
    std::array<std::pair<Vec3, Vec3>, 32> boxes_small;
    std::vector<std::pair<Vec3, Vec3>> boxes_big;
    std::pair<Vec3, Vec3>* boxes = boxes_small.data();
    if (tris.size() > boxes_small.size())
    {
        boxes_big.resize(tris.size());
        boxes = boxes_big.data();
    }
    Vec3 ulo(1e300), uhi(-1e300);
    for (std::size_t i = 0; i < tris.size(); ++i)
    {
        boxes[i] = box(tris[i]);
        ulo = glm::min(ulo, boxes[i].first);
        uhi = glm::max(uhi, boxes[i].second);
    }
    const std::uint32_t s = ++stamp_;
    bool hit = false;
    std::uint64_t visited = 0;
    auto test = [&](std::uint32_t g)
    {
        ++visited;
        if (hit || excl_[g] == ex || seen_[g] == s || !talive_[g])
            return;
        seen_[g] = s;
        const auto& [glo, ghi] = grid_on_ ? tbox_[g] : box(T_[g]);
        if (glo.x > uhi.x || glo.y > uhi.y || glo.z > uhi.z || ghi.x < ulo.x || ghi.y < ulo.y || ghi.z < ulo.z)
            return;
        for (std::size_t i = 0; i < tris.size() && !hit; ++i)
        {
            const auto& [lo, hi] = boxes[i];
            if (glo.x > hi.x || glo.y > hi.y || glo.z > hi.z || ghi.x < lo.x || ghi.y < lo.y || ghi.z < lo.z)
                continue;
            spend(1);
            if (intersect::triangles_cross(P_, canon(tris[i]), canon(T_[g])))
                hit = true;
        }
    };
    const bool queried = grid_on_ && grid_.query(ulo, uhi, test);
    // Every triangle a query hands over costs a visit, like a triangle of an exhaustive scan:
    // on a needle the grid's cells (and its list of huge triangles) hand over thousands per
    // check, and only the exact tests were counted (the fuzz spike at h = 0.2 flipped for > 600 s).
    candidates_ += visited;
    candidate_carry_ += visited;
    spend(candidate_carry_ / 16);
    candidate_carry_ %= 16;
    if (!queried)
    {
        if (exhaustive_ < 20 && std::getenv("SURFMEND_MESHER_TRACE"))
            std::fprintf(stderr, "remesh exhaustive query: box %g %g %g, %zu triangles, grid %d\n", uhi.x - ulo.x,
                         uhi.y - ulo.y, uhi.z - ulo.z, T_.size(), int(grid_on_));
        ++exhaustive_;
        spend(T_.size() / 16 + 1);
        for (std::uint32_t g = 0; g < T_.size() && !hit; ++g)
            test(g);
    }
    if (hit)
    {
        ++refused_;
        return false;
    }
    for (std::size_t i = 0; i < tris.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            if (intersect::triangles_cross(P_, canon(tris[i]), canon(tris[j])))
            {
                ++refused_;
                return false;
            }
    return true;
}

bool Remesher::folds_ok(const std::vector<std::uint32_t>& ids, const std::vector<Tri>& tris,
                        const std::vector<std::uint32_t>& removed)
{
    // No new triangle lies back on a neighbour (normals within 1° of opposite): no crossing
    // test sees such a flap, TetGen stops on it. Feature edges too: a knife edge of the
    // background is split exactly (no check) and keeps its angle, nothing sharpens it.
    const std::uint32_t ex = exclude(ids, removed);
    const double c = std::cos(1.0 * kDeg);
    auto folded = [&](const Tri& x, const Tri& y)
    {
        const Vec3 n = tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]), m = tri_normal(P_[y[0]], P_[y[1]], P_[y[2]]);
        return glm::dot(n, m) < -c * glm::length(n) * glm::length(m);
    };
    auto has = [](const Tri& x, std::uint32_t v) { return x[0] == v || x[1] == v || x[2] == v; };
    for (std::size_t i = 0; i < tris.size(); ++i)
        for (int k = 0; k < 3; ++k)
        {
            const std::uint32_t u = tris[i][k], w = tris[i][(k + 1) % 3];
            for (std::size_t j = 0; j < tris.size(); ++j)
                if (j != i && has(tris[j], u) && has(tris[j], w) && folded(tris[i], tris[j]))
                    return false;
            for (const std::uint32_t g : vt_[u])
                if (excl_[g] != ex && talive_[g] && has(T_[g], w) && folded(tris[i], T_[g]))
                    return false;
        }
    return true;
}

bool Remesher::shapes_ok(const std::vector<Tri>& tris, const std::vector<Vec3>& old_normals, double before_min,
                         Rule rule, double* after_min, int before_below) const
{
    double mn = 180.0;
    int below = 0;
    for (std::size_t i = 0; i < tris.size(); ++i)
    {
        const Tri& t = tris[i];
        const Vec3 n = tri_normal(P_[t[0]], P_[t[1]], P_[t[2]]);
        const double ln = glm::length(n), lo = glm::length(old_normals[i]);
        if (!(ln > 0.0) || !(lo > 0.0))
            return false;
        const double c = glm::dot(n, old_normals[i]) / (ln * lo);
        if (c < (rule == Rule::valid_only ? 0.5 : cos_turn_))
            return false;
        const double ma = min_angle(P_[t[0]], P_[t[1]], P_[t[2]]);
        mn = std::min(mn, ma);
        below += ma < 30.0 ? 1 : 0;
        // Exact collinearity only where the double normal is too small to be sure.
        const double l2 = std::max({glm::dot(P_[t[1]] - P_[t[0]], P_[t[1]] - P_[t[0]]),
                                    glm::dot(P_[t[2]] - P_[t[1]], P_[t[2]] - P_[t[1]]),
                                    glm::dot(P_[t[0]] - P_[t[2]], P_[t[0]] - P_[t[2]])});
        if (ln * ln <= 1e-20 * l2 * l2 && intersect::degenerate(P_, t))
            return false;
    }
    if (after_min)
        *after_min = mn;
    switch (rule)
    {
    case Rule::keep_decent:
        return mn >= std::min(before_min, 15.0);
    case Rule::improve:
        return mn > before_min + 1e-6;
    case Rule::improve_share:
        return below <= before_below && (below < before_below ? mn >= before_min : mn > before_min + 1e-6);
    case Rule::valid_only:
        return mn > 0.0;
    }
    return false;
}

bool Remesher::split(std::uint32_t a, std::uint32_t b)
{
    std::vector<std::uint32_t> e;
    edge_tris(a, b, e);
    if (e.empty() || e.size() > 2)
        return false;
    // A split adds a triangle at each opposite vertex: not at a hub (a needle fan of the
    // background), whose list would grow with every split of its fan's far edges; the flips
    // between split sweeps thin such fans first.
    for (const std::uint32_t t : e)
        for (const std::uint32_t v : T_[t])
            if (v != a && v != b && vt_[v].size() >= kMaxValence)
            {
                ++split_hub_refusals_;
                return false;
            }
    Vec3 m;
    bool exact = exact_midpoint(P_[a], P_[b], m);
    if (!exact)
        m = 0.5 * (P_[a] + P_[b]);
    // By a fold of the background (a flap lying back on its neighbour, within an ulp of it) a
    // midpoint left double can find no clean float32 position later, and rounded anyway for
    // the file it crosses the flap (beetle.obj: 4 such nodes, 8 crossing pairs, the fallback
    // refused). There the split node is rounded at once and checked, or the edge stays.
    const bool tight = opt_.round_to_float && !is_float(m) && near_fold(e);
    if (tight)
    {
        m = to_float(m);
        exact = false;
        if (m == P_[a] || m == P_[b])
            return false;
    }
    const std::uint32_t n = static_cast<std::uint32_t>(P_.size());
    P_.push_back(m);
    cid_.push_back(n);
    vt_.emplace_back();
    const bool feat = is_feature(a, b);
    kind_.push_back(feat ? 1 : 0);
    vh_.push_back(0.5 * (vh_[a] + vh_[b]));
    std::vector<Tri> halves;
    for (const std::uint32_t t : e)
    {
        const Tri x = T_[t];
        int k = 0;
        while (!((x[k] == a && x[(k + 1) % 3] == b) || (x[k] == b && x[(k + 1) % 3] == a)))
            ++k;
        const std::uint32_t p = x[k], q = x[(k + 1) % 3], c = x[(k + 2) % 3];
        halves.push_back({p, n, c});
        halves.push_back({n, q, c});
    }
    if (!exact)
    {
        // Off the segment by rounding: the halves must not cross anything.
        bool ok = true;
        for (const Tri& t : halves)
            ok = ok && !intersect::degenerate(P_, t);
        if (!ok || !folds_ok(e, halves, {}) || !crossing_free(e, halves, {}))
        {
            tight_refusals_ += tight ? 1 : 0;
            P_.pop_back();
            cid_.pop_back();
            vt_.pop_back();
            kind_.pop_back();
            vh_.pop_back();
            return false;
        }
    }
    for (std::size_t i = 0; i < e.size(); ++i)
    {
        const std::uint32_t t = e[i];
        const Tri x = T_[t];
        for (const std::uint32_t v : x)
            vt_remove(v, t);
        T_[t] = halves[2 * i];
        for (const std::uint32_t v : T_[t])
            vt_[v].push_back(t);
        grid_update(t);
        const std::uint32_t u = static_cast<std::uint32_t>(T_.size());
        T_.push_back(halves[2 * i + 1]);
        talive_.push_back(1);
        tpatch_.push_back(tpatch_[t]);
        tri_add(u);
    }
    tight_splits_ += tight ? 1 : 0;
    if (feat)
    {
        const std::uint32_t curve = fe_[ukey(a, b)];
        fe_.erase(ukey(a, b));
        fe_[ukey(a, n)] = curve;
        fe_[ukey(n, b)] = curve;
    }
    ++splits_;
    return true;
}

bool Remesher::collapse(std::uint32_t a, std::uint32_t b, Rule rule)
{
    // a disappears into b.
    if (kind_[a] == 2)
        return false;
    const bool feat = is_feature(a, b);
    if (kind_[a] == 1)
    {
        if (!feat)
            return false;
        std::vector<std::uint32_t> r;
        ring(a, r);
        int nf = 0;
        std::uint32_t other = invalid_id;
        for (const std::uint32_t w : r)
            if (is_feature(a, w))
            {
                ++nf;
                if (w != b)
                    other = w;
            }
        if (nf != 2 || other == invalid_id)
            return false;
        // The new curve edge (b, other) must still follow the curve.
        const std::uint32_t curve = fe_.at(ukey(a, b));
        if (fe_.at(ukey(a, other)) != curve || !chord_ok(P_[b], P_[other], curve))
            return false;
    }
    else if (feat)
        return false;
    std::vector<std::uint32_t> e;
    edge_tris(a, b, e);
    if (e.size() != 2 && !(e.size() == 1 && feat))
        return false;
    std::vector<std::uint32_t> ra, rb;
    ring(b, rb);
    ring(a, ra); // vmark_ now holds a's ring
    const std::uint32_t sa = vstamp_;
    std::size_t common = 0;
    for (const std::uint32_t w : rb)
        if (vmark_[w] == sa)
        {
            ++common;
            if (vt_[w].size() <= 3)
                return false; // would be left with two triangles
        }
    if (common != e.size())
        return false; // link condition
    if (ra.size() < 3 || rb.size() < 3 || ra.size() + rb.size() <= 8)
        return false; // a tetrahedron or a tiny closed piece
    const double limit = opt_.split_ratio;
    std::vector<Tri> tris;
    std::vector<std::uint32_t> ids;
    std::vector<Vec3> oldn;
    double before = 180.0;
    int before_below = 0;
    for (const std::uint32_t t : vt_[a])
    {
        const Tri& x = T_[t];
        const double ma = min_angle(P_[x[0]], P_[x[1]], P_[x[2]]);
        before = std::min(before, ma);
        before_below += ma < 30.0 ? 1 : 0;
        if (std::find(e.begin(), e.end(), t) != e.end())
            continue;
        Tri y = x;
        for (std::uint32_t& v : y)
            if (v == a)
                v = b;
        tris.push_back(y);
        ids.push_back(t);
        oldn.push_back(tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]));
    }
    for (const std::uint32_t w : ra)
        if (w != b && glm::length(P_[w] - P_[b]) >
                          (rule == Rule::improve || rule == Rule::improve_share ? 1.5 * limit : limit) * target(w, b))
            return false;
    if (!shapes_ok(tris, oldn, before, rule, nullptr, before_below))
        return false;
    // The surface may move by at most max_dev_: a's distance to the new fan.
    double d2 = 1e300;
    for (const Tri& t : tris)
    {
        double u, v, w;
        const Vec3 q = detail::closest_on_triangle(P_[a], P_[t[0]], P_[t[1]], P_[t[2]], u, v, w);
        d2 = std::min(d2, glm::dot(q - P_[a], q - P_[a]));
    }
    if (d2 > max_dev_ * max_dev_)
        return false;
    if (!folds_ok(ids, tris, e) || !crossing_free(ids, tris, e))
        return false;
    // Apply.
    for (const std::uint32_t t : e)
    {
        for (const std::uint32_t v : T_[t])
            if (v != a)
                vt_remove(v, t);
        talive_[t] = 0;
        if (grid_on_)
            grid_.remove(t);
    }
    for (std::size_t i = 0; i < ids.size(); ++i)
    {
        T_[ids[i]] = tris[i];
        vt_[b].push_back(ids[i]);
        grid_update(ids[i]);
    }
    vt_[a].clear();
    for (const std::uint32_t w : ra)
    {
        auto it = fe_.find(ukey(a, w));
        if (it == fe_.end())
            continue;
        const std::uint32_t curve = it->second;
        fe_.erase(it);
        if (w != b)
            fe_[ukey(b, w)] = curve;
    }
    ++collapses_;
    return true;
}

bool Remesher::flip(std::uint32_t a, std::uint32_t b, Rule rule)
{
    if (is_feature(a, b))
        return false;
    std::vector<std::uint32_t> e;
    edge_tris(a, b, e);
    if (e.size() != 2 || tpatch_[e[0]] != tpatch_[e[1]])
        return false;
    // Orient: t0 = (a, b, c), t1 = (b, a, d).
    std::uint32_t t0 = e[0], t1 = e[1];
    auto opposite = [&](std::uint32_t t, std::uint32_t x, std::uint32_t y, bool& forward)
    {
        const Tri& tr = T_[t];
        for (int k = 0; k < 3; ++k)
            if (tr[k] != x && tr[k] != y)
            {
                forward = tr[(k + 1) % 3] == x;
                return tr[k];
            }
        return invalid_id;
    };
    bool f0 = false, f1 = false;
    std::uint32_t c = opposite(t0, a, b, f0);
    std::uint32_t d = opposite(t1, a, b, f1);
    if (f0 == f1)
        return false; // inconsistent orientation
    if (!f0)
    {
        std::swap(t0, t1);
        std::swap(c, d);
    }
    // (c, a, b) with c->a->b rotated is (a, b, c): t0 holds a->b.
    if (c == d)
        return false;
    if (has_edge(c, d))
        return false;
    if (vt_[a].size() <= 3 || vt_[b].size() <= 3)
        return false;
    const Vec3 &pa = P_[a], &pb = P_[b], &pc = P_[c], &pd = P_[d];
    const double a0 = min_angle(pa, pb, pc), a1 = min_angle(pb, pa, pd);
    const double before = std::min(a0, a1);
    const int before_below = (a0 < 30.0 ? 1 : 0) + (a1 < 30.0 ? 1 : 0);
    const std::vector<Tri> tris = {Tri{c, a, d}, Tri{d, b, c}};
    const Vec3 n0 = tri_normal(pa, pb, pc), n1 = tri_normal(pb, pa, pd);
    const Vec3 avg = glm::normalize(n0) + glm::normalize(n1);
    const std::vector<Vec3> oldn = {avg, avg};
    double after = 0.0;
    if (!shapes_ok(tris, oldn, before, rule == Rule::keep_decent ? Rule::improve : rule, &after, before_below))
        return false;
    // The old and the new diagonal are at most max_dev_ apart (the flip's tetrahedron).
    {
        double u, v, w;
        const Vec3 mid = 0.5 * (pc + pd);
        const Vec3 q0 = detail::closest_on_triangle(mid, pa, pb, pc, u, v, w);
        const Vec3 q1 = detail::closest_on_triangle(mid, pb, pa, pd, u, v, w);
        const double dd = std::min(glm::length(q0 - mid), glm::length(q1 - mid));
        if (dd > max_dev_)
            return false;
    }
    // Not sharper between the new pair than between the old one (or 20°).
    {
        const Vec3 m0 = glm::normalize(tri_normal(pc, pa, pd)), m1 = glm::normalize(tri_normal(pd, pb, pc));
        const double cold = glm::dot(glm::normalize(n0), glm::normalize(n1));
        if (glm::dot(m0, m1) < std::min(cold, std::cos(20.0 * kDeg)))
            return false;
    }
    const std::vector<std::uint32_t> ids = {t0, t1}, none;
    if (!folds_ok(ids, tris, none) || !crossing_free(ids, tris, none))
        return false;
    T_[t0] = tris[0];
    T_[t1] = tris[1];
    vt_remove(a, t1);
    vt_remove(b, t0);
    vt_[c].push_back(t1);
    vt_[d].push_back(t0);
    grid_update(t0);
    grid_update(t1);
    ++flips_;
    return true;
}

bool Remesher::move(std::uint32_t v, const Vec3& q, Rule rule, double new_h)
{
    const Vec3 old = P_[v];
    if (q == old)
        return false;
    std::vector<Tri> tris;
    std::vector<Vec3> oldn;
    std::vector<std::uint32_t> ids;
    double before = 180.0;
    int before_below = 0;
    for (const std::uint32_t t : vt_[v])
    {
        const Tri& x = T_[t];
        tris.push_back(x);
        ids.push_back(t);
        oldn.push_back(tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]));
        const double ma = min_angle(P_[x[0]], P_[x[1]], P_[x[2]]);
        before = std::min(before, ma);
        before_below += ma < 30.0 ? 1 : 0;
    }
    P_[v] = q;
    const std::vector<std::uint32_t> none;
    if (!shapes_ok(tris, oldn, before, rule, nullptr, before_below) || !folds_ok(ids, tris, none) ||
        !crossing_free(ids, tris, none))
    {
        P_[v] = old;
        return false;
    }
    for (const std::uint32_t t : ids)
        grid_update(t);
    if (new_h > 0.0)
        vh_[v] = new_h;
    ++moves_;
    return true;
}

bool Remesher::chord_ok(const Vec3& u, const Vec3& w, std::uint32_t curve) const
{
    // A curve edge follows its background curve within the size field's curve tolerance
    // (or max_deviation): checked at its quarter points.
    if (curve == invalid_id)
        return true;
    const double tol = size_.curve_tolerance > 0.0 ? size_.curve_tolerance : max_dev_;
    for (const double t : {0.25, 0.5, 0.75})
    {
        const Vec3 q = u + t * (w - u);
        Vec3 x(0.0);
        if (!curves_.closest(q, curve, x) || glm::length(x - q) > tol)
            return false;
    }
    return true;
}

bool Remesher::curve_neighbours(std::uint32_t v, std::uint32_t (&nb)[2], std::uint32_t& curve)
{
    std::vector<std::uint32_t> r;
    ring(v, r);
    nb[0] = nb[1] = curve = invalid_id;
    int n = 0;
    for (const std::uint32_t w : r)
    {
        auto it = fe_.find(ukey(v, w));
        if (it == fe_.end())
            continue;
        if (n < 2)
            nb[n] = w;
        ++n;
        if (curve == invalid_id)
            curve = it->second;
        else if (curve != it->second)
            return false;
    }
    return n == 2 && curve != invalid_id;
}

bool Remesher::slide_vertex(std::uint32_t v, Rule rule)
{
    // A curve node: towards the middle of its two curve neighbours, projected on its curve.
    std::uint32_t nb[2], curve;
    if (!curve_neighbours(v, nb, curve))
        return false;
    const Vec3 p = P_[v];
    const Vec3 mid = 0.5 * (P_[nb[0]] + P_[nb[1]]);
    if (glm::length(mid - p) > 0.45 * curve_cell_)
        return false; // beyond what the segment grid finds reliably
    Vec3 q(0.0);
    if (!curves_.closest(mid, curve, q))
        return false;
    if (opt_.round_to_float)
        q = to_float(q);
    if (rule == Rule::keep_decent && glm::length(q - p) < 0.02 * vh_[v])
        return false;
    if (!chord_ok(P_[nb[0]], q, curve) || !chord_ok(q, P_[nb[1]], curve))
        return false;
    return move(v, q, rule, 0.0);
}

double Remesher::fan_min_at(std::uint32_t v, const Vec3& q, int* below)
{
    const Vec3 old = P_[v];
    P_[v] = q;
    double mn = 180.0;
    int n = 0;
    for (const std::uint32_t t : vt_[v])
    {
        const double a = min_angle(P_[T_[t][0]], P_[T_[t][1]], P_[T_[t][2]]);
        mn = std::min(mn, a);
        n += a < 30.0 ? 1 : 0;
    }
    P_[v] = old;
    if (below)
        *below = n;
    return mn;
}

bool Remesher::optimize_vertex(std::uint32_t v)
{
    // The clean-up's search: candidate positions around v (in the tangent plane projected on
    // its patch, or along its curve), the one with the largest smallest angle of the fan is
    // tried with all the checks. Session 13: 16 directions at 7 distances (0.02-0.4 h; along
    // a curve 7 fractions of the way to each curve neighbour), was 8 at 3.
    if (kind_[v] == 2 || vt_[v].size() < 3)
        return false;
    const Vec3 p = P_[v];
    int current_below = 0;
    const double current = fan_min_at(v, p, &current_below);
    // As Rule::improve_share: fewer triangles below 30° (the smallest angle not lower), or as
    // many with a larger smallest angle (by 0.1° at least); the best by (count, angle).
    double best = current + 0.1;
    int best_below = current_below;
    Vec3 best_q = p;
    double best_h = 0.0;
    auto consider = [&](const Vec3& q, double h)
    {
        int below = 0;
        const double a = fan_min_at(v, q, &below);
        if (below > current_below || (below < current_below ? a < current : a <= current + 0.1))
            return;
        if (below < best_below || (below == best_below && a > best))
        {
            best = a;
            best_below = below;
            best_q = q;
            best_h = h;
        }
    };
    if (kind_[v] == 0)
    {
        Vec3 n(0.0);
        for (const std::uint32_t t : vt_[v])
            n += tri_normal(P_[T_[t][0]], P_[T_[t][1]], P_[T_[t][2]]);
        if (!(glm::length(n) > 0.0))
            return false;
        n = glm::normalize(n);
        const Vec3 ref = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        const Vec3 e1 = glm::normalize(glm::cross(n, ref)), e2 = glm::cross(n, e1);
        const std::uint32_t patch = tpatch_[vt_[v][0]];
        for (const double step : {0.02, 0.05, 0.1, 0.15, 0.22, 0.3, 0.4})
            for (int k = 0; k < 16; ++k)
            {
                const double ang = k * kPi / 8.0;
                const Vec3 q0 = p + step * vh_[v] * (std::cos(ang) * e1 + std::sin(ang) * e2);
                const double reach = step * vh_[v] + 2.0 * max_dev_ + 0.5 * vh_[v];
                const detail::ClosestHit hit = bvh_.closest(q0, reach * reach);
                if (hit.facet == invalid_id || f_.patch_of_facet[hit.facet] != patch)
                    continue;
                const Vec3 q = opt_.round_to_float ? to_float(hit.point) : hit.point;
                consider(q, size_.at(bg_.triangles[hit.facet], hit.u, hit.v, hit.w));
            }
    }
    else
    {
        std::uint32_t nb[2], curve;
        if (!curve_neighbours(v, nb, curve))
            return false;
        for (const std::uint32_t w : nb)
            for (const double f : {0.03, 0.07, 0.12, 0.18, 0.25, 0.32, 0.4})
            {
                const Vec3 q0 = p + f * (P_[w] - p);
                if (glm::length(q0 - p) > 0.45 * curve_cell_)
                    continue;
                Vec3 q(0.0);
                if (!curves_.closest(q0, curve, q))
                    continue;
                if (opt_.round_to_float)
                    q = to_float(q);
                if (chord_ok(P_[nb[0]], q, curve) && chord_ok(q, P_[nb[1]], curve))
                    consider(q, 0.0);
            }
    }
    if (best_q == p)
        return false;
    return move(v, best_q, Rule::improve_share, best_h);
}

bool Remesher::smooth_vertex(std::uint32_t v, Rule rule)
{
    if (kind_[v] == 1)
        return slide_vertex(v, rule);
    if (kind_[v] != 0 || vt_[v].size() < 3)
        return false;
    // Area-weighted centroid of the fan, moved in the tangent plane only.
    Vec3 c(0.0), n(0.0);
    double area = 0.0;
    for (const std::uint32_t t : vt_[v])
    {
        const Tri& x = T_[t];
        const Vec3 nn = tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]);
        const double ar = glm::length(nn);
        n += nn;
        c += ar * (P_[x[0]] + P_[x[1]] + P_[x[2]]) / 3.0;
        area += ar;
    }
    if (!(area > 0.0) || !(glm::length(n) > 0.0))
        return false;
    c /= area;
    n = glm::normalize(n);
    const Vec3 p = P_[v];
    Vec3 q = c - glm::dot(c - p, n) * n;
    // The surface is near: within the move plus the fan's deviation from it.
    const double reach = glm::length(q - p) + 2.0 * max_dev_ + 0.5 * vh_[v];
    const detail::ClosestHit hit = bvh_.closest(q, reach * reach);
    if (hit.facet == invalid_id || f_.patch_of_facet[hit.facet] != tpatch_[vt_[v][0]])
        return false;
    q = hit.point;
    if (opt_.round_to_float)
        q = to_float(q);
    // Settled vertices are left alone (most of them after a few rounds: saves the checks).
    if (rule == Rule::keep_decent && glm::length(q - p) < 0.02 * vh_[v])
        return false;
    const double h = size_.at(bg_.triangles[hit.facet], hit.u, hit.v, hit.w);
    return move(v, q, rule, h);
}

void Remesher::collect_edges(std::vector<std::uint64_t>& edges) const
{
    edges.clear();
    for (std::uint32_t t = 0; t < T_.size(); ++t)
        if (talive_[t])
            for (int k = 0; k < 3; ++k)
            {
                const std::uint32_t a = T_[t][k], b = T_[t][(k + 1) % 3];
                edges.push_back(ukey(a, b));
            }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
}

std::size_t Remesher::split_pass()
{
    std::size_t total = 0, hub_refusals = split_hub_refusals_;
    std::vector<std::uint64_t> edges;
    // The split rule, shared by the triangle cap's count and the sweep (an edge key a << 32 | b).
    const auto too_long = [&](std::uint64_t k)
    {
        const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
        return glm::length(P_[a] - P_[b]) > opt_.split_ratio * target(a, b);
    };
    for (int sweep = 0; sweep < 40; ++sweep)
    {
        progress_.throw_if_stopped();
        // The grid's cells follow the mean edge at its build: once the splits have made four
        // times as many triangles, its cells hold that many more each, and every check scans
        // them (a needle 8192 long split down to h = 1: quadratic). Rebuilt at the new edge
        // length; the checks' answers do not depend on the grid.
        if (grid_on_ && T_.size() > 4 * grid_tris_)
            build_grid();
        collect_edges(edges);
        // Splitting every long edge of a needle splits its long diagonals too, into nodes
        // inside it: each sweep triples the triangles while halving their length (a needle
        // 8192 long at h = 1: 5.3 M triangles for 32 k expected, then the collapses ran out of
        // budget; at h = 0.2 it would not fit in memory). Past the cap (a split makes two
        // triangles of one: at most 2 more per edge split) the run ends as out of budget.
        if (triangle_cap_ > 0 && T_.size() + 2 * edges.size() > triangle_cap_)
        {
            std::size_t to_split = 0;
            for (const std::uint64_t k : edges)
                to_split += too_long(k) ? 1 : 0;
            if (T_.size() + 2 * to_split > triangle_cap_)
            {
                triangle_cap_hit_ = true;
                throw WorkBudgetExhausted{};
            }
        }
        std::size_t n = 0;
        for (const std::uint64_t k : edges)
            if (too_long(k) && split(static_cast<std::uint32_t>(k >> 32), static_cast<std::uint32_t>(k & 0xffffffffu)))
                ++n;
        total += n;
        if (split_hub_refusals_ > hub_refusals)
        {
            hub_refusals = split_hub_refusals_;
            n += flip_pass(Rule::improve);
        }
        if (n == 0)
            break;
    }
    return total;
}

std::size_t Remesher::collapse_pass()
{
    std::size_t total = 0;
    std::vector<std::uint64_t> edges;
    for (int sweep = 0; sweep < 4; ++sweep)
    {
        progress_.throw_if_stopped();
        collect_edges(edges);
        std::size_t n = 0;
        std::vector<std::uint32_t> e;
        for (const std::uint64_t k : edges)
        {
            const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
            if (vt_[a].empty() || vt_[b].empty())
                continue;
            if (glm::length(P_[a] - P_[b]) >= opt_.collapse_ratio * target(a, b))
                continue;
            edge_tris(a, b, e);
            if (e.empty())
                continue;
            // Remove the vertex of lower kind (an interior one before a curve node).
            const bool ab_first = kind_[a] <= kind_[b];
            if (ab_first ? (collapse(a, b, Rule::keep_decent) || collapse(b, a, Rule::keep_decent))
                         : (collapse(b, a, Rule::keep_decent) || collapse(a, b, Rule::keep_decent)))
                ++n;
        }
        total += n;
        if (n == 0)
            break;
    }
    return total;
}

std::size_t Remesher::flip_pass(Rule rule)
{
    std::size_t total = 0;
    std::vector<std::uint64_t> edges;
    for (int sweep = 0; sweep < 3; ++sweep)
    {
        progress_.throw_if_stopped();
        collect_edges(edges);
        std::size_t n = 0;
        for (const std::uint64_t k : edges)
        {
            const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
            if (flip(a, b, rule))
                ++n;
        }
        total += n;
        if (n == 0)
            break;
    }
    return total;
}

std::size_t Remesher::smooth_pass(Rule rule)
{
    progress_.throw_if_stopped();
    std::size_t n = 0;
    for (std::uint32_t v = 0; v < P_.size(); ++v)
        if (!vt_[v].empty() && smooth_vertex(v, rule))
            ++n;
    return n;
}

std::size_t Remesher::cleanup_pass()
{
    progress_.throw_if_stopped();
    std::size_t n = 0;
    const std::size_t count = T_.size();
    for (std::uint32_t t = 0; t < count; ++t)
    {
        if (!talive_[t])
            continue;
        const Tri x = T_[t];
        if (min_angle(P_[x[0]], P_[x[1]], P_[x[2]]) >= 30.0)
            continue;
        // Shortest and longest edge of the triangle.
        int ks = 0, kl = 0;
        double ls = 1e300, ll = -1.0;
        for (int k = 0; k < 3; ++k)
        {
            const double l = glm::length(P_[x[k]] - P_[x[(k + 1) % 3]]);
            if (l < ls)
            {
                ls = l;
                ks = k;
            }
            if (l > ll)
            {
                ll = l;
                kl = k;
            }
        }
        // The longest edge first, then the other two (session 13; at a curve the longest edge
        // may be the feature edge, which never flips).
        if (flip(x[kl], x[(kl + 1) % 3], Rule::improve_share) ||
            flip(x[(kl + 1) % 3], x[(kl + 2) % 3], Rule::improve_share) ||
            flip(x[(kl + 2) % 3], x[kl], Rule::improve_share))
        {
            ++n;
            continue;
        }
        {
            // A long edge over a low apex (a strip between two curves, a wedge at a corner
            // with unequal sides): split it, the halves are better; the new node is moved onto
            // the surface (its curve) and its neighbours smoothed at once.
            const std::uint32_t a = x[kl], b = x[(kl + 1) % 3], c = x[(kl + 2) % 3];
            const double area = 0.5 * glm::length(tri_normal(P_[a], P_[b], P_[c]));
            const double height = 2.0 * area / ll;
            if (ll >= 1.5 * height && ll <= opt_.cleanup_split_ratio * height && cleanup_splits_ < split_budget_ &&
                split_improves(a, b))
            {
                const auto nv = static_cast<std::uint32_t>(P_.size());
                if (split(a, b))
                {
                    ++cleanup_splits_;
                    smooth_vertex(nv, Rule::keep_decent);
                    std::vector<std::uint32_t> r;
                    ring(nv, r);
                    for (const std::uint32_t w : r)
                        smooth_vertex(w, Rule::improve_share);
                    ++n;
                    continue;
                }
            }
        }
        const std::uint32_t a = x[ks], b = x[(ks + 1) % 3];
        if (ls < 0.5 * ll && (collapse(a, b, Rule::improve_share) || collapse(b, a, Rule::improve_share)))
        {
            ++n;
            continue;
        }
        // The search for the best smallest angle first (it aims at it; the centroid does not).
        for (const std::uint32_t v : x)
            if (!vt_[v].empty() && (optimize_vertex(v) || smooth_vertex(v, Rule::improve_share)))
            {
                ++n;
                break;
            }
    }
    return n;
}

bool Remesher::split_improves(std::uint32_t a, std::uint32_t b) const
{
    // The smallest angle of the triangles on the edge against that of their halves at the
    // midpoint.
    const Vec3 m = 0.5 * (P_[a] + P_[b]);
    double before = 180.0, after = 180.0;
    for (const std::uint32_t t : vt_[a])
    {
        const Tri& x = T_[t];
        if (x[0] != b && x[1] != b && x[2] != b)
            continue;
        std::uint32_t c = x[0];
        for (const std::uint32_t v : x)
            if (v != a && v != b)
                c = v;
        before = std::min(before, min_angle(P_[a], P_[b], P_[c]));
        after = std::min({after, min_angle(P_[a], m, P_[c]), min_angle(m, P_[b], P_[c])});
    }
    return after > before + 1e-6;
}

bool Remesher::move_group(const std::vector<std::uint32_t>& group, const Vec3& q)
{
    // All vertices at one point moved together (a pinch stays a pinch), with the checks of move().
    std::vector<Tri> tris;
    std::vector<Vec3> oldn;
    std::vector<std::uint32_t> ids;
    for (const std::uint32_t v : group)
        for (const std::uint32_t t : vt_[v])
        {
            if (std::find(ids.begin(), ids.end(), t) != ids.end())
                continue;
            const Tri& x = T_[t];
            tris.push_back(x);
            ids.push_back(t);
            oldn.push_back(tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]));
        }
    const Vec3 old = P_[group[0]];
    for (const std::uint32_t v : group)
        P_[v] = q;
    if (!shapes_ok(tris, oldn, 0.0, Rule::valid_only) || !folds_ok(ids, tris, {}) || !crossing_free(ids, tris, {}))
    {
        for (const std::uint32_t v : group)
            P_[v] = old;
        return false;
    }
    for (const std::uint32_t t : ids)
        grid_update(t);
    ++moves_;
    return true;
}

bool Remesher::round_elsewhere(std::uint32_t v)
{
    // A vertex whose float neighbours all spoil a triangle (a tight spot by another sheet): a
    // few positions nearer its ring's centre (or along its curve), on the surface, rounded.
    std::vector<Vec3> cand;
    const Vec3 p = P_[v];
    if (kind_[v] == 0)
    {
        Vec3 c(0.0);
        double area = 0.0;
        for (const std::uint32_t t : vt_[v])
        {
            const Tri& x = T_[t];
            const double ar = glm::length(tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]));
            c += ar * (P_[x[0]] + P_[x[1]] + P_[x[2]]) / 3.0;
            area += ar;
        }
        if (!(area > 0.0))
            return false;
        c /= area;
        for (const double t : {0.05, 0.1, 0.25, 0.5, 1.0})
        {
            const Vec3 q0 = p + t * (c - p);
            const double reach = glm::length(q0 - p) + 2.0 * max_dev_ + 0.5 * vh_[v];
            const detail::ClosestHit hit = bvh_.closest(q0, reach * reach);
            if (hit.facet != invalid_id && f_.patch_of_facet[hit.facet] == tpatch_[vt_[v][0]])
                cand.push_back(to_float(hit.point));
        }
    }
    else
    {
        std::vector<std::uint32_t> r;
        ring(v, r);
        for (const std::uint32_t w : r)
        {
            auto it = fe_.find(ukey(v, w));
            if (it == fe_.end())
                continue;
            for (const double f : {0.05, 0.1, 0.25})
            {
                Vec3 q(0.0);
                if (curves_.closest(p + f * (P_[w] - p), it->second, q))
                    cand.push_back(to_float(q));
            }
        }
    }
    for (const Vec3& q : cand)
        if (move(v, q, Rule::valid_only, 0.0))
            return true;
    return false;
}

std::size_t Remesher::round_pass()
{
    // Every vertex to float32: the nearest value, else one of its 26 neighbours (one ulp off
    // per coordinate). Vertices sharing a point move as one.
    std::vector<std::vector<std::uint32_t>> members(P_.size());
    for (std::uint32_t v = 0; v < pinched_.size(); ++v)
        if (pinched_[v] && !vt_[v].empty())
            members[cid_[v]].push_back(v);
    std::size_t left = 0;
    for (std::uint32_t v = 0; v < P_.size(); ++v)
    {
        if (vt_[v].empty() || is_float(P_[v]))
            continue;
        std::vector<std::uint32_t> group = {v};
        if (v < pinched_.size() && pinched_[v])
        {
            if (cid_[v] != v && !members[cid_[v]].empty() && members[cid_[v]][0] != v)
                continue; // moved with the first member of its point
            group = members[cid_[v]];
            if (group.empty())
                group = {v};
        }
        const Vec3 f = to_float(P_[v]);
        bool done = move_group(group, f);
        for (int k = 0; k < 27 && !done; ++k)
        {
            if (k == 13)
                continue; // the nearest value, tried
            Vec3 q = f;
            const int d[3] = {k % 3 - 1, k / 3 % 3 - 1, k / 9 - 1};
            for (int c = 0; c < 3; ++c)
                if (d[c] != 0)
                    q[c] = static_cast<double>(std::nextafter(static_cast<float>(f[c]), d[c] > 0 ? 1e30f : -1e30f));
            done = move_group(group, q);
        }
        if (!done && group.size() == 1 && kind_[v] != 2)
            done = round_elsewhere(v);
        if (!done)
        {
            left += group.size();
            if (std::getenv("SURFMEND_MESHER_TRACE"))
                std::fprintf(stderr, "remesh kept double: vertex %u kind %d pinched %d group %zu valence %zu\n", v, kind_[v],
                             v < pinched_.size() ? int(pinched_[v]) : 0, group.size(), vt_[v].size());
        }
    }
    return left;
}

void Remesher::build_folds()
{
    std::vector<std::pair<std::uint64_t, std::uint32_t>> uses;
    uses.reserve(3 * T_.size());
    for (std::uint32_t t = 0; t < T_.size(); ++t)
        for (int k = 0; k < 3; ++k)
            uses.push_back({ukey(T_[t][k], T_[t][(k + 1) % 3]), t});
    std::sort(uses.begin(), uses.end());
    const double c = std::cos(1.0 * kDeg);
    std::vector<std::pair<Vec3, Vec3>> boxes;
    for (std::size_t i = 0; i < uses.size();)
    {
        std::size_t j = i + 1;
        while (j < uses.size() && uses[j].first == uses[i].first)
            ++j;
        if (j - i == 2)
        {
            const Tri &x = T_[uses[i].second], &y = T_[uses[i + 1].second];
            const Vec3 n = tri_normal(P_[x[0]], P_[x[1]], P_[x[2]]), m = tri_normal(P_[y[0]], P_[y[1]], P_[y[2]]);
            if (glm::dot(n, m) < -c * glm::length(n) * glm::length(m))
            {
                const auto bx = box(x), by = box(y);
                boxes.push_back({glm::min(bx.first, by.first) - Vec3(max_dev_), glm::max(bx.second, by.second) + Vec3(max_dev_)});
            }
        }
        i = j;
    }
    fold_count_ = boxes.size();
    fold_boxes_ = boxes;
    if (boxes.empty())
        return;
    Box3 bb;
    double len = 0.0;
    for (const auto& [lo, hi] : boxes)
    {
        bb.add(lo);
        bb.add(hi);
        len += glm::length(hi - lo);
    }
    folds_.reset(std::max(len / static_cast<double>(boxes.size()), 1e-300), bb.min, boxes.size());
    for (std::uint32_t i = 0; i < boxes.size(); ++i)
        folds_.insert(i, boxes[i]);
}

bool Remesher::near_fold(const std::vector<std::uint32_t>& tris) const
{
    if (fold_count_ == 0)
        return false;
    Vec3 lo(1e300), hi(-1e300);
    for (const std::uint32_t t : tris)
    {
        const auto b = box(T_[t]);
        lo = glm::min(lo, b.first);
        hi = glm::max(hi, b.second);
    }
    // The grid says which fold boxes may meet; the exact box test is cheap and their count small.
    bool hit = false;
    auto test = [&](std::uint32_t i)
    {
        const auto& [flo, fhi] = fold_boxes_[i];
        hit = hit || !(flo.x > hi.x || flo.y > hi.y || flo.z > hi.z || fhi.x < lo.x || fhi.y < lo.y || fhi.z < lo.z);
    };
    if (!folds_.query(lo, hi, test))
        return true; // too large a box to tell: treat as near
    return hit;
}

void Remesher::build_grid()
{
    double len = 0.0;
    std::size_t ne = 0;
    Box3 bb;
    for (std::uint32_t t = 0; t < T_.size(); ++t)
        if (talive_[t])
            for (int k = 0; k < 3; ++k)
            {
                len += glm::length(P_[T_[t][k]] - P_[T_[t][(k + 1) % 3]]);
                ++ne;
                bb.add(P_[T_[t][k]]);
            }
    const double cell = ne ? 1.5 * len / static_cast<double>(ne) : 1.0;
    grid_.reset(cell > 0.0 ? cell : 1.0, bb.min, T_.size());
    grid_on_ = true;
    grid_tris_ = T_.size();
    for (std::uint32_t t = 0; t < T_.size(); ++t)
        if (talive_[t])
            grid_insert(t);
}

void Remesher::run(RemeshResult& out)
{
    const auto t_all = Clock::now();
    const std::size_t nv = bg_.vertex_count();
    P_ = bg_.positions;
    // Start from the background rounded to float32 when that keeps it clean (no crossing pair,
    // no degenerate triangle, no two points merged): midpoints of float32 points are exact in
    // double, so the splits then change no geometry and need no check.
    bool rounded_start = false;
    if (opt_.round_to_float && !std::all_of(P_.begin(), P_.end(), is_float))
    {
        std::vector<Vec3> R(P_.size());
        std::transform(P_.begin(), P_.end(), R.begin(), to_float);
        const std::vector<std::uint32_t> c0 = canonical_ids(P_), c1 = canonical_ids(R);
        bool ok = c0 == c1;
        for (std::size_t f = 0; ok && f < bg_.triangles.size(); ++f)
            ok = !intersect::degenerate(R, bg_.triangles[f]);
        ok = ok && intersect::self_intersections(R, canonical_tris(bg_.triangles, c1)).empty();
        if (ok)
        {
            P_.swap(R);
            rounded_start = true;
        }
    }
    out.report.set_count("rounded_background", rounded_start ? 1.0 : 0.0);
    cid_ = canonical_ids(P_);
    // Vertices sharing a point never move (their canonical id would go stale).
    pinched_.assign(nv, 0);
    for (std::uint32_t v = 0; v < nv; ++v)
        if (cid_[v] != v)
            pinched_[v] = pinched_[cid_[v]] = 1;
    T_ = bg_.triangles;
    talive_.assign(T_.size(), 1);
    tpatch_ = f_.patch_of_facet;
    vt_.assign(nv, {});
    for (std::uint32_t t = 0; t < T_.size(); ++t)
        for (const std::uint32_t v : T_[t])
            vt_[v].push_back(t);
    vh_ = size_.vertex_h;
    kind_.assign(nv, 0);
    std::vector<int> nfeat(nv, 0);
    for (std::size_t e = 0; e < f_.edges.size(); ++e)
        if (f_.is_feature(e))
        {
            const auto& ed = f_.edges.edges[e];
            fe_[ukey(ed.v0, ed.v1)] = f_.curve_of_edge.empty() ? invalid_id : f_.curve_of_edge[e];
            ++nfeat[ed.v0];
            ++nfeat[ed.v1];
        }
    for (std::size_t v = 0; v < nv; ++v)
        if ((!f_.corner.empty() && f_.corner[v]) || (nfeat[v] > 0 && nfeat[v] != 2) || pinched_[v])
            kind_[v] = 2;
        else if (nfeat[v] == 2)
            kind_[v] = 1;
    const Box3 bb = bounding_box(bg_.positions);
    max_dev_ = opt_.max_deviation * bb.diagonal();
    cos_turn_ = std::cos(opt_.max_normal_turn_degrees * kDeg);
    bvh_.build(bg_.positions, bg_.triangles);
    if (opt_.round_to_float)
        build_folds();
    curve_cell_ = size_.h_max > 0.0 ? size_.h_max : (size_.h > 0.0 ? size_.h : bb.diagonal() / 40.0);
    curves_.build(bg_.positions, f_, curve_cell_);

    const int iterations = std::max(0, opt_.iterations);
    progress_.begin_phase("remesh", static_cast<std::uint64_t>(iterations + opt_.cleanup_passes + 1));
    auto t = Clock::now();
    // The grid twice: over the background for the first splits (a split off its segment is
    // checked), then at the split mesh's edge length.
    build_grid();
    split_pass();
    build_grid();
    out.report.set_count("seconds_first_split", since(t));
    if (std::getenv("SURFMEND_MESHER_TRACE"))
        std::fprintf(stderr, "remesh after the first splits: work %llu, %zu splits, %zu triangles, rounded %d\n",
                     static_cast<unsigned long long>(work_), splits_, T_.size(), int(rounded_start));
    t = Clock::now();
    for (int it = 0; it < iterations; ++it)
    {
        auto tp = Clock::now();
        split_pass();
        sec_[0] += since(tp);
        tp = Clock::now();
        collapse_pass();
        sec_[1] += since(tp);
        tp = Clock::now();
        flip_pass(Rule::keep_decent);
        sec_[2] += since(tp);
        tp = Clock::now();
        for (int s = 0; s < opt_.smoothing_steps; ++s)
            smooth_pass(Rule::keep_decent);
        sec_[3] += since(tp);
        progress_.advance(1);
    }
    out.report.set_count("seconds_rounds", since(t));
    out.report.set_count("seconds_splits", sec_[0]);
    out.report.set_count("seconds_collapses", sec_[1]);
    out.report.set_count("seconds_flips", sec_[2]);
    out.report.set_count("seconds_smoothing", sec_[3]);
    t = Clock::now();
    split_budget_ = T_.size() / 20 + 16;
    // Until nothing changes, or three rounds in a row leave as many triangles below 30°.
    auto below_30 = [this]
    {
        std::size_t n = 0;
        for (std::uint32_t f = 0; f < T_.size(); ++f)
            n += talive_[f] && min_angle(P_[T_[f][0]], P_[T_[f][1]], P_[T_[f][2]]) < 30.0 ? 1 : 0;
        return n;
    };
    std::size_t fewest = below_30();
    out.report.set_count("cleanup_below_30_before", static_cast<double>(fewest));
    int stale = 0, rounds = 0;
    for (int it = 0; it < opt_.cleanup_passes; ++it)
    {
        const std::size_t n = cleanup_pass() + flip_pass(Rule::improve_share);
        progress_.advance(1);
        ++rounds;
        if (n == 0)
            break;
        const std::size_t b = below_30();
        if (b < fewest)
        {
            fewest = b;
            stale = 0;
        }
        else if (++stale >= 3)
            break;
    }
    out.report.set_count("cleanup_rounds", static_cast<double>(rounds));
    out.report.set_count("seconds_cleanup", since(t));
    std::size_t kept_double = 0;
    if (opt_.round_to_float)
        kept_double = round_pass();
    out.report.set_count("kept_double", static_cast<double>(kept_double));
    finish(out);
    out.report.seconds = since(t_all);
    if (std::getenv("SURFMEND_MESHER_TRACE"))
    {
        std::size_t bad[3] = {0, 0, 0};
        for (std::uint32_t f = 0; f < T_.size(); ++f)
            if (talive_[f] && min_angle(P_[T_[f][0]], P_[T_[f][1]], P_[T_[f][2]]) < 30.0)
                ++bad[std::max({kind_[T_[f][0]], kind_[T_[f][1]], kind_[T_[f][2]]})];
        std::fprintf(stderr, "remesh below 30 by highest vertex kind: %zu %zu %zu\n", bad[0], bad[1], bad[2]);
        // By (feature edges, curve or corner vertices, corners) of the triangle.
        std::vector<int> cat(1000, 0);
        for (std::uint32_t f = 0; f < T_.size(); ++f)
        {
            const Tri& x = T_[f];
            if (!talive_[f] || min_angle(P_[x[0]], P_[x[1]], P_[x[2]]) >= 30.0)
                continue;
            int nfe = 0, nk = 0, nc = 0;
            for (int k = 0; k < 3; ++k)
            {
                nfe += is_feature(x[k], x[(k + 1) % 3]) ? 1 : 0;
                nk += kind_[x[k]] >= 1 ? 1 : 0;
                nc += kind_[x[k]] == 2 ? 1 : 0;
            }
            ++cat[static_cast<std::size_t>(nfe * 100 + nk * 10 + nc)];
        }
        for (std::size_t c = 0; c < cat.size(); ++c)
            if (cat[c])
                std::fprintf(stderr, "remesh below 30, %zu feature edges, %zu feature vertices, %zu corners: %d\n", c / 100,
                             c / 10 % 10, c % 10, cat[c]);
        for (const auto& [k, v] : out.report.counts)
            std::fprintf(stderr, "remesh %s: %g\n", k.c_str(), v);
    }
    out.report.set_count("seconds", out.report.seconds);
    out.report.set_count("triangles_per_second",
                         out.report.seconds > 0 ? static_cast<double>(out.surface.facet_count()) / out.report.seconds
                                                : 0.0);
}

void Remesher::finish(RemeshResult& out)
{
    std::vector<std::uint32_t> remap(P_.size(), invalid_id);
    IndexedSoup& s = out.surface;
    s.part_names = bg_.part_names;
    for (std::uint32_t t = 0; t < T_.size(); ++t)
    {
        if (!talive_[t])
            continue;
        Tri y = T_[t];
        for (std::uint32_t& v : y)
        {
            if (remap[v] == invalid_id)
            {
                remap[v] = static_cast<std::uint32_t>(s.positions.size());
                s.positions.push_back(P_[v]);
                out.vertex_kind.push_back(kind_[v]);
                out.vertex_h.push_back(vh_[v]);
            }
            v = remap[v];
        }
        s.triangles.push_back(y);
        out.patch_of_facet.push_back(tpatch_[t]);
        const Vec3 c = (P_[T_[t][0]] + P_[T_[t][1]] + P_[T_[t][2]]) / 3.0;
        const detail::ClosestHit hit = bvh_.closest(c);
        const std::uint32_t src = hit.facet == invalid_id ? 0u : hit.facet;
        s.source_facet.push_back(bg_.source_of(src));
        s.part.push_back(bg_.part_of(src));
    }
    for (const auto& [k, curve] : fe_)
    {
        const std::uint32_t a = remap[static_cast<std::uint32_t>(k >> 32)];
        const std::uint32_t b = remap[static_cast<std::uint32_t>(k & 0xffffffffu)];
        if (a != invalid_id && b != invalid_id)
            out.feature_edges.push_back({std::min(a, b), std::max(a, b)});
    }
    std::sort(out.feature_edges.begin(), out.feature_edges.end());

    // What a float32 file holds: any vertex the rounding pass could not place is rounded
    // anyway, and the final check judges that.
    if (opt_.round_to_float)
        for (Vec3& p : s.positions)
            p = to_float(p);
    // The final exact check: crossing pairs, edges not shared by two triangles, folds.
    const auto t = Clock::now();
    const std::vector<std::uint32_t> cid = canonical_ids(s.positions);
    const std::vector<Tri> by_position = canonical_tris(s.triangles, cid);
    const auto pairs = detail::crossings_by_position(s.positions, s.triangles, cid); // duplicates too
    // Edges by position too: the written file welds vertices at one point.
    std::size_t not_two_by_position = 0;
    {
        std::vector<std::uint64_t> keys;
        keys.reserve(3 * by_position.size());
        for (const Tri& x : by_position)
            for (int k = 0; k < 3; ++k)
                keys.push_back(ukey(x[k], x[(k + 1) % 3]));
        std::sort(keys.begin(), keys.end());
        for (std::size_t i = 0; i < keys.size();)
        {
            std::size_t j = i + 1;
            while (j < keys.size() && keys[j] == keys[i])
                ++j;
            not_two_by_position += j - i != 2 ? 1 : 0;
            i = j;
        }
    }
    const auto pairs_by_id = intersect::self_intersections(s.positions, s.triangles);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> uses;
    for (std::uint32_t f = 0; f < s.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k)
            uses.push_back({ukey(s.triangles[f][k], s.triangles[f][(k + 1) % 3]), f});
    std::sort(uses.begin(), uses.end());
    std::size_t not_two = 0, folds = 0, smooth_folds = 0;
    const double cfold = std::cos(1.0 * kDeg);
    for (std::size_t i = 0; i < uses.size();)
    {
        std::size_t j = i + 1;
        while (j < uses.size() && uses[j].first == uses[i].first)
            ++j;
        if (j - i != 2)
            ++not_two;
        else
        {
            const Tri& a = s.triangles[uses[i].second];
            const Tri& b = s.triangles[uses[i + 1].second];
            const Vec3 na = tri_normal(s.positions[a[0]], s.positions[a[1]], s.positions[a[2]]);
            const Vec3 nb = tri_normal(s.positions[b[0]], s.positions[b[1]], s.positions[b[2]]);
            const double la = glm::length(na), lb = glm::length(nb);
            if (la > 0.0 && lb > 0.0 && glm::dot(na, nb) < -cfold * la * lb)
            {
                ++folds;
                const auto k = uses[i].first;
                const std::uint32_t v0 = static_cast<std::uint32_t>(k >> 32), v1 = static_cast<std::uint32_t>(k);
                if (!std::binary_search(out.feature_edges.begin(), out.feature_edges.end(), std::make_pair(v0, v1)))
                {
                    ++smooth_folds;
                    if (std::getenv("SURFMEND_MESHER_TRACE"))
                        std::fprintf(stderr, "remesh fold off features: %u-%u kinds %d %d\n", v0, v1, out.vertex_kind[v0],
                                     out.vertex_kind[v1]);
                }
            }
        }
        i = j;
    }
    ElementSet crossing{"self_intersecting", ElementType::Facet,
                        "facets of crossing pairs (none when the background is clean)", {}, {}};
    for (const auto& [a, b] : pairs)
    {
        crossing.ids.push_back(a);
        crossing.ids.push_back(b);
    }
    std::sort(crossing.ids.begin(), crossing.ids.end());
    crossing.ids.erase(std::unique(crossing.ids.begin(), crossing.ids.end()), crossing.ids.end());
    ElementSet low{"min_angle_below_30", ElementType::Facet, "triangles with a smallest angle below 30°", {}, {}};
    for (std::uint32_t f = 0; f < s.triangles.size(); ++f)
    {
        const Tri& x = s.triangles[f];
        if (min_angle(s.positions[x[0]], s.positions[x[1]], s.positions[x[2]]) < 30.0)
            low.ids.push_back(f);
    }
    out.report.set_count("triangles", static_cast<double>(s.triangles.size()));
    out.report.set_count("vertices", static_cast<double>(s.positions.size()));
    count_work(out.report);
    out.report.set_count("cleanup_splits", static_cast<double>(cleanup_splits_));
    out.report.set_count("background_folds", static_cast<double>(fold_count_));
    out.report.set_count("fold_splits_rounded", static_cast<double>(tight_splits_));
    out.report.set_count("fold_splits_refused", static_cast<double>(tight_refusals_));
    out.report.set_count("split_hub_refusals", static_cast<double>(split_hub_refusals_));
    out.report.set_count("crossing_pairs", static_cast<double>(pairs.size()));
    out.report.set_count("crossing_pairs_by_id", static_cast<double>(pairs_by_id.size()));
    out.report.set_count("not_two_edges", static_cast<double>(not_two));
    out.report.set_count("not_two_edges_by_position", static_cast<double>(not_two_by_position));
    out.report.set_count("pinched_vertices", static_cast<double>(std::count(pinched_.begin(), pinched_.end(), 1)));
    out.report.set_count("folds", static_cast<double>(folds));
    out.report.set_count("folds_off_features", static_cast<double>(smooth_folds));
    out.report.set_count("min_angle_below_30", static_cast<double>(low.ids.size()));
    out.report.set_count("seconds_check", since(t));
    out.report.flagged.push_back(std::move(crossing));
    out.report.flagged.push_back(std::move(low));
}

} // namespace

RemeshResult remesh_surface(const IndexedSoup& background, const Features& features, const SizeField& size,
                            const RemeshOptions& options, Progress& progress)
{
    for (const Tri& t : background.triangles)
        for (const std::uint32_t v : t)
            if (v >= background.positions.size())
                throw InvalidInput("remesh_surface: a triangle refers to a missing vertex");
    if (features.patch_of_facet.size() != background.facet_count())
        throw InvalidInput("remesh_surface: the features do not belong to this surface");
    if (size.vertex_h.size() != background.vertex_count())
        throw InvalidInput("remesh_surface: the size field does not belong to this surface");
    if (!(options.split_ratio > options.collapse_ratio) || !(options.collapse_ratio > 0.0) ||
        !std::isfinite(options.max_deviation) || !std::isfinite(options.max_normal_turn_degrees))
        throw InvalidInput("remesh_surface: split_ratio must exceed collapse_ratio > 0; options finite");
    RemeshResult out;
    out.report.stage = "remesh";
    if (background.facet_count() == 0)
        return out;
    // Valid by construction only from a clean start.
    const auto bg_pairs = intersect::self_intersections(
        background.positions, canonical_tris(background.triangles, canonical_ids(background.positions)));
    out.report.set_count("background_crossing_pairs", static_cast<double>(bg_pairs.size()));
    if (!bg_pairs.empty())
    {
        out.report.warnings.push_back(std::to_string(bg_pairs.size()) +
                                      " pairs of background triangles cross: not remeshed");
        return out;
    }
    // The budget: work_budget exact tests per triangle the size field asks for (facet area over
    // that of an equilateral triangle of the facet's mean target size), so a surface the remesher
    // cannot settle ends in bounded time, whatever the machine.
    double expected = 0.0;
    for (const Tri& t : background.triangles)
    {
        const Vec3 &a = background.positions[t[0]], &b = background.positions[t[1]], &c = background.positions[t[2]];
        const double h = (size.vertex_h[t[0]] + size.vertex_h[t[1]] + size.vertex_h[t[2]]) / 3.0;
        if (h > 0.0)
            expected += 0.5 * glm::length(glm::cross(b - a, c - a)) / (0.4330127 * h * h);
    }
    expected = std::max(expected, static_cast<double>(background.facet_count()));
    out.report.set_count("expected_triangles", expected);
    Remesher r(background, features, size, options, progress);
    if (options.work_budget > 0.0)
    {
        r.set_work_budget(static_cast<std::uint64_t>(std::min(options.work_budget * expected, 1e18)));
        r.set_triangle_cap(static_cast<std::size_t>(std::min(kTriangleCapFactor * expected + 65536.0, 4e9)));
    }
    try
    {
        r.run(out);
    }
    catch (const WorkBudgetExhausted&)
    {
        RemeshResult none;
        none.report.stage = "remesh";
        none.report.counts = out.report.counts;
        r.count_work(none.report);
        none.report.set_count("work_budget_exhausted", 1.0);
        none.report.set_count("triangle_cap_exhausted", r.triangle_cap_hit() ? 1.0 : 0.0);
        if (r.triangle_cap_hit())
            none.report.warnings.push_back("remesh: the splits would make more than " +
                                           std::to_string(static_cast<int>(kTriangleCapFactor)) +
                                           " times the expected triangles: not remeshed");
        else
            none.report.warnings.push_back("remesh: work budget exhausted (" + std::to_string(options.work_budget) +
                                           " units of work per expected triangle: exact tests, and scanned or"
                                           " queried triangles at 1/16): not remeshed");
        return none;
    }
    return out;
}

} // namespace engine
