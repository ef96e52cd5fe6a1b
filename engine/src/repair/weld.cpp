#include "engine/repair/weld.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>

#include "engine/core/edges.h"
#include "engine/core/memory.h"
#include "core/detail/cell_index.h"

namespace engine {

namespace {

std::uint64_t mix(std::uint64_t h)
{
    // splitmix64 finaliser: cheap and spreads the low-entropy float bits well.
    h ^= h >> 30;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 27;
    h *= 0x94d049bb133111ebull;
    h ^= h >> 31;
    return h;
}

std::uint64_t bits_of(double v)
{
    v += 0.0; // -0.0 -> +0.0, so both hash (and compare) alike
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

std::uint64_t hash_point(const Vec3& p)
{
    return mix(bits_of(p.x) ^ mix(bits_of(p.y) ^ mix(bits_of(p.z))));
}

// Exact welding: one open-addressing table, grown at load 1/2. A slot holds the point id in its
// low 32 bits and 32 bits of the point's hash above them, so a probe rejects a different point
// without loading it (that second, dependent cache miss was 15 % of the weld). Fills `ids` with
// the distinct point of each corner (numbered by first appearance) and returns those points.
class ExactWelder
{
public:
    static constexpr std::uint64_t empty = ~0ull;

    ExactWelder(std::size_t expected, std::size_t most)
    {
        std::size_t cap = 16;
        while (cap < 2 * expected)
            cap <<= 1;
        resize_huge(slots_, cap);
        std::fill(slots_.begin(), slots_.end(), empty);
        // Address space only: untouched pages cost no memory, and the points never move.
        reserve_huge(points_, most);
    }

    static std::uint64_t hash_of(const Vec3& p) { return hash_point(p + Vec3(0.0)); }
    void prefetch(std::uint64_t h) const { __builtin_prefetch(&slots_[h & (slots_.size() - 1)]); }

    std::uint32_t insert(const Vec3& p, std::uint64_t h)
    {
        const Vec3 q = p + Vec3(0.0); // normalise -0.0 for the stored copy as well
        const std::size_t mask = slots_.size() - 1;
        const std::uint64_t tag = h & 0xffffffff00000000ull;
        std::size_t i = h & mask;
        while (true) {
            const std::uint64_t slot = slots_[i];
            if (slot == empty)
                break;
            if ((slot & 0xffffffff00000000ull) == tag) {
                const auto id = static_cast<std::uint32_t>(slot);
                if (points_[id] == q)
                    return id;
            }
            i = (i + 1) & mask;
        }
        const auto id = static_cast<std::uint32_t>(points_.size());
        points_.push_back(q);
        slots_[i] = tag | id;
        if (2 * points_.size() > slots_.size())
            grow();
        return id;
    }

    std::vector<Vec3> take_points() { return std::move(points_); }

private:
    void grow()
    {
        const std::size_t cap = 2 * slots_.size(); // stays a power of two: the mask needs it
        std::vector<std::uint64_t>().swap(slots_); // free first: keeps the peak down
        resize_huge(slots_, cap);
        std::fill(slots_.begin(), slots_.end(), empty);
        const std::size_t mask = cap - 1;
        for (std::uint32_t id = 0; id < points_.size(); ++id) {
            const std::uint64_t h = hash_point(points_[id]);
            std::size_t i = h & mask;
            while (slots_[i] != empty)
                i = (i + 1) & mask;
            slots_[i] = (h & 0xffffffff00000000ull) | id;
        }
    }

    std::vector<std::uint64_t> slots_;
    std::vector<Vec3> points_;
};

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]]; // path halving
        i = parent[i];
    }
    return i;
}

void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b)
{
    a = find_root(parent, a);
    b = find_root(parent, b);
    // The smaller id becomes the root, so the result does not depend on the order of unions.
    if (a < b)
        parent[b] = a;
    else if (b < a)
        parent[a] = b;
}

