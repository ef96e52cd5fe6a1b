#include "detail/surface_ops.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "engine/core/error.h"
#include "core/detail/cell_index.h"

namespace engine::detail {

double total_area(const IndexedSoup& s)
{
    double a = 0.0;
    for (const auto& t : s.triangles)
        a += facet_area(s.positions, t);
    return a;
}

namespace {

struct RadialUse
{
    std::uint32_t slot; // 3 * facet + corner
    bool forward;       // traverses the edge from v0 to v1
    double angle;       // of the third corner around the edge
};

// Scores a pairing of uses sorted radially: consistent pairs first, then pairs whose wedge lies
// behind both facets (inside a solid). A forward use's normal points towards growing angle.
int pair_score(const RadialUse& a, const RadialUse& b)
{
    if (a.forward == b.forward)
        return 0;
    return (!a.forward && b.forward) ? 3 : 2;
}

} // namespace

Adjacency pair_edges(const IndexedSoup& s, const EdgeTable& table, bool consistent_only)
{
    const auto& P = s.positions;
    const auto& T = s.triangles;
    Adjacency adj;
    adj.across.assign(3 * T.size(), invalid_id);
    std::vector<RadialUse> radial;
    std::vector<std::uint32_t> best, trial;
    auto link = [&](const RadialUse& a, const RadialUse& b) {
        adj.across[a.slot] = b.slot;
        adj.across[b.slot] = a.slot;
        if (a.forward == b.forward)
            ++adj.inconsistent;
    };
    for (std::size_t e = 0; e < table.size(); ++e) {
        const std::uint32_t n = table.use_count(e);
        const std::uint32_t* uses = table.uses.data() + table.offsets[e];
        auto slot_of = [](std::uint32_t use) {
            return 3 * EdgeTable::facet(use) + static_cast<std::uint32_t>(EdgeTable::corner(use));
        };
        if (n == 1) {
            ++adj.unpaired;
            continue;
        }
        if (n == 2) {
            const bool f0 = traverses_forward(T, uses[0]), f1 = traverses_forward(T, uses[1]);
            if (f0 != f1 || !consistent_only)
                link({slot_of(uses[0]), f0, 0.0}, {slot_of(uses[1]), f1, 0.0});
            else
                adj.unpaired += 2;
            continue;
        }
        // More than two facets: sort them around the edge.
        const Vec3 p0 = P[table.edges[e].v0];
        const Vec3 axis = unit_or_zero(P[table.edges[e].v1] - p0);
        Vec3 u = std::abs(axis.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        u = unit_or_zero(u - axis * glm::dot(u, axis));
        const Vec3 w = glm::cross(axis, u);
        radial.clear();
        for (std::uint32_t i = 0; i < n; ++i) {
            const std::uint32_t f = EdgeTable::facet(uses[i]);
            const int c = EdgeTable::corner(uses[i]);
            const Vec3 q = P[T[f][static_cast<std::size_t>((c + 2) % 3)]] - p0;
            radial.push_back({slot_of(uses[i]), traverses_forward(T, uses[i]),
                              std::atan2(glm::dot(q, w), glm::dot(q, u))});
        }
        std::sort(radial.begin(), radial.end(), [](const RadialUse& a, const RadialUse& b) {
            return a.angle < b.angle || (a.angle == b.angle && a.slot < b.slot);
        });
        // Try every start (and, for an odd count, every use left alone); keep the best score.
        int best_score = -1;
        best.clear();
        const std::uint32_t starts = (n % 2 == 0) ? 2u : n;
        for (std::uint32_t s0 = 0; s0 < starts && s0 < 64; ++s0) {
            trial.clear();
            int score = 0;
            const std::uint32_t first = (n % 2 == 0) ? s0 : s0 + 1;
            for (std::uint32_t k = 0; k + 1 < n; k += 2) {
                const std::uint32_t i = (first + k) % n, j = (first + k + 1) % n;
                const int sc = pair_score(radial[i], radial[j]);
                if (sc == 0 && consistent_only)
                    continue;
                score += sc == 0 ? 1 : 2 * sc;
                trial.push_back(i);
                trial.push_back(j);
            }
            if (score > best_score) {
                best_score = score;
                best = trial;
            }
        }
        for (std::size_t k = 0; k + 1 < best.size(); k += 2)
            link(radial[best[k]], radial[best[k + 1]]);
        adj.unpaired += n - best.size();
    }
    return adj;
}

UnionFind::UnionFind(std::size_t n) : parent(n)
{
    std::iota(parent.begin(), parent.end(), 0u);
}

std::uint32_t UnionFind::find(std::uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

void UnionFind::unite(std::uint32_t a, std::uint32_t b)
{
    a = find(a);
    b = find(b);
    if (a == b)
        return;
    if (a < b)
        parent[b] = a;
    else
        parent[a] = b;
}

std::vector<std::uint32_t> facet_components(const Adjacency& adj, std::size_t facets,
                                            std::size_t& count)
{
    UnionFind uf(facets);
    for (std::size_t i = 0; i < adj.across.size(); ++i)
        if (adj.across[i] != invalid_id)
            uf.unite(static_cast<std::uint32_t>(i / 3), adj.across[i] / 3);
    std::vector<std::uint32_t> comp(facets), id_of_root(facets, invalid_id);
    count = 0;
    for (std::size_t f = 0; f < facets; ++f) {
        const auto r = uf.find(static_cast<std::uint32_t>(f));
        if (id_of_root[r] == invalid_id)
            id_of_root[r] = static_cast<std::uint32_t>(count++);
        comp[f] = id_of_root[r];
    }
    return comp;
}

IndexedSoup keep_facets(const IndexedSoup& s, const std::vector<char>& keep,
                        std::vector<std::uint32_t>* new_id)
{
    IndexedSoup out;
    out.positions = s.positions;
    out.part_names = s.part_names;
    if (new_id)
        new_id->assign(s.triangles.size(), invalid_id);
    out.triangles.reserve(s.triangles.size());
    out.part.reserve(s.triangles.size());
    out.source_facet.reserve(s.triangles.size());
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        if (!keep[f])
            continue;
        if (new_id)
            (*new_id)[f] = static_cast<std::uint32_t>(out.triangles.size());
        out.triangles.push_back(s.triangles[f]);
        out.part.push_back(s.part_of(f));
        out.source_facet.push_back(s.source_of(f));
    }
    return out;
}

double point_triangle_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c)
{
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    auto d2 = [&](const Vec3& q) { return glm::dot(p - q, p - q); };
    const double d1 = glm::dot(ab, ap), d2v = glm::dot(ac, ap);
    if (d1 <= 0 && d2v <= 0)
        return d2(a);
    const Vec3 bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return d2(b);
    const double vc = d1 * d4 - d3 * d2v;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
        return d2(a + ab * (d1 / (d1 - d3)));
    const Vec3 cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return d2(c);
    const double vb = d5 * d2v - d1 * d6;
    if (vb <= 0 && d2v >= 0 && d6 <= 0)
        return d2(a + ac * (d2v / (d2v - d6)));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return d2(b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))));
    const double den = va + vb + vc;
    if (!(std::abs(den) > 0.0))
        return std::min({d2(a), d2(b), d2(c)});
    const double v = vb / den, w = vc / den;
    return d2(a + ab * v + ac * w);
}

