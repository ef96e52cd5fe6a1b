#include "engine/repair/separate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "engine/core/edges.h"
#include "engine/core/error.h"
#include "intersect/arrangement.h"
#include "repair/detail/surface_ops.h"
#include "core/detail/cell_index.h"

namespace engine {

namespace {

using detail::edge_key;

// Vertex -> first vertex at the same position (exact bits; -0.0 is 0.0), as a checker welds.
std::vector<std::uint32_t> weld_by_position(const std::vector<Vec3>& P)
{
    struct Hash
    {
        std::size_t operator()(const Vec3& p) const
        {
            std::uint64_t h = 0x9e3779b97f4a7c15ull;
            for (int k = 0; k < 3; ++k) {
                const double x = p[k] + 0.0;
                std::uint64_t b = 0;
                std::memcpy(&b, &x, sizeof b);
                h ^= b + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
            }
            return static_cast<std::size_t>(h);
        }
    };
    struct Eq
    {
        bool operator()(const Vec3& a, const Vec3& b) const { return a.x == b.x && a.y == b.y && a.z == b.z; }
    };
    std::unordered_map<Vec3, std::uint32_t, Hash, Eq> first;
    first.reserve(P.size());
    std::vector<std::uint32_t> canon(P.size());
    for (std::uint32_t v = 0; v < P.size(); ++v)
        canon[v] = first.insert({P[v], v}).first->second;
    return canon;
}

// Edges by coordinates (welded vertex pairs): those with more than two facets (sorted keys)
// and how many have one facet (a move must not open the surface anywhere). One sort serves both.
struct WeldedEdges {
    std::vector<std::uint64_t> touching;
    std::size_t open = 0;
};

WeldedEdges welded_edges(const std::vector<Tri>& T, const std::vector<std::uint32_t>& canon)
{
    std::vector<std::uint64_t> keys;
    keys.reserve(3 * T.size());
    for (const auto& t : T)
        for (int c = 0; c < 3; ++c) {
            const auto a = canon[t[static_cast<std::size_t>(c)]], b = canon[t[static_cast<std::size_t>((c + 1) % 3)]];
            if (a != b)
                keys.push_back(edge_key(a, b));
        }
    std::sort(keys.begin(), keys.end());
    WeldedEdges out;
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j] == keys[i])
            ++j;
        if (j - i > 2)
            out.touching.push_back(keys[i]);
        out.open += j - i == 1 ? 1 : 0;
        i = j;
    }
    return out;
}

// intersect::self_intersections() on the facets near the flagged ones only: the whole surface
// would cost a box tree of every facet per check (openfoam/motorBike: 331 k facets, 949 touching
// edges, seconds), and only facets whose boxes come near a moved vertex can start crossing.
std::vector<std::pair<std::uint32_t, std::uint32_t>>
crossings_near(const std::vector<Vec3>& P, const std::vector<Tri>& T, const std::vector<char>& subset)
{
    auto box_of = [&](const Tri& t) {
        Box3 b;
        for (const auto v : t)
            b.add(P[v]);
        return b;
    };
    // Cells of the median facet size (the biggest would take in most of a surface with a few
    // large facets; the flagged ones alone would make the others span many cells).
    std::vector<double> extent;
    bool any = false;
    for (std::size_t f = 0; f < T.size(); ++f) {
        const Box3 b = box_of(T[f]);
        extent.push_back(std::max({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z}));
        any = any || subset[f];
    }
    if (!any)
        return {};
    std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2), extent.end());
    const double cell = extent[extent.size() / 2];
    if (!(cell > 0.0))
        return intersect::self_intersections(P, T, &subset);
    // Clamped before the conversion: a cell index beyond ±2^40 (coordinates 1e34 over cells of
    // 1e-30 in a fuzzed file) would overflow long long, undefined behaviour (UBSan, session 15).
    // Clamped boxes still span more than the limit or share a cell: more candidates, none lost.
    auto lo = [&](double x) { return static_cast<long long>(::engine::detail::cell_floor(x / cell)); };
    // Calls f for every cell of the box (and a margin of one); false if it spans more than limit.
    auto cells = [&](const Box3& b, long long limit, auto&& f) {
        const long long x0 = lo(b.min.x) - 1, y0 = lo(b.min.y) - 1, z0 = lo(b.min.z) - 1;
        const long long x1 = lo(b.max.x) + 1, y1 = lo(b.max.y) + 1, z1 = lo(b.max.z) + 1;
        if (x1 - x0 >= limit || y1 - y0 >= limit || z1 - z0 >= limit ||
            (x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > limit)
            return false;
        for (long long x = x0; x <= x1; ++x)
            for (long long y = y0; y <= y1; ++y)
                for (long long z = z0; z <= z1; ++z)
                    if (f(detail::cell_key(x, y, z)))
                        return true;
        return true;
    };
    std::unordered_set<std::uint64_t> near;
    for (std::size_t f = 0; f < T.size(); ++f)
        if (subset[f] && !cells(box_of(T[f]), 4096, [&](std::uint64_t k) {
                near.insert(k);
                return false;
            }))
            return intersect::self_intersections(P, T, &subset); // a huge flagged facet: all
    Box3 all; // of the flagged facets, one cell wider: most facets are rejected by it alone
    for (std::size_t f = 0; f < T.size(); ++f)
        if (subset[f])
            for (const auto v : T[f])
                all.add(P[v]);
    all.min -= Vec3(cell);
    all.max += Vec3(cell);
    std::vector<Tri> local;
    std::vector<char> local_subset;
    std::vector<std::uint32_t> global;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        bool in = subset[f] != 0;
        if (!in) {
            const Box3 b = box_of(T[f]);
            if (b.min.x > all.max.x || b.max.x < all.min.x || b.min.y > all.max.y || b.max.y < all.min.y ||
                b.min.z > all.max.z || b.max.z < all.min.z)
                continue;
        }
        if (!in && !cells(box_of(T[f]), 4096, [&](std::uint64_t k) { return in = near.count(k) != 0; }))
            in = true; // a facet over many cells: always tested
        if (in) {
            local.push_back(T[f]);
            local_subset.push_back(subset[f]);
            global.push_back(f);
        }
    }
    auto pairs = intersect::self_intersections(P, local, &local_subset);
    for (auto& [a, b] : pairs) {
        a = global[a];
        b = global[b];
    }
    return pairs;
}