// Spatial bins no smaller than eps (paper eq. 3): every pair within eps lies in the same or in
// neighbouring bins. Cells are found through a hash of their integer coordinates, so empty space
// costs nothing, and points are counting-sorted by cell: linear time overall.
std::vector<std::uint32_t> cluster_within(const std::vector<Vec3>& points, double eps, Progress& progress)
{
    const auto n = static_cast<std::uint32_t>(points.size());
    std::vector<std::uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    if (n < 2)
        return parent;

    const Box3 box = bounding_box(points);
    const Vec3 extent = box.max - box.min;
    const double largest = std::max({extent.x, extent.y, extent.z});
    // Keep cell coordinates well inside 2^21 per axis so that three pack into one 64-bit key.
    const double cell = std::max({eps, 1e-12, largest / double(1u << 20)});
    auto coord = [&](double v, double lo) { return ::engine::detail::cell_floor((v - lo) / cell); };
    auto key_of = [](std::int64_t x, std::int64_t y, std::int64_t z) {
        return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
               static_cast<std::uint64_t>(z);
    };

    // Cell table: key -> dense cell id.
    std::size_t cap = 16;
    while (cap < 2 * static_cast<std::size_t>(n))
        cap <<= 1;
    std::vector<std::uint64_t> cell_keys(cap, ~0ull);
    std::vector<std::uint32_t> cell_ids(cap, invalid_id);
    const std::size_t mask = cap - 1;
    std::uint32_t cell_count = 0;
    auto lookup = [&](std::uint64_t key, bool insert) -> std::uint32_t {
        std::size_t i = mix(key) & mask;
        while (cell_keys[i] != ~0ull) {
            if (cell_keys[i] == key)
                return cell_ids[i];
            i = (i + 1) & mask;
        }
        if (!insert)
            return invalid_id;
        cell_keys[i] = key;
        cell_ids[i] = cell_count;
        return cell_count++;
    };

    std::vector<std::uint32_t> cell_of(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3& p = points[i];
        cell_of[i] = lookup(key_of(coord(p.x, box.min.x), coord(p.y, box.min.y), coord(p.z, box.min.z)), true);
    }
    // Counting sort of point ids by cell.
    std::vector<std::uint32_t> start(cell_count + 1, 0);
    for (const auto c : cell_of)
        ++start[c + 1];
    for (std::uint32_t c = 0; c < cell_count; ++c)
        start[c + 1] += start[c];
    std::vector<std::uint32_t> members(n);
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::uint32_t i = 0; i < n; ++i)
            members[fill[cell_of[i]]++] = i;
    }

    const double eps2 = eps * eps;
    progress.begin_phase("weld: compare neighbouring bins", n);
    for (std::uint32_t i = 0; i < n; ++i) {
        if ((i & 0xffff) == 0) {
            progress.throw_if_stopped();
            progress.advance(std::min<std::uint32_t>(0x10000, n - i));
        }
        const Vec3& p = points[i];
        const std::int64_t cx = coord(p.x, box.min.x), cy = coord(p.y, box.min.y), cz = coord(p.z, box.min.z);
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    const std::int64_t x = cx + dx, y = cy + dy, z = cz + dz;
                    if (x < 0 || y < 0 || z < 0)
                        continue;
                    const std::uint32_t c = lookup(key_of(x, y, z), false);
                    if (c == invalid_id)
                        continue;
                    for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
                        const std::uint32_t j = members[k];
                        if (j <= i)
                            continue; // each pair once
                        const Vec3 d = points[j] - p;
                        if (d.x * d.x + d.y * d.y + d.z * d.z <= eps2)
                            unite(parent, i, j);
                    }
                }
    }
    for (std::uint32_t i = 0; i < n; ++i)
        parent[i] = find_root(parent, i);
    return parent;
}

} // namespace