ElementSet& element_set(std::vector<ElementSet>& sets, const std::string& kind, ElementType type,
                        const std::string& description)
{
    for (auto& s : sets)
        if (s.kind == kind)
            return s;
    sets.push_back({kind, type, description, {}, {}});
    return sets.back();
}

void report_totals(StageReport& r, const IndexedSoup& in, const IndexedSoup& out,
                   std::size_t removed, std::size_t added)
{
    r.set_count("facets_in", static_cast<double>(in.facet_count()));
    r.set_count("facets_out", static_cast<double>(out.facet_count()));
    r.set_count("facets_removed", static_cast<double>(removed));
    r.set_count("facets_added", static_cast<double>(added));
    r.set_count("area_before", total_area(in));
    r.set_count("area_after", total_area(out));
}

void remap_ids(std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& new_id)
{
    std::size_t k = 0;
    for (const auto id : ids)
        if (id < new_id.size() && new_id[id] != invalid_id)
            ids[k++] = new_id[id];
    ids.resize(k);
}

} // namespace engine::detail

namespace engine::detail {

bool usable_edges(const EdgeTable* t, const IndexedSoup& s)
{
    if (!t || t->offsets.size() != t->edges.size() + 1 || t->offsets.back() != t->uses.size())
        return false;
    std::uint32_t top = 0;
    for (const auto u : t->uses)
        top = std::max(top, EdgeTable::facet(u));
    return t->uses.empty() || top < s.facet_count();
}

void check_vertex_ids(const IndexedSoup& s, const char* stage)
{
    for (const auto& t : s.triangles)
        for (const auto v : t)
            if (v >= s.positions.size())
                throw InvalidInput(std::string(stage) + ": a triangle refers to vertex " +
                                   std::to_string(v) + " of " + std::to_string(s.positions.size()));
}

std::uint64_t FacetGrid::key(long long x, long long y, long long z) const
{
    auto m = [](long long v) { return static_cast<std::uint64_t>(v + (1ll << 20)) & 0x1fffffu; };
    return (m(x) << 42) | (m(y) << 21) | m(z);
}

FacetGrid::FacetGrid(const IndexedSoup& s, const std::vector<std::uint32_t>& facets, double cell)
    : s_(s), cell_(cell > 0.0 ? cell : 1.0)
{
    std::vector<std::pair<std::uint64_t, std::uint32_t>> items;
    for (const auto f : facets) {
        const auto& t = s.triangles[f];
        Vec3 lo = glm::min(glm::min(s.positions[t[0]], s.positions[t[1]]), s.positions[t[2]]);
        Vec3 hi = glm::max(glm::max(s.positions[t[0]], s.positions[t[1]]), s.positions[t[2]]);
        const auto x0 = ::engine::detail::cell_floor(lo.x / cell_);
        const auto y0 = ::engine::detail::cell_floor(lo.y / cell_);
        const auto z0 = ::engine::detail::cell_floor(lo.z / cell_);
        const auto x1 = ::engine::detail::cell_floor(hi.x / cell_);
        const auto y1 = ::engine::detail::cell_floor(hi.y / cell_);
        const auto z1 = ::engine::detail::cell_floor(hi.z / cell_);
        if ((x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > 64) {
            big_.push_back(f);
            continue;
        }
        for (auto x = x0; x <= x1; ++x)
            for (auto y = y0; y <= y1; ++y)
                for (auto z = z0; z <= z1; ++z)
                    items.push_back({key(x, y, z), f});
    }
    std::sort(items.begin(), items.end());
    for (const auto& [k, f] : items) {
        keys_.push_back(k);
        facet_of_.push_back(f);
    }
}

bool FacetGrid::near(const Vec3& p, double d) const
{
    const double d2 = d * d;
    auto test = [&](std::uint32_t f) {
        const auto& t = s_.triangles[f];
        return point_triangle_distance2(p, s_.positions[t[0]], s_.positions[t[1]],
                                        s_.positions[t[2]]) <= d2;
    };
    for (const auto f : big_)
        if (test(f))
            return true;
    const auto x0 = ::engine::detail::cell_floor((p.x - d) / cell_);
    const auto y0 = ::engine::detail::cell_floor((p.y - d) / cell_);
    const auto z0 = ::engine::detail::cell_floor((p.z - d) / cell_);
    const auto x1 = ::engine::detail::cell_floor((p.x + d) / cell_);
    const auto y1 = ::engine::detail::cell_floor((p.y + d) / cell_);
    const auto z1 = ::engine::detail::cell_floor((p.z + d) / cell_);
    for (auto x = x0; x <= x1; ++x)
        for (auto y = y0; y <= y1; ++y)
            for (auto z = z0; z <= z1; ++z) {
                const auto k = key(x, y, z);
                auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
                for (; it != keys_.end() && *it == k; ++it)
                    if (test(facet_of_[static_cast<std::size_t>(it - keys_.begin())]))
                        return true;
            }
    return false;
}

} // namespace engine::detail

namespace engine::detail {

std::vector<std::uint8_t> propagate_parity(const IndexedSoup& s, const Adjacency& adj)
{
    const auto& T = s.triangles;
    const std::size_t nf = T.size();
    std::vector<std::uint8_t> flip(nf, 0), seen(nf, 0);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t seed = 0; seed < nf; ++seed) {
        if (seen[seed])
            continue;
        seen[seed] = 1;
        queue.assign(1, seed);
        for (std::size_t qi = 0; qi < queue.size(); ++qi) {
            const std::uint32_t f = queue[qi];
            for (std::uint32_t c = 0; c < 3; ++c) {
                const std::uint32_t o = adj.across[3 * f + c];
                if (o == invalid_id || seen[o / 3])
                    continue;
                const std::uint32_t g = o / 3, d = o % 3;
                seen[g] = 1;
                flip[g] = static_cast<std::uint8_t>(flip[f] ^ (T[f][c] == T[g][d] ? 1 : 0));
                queue.push_back(g);
            }
        }
    }
    return flip;
}

FanSplit split_fans(IndexedSoup& s, const Adjacency& adj)
{
    auto& T = s.triangles;
    UnionFind corners(3 * T.size());
    auto corner_at = [&](std::uint32_t slot, std::uint32_t v) -> std::uint32_t {
        const auto g = slot / 3, d = slot % 3;
        return T[g][d] == v ? slot : 3 * g + (d + 1) % 3;
    };
    for (std::uint32_t f = 0; f < T.size(); ++f)
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint32_t v = T[f][c];
            for (std::uint32_t c2 = c + 1; c2 < 3; ++c2)
                if (T[f][c2] == v)
                    corners.unite(3 * f + c, 3 * f + c2);
            const std::uint32_t out = adj.across[3 * f + c];             // edge v -> next
            const std::uint32_t in = adj.across[3 * f + (c + 2) % 3];    // edge prev -> v
            if (out != invalid_id)
                corners.unite(3 * f + c, corner_at(out, v));
            if (in != invalid_id)
                corners.unite(3 * f + c, corner_at(in, v));
        }
    std::vector<std::uint32_t> vertex_of_root(3 * T.size(), invalid_id);
    std::vector<char> used(s.positions.size(), 0);
    std::vector<std::vector<std::uint32_t>> copies_of; // indexed by split order
    std::vector<std::uint32_t> split_index(s.positions.size(), invalid_id);
    for (std::uint32_t f = 0; f < T.size(); ++f)
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint32_t r = corners.find(3 * f + c);
            const std::uint32_t v = T[f][c];
            if (vertex_of_root[r] == invalid_id) {
                if (!used[v]) {
                    used[v] = 1;
                    vertex_of_root[r] = v;
                } else {
                    const auto nv = static_cast<std::uint32_t>(s.positions.size());
                    s.positions.push_back(s.positions[v]);
                    vertex_of_root[r] = nv;
                    if (split_index[v] == invalid_id) {
                        split_index[v] = static_cast<std::uint32_t>(copies_of.size());
                        copies_of.push_back({v});
                    }
                    copies_of[split_index[v]].push_back(nv);
                }
            }
        }
    std::vector<std::uint32_t> renamed; // facets with a corner on a new copy
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        bool any = false;
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint32_t v = vertex_of_root[corners.find(3 * f + c)];
            any = any || v != T[f][c];
            T[f][c] = v;
        }
        if (any)
            renamed.push_back(f);
    }
    FanSplit out;
    out.copies = std::move(copies_of);
    out.renamed = std::move(renamed);
    return out;
}

} // namespace engine::detail