// Session 10, step 5: an edge where solids still touch after the vertex moves gets a dent.
// The two facets one solid has on the edge, (x, y, c) and (y', x', d), become (x, m, c),
// (m, y, c), (y', m, d), (m, x', d) with one new vertex m a hair into that solid from the
// edge's midpoint: the edge then has only the other solid's two facets, x and y stay where they
// are, nothing else moves. Where the vertex moves cannot act (the fan at one end is shared by
// both solids; an edge shorter than the float step; a fin whose -normal lies in the other
// solid's face: manifold/openscad-nonmanifold-crash) the dent still can, since it needs no
// split vertex and no fan to move. Every solid but one on the edge is dented. The solids on an
// edge are the sectors between its facets taken around it (a facet traversing the edge
// forwards has its inside clockwise of its ray in the frame (u, d x u), one traversing it
// backwards counter-clockwise), so the facets must alternate backward/forward around the edge.
// Candidates: depths from the smallest (two float steps, 1/256 of relative_offset * r) up,
// along the sector's bisector and at 30 % / 70 % of its angle; each rounded to float32 with
// to_float. Checked like step 4 on the coordinate-welded surface: the dent's facets must not
// cross anything or degenerate and m must be a position of its own; a failing dent tries its
// next candidate; all dents together are checked once more at the end (else none is kept).
struct DentOutcome
{
    std::size_t dents = 0;
    double depth = 0.0;
    std::vector<std::uint32_t> vertices;
};