namespace {

// Bad input guard (the fuzz campaign of session 15, scripts/fuzz_inputs.py): a binary record
// read out of step or a stray vertex gives coordinates like 1e38 beside facets of size 1. Such a
// model cannot be meant (float32 resolves 1 part in 1.7e7 of the extent; the corpus' largest
// diagonal / median edge is 4.3e3, manifold/Offset1), and its spikes make the exact union's
// rationals and pair counts explode (minutes to hours on 744 facets). Refused with the figures.
void check_coordinate_span(const TriangleSoup& raw, const std::vector<Vec3>& points)
{
    constexpr double max_span = 1e9;
    const std::size_t nf = raw.facet_count();
    if (nf == 0 || points.empty())
        return;
    const double diagonal = bounding_box(points).diagonal();
    if (!(diagonal < std::numeric_limits<double>::infinity()))
        throw InvalidInput("the coordinates span more than the largest double: the file is corrupt");
    // The typical edge: the median over up to 4096 facets spread evenly through the file.
    const std::size_t take = std::min<std::size_t>(nf, 4096);
    std::vector<double> lengths;
    lengths.reserve(3 * take);
    for (std::size_t i = 0; i < take; ++i) {
        const std::size_t f = i * nf / take;
        for (int k = 0; k < 3; ++k) {
            const double l = glm::length(raw.points[raw.corner(f, k)] - raw.points[raw.corner(f, (k + 1) % 3)]);
            if (l > 0.0)
                lengths.push_back(l);
        }
    }
    if (lengths.empty())
        return;
    auto mid = lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2);
    std::nth_element(lengths.begin(), mid, lengths.end());
    if (diagonal > max_span * *mid) {
        char msg[400];
        std::snprintf(msg, sizeof msg,
                      "the model's bounding box (diagonal %.3g) is %.2g times its typical facet edge (%.3g, the median "
                      "of %zu sampled facets), more than %.0g: facets far out of place (a corrupt or misread file, "
                      "stray vertices); refused",
                      diagonal, diagonal / *mid, *mid, take, max_span);
        throw InvalidInput(msg);
    }
}

} // namespace