DentOutcome dent_touching_edges(IndexedSoup& s, const std::vector<std::uint64_t>& touching,
                                const std::vector<std::uint32_t>& canon, const SeparateOptions& options, double r,
                                Progress& progress)
{
    DentOutcome out;
    auto& P = s.positions;
    auto& T = s.triangles;
    // Facets on each touching edge (by welded ids), with the corner where the edge starts.
    std::unordered_map<std::uint64_t, std::vector<std::pair<std::uint32_t, int>>> on_edge;
    for (const auto k : touching)
        on_edge[k];
    for (std::uint32_t f = 0; f < T.size(); ++f)
        for (int c = 0; c < 3; ++c) {
            const auto a = canon[T[f][static_cast<std::size_t>(c)]], b = canon[T[f][static_cast<std::size_t>((c + 1) % 3)]];
            if (a == b)
                continue;
            const auto it = on_edge.find(edge_key(a, b));
            if (it != on_edge.end())
                it->second.push_back({f, c});
        }
    auto float_step = [](const Vec3& p) {
        const double m = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
        const auto f = static_cast<float>(m);
        return static_cast<double>(std::nextafter(f, std::numeric_limits<float>::infinity())) - static_cast<double>(f);
    };
    auto rounded = [&](const Vec3& p) {
        return options.to_float ? Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z))
                                : p;
    };
    struct Option
    {
        std::uint32_t f1, f2; // f1 traverses the edge forwards (x -> y), f2 backwards
        int c1, c2;           // corner of f1 / f2 where the edge starts
        Vec3 p;               // the new vertex
    };
    struct Dent
    {
        std::vector<Option> options;
        std::size_t next = 0;
    };
    std::vector<Dent> dents;
    std::vector<char> taken(T.size(), 0);
    for (const auto k : touching) {
        const auto& fs = on_edge[k];
        if (fs.size() < 4 || fs.size() % 2 != 0)
            continue;
        const auto ea = static_cast<std::uint32_t>(k >> 32);
        const Vec3 A = P[ea];
        const Vec3 B = P[static_cast<std::uint32_t>(k & 0xffffffffu)];
        const Vec3 d = detail::unit_or_zero(B - A);
        if (d == Vec3(0.0))
            continue;
        struct Ray
        {
            double angle;
            std::uint32_t f;
            int c;
            bool forward;
        };
        std::vector<Ray> rays;
        Vec3 u(0.0), v(0.0);
        bool ok = true;
        for (const auto& [f, c] : fs) {
            const Tri& t = T[f];
            const bool forward = canon[t[static_cast<std::size_t>(c)]] == ea;
            const Vec3 w0 = P[t[static_cast<std::size_t>((c + 2) % 3)]] - A;
            const Vec3 w = w0 - glm::dot(w0, d) * d;
            if (u == Vec3(0.0)) {
                u = detail::unit_or_zero(w);
                v = glm::cross(d, u);
                if (u == Vec3(0.0)) {
                    ok = false;
                    break;
                }
            }
            rays.push_back({std::atan2(glm::dot(w, v), glm::dot(w, u)), f, c, forward});
        }
        if (!ok)
            continue;
        std::sort(rays.begin(), rays.end(), [](const Ray& p, const Ray& q) { return p.angle < q.angle; });
        // Alternation; the first solid starts at the first backward ray.
        const std::size_t n = rays.size();
        std::size_t first = n;
        for (std::size_t i = 0; i < n && ok; ++i) {
            ok = rays[i].forward != rays[(i + 1) % n].forward && rays[i].angle != rays[(i + 1) % n].angle;
            if (!rays[i].forward && first == n)
                first = i;
        }
        if (!ok || first == n)
            continue;
        const Vec3 mid = 0.5 * (A + B);
        const double fs_step = options.to_float ? float_step(mid) : 0.0;
        std::vector<double> depths{options.relative_offset * r / 256.0, options.relative_offset * r / 16.0,
                                   options.relative_offset * r};
        if (options.to_float)
            for (const double k2 : {2.0, 4.0, 8.0, 32.0})
                depths.push_back(k2 * fs_step);
        std::sort(depths.begin(), depths.end());
        // Candidates for the solid between rays lo and hi (its facets), appended to \p dent.
        auto add_options = [&](Dent& dent, const Ray& lo, const Ray& hi) {
            double span = hi.angle - lo.angle;
            if (span <= 0.0)
                span += 2.0 * 3.14159265358979323846;
            for (const double depth : depths) {
                if (!(depth > 0.0))
                    continue;
                for (const double frac : {0.5, 0.3, 0.7}) {
                    const double a = lo.angle + frac * span;
                    const Vec3 p = rounded(mid + depth * (std::cos(a) * u + std::sin(a) * v));
                    if (p == A || p == B)
                        continue;
                    if (std::none_of(dent.options.begin(), dent.options.end(),
                                     [&](const Option& o) { return o.f1 == hi.f && o.p == p; }))
                        dent.options.push_back({hi.f, lo.f, hi.c, lo.c, p});
                }
            }
        };
        if (n == 4) {
            // Two solids: either may take the dent (the first one's candidates first).
            const Ray &l0 = rays[first], &h0 = rays[(first + 1) % n], &l1 = rays[(first + 2) % n],
                      &h1 = rays[(first + 3) % n];
            if (taken[l0.f] || taken[h0.f] || taken[l1.f] || taken[h1.f])
                continue;
            Dent dent;
            add_options(dent, l0, h0);
            add_options(dent, l1, h1);
            if (dent.options.empty())
                continue;
            taken[l0.f] = taken[h0.f] = taken[l1.f] = taken[h1.f] = 1;
            dents.push_back(std::move(dent));
            continue;
        }
        // Every solid but the last one around the edge.
        for (std::size_t j = 0; j + 1 < n / 2; ++j) {
            const Ray& lo = rays[(first + 2 * j) % n];
            const Ray& hi = rays[(first + 2 * j + 1) % n];
            if (taken[lo.f] || taken[hi.f])
                continue;
            Dent dent;
            add_options(dent, lo, hi);
            if (dent.options.empty())
                continue;
            taken[lo.f] = taken[hi.f] = 1;
            dents.push_back(std::move(dent));
        }
    }
    if (dents.empty())
        return out;
    // The facets as they are; a dent adds one vertex and two facets, and changes two.
    const std::vector<Tri> T0 = T;
    const std::size_t nv0 = P.size(), nf0 = T.size();
    std::vector<char> active(dents.size(), 1);
    auto build = [&](std::vector<Vec3>& Pt, std::vector<Tri>& Tt, std::vector<std::uint32_t>& owner) {
        Pt.assign(P.begin(), P.begin() + static_cast<std::ptrdiff_t>(nv0));
        Tt = T0;
        owner.assign(nf0, invalid_id);
        for (std::uint32_t i = 0; i < dents.size(); ++i) {
            if (!active[i])
                continue;
            const Option& dn = dents[i].options[dents[i].next];
            const auto m = static_cast<std::uint32_t>(Pt.size());
            Pt.push_back(dn.p);
            for (const auto& [f, c] : {std::pair{dn.f1, dn.c1}, std::pair{dn.f2, dn.c2}}) {
                const Tri t = T0[f];
                const auto x = t[static_cast<std::size_t>(c)], y = t[static_cast<std::size_t>((c + 1) % 3)],
                           z = t[static_cast<std::size_t>((c + 2) % 3)];
                Tt[f] = Tri{x, m, z};
                Tt.push_back(Tri{m, y, z});
                owner[f] = i;
                owner.push_back(i);
            }
        }
    };
    std::vector<Vec3> Pt;
    std::vector<Tri> Tt;
    std::vector<std::uint32_t> owner;
    auto bad_dents = [&]() {
        build(Pt, Tt, owner);
        const auto cw = weld_by_position(Pt);
        std::vector<Tri> welded(Tt.size());
        std::vector<char> subset(Tt.size(), 0);
        std::vector<char> bad(dents.size(), 0);
        for (std::size_t f = 0; f < Tt.size(); ++f) {
            for (int c = 0; c < 3; ++c)
                welded[f][static_cast<std::size_t>(c)] = cw[Tt[f][static_cast<std::size_t>(c)]];
            subset[f] = owner[f] != invalid_id;
        }
        for (std::uint32_t v = static_cast<std::uint32_t>(nv0); v < Pt.size(); ++v)
            if (cw[v] != v) // m at a position that is taken: it would weld onto another vertex
                for (std::size_t f = 0; f < Tt.size(); ++f)
                    if (owner[f] != invalid_id && (Tt[f][0] == v || Tt[f][1] == v || Tt[f][2] == v))
                        bad[owner[f]] = 1;
        for (std::size_t f = 0; f < Tt.size(); ++f)
            if (subset[f] && intersect::degenerate(Pt, welded[f]))
                bad[owner[f]] = 1;
        for (const auto& [f, g] : crossings_near(Pt, welded, subset)) {
            if (owner[f] != invalid_id)
                bad[owner[f]] = 1;
            if (owner[g] != invalid_id)
                bad[owner[g]] = 1;
        }
        return bad;
    };
    for (int round = 0; round < 64; ++round) {
        progress.throw_if_stopped();
        const auto bad = bad_dents();
        bool any = false;
        for (std::size_t i = 0; i < dents.size(); ++i)
            if (active[i] && bad[i]) {
                any = true;
                if (++dents[i].next >= dents[i].options.size())
                    active[i] = 0;
            }
        if (!any)
            break;
    }
    {
        const auto bad = bad_dents();
        if (std::any_of(bad.begin(), bad.end(), [](char b) { return b != 0; }))
            return out; // nothing changed
    }
    if (std::none_of(active.begin(), active.end(), [](char a) { return a != 0; }))
        return out;
    // Keep them: positions, facets, and the part and provenance of the facet each piece is of
    // (the appended facets follow build()'s order: f1's piece, then f2's).
    std::vector<std::uint32_t> piece_of;
    for (std::uint32_t i = 0; i < dents.size(); ++i)
        if (active[i]) {
            const Option& o = dents[i].options[dents[i].next];
            piece_of.push_back(o.f1);
            piece_of.push_back(o.f2);
            out.vertices.push_back(static_cast<std::uint32_t>(nv0 + out.dents));
            const Tri& t1 = T0[o.f1];
            out.depth = std::max(out.depth, glm::length(o.p - 0.5 * (P[t1[static_cast<std::size_t>(o.c1)]] +
                                                                     P[t1[static_cast<std::size_t>((o.c1 + 1) % 3)]])));
            ++out.dents;
        }
    P = Pt;
    T = Tt;
    for (const auto f : piece_of) {
        s.part.push_back(s.part[f]);
        s.source_facet.push_back(s.source_facet[f]);
    }
    return out;
}

} // namespace

SeparateResult separate_touching(const IndexedSoup& surface, const SeparateOptions& options, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "separate_touching");
    if (!(options.relative_offset >= 0.0) || !std::isfinite(options.relative_offset))
        throw InvalidInput("separate_touching: relative_offset must be finite and >= 0");
    SeparateResult result;
    StageReport& report = result.report;
    report.stage = "separate";
    result.surface = surface;
    IndexedSoup& s = result.surface;
    auto finish = [&] {
        report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return std::move(result);
    };
    if (!options.enabled)
        return finish();
    double sliver_area_pairs = 0.0;
    progress.begin_phase("separate: touching edges", 0);
    auto touching = welded_edges(s.triangles, weld_by_position(s.positions)).touching;
    report.set_count("touching_edges_before", static_cast<double>(touching.size()));
    if (touching.empty()) {
        report.set_count("touching_edges_after", 0.0);
        return finish();
    }
    s.materialize();
    // 1b. (Session 10) Two facets on the same three positions facing opposite ways, with an edge
    // where solids touch: a sheet of no volume the float rounding made of two sub-triangles of
    // the arrangement (manifold/openscad-nonmanifold-crash.obj.stl: a pair of area 2.6e-11 on
    // two touching edges). Around the edge their rays coincide, so no radial pairing can put
    // them on one side; both go (each of their edges keeps the facets it had without them, in
    // balance, since the pair itself balances).
    std::size_t opposite_pairs = 0;
    {
        const auto canon0 = weld_by_position(s.positions);
        struct Key
        {
            std::array<std::uint32_t, 3> v;
            bool operator<(const Key& o) const { return v < o.v; }
        };
        std::map<Key, std::vector<std::pair<std::uint32_t, bool>>> by_corners; // facet, even rotation
        auto on_touching = [&](const Tri& t) {
            for (int c = 0; c < 3; ++c) {
                const auto a = canon0[t[static_cast<std::size_t>(c)]], b = canon0[t[static_cast<std::size_t>((c + 1) % 3)]];
                if (a != b && std::binary_search(touching.begin(), touching.end(), edge_key(a, b)))
                    return true;
            }
            return false;
        };
        for (std::uint32_t f = 0; f < s.triangles.size(); ++f) {
            const Tri& t = s.triangles[f];
            if (!on_touching(t))
                continue;
            std::array<std::uint32_t, 3> w{canon0[t[0]], canon0[t[1]], canon0[t[2]]};
            if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2])
                continue;
            // Rotate the smallest first; the orientation is then the order of the other two.
            while (w[0] > w[1] || w[0] > w[2])
                std::rotate(w.begin(), w.begin() + 1, w.end());
            const bool even = w[1] < w[2];
            if (!even)
                std::swap(w[1], w[2]);
            by_corners[Key{w}].push_back({f, even});
        }
        std::vector<char> keep(s.triangles.size(), 1);
        for (const auto& [k, fs] : by_corners) {
            (void)k;
            std::vector<std::uint32_t> even, odd;
            for (const auto& [f, e] : fs)
                (e ? even : odd).push_back(f);
            for (std::size_t i = 0; i < std::min(even.size(), odd.size()); ++i) {
                keep[even[i]] = keep[odd[i]] = 0;
                ++opposite_pairs;
                sliver_area_pairs += 2.0 * detail::facet_area(s.positions, s.triangles[even[i]]);
            }
        }
        if (opposite_pairs > 0) {
            s = detail::keep_facets(s, keep);
            touching = welded_edges(s.triangles, canon0).touching;
        }
    }
    report.set_count("opposite_pairs_removed", static_cast<double>(opposite_pairs));
    if (opposite_pairs > 0) {
        report.warnings.push_back("separate: " + std::to_string(opposite_pairs) +
                                  " pairs of opposite facets on the same corners at edges where solids touch removed "
                                  "(area " + std::to_string(sliver_area_pairs) + ")");
        if (touching.empty()) {
            report.set_count("touching_edges_after", 0.0);
            return finish();
        }
    }
    // 2. One copy per fan.
    std::size_t slivers = 0;
    double sliver_area = 0.0;
    // The welding by position after the split (copies keep their positions; nothing moves until
    // step 3, so every step until then shares it).
    std::vector<std::uint32_t> canon;
    {
        const EdgeTable table = build_edge_table(s.triangles, s.positions.size());
        const detail::Adjacency adj = detail::pair_edges(s, table, false);
        const auto split = detail::split_fans(s, adj);
        report.set_count("vertices_split", static_cast<double>(split.copies.size()));
        // 2b. A closed shell of its own that encloses next to no volume, on a touching edge: two
        // triangulations of one slightly non-planar quad (or polygon) facing opposite ways, a wall
        // two solids share whose sides the float rounding of the input tilted apart (thingi10k/
        // 96582: quads 3 x 3 with 1e-6 out of plane). The union keeps it as a sliver cavity
        // touching the rest along the polygon's rim, four facets on each rim edge, and no move
        // can separate it (its facets are all on the rim). Its facets go; the rim then has the
        // two facets of the solids around it.
        std::size_t count = 0;
        const auto comp = detail::facet_components(adj, s.triangles.size(), count);
        std::vector<double> area(count, 0.0), volume(count, 0.0);
        std::vector<char> closed_comp(count, 1), on_rim(count, 0);
        std::vector<Vec3> origin(count, Vec3(0.0));
        std::vector<char> has_origin(count, 0);
        canon = weld_by_position(s.positions);
        const auto& canon0 = canon;
        for (std::size_t f = 0; f < s.triangles.size(); ++f) {
            const Tri& t = s.triangles[f];
            const auto c = comp[f];
            if (!has_origin[c]) {
                origin[c] = s.positions[t[0]];
                has_origin[c] = 1;
            }
            // Relative to a point of the shell: the volume of a sliver far from the origin is
            // the difference of large terms otherwise.
            const Vec3 a = s.positions[t[0]] - origin[c], b = s.positions[t[1]] - origin[c],
                       d = s.positions[t[2]] - origin[c];
            volume[c] += glm::dot(a, glm::cross(b, d)) / 6.0;
            area[c] += detail::facet_area(s.positions, t);
            for (int k = 0; k < 3; ++k) {
                if (adj.across[3 * f + static_cast<std::size_t>(k)] == invalid_id)
                    closed_comp[c] = 0;
                const auto x = canon0[t[static_cast<std::size_t>(k)]], y = canon0[t[static_cast<std::size_t>((k + 1) % 3)]];
                if (std::binary_search(touching.begin(), touching.end(), edge_key(x, y)))
                    on_rim[c] = 1;
            }
        }
        const double r0 = bounding_box(s.positions).diagonal();
        std::vector<char> keep(s.triangles.size(), 1);
        std::vector<char> sliver(count, 0);
        for (std::size_t c = 0; c < count; ++c)
            if (closed_comp[c] && on_rim[c] && area[c] > 0.0 &&
                3.0 * std::abs(volume[c]) / area[c] < options.sliver_thickness * r0) {
                sliver[c] = 1;
                ++slivers;
                sliver_area += area[c];
            }
        if (slivers > 0) {
            for (std::size_t f = 0; f < s.triangles.size(); ++f)
                keep[f] = !sliver[comp[f]];
            s = detail::keep_facets(s, keep);
        }
    }
    report.set_count("sliver_shells_removed", static_cast<double>(slivers));
    report.set_count("sliver_area_removed", sliver_area);
    if (slivers > 0) {
        report.warnings.push_back("separate: " + std::to_string(slivers) +
                                  " closed shells of next to no volume on edges where solids touch removed "
                                  "(area " + std::to_string(sliver_area) + ")");
        touching = welded_edges(s.triangles, canon).touching; // keep_facets keeps the positions
        if (touching.empty()) {
            report.set_count("touching_edges_after", 0.0);
            return finish();
        }
    }
    progress.throw_if_stopped();
    // 3. Copies on a touching edge, with a closed fan, move into their solid.
    auto& P = s.positions;
    const auto& T = s.triangles;
    std::vector<std::uint32_t> members(P.size(), 0); // vertices per welded position
    for (std::uint32_t v = 0; v < P.size(); ++v)
        ++members[canon[v]];
    const EdgeTable table = build_edge_table(T, P.size());
    std::vector<char> closed(P.size(), 1), on_touching(P.size(), 0), used(P.size(), 0);
    std::vector<double> shortest(P.size(), std::numeric_limits<double>::max());
    for (std::size_t e = 0; e < table.size(); ++e) {
        const auto a = table.edges[e].v0, b = table.edges[e].v1;
        // Balanced: as many facets traverse the edge one way as the other (an edge where the
        // rounding left two sheets meeting, four facets, still bounds an inside).
        const auto n = table.use_count(e);
        std::size_t forward = 0;
        for (std::size_t k = 0; k < n; ++k)
            forward += traverses_forward(T, table.uses[table.offsets[e] + k]) ? 1 : 0;
        const bool ok = n >= 2 && 2 * forward == n;
        if (!ok)
            closed[a] = closed[b] = 0;
        const double l = glm::length(P[b] - P[a]);
        shortest[a] = std::min(shortest[a], l);
        shortest[b] = std::min(shortest[b], l);
        if (std::binary_search(touching.begin(), touching.end(), edge_key(canon[a], canon[b])))
            on_touching[a] = on_touching[b] = 1;
    }
    // Only closed shells are solids with an inside to move into (the union also passes open
    // shells through untouched): a vertex of a shell with any open or inconsistent edge stays.
    {
        detail::UnionFind shell(P.size());
        for (const auto& t : T) {
            shell.unite(t[0], t[1]);
            shell.unite(t[1], t[2]);
        }
        std::vector<char> shell_open(P.size(), 0);
        for (std::uint32_t v = 0; v < P.size(); ++v)
            if (!closed[v])
                shell_open[shell.find(v)] = 1;
        for (std::uint32_t v = 0; v < P.size(); ++v)
            closed[v] = closed[v] && !shell_open[shell.find(v)];
    }
    std::vector<Vec3> normal(P.size(), Vec3(0.0));
    for (const auto& t : T)
        for (const auto v : t) {
            normal[v] += detail::facet_cross(P, t);
            used[v] = 1;
        }
    const double r = bounding_box(P).diagonal();
    const std::vector<Vec3> before = P;
    // Candidates: a closed fan on a touching edge, with a copy elsewhere at its position.
    struct Move
    {
        std::uint32_t v;
        Vec3 dir;
        double d;
        Vec3 along; // second choice: towards the mean of the fan's other corners
    };
    // The mean of the neighbours: where the fan is a thin plate (two sheets facing opposite
    // ways, thingi10k/73338), the normals cancel and -normal points through a sheet, while
    // the way along the plate towards its inside retracts the tip from the other solid.
    std::vector<Vec3> corner_sum(P.size(), Vec3(0.0));
    std::vector<std::uint32_t> corner_count(P.size(), 0);
    for (const auto& t : T)
        for (int c = 0; c < 3; ++c) {
            const auto v = t[static_cast<std::size_t>(c)];
            for (int k = 1; k < 3; ++k) {
                corner_sum[v] += P[t[static_cast<std::size_t>((c + k) % 3)]];
                ++corner_count[v];
            }
        }
    std::vector<Move> todo;
    for (std::uint32_t v = 0; v < P.size(); ++v) {
        if (!used[v] || !on_touching[v] || !closed[v] || members[canon[v]] < 2)
            continue;
        const Vec3 dir = -detail::unit_or_zero(normal[v]);
        const double d = std::min(options.relative_offset * r, 0.01 * shortest[v]);
        const Vec3 along = detail::unit_or_zero(corner_sum[v] / static_cast<double>(corner_count[v]) - P[v]);
        if (dir != Vec3(0.0) && d > 0.0)
            todo.push_back({v, dir, d, along});
    }
    // 4. Checked as a checker sees the file: facets welded by position. A facet around a moved
    // vertex that crosses another or degenerates sends its moved corners back, to be tried again
    // closer (1/16 of the distance, twice); what is left must have fewer touching edges and no
    // more open ones, else nothing moves.
    const auto& canon_before = canon; // P == before here
    // Only vertices at the candidates' positions can change their welding (the moves are far
    // below every edge): the welding of the others is computed once.
    std::vector<std::uint32_t> group_vertices;
    {
        std::vector<char> group(P.size(), 0);
        for (const auto& m : todo)
            group[canon_before[m.v]] = 1;
        for (std::uint32_t v = 0; v < P.size(); ++v)
            if (group[canon_before[v]])
                group_vertices.push_back(v);
    }
    auto weld_now = [&] {
        std::vector<std::uint32_t> c = canon_before;
        std::vector<Vec3> pos;
        for (const auto v : group_vertices)
            pos.push_back(P[v]);
        const auto local = weld_by_position(pos);
        for (std::size_t i = 0; i < group_vertices.size(); ++i)
            c[group_vertices[i]] = group_vertices[local[i]];
        return c;
    };
    std::vector<char> is_moved(P.size(), 0);
    // The facets on the coordinate-welded surface as it is now, and which of them have a moved
    // vertex (the only ones that can have started to cross).
    auto welded_and_moved = [&]() {
        const auto canon_now = weld_now();
        std::vector<Tri> welded(T.size());
        std::vector<char> subset(T.size(), 0);
        for (std::size_t f = 0; f < T.size(); ++f) {
            for (int c = 0; c < 3; ++c)
                welded[f][static_cast<std::size_t>(c)] = canon_now[T[f][static_cast<std::size_t>(c)]];
            for (const auto v : T[f])
                subset[f] = subset[f] || is_moved[v];
        }
        return std::pair{std::move(welded), std::move(subset)};
    };
    std::vector<std::uint32_t> moved;
    std::size_t sent_back = 0;
    // With float output a move below the float spacing at the vertex rounds back onto it: the
    // union's rounding leaves touching edges a float step or two long (thingi10k/68435: 1e-7 to
    // 5e-6 at coordinates ~10), whose 1 % bound is far below that. Such a copy moves by two
    // float steps instead (the crossing and degeneracy checks below still decide); a distance
    // that gives the same point as the previous scale is not tried again.
    auto float_step = [](const Vec3& p) {
        const double m = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
        const auto f = static_cast<float>(m);
        return static_cast<double>(std::nextafter(f, std::numeric_limits<float>::infinity())) - static_cast<double>(f);
    };
    std::vector<double> last_distance(P.size(), -1.0);
    // Three distances along -normal; what still crosses then, three along the fan.
    for (int phase = 0; phase < 6; ++phase) {
        const double scale = phase % 3 == 0 ? 1.0 : phase % 3 == 1 ? 1.0 / 16.0 : 1.0 / 256.0;
        if (phase == 3)
            for (auto& m : todo) {
                m.dir = m.along;
                last_distance[m.v] = -1.0;
            }
        for (const auto& m : todo) {
            if (m.dir == Vec3(0.0))
                continue;
            auto place = [&](double d) {
                Vec3 p = before[m.v] + d * m.dir;
                if (options.to_float)
                    p = Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
                return p;
            };
            double d = scale * m.d;
            Vec3 p = place(d);
            if (p == before[m.v] && options.to_float) {
                d = std::max(d, 2.0 * float_step(before[m.v]));
                p = place(d);
            }
            if (p == before[m.v] || d == last_distance[m.v])
                continue;
            last_distance[m.v] = d;
            P[m.v] = p;
            is_moved[m.v] = 1;
            moved.push_back(m.v);
        }
        std::vector<Move> again;
        for (int round = 0; round < 8 && !moved.empty(); ++round) {
            progress.throw_if_stopped();
            const auto [welded, subset] = welded_and_moved();
            std::vector<std::uint32_t> bad;
            for (std::uint32_t f = 0; f < T.size(); ++f)
                if (subset[f] && intersect::degenerate(P, welded[f]))
                    bad.push_back(f);
            for (const auto& [f, g] : crossings_near(P, welded, subset)) {
                bad.push_back(f);
                bad.push_back(g);
            }
            if (bad.empty())
                break;
            for (const auto f : bad)
                for (const auto v : T[f])
                    if (is_moved[v]) {
                        is_moved[v] = 0;
                        P[v] = before[v];
                        ++sent_back;
                        for (const auto& m : todo)
                            if (m.v == v)
                                again.push_back(m);
                    }
            moved.erase(std::remove_if(moved.begin(), moved.end(), [&](std::uint32_t v) { return !is_moved[v]; }),
                        moved.end());
        }
        todo = std::move(again);
        if (todo.empty())
            break;
    }
    {
        // Anything still crossing after the last round stays where it was.
        const auto [welded, subset] = welded_and_moved();
        bool bad = false;
        for (std::uint32_t f = 0; f < T.size() && !bad; ++f)
            bad = subset[f] && intersect::degenerate(P, welded[f]);
        if (bad || (!moved.empty() && !crossings_near(P, welded, subset).empty())) {
            P = before;
            moved.clear();
        }
    }
    bool ok = !moved.empty();
    if (ok) {
        const WeldedEdges after = welded_edges(T, weld_by_position(P));
        ok = after.touching.size() < touching.size() && after.open <= welded_edges(T, canon_before).open;
    }
    report.set_count("vertices_sent_back", static_cast<double>(sent_back));
    if (!ok) {
        report.set_count("separation_reverted", moved.empty() ? 0.0 : 1.0);
        P = before;
        moved.clear();
    }
    // 5. Dents where solids still touch.
    DentOutcome dents;
    if (options.dents) {
        const auto canon_now = weld_by_position(P);
        const auto left = welded_edges(T, canon_now).touching;
        if (!left.empty())
            dents = dent_touching_edges(s, left, canon_now, options, r, progress);
    }
    // 6. An edge still touching that is shorter than four float steps (a dent deep enough for
    // the float grid pokes through the other facets at its ends: manifold/Offset1.obj.stl, an
    // edge 9.8e-4 long at |y| = 20 170, where the step is 2e-3): collapsed, one end onto the
    // other (both float points; each way tried), the facets on it dropped. Kept only if nothing
    // around the moved end crosses or degenerates and there are fewer touching edges and no more
    // open ones; at most 64 edges.
    std::size_t collapsed = 0;
    if (options.dents && options.to_float) {
        for (int iter = 0; iter < 64; ++iter) {
            progress.throw_if_stopped();
            const auto cw = weld_by_position(P);
            const WeldedEdges now = welded_edges(T, cw);
            bool done_one = false;
            for (std::size_t i = 0; i < now.touching.size() && i < 64 && !done_one; ++i) {
                const auto a = static_cast<std::uint32_t>(now.touching[i] >> 32);
                const auto b = static_cast<std::uint32_t>(now.touching[i] & 0xffffffffu);
                if (glm::length(P[a] - P[b]) > 4.0 * float_step(P[a]))
                    continue;
                for (int way = 0; way < 2 && !done_one; ++way) {
                    const auto from = way == 0 ? b : a, to = way == 0 ? a : b;
                    IndexedSoup trial = s;
                    std::vector<char> moved_v(P.size(), 0);
                    for (std::uint32_t x = 0; x < P.size(); ++x)
                        if (cw[x] == from) {
                            trial.positions[x] = P[to];
                            moved_v[x] = 1;
                        }
                    std::vector<char> keep(T.size(), 1);
                    for (std::size_t f = 0; f < T.size(); ++f) {
                        int ends = 0;
                        for (const auto x : T[f])
                            ends += cw[x] == from || cw[x] == to ? 1 : 0;
                        keep[f] = ends < 2;
                    }
                    trial = detail::keep_facets(trial, keep);
                    const auto cw2 = weld_by_position(trial.positions);
                    std::vector<Tri> welded(trial.triangles.size());
                    std::vector<char> subset(trial.triangles.size(), 0);
                    bool bad = false;
                    for (std::size_t f = 0; f < trial.triangles.size(); ++f) {
                        for (int c = 0; c < 3; ++c) {
                            const auto x = trial.triangles[f][static_cast<std::size_t>(c)];
                            welded[f][static_cast<std::size_t>(c)] = cw2[x];
                            subset[f] = subset[f] || moved_v[x];
                        }
                        bad = bad || (subset[f] && intersect::degenerate(trial.positions, welded[f]));
                    }
                    if (bad || !crossings_near(trial.positions, welded, subset).empty())
                        continue;
                    const WeldedEdges after = welded_edges(trial.triangles, cw2);
                    if (after.touching.size() >= now.touching.size() || after.open > now.open)
                        continue;
                    s = std::move(trial);
                    ++collapsed;
                    done_one = true;
                }
            }
            if (!done_one)
                break;
        }
    }
    report.set_count("touching_edges_collapsed", static_cast<double>(collapsed));
    if (collapsed > 0)
        report.warnings.push_back("separate: " + std::to_string(collapsed) +
                                  " edges where solids touched, shorter than four float steps, collapsed");
    report.set_count("edges_dented", static_cast<double>(dents.dents));
    report.set_count("dent_depth", dents.depth);
    if (dents.dents > 0) {
        detail::element_set(report.changed, "dent_vertex", ElementType::Vertex,
                            "new vertices a hair into one solid where two touched along an edge (the edge "
                            "keeps the other solid's two facets)")
            .ids = dents.vertices;
        report.warnings.push_back("separate: " + std::to_string(dents.dents) +
                                  " edges where solids still touched dented by at most " +
                                  std::to_string(dents.depth) + " into one of them");
    }
    double distance = 0.0;
    for (const auto v : moved)
        distance = std::max(distance, glm::length(P[v] - before[v]));
    report.set_count("touching_edges_after",
                     static_cast<double>(welded_edges(T, weld_by_position(P)).touching.size()));
    report.set_count("vertices_separated", static_cast<double>(moved.size()));
    report.set_count("separation_distance", distance);
    if (!moved.empty()) {
        detail::element_set(report.changed, "separated_vertex", ElementType::Vertex,
                            "copies of a vertex on an edge where solids touch, moved into their own solid")
            .ids = moved;
        report.warnings.push_back("separate: " + std::to_string(moved.size()) +
                                  " vertices where solids touch along an edge moved apart by at most " +
                                  std::to_string(distance) + " (into their own solid)");
    }
    return finish();
}

} // namespace engine