WeldResult weld_vertices(const TriangleSoup& raw, const WeldOptions& options, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    if (!std::isfinite(options.tolerance) || options.tolerance < 0.0)
        throw InvalidInput("weld: tolerance must be a finite number >= 0");
    const std::size_t nf = raw.facet_count();
    if (raw.points.size() >= invalid_id || nf >= (std::size_t{1} << 30))
        throw InvalidInput("weld: more than 2^30 facets or 2^32 points");

    WeldResult result;
    IndexedSoup& out = result.surface;
    out.part = raw.part;
    out.source_facet = raw.source_facet;
    out.part_names = raw.part_names;
    resize_huge(out.triangles, nf);

    // 1. Exact identification (bit-equal coordinates), writing each facet's distinct points.
    progress.begin_phase("weld: identify equal points", nf);
    // A closed surface has about half as many vertices as facets; the table starts there.
    ExactWelder welder(std::max<std::size_t>(16, nf / 2), raw.points.size());
    // Corners go through in batches: hash a batch and prefetch its slots, then insert, so the
    // table's cache misses overlap instead of queueing one after another.
    constexpr std::size_t batch = 16;
    std::uint64_t hashes[batch];
    const std::size_t corners = 3 * nf;
    for (std::size_t k0 = 0; k0 < corners; k0 += batch) {
        if ((k0 & 0x3ffff) == 0) {
            progress.throw_if_stopped();
            progress.advance(std::min<std::size_t>(0x40000 / 3, nf - k0 / 3));
        }
        const std::size_t k1 = std::min(corners, k0 + batch);
        for (std::size_t k = k0; k < k1; ++k) {
            hashes[k - k0] = ExactWelder::hash_of(raw.points[raw.corner(k / 3, static_cast<int>(k % 3))]);
            welder.prefetch(hashes[k - k0]);
        }
        for (std::size_t k = k0; k < k1; ++k)
            out.triangles[k / 3][k % 3] =
                welder.insert(raw.points[raw.corner(k / 3, static_cast<int>(k % 3))], hashes[k - k0]);
    }
    std::vector<Vec3> distinct = welder.take_points();
    check_coordinate_span(raw, distinct);

    double eps = options.tolerance;
    if (options.relative)
        eps *= bounding_box(distinct).diagonal();
    result.epsilon = eps;
    StageReport& report = result.report;
    report.stage = "weld";
    report.set_count("input_corners", static_cast<double>(3 * nf));
    report.set_count("distinct_points", static_cast<double>(distinct.size()));
    report.set_count("epsilon", eps);

    if (eps <= 0.0) {
        out.positions = std::move(distinct);
        report.set_count("vertices", static_cast<double>(out.positions.size()));
        report.set_count("merged_points", 0);
        report.set_count("clusters", 0);
        report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return result;
    }

    // 2. Tolerance identification between distinct points, then renumber the clusters in order
    //    of first appearance; each keeps its lowest-numbered (first-read) point's position.
    const std::vector<std::uint32_t> root = cluster_within(distinct, eps, progress);
    std::vector<std::uint32_t> final_id(distinct.size(), invalid_id);
    std::vector<std::uint32_t> members(distinct.size(), 0);
    for (std::uint32_t i = 0; i < distinct.size(); ++i) {
        if (root[i] == i) {
            final_id[i] = static_cast<std::uint32_t>(out.positions.size());
            out.positions.push_back(distinct[i]);
        }
    }
    double farthest = 0.0;
    for (std::uint32_t i = 0; i < distinct.size(); ++i) {
        final_id[i] = final_id[root[i]];
        ++members[final_id[i]];
        farthest = std::max(farthest, glm::length(distinct[i] - distinct[root[i]]));
    }
    ElementSet merged{"merged_vertex", ElementType::Vertex,
                      "vertices that absorbed more than one distinct input point", {}, {}};
    std::size_t clusters = 0;
    for (std::uint32_t v = 0; v < out.positions.size(); ++v)
        if (members[v] > 1) {
            merged.ids.push_back(v);
            ++clusters;
        }
    report.set_count("vertices", static_cast<double>(out.positions.size()));
    report.set_count("merged_points", static_cast<double>(distinct.size() - out.positions.size()));
    report.set_count("clusters", static_cast<double>(clusters));
    report.set_count("farthest_merge", farthest);

    if (clusters > 0) {
        // What the merge did to the topology: compare against the exact identification.
        std::vector<Tri> exact = out.triangles;
        for (auto& t : out.triangles)
            for (auto& v : t)
                v = final_id[v];
        ElementSet degenerate{"degenerate_by_merge", ElementType::Facet,
                              "facets with a repeated vertex only because of the tolerance merge", {}, {}};
        for (std::uint32_t f = 0; f < nf; ++f) {
            const auto& a = exact[f];
            const auto& b = out.triangles[f];
            const bool was = a[0] == a[1] || a[1] == a[2] || a[0] == a[2];
            const bool is = b[0] == b[1] || b[1] == b[2] || b[0] == b[2];
            if (is && !was)
                degenerate.ids.push_back(f);
        }
        const EdgeTable before = build_edge_table(exact, distinct.size());
        const EdgeTable after = build_edge_table(out.triangles, out.positions.size());
        std::vector<std::uint32_t> edge_of_use(4 * nf, invalid_id);
        for (std::size_t e = 0; e < before.size(); ++e)
            for (auto k = before.offsets[e]; k < before.offsets[e + 1]; ++k)
                edge_of_use[before.uses[k]] = static_cast<std::uint32_t>(e);
        ElementSet nonmanifold{"nonmanifold_by_merge", ElementType::Edge,
                               "edges with more than two facets only because of the tolerance merge", {}, {}};
        for (std::size_t e = 0; e < after.size(); ++e) {
            const auto n = after.use_count(e);
            if (n <= 2)
                continue;
            std::uint32_t most_before = 0;
            for (auto k = after.offsets[e]; k < after.offsets[e + 1]; ++k) {
                const auto eb = edge_of_use[after.uses[k]];
                if (eb != invalid_id)
                    most_before = std::max(most_before, before.use_count(eb));
            }
            if (most_before < n) {
                nonmanifold.ids.push_back(after.edges[e].v0);
                nonmanifold.ids.push_back(after.edges[e].v1);
            }
        }
        report.set_count("degenerate_by_merge", static_cast<double>(degenerate.ids.size()));
        report.set_count("nonmanifold_by_merge", static_cast<double>(nonmanifold.item_count()));
        report.flagged.push_back(std::move(degenerate));
        report.flagged.push_back(std::move(nonmanifold));
        report.changed.push_back(std::move(merged));
    }
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
