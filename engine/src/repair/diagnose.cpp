#include "engine/repair/diagnose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "engine/core/edges.h"
#include "engine/core/predicates.h"

namespace engine {

namespace {

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

// The pieces below are shared by diagnose() and rediagnose(), so that both compute every
// figure with the same expressions in the same order (the equality test relies on it).

ElementSet boundary_set() { return {"boundary_edge", ElementType::Edge, "edges used by exactly one facet", {}, {}}; }
ElementSet nonmanifold_set()
{
    return {"nonmanifold_edge", ElementType::Edge, "edges used by more than two facets", {}, {}};
}
ElementSet inconsistent_set()
{
    return {"inconsistent_edge", ElementType::Edge, "edges whose two facets traverse them in the same direction",
            {}, {}};
}
ElementSet degenerate_set()
{
    return {"degenerate_facet", ElementType::Facet, "facets with a repeated vertex or three exactly collinear corners",
            {}, {}};
}
ElementSet high_aspect_set()
{
    return {"high_aspect_facet", ElementType::Facet, "facets failing the paper's aspect-ratio test (eq. 4)", {}, {}};
}
ElementSet sliver_set()
{
    return {"sliver_facet", ElementType::Facet, "non-degenerate facets thinner than the sliver ratio", {}, {}};
}
ElementSet duplicate_set()
{
    return {"duplicate_facet", ElementType::Facet, "facets on the same three vertices as an earlier facet", {}, {}};
}

void check_vertices(const Tri& t, std::size_t vertex_count, const char* who)
{
    for (const auto v : t)
        if (v >= vertex_count)
            throw InvalidInput(std::string(who) + ": a triangle refers to vertex " + std::to_string(v) + " of " +
                               std::to_string(vertex_count));
}

// Edge status by its uses: 1 boundary, 2 non-manifold, 3 inconsistent, 0 fine.
enum EdgeKind : int { edge_ok = 0, edge_boundary = 1, edge_nonmanifold = 2, edge_inconsistent = 3 };

EdgeKind classify(std::uint32_t uses, bool first_forward, bool second_forward)
{
    if (uses == 1)
        return edge_boundary;
    if (uses > 2)
        return edge_nonmanifold;
    return uses == 2 && first_forward == second_forward ? edge_inconsistent : edge_ok;
}

// Shells: facets connected through shared vertices (union-find on vertices), numbered in order
// of their first facet.
void compute_shells(const IndexedSoup& surface, Diagnosis& d)
{
    const auto& T = surface.triangles;
    std::vector<std::uint32_t> parent(surface.positions.size());
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& t : T)
        for (int c = 1; c < 3; ++c) {
            const auto a = find_root(parent, t[0]);
            const auto b = find_root(parent, t[static_cast<std::size_t>(c)]);
            if (a != b)
                parent[std::max(a, b)] = std::min(a, b);
        }
    std::vector<std::uint32_t> shell_of_root(surface.positions.size(), invalid_id);
    d.shells = 0;
    d.shell_of_facet.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f) {
        const auto r = find_root(parent, T[f][0]);
        if (shell_of_root[r] == invalid_id)
            shell_of_root[r] = static_cast<std::uint32_t>(d.shells++);
        d.shell_of_facet[f] = shell_of_root[r];
    }
}

// Area and signed volume of one facet (summed in facet order by both entries).
struct FacetMeasure
{
    double area, volume, dbl_area;
};

FacetMeasure measure(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const Vec3 cr = glm::cross(b - a, c - a);
    const double dbl_area = glm::length(cr);
    return {0.5 * dbl_area, glm::dot(a, glm::cross(b, c)) / 6.0, dbl_area};
}

// The per-facet tests: bit 0 degenerate, bit 1 high aspect, bit 2 sliver.
unsigned facet_tests(const Tri& t, const Vec3& a, const Vec3& b, const Vec3& c, double dbl_area, double cos_alpha,
                     double sliver_ratio)
{
    unsigned bits = 0;
    const bool topo = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (topo || collinear_exact(a, b, c))
        bits |= 1u;
    if (is_high_aspect(a, b, c, cos_alpha))
        bits |= 2u;
    if (!topo && dbl_area > 0.0) {
        const double l2 = std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
        if (l2 > 0.0 && dbl_area / l2 < sliver_ratio)
            bits |= 4u;
    }
    return bits;
}

double cos_alpha_of(const DiagnoseOptions& options)
{
    return std::cos(options.alpha_degrees * 3.14159265358979323846 / 180.0);
}

// Counts and flagged sets into the report, in the one order both entries use.
void finish_report(Diagnosis& d, std::vector<ElementSet> sets)
{
    StageReport& report = d.report;
    report.stage = "diagnose";
    report.set_count("facets", static_cast<double>(d.facets));
    report.set_count("vertices", static_cast<double>(d.vertices));
    report.set_count("parts", static_cast<double>(d.parts));
    report.set_count("edges", static_cast<double>(d.edges));
    report.set_count("boundary_edges", static_cast<double>(d.boundary_edges));
    report.set_count("nonmanifold_edges", static_cast<double>(d.nonmanifold_edges));
    report.set_count("inconsistent_edges", static_cast<double>(d.inconsistent_edges));
    report.set_count("shells", static_cast<double>(d.shells));
    report.set_count("degenerate_facets", static_cast<double>(d.degenerate_facets));
    report.set_count("duplicate_facets", static_cast<double>(d.duplicate_facets));
    report.set_count("high_aspect_facets", static_cast<double>(d.high_aspect_facets));
    report.set_count("slivers", static_cast<double>(d.slivers));
    report.set_count("area", d.area);
    report.set_count("signed_volume", d.signed_volume);
    for (auto& set : sets)
        if (!set.ids.empty())
            report.flagged.push_back(std::move(set));
}

} // namespace

bool is_high_aspect(const Vec3& a, const Vec3& b, const Vec3& c, double cos_alpha)
{
    double l[3] = {glm::length(b - a), glm::length(c - b), glm::length(a - c)};
    std::sort(l, l + 3); // l[2] = l1 (longest) >= l[1] = l2 >= l[0] = l3
    if (!(l[2] > 0.0))
        return true; // all corners coincide
    // Eq. 4 as printed, (l2+l3)/(l1 cos a) < 1, can never hold (triangle inequality); the
    // intended test is that the facet is within about alpha of being flat: (l2+l3) cos a < l1.
    return (l[1] + l[0]) * cos_alpha < l[2];
}

Diagnosis diagnose(const IndexedSoup& surface, const DiagnoseOptions& options, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    const auto& P = surface.positions;
    const auto& T = surface.triangles;
    const std::size_t nf = T.size();
    for (const auto& t : T)
        check_vertices(t, P.size(), "diagnose");

    Diagnosis d;
    d.facets = nf;
    d.parts = surface.part_count();

    // Vertices that are used, and their bounding box.
    {
        std::vector<char> used(P.size(), 0);
        for (const auto& t : T)
            for (const auto v : t)
                used[v] = 1;
        for (std::size_t v = 0; v < P.size(); ++v)
            if (used[v]) {
                ++d.vertices;
                d.bbox.add(P[v]);
            }
    }

    // Edges.
    progress.begin_phase("diagnose: edges", 0);
    progress.throw_if_stopped();
    const EdgeTable edges = build_edge_table(T, P.size());
    d.edges = edges.size();
    ElementSet boundary = boundary_set(), nonmanifold = nonmanifold_set(), inconsistent = inconsistent_set();
    for (std::size_t e = 0; e < edges.size(); ++e) {
        const auto n = edges.use_count(e);
        const auto k = edges.offsets[e];
        const EdgeKind kind =
            classify(n, traverses_forward(T, edges.uses[k]), n > 1 && traverses_forward(T, edges.uses[k + 1]));
        ElementSet* target = kind == edge_boundary      ? &boundary
                             : kind == edge_nonmanifold ? &nonmanifold
                             : kind == edge_inconsistent ? &inconsistent
                                                         : nullptr;
        if (target) {
            target->ids.push_back(edges.edges[e].v0);
            target->ids.push_back(edges.edges[e].v1);
        }
    }
    d.boundary_edges = boundary.item_count();
    d.nonmanifold_edges = nonmanifold.item_count();
    d.inconsistent_edges = inconsistent.item_count();

    progress.begin_phase("diagnose: shells", 0);
    progress.throw_if_stopped();
    compute_shells(surface, d);

    // Per-facet geometry: degenerate (exact), high aspect (eq. 4), slivers, area, volume.
    progress.begin_phase("diagnose: facets", nf);
    ElementSet degenerate = degenerate_set(), high_aspect = high_aspect_set(), slivers = sliver_set();
    const double cos_alpha = cos_alpha_of(options);
    for (std::uint32_t f = 0; f < nf; ++f) {
        if ((f & 0xffff) == 0) {
            progress.throw_if_stopped();
            progress.advance(std::min<std::size_t>(0x10000, nf - f));
        }
        const auto& t = T[f];
        const Vec3 &a = P[t[0]], &b = P[t[1]], &c = P[t[2]];
        const FacetMeasure m = measure(a, b, c);
        d.area += m.area;
        d.signed_volume += m.volume;
        const unsigned bits = facet_tests(t, a, b, c, m.dbl_area, cos_alpha, options.sliver_ratio);
        if (bits & 1u)
            degenerate.ids.push_back(f);
        if (bits & 2u)
            high_aspect.ids.push_back(f);
        if (bits & 4u)
            slivers.ids.push_back(f);
    }
    d.degenerate_facets = degenerate.ids.size();
    d.high_aspect_facets = high_aspect.ids.size();
    d.slivers = slivers.ids.size();

    // Duplicate facets: the same vertex set as an earlier facet (either orientation).
    progress.begin_phase("diagnose: duplicates", 0);
    progress.throw_if_stopped();
    ElementSet duplicate = duplicate_set();
    {
        std::vector<std::uint32_t> order(nf);
        std::iota(order.begin(), order.end(), 0u);
        auto sorted = [&](std::uint32_t f) {
            Tri s = T[f];
            std::sort(s.begin(), s.end());
            return s;
        };
        std::vector<Tri> keys(nf);
        for (std::uint32_t f = 0; f < nf; ++f)
            keys[f] = sorted(f);
        std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
            return keys[x] != keys[y] ? keys[x] < keys[y] : x < y;
        });
        for (std::size_t i = 1; i < nf; ++i)
            if (keys[order[i]] == keys[order[i - 1]])
                duplicate.ids.push_back(order[i]);
        std::sort(duplicate.ids.begin(), duplicate.ids.end());
    }
    d.duplicate_facets = duplicate.ids.size();

    std::vector<ElementSet> sets;
    for (auto* set : {&boundary, &nonmanifold, &inconsistent, &degenerate, &duplicate, &high_aspect, &slivers})
        sets.push_back(std::move(*set));
    finish_report(d, std::move(sets));
    d.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
}

std::size_t SurfaceChange::kept_count(std::size_t old_facets) const
{
    if (new_facet_id.empty())
        return old_facets;
    return static_cast<std::size_t>(
        std::count_if(new_facet_id.begin(), new_facet_id.end(), [](std::uint32_t g) { return g != invalid_id; }));
}

SurfaceChange compose_changes(const SurfaceChange& first, const SurfaceChange& second, std::size_t old_facets,
                              std::size_t middle_facets)
{
    SurfaceChange out;
    auto second_id = [&](std::uint32_t g) {
        return second.new_facet_id.empty() ? g : g < second.new_facet_id.size() ? second.new_facet_id[g] : invalid_id;
    };
    if (!first.new_facet_id.empty() || !second.new_facet_id.empty()) {
        out.new_facet_id.resize(old_facets);
        for (std::size_t f = 0; f < old_facets; ++f) {
            const std::uint32_t g = first.new_facet_id.empty() ? static_cast<std::uint32_t>(f) : first.new_facet_id[f];
            out.new_facet_id[f] = g == invalid_id ? invalid_id : second_id(g);
        }
    }
    // The middle surface's changed facets (listed, or appended by the first change), carried on.
    const std::size_t first_kept = first.kept_count(old_facets);
    auto carry = [&](std::uint32_t g) {
        const std::uint32_t h = second_id(g);
        if (h != invalid_id)
            out.changed_facets.push_back(h);
    };
    for (const auto g : first.changed_facets)
        carry(g);
    for (std::size_t g = first_kept; g < middle_facets; ++g)
        carry(static_cast<std::uint32_t>(g));
    out.changed_facets.insert(out.changed_facets.end(), second.changed_facets.begin(), second.changed_facets.end());
    out.moved_vertices = first.moved_vertices;
    out.moved_vertices.insert(out.moved_vertices.end(), second.moved_vertices.begin(), second.moved_vertices.end());
    return out;
}

namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b)
{
    return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

Tri sorted_key(Tri t)
{
    std::sort(t.begin(), t.end());
    return t;
}

// The old edge set without the edges in `affected` (sorted keys), merged with `fresh` (sorted
// keys of affected edges now in the set): the result is in edge-table order, (v0, v1).
std::vector<std::uint32_t> merge_edge_set(const ElementSet* old, const std::vector<std::uint64_t>& affected,
                                          const std::vector<std::uint64_t>& fresh)
{
    std::vector<std::uint64_t> kept;
    if (old) {
        kept.reserve(old->ids.size() / 2);
        for (std::size_t i = 0; i + 1 < old->ids.size(); i += 2) {
            const std::uint64_t key = (std::uint64_t{old->ids[i]} << 32) | old->ids[i + 1];
            if (!std::binary_search(affected.begin(), affected.end(), key))
                kept.push_back(key);
        }
    }
    std::vector<std::uint64_t> all(kept.size() + fresh.size());
    std::merge(kept.begin(), kept.end(), fresh.begin(), fresh.end(), all.begin());
    std::vector<std::uint32_t> ids;
    ids.reserve(2 * all.size());
    for (const auto key : all) {
        ids.push_back(static_cast<std::uint32_t>(key >> 32));
        ids.push_back(static_cast<std::uint32_t>(key));
    }
    return ids;
}

// The old facet set remapped to new ids, without the re-tested facets, merged with `fresh`
// (sorted new ids). The map keeps order, so the remapped ids stay sorted.
std::vector<std::uint32_t> merge_facet_set(const ElementSet* old, const std::vector<std::uint32_t>& new_facet_id,
                                           const std::vector<char>& retested, const std::vector<std::uint32_t>& fresh)
{
    std::vector<std::uint32_t> kept;
    if (old)
        for (const auto f : old->ids) {
            const std::uint32_t g = new_facet_id.empty() ? f : new_facet_id[f];
            if (g != invalid_id && !retested[g])
                kept.push_back(g);
        }
    std::vector<std::uint32_t> ids(kept.size() + fresh.size());
    std::merge(kept.begin(), kept.end(), fresh.begin(), fresh.end(), ids.begin());
    return ids;
}

// Vertex -> facet-corner incidence (CSR) of the few vertices the update looks at: one pass
// over the facets collects their corners (in facet order), a counting pass files them by
// vertex. The same pass marks the used vertices. No sort of the surface, nothing allocated per
// vertex of the surface but two byte flags.
struct LocalIncidence
{
    std::vector<std::uint32_t> vertices; // sorted
    std::vector<std::uint32_t> offsets;  // vertices.size() + 1
    std::vector<std::uint32_t> corners;  // facet * 3 + corner

    std::pair<std::uint32_t, std::uint32_t> range(std::uint32_t v) const
    {
        const auto it = std::lower_bound(vertices.begin(), vertices.end(), v);
        if (it == vertices.end() || *it != v)
            return {0, 0};
        const auto i = static_cast<std::size_t>(it - vertices.begin());
        return {offsets[i], offsets[i + 1]};
    }
    static std::uint32_t facet(std::uint32_t corner) { return corner / 3; }
    static std::size_t corner_index(std::uint32_t corner) { return corner % 3; }
};

LocalIncidence build_local_incidence(const std::vector<Tri>& T, std::size_t vertex_count,
                                     std::vector<std::uint32_t> marked, std::vector<char>& used)
{
    LocalIncidence inc;
    std::sort(marked.begin(), marked.end());
    marked.erase(std::unique(marked.begin(), marked.end()), marked.end());
    std::vector<char> mark(vertex_count, 0);
    for (const auto v : marked)
        mark[v] = 1;
    used.assign(vertex_count, 0);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> hits; // (vertex, corner)
    const auto nf = static_cast<std::uint32_t>(T.size());
    for (std::uint32_t f = 0; f < nf; ++f)
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint32_t v = T[f][c];
            used[v] = 1;
            if (mark[v])
                hits.push_back({v, f * 3 + c});
        }
    inc.vertices = std::move(marked);
    inc.offsets.assign(inc.vertices.size() + 1, 0);
    std::vector<std::uint32_t> slot(hits.size());
    for (std::size_t i = 0; i < hits.size(); ++i) {
        slot[i] = static_cast<std::uint32_t>(
            std::lower_bound(inc.vertices.begin(), inc.vertices.end(), hits[i].first) - inc.vertices.begin());
        ++inc.offsets[slot[i] + 1];
    }
    for (std::size_t i = 0; i + 1 < inc.offsets.size(); ++i)
        inc.offsets[i + 1] += inc.offsets[i];
    inc.corners.resize(hits.size());
    std::vector<std::uint32_t> fill(inc.offsets.begin(), inc.offsets.end() - 1);
    for (std::size_t i = 0; i < hits.size(); ++i)
        inc.corners[fill[slot[i]]++] = hits[i].second;
    return inc;
}

} // namespace

Diagnosis rediagnose(const IndexedSoup& before, const Diagnosis& diagnosis, const IndexedSoup& after,
                     const SurfaceChange& change, const DiagnoseOptions& options, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    const auto& P = after.positions;
    const auto& T = after.triangles;
    const auto& T0 = before.triangles;
    const std::size_t n0 = T0.size(), nf = T.size();
    if (after.positions.size() < before.positions.size())
        return diagnose(after, options, progress); // vertices renumbered: moved_vertices would not say enough

    // Check that the change fits the two surfaces.
    if (diagnosis.facets != n0 || diagnosis.shell_of_facet.size() != n0)
        throw InvalidInput("rediagnose: the diagnosis is not of the old surface (" +
                           std::to_string(diagnosis.facets) + " facets, the surface has " + std::to_string(n0) + ")");
    const auto& map = change.new_facet_id;
    if (!map.empty() && map.size() != n0)
        throw InvalidInput("rediagnose: new_facet_id has " + std::to_string(map.size()) + " entries for " +
                           std::to_string(n0) + " facets");
    std::size_t kept = 0;
    if (map.empty())
        kept = n0;
    else
        for (const auto g : map)
            if (g != invalid_id) {
                if (g != kept)
                    throw InvalidInput("rediagnose: kept facets must keep their order (new ids 0, 1, ...)");
                ++kept;
            }
    if (kept > nf)
        throw InvalidInput("rediagnose: more facets kept than the new surface has");
    progress.begin_phase("diagnose: changes", 0);
    progress.throw_if_stopped();

    // New facets whose corners may differ from the old ones: listed or appended.
    std::vector<char> is_new(nf, 0);
    for (const auto g : change.changed_facets) {
        if (g >= nf)
            throw InvalidInput("rediagnose: changed facet " + std::to_string(g) + " of " + std::to_string(nf));
        is_new[g] = 1;
    }
    std::fill(is_new.begin() + static_cast<std::ptrdiff_t>(kept), is_new.end(), char{1});
    std::vector<std::uint32_t> fresh_facets; // ids with is_new, increasing
    for (std::uint32_t g = 0; g < nf; ++g)
        if (is_new[g]) {
            check_vertices(T[g], P.size(), "rediagnose");
            fresh_facets.push_back(g);
        }
    // Old facets that are gone in their old form: removed, or kept and changed.
    std::vector<std::uint32_t> gone_facets;
    for (std::uint32_t f = 0; f < n0; ++f) {
        const std::uint32_t g = map.empty() ? f : map[f];
        if (g == invalid_id || is_new[g])
            gone_facets.push_back(f);
    }

    // Edges: the edges of new and gone facets, each with the net change of its use count.
    std::vector<std::pair<std::uint64_t, int>> deltas;
    for (const auto g : fresh_facets)
        for (std::size_t c = 0; c < 3; ++c)
            if (T[g][c] != T[g][(c + 1) % 3])
                deltas.push_back({edge_key(T[g][c], T[g][(c + 1) % 3]), +1});
    for (const auto f : gone_facets)
        for (std::size_t c = 0; c < 3; ++c)
            if (T0[f][c] != T0[f][(c + 1) % 3])
                deltas.push_back({edge_key(T0[f][c], T0[f][(c + 1) % 3]), -1});
    std::sort(deltas.begin(), deltas.end());
    // Duplicate keys (sorted corners) of new and gone facets.
    std::vector<Tri> keys;
    keys.reserve(fresh_facets.size() + gone_facets.size());
    for (const auto g : fresh_facets)
        keys.push_back(sorted_key(T[g]));
    for (const auto f : gone_facets)
        keys.push_back(sorted_key(T0[f]));
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

    // The incidence of the vertices looked at: each affected edge's smaller vertex, each key's
    // smallest, each moved vertex.
    std::vector<std::uint32_t> marked;
    for (const auto& [key, delta] : deltas)
        marked.push_back(static_cast<std::uint32_t>(key >> 32));
    for (const Tri& key : keys)
        marked.push_back(key[0]);
    for (const auto v : change.moved_vertices)
        if (v < P.size())
            marked.push_back(v);
    std::vector<char> used;
    const LocalIncidence inc = build_local_incidence(T, P.size(), std::move(marked), used);
    progress.throw_if_stopped();

    Diagnosis d;
    d.facets = nf;
    d.parts = after.part_count();
    for (std::size_t v = 0; v < P.size(); ++v)
        if (used[v]) {
            ++d.vertices;
            d.bbox.add(P[v]);
        }

    std::vector<std::uint64_t> affected, fresh_boundary, fresh_nonmanifold, fresh_inconsistent;
    std::ptrdiff_t edges = static_cast<std::ptrdiff_t>(diagnosis.edges);
    for (std::size_t i = 0; i < deltas.size();) {
        const std::uint64_t key = deltas[i].first;
        int net = 0;
        for (; i < deltas.size() && deltas[i].first == key; ++i)
            net += deltas[i].second;
        affected.push_back(key);
        // Its uses now, from the corners of its smaller vertex: a use has exactly one end there.
        const auto v0 = static_cast<std::uint32_t>(key >> 32), v1 = static_cast<std::uint32_t>(key);
        std::uint32_t uses = 0;
        bool forward[2] = {false, false};
        const auto [first0, last0] = inc.range(v0);
        for (std::uint32_t k = first0; k < last0; ++k) {
            const Tri& t = T[LocalIncidence::facet(inc.corners[k])];
            const std::size_t c = LocalIncidence::corner_index(inc.corners[k]);
            if (t[(c + 1) % 3] == v1) { // v0 -> v1: forward
                if (uses < 2)
                    forward[uses] = true;
                ++uses;
            }
            if (t[(c + 2) % 3] == v1) { // v1 -> v0
                if (uses < 2)
                    forward[uses] = false;
                ++uses;
            }
        }
        const auto old_uses = static_cast<std::int64_t>(uses) - net;
        edges += (uses > 0 ? 1 : 0) - (old_uses > 0 ? 1 : 0);
        switch (classify(uses, forward[0], forward[1])) {
        case edge_boundary: fresh_boundary.push_back(key); break;
        case edge_nonmanifold: fresh_nonmanifold.push_back(key); break;
        case edge_inconsistent: fresh_inconsistent.push_back(key); break;
        case edge_ok: break;
        }
    }
    d.edges = static_cast<std::size_t>(edges);
    const StageReport& old = diagnosis.report;
    ElementSet boundary = boundary_set(), nonmanifold = nonmanifold_set(), inconsistent = inconsistent_set();
    boundary.ids = merge_edge_set(old.find_flagged("boundary_edge"), affected, fresh_boundary);
    nonmanifold.ids = merge_edge_set(old.find_flagged("nonmanifold_edge"), affected, fresh_nonmanifold);
    inconsistent.ids = merge_edge_set(old.find_flagged("inconsistent_edge"), affected, fresh_inconsistent);
    d.boundary_edges = boundary.item_count();
    d.nonmanifold_edges = nonmanifold.item_count();
    d.inconsistent_edges = inconsistent.item_count();
    progress.throw_if_stopped();

    compute_shells(after, d);
    progress.throw_if_stopped();

    // Per-facet tests on the new facets and the facets of moved vertices; sums over all.
    std::vector<char> retested = is_new;
    for (const auto v : change.moved_vertices)
        if (v < P.size()) {
            const auto [first, last] = inc.range(v);
            for (std::uint32_t k = first; k < last; ++k)
                retested[LocalIncidence::facet(inc.corners[k])] = 1;
        }
    const double cos_alpha = cos_alpha_of(options);
    std::vector<std::uint32_t> fresh_degenerate, fresh_high_aspect, fresh_slivers;
    for (std::uint32_t f = 0; f < nf; ++f) {
        const auto& t = T[f];
        const Vec3 &a = P[t[0]], &b = P[t[1]], &c = P[t[2]];
        const FacetMeasure m = measure(a, b, c);
        d.area += m.area;
        d.signed_volume += m.volume;
        if (!retested[f])
            continue;
        const unsigned bits = facet_tests(t, a, b, c, m.dbl_area, cos_alpha, options.sliver_ratio);
        if (bits & 1u)
            fresh_degenerate.push_back(f);
        if (bits & 2u)
            fresh_high_aspect.push_back(f);
        if (bits & 4u)
            fresh_slivers.push_back(f);
    }
    ElementSet degenerate = degenerate_set(), high_aspect = high_aspect_set(), slivers = sliver_set();
    degenerate.ids = merge_facet_set(old.find_flagged("degenerate_facet"), map, retested, fresh_degenerate);
    high_aspect.ids = merge_facet_set(old.find_flagged("high_aspect_facet"), map, retested, fresh_high_aspect);
    slivers.ids = merge_facet_set(old.find_flagged("sliver_facet"), map, retested, fresh_slivers);
    d.degenerate_facets = degenerate.ids.size();
    d.high_aspect_facets = high_aspect.ids.size();
    d.slivers = slivers.ids.size();

    // Duplicates: only groups of facets with the key of a new or gone facet can have changed;
    // every other group is the same facets in the same order (the map keeps order).
    std::vector<std::uint32_t> fresh_duplicates;
    for (const Tri& key : keys) {
        bool first = true;
        std::uint32_t last = invalid_id;
        const auto [first_k, last_k] = inc.range(key[0]);
        for (std::uint32_t k = first_k; k < last_k; ++k) {
            const std::uint32_t f = LocalIncidence::facet(inc.corners[k]);
            if (f == last || sorted_key(T[f]) != key)
                continue; // a facet is listed once per corner at key[0]
            last = f;
            if (!first)
                fresh_duplicates.push_back(f);
            first = false;
        }
    }
    std::sort(fresh_duplicates.begin(), fresh_duplicates.end());
    ElementSet duplicate = duplicate_set();
    if (const ElementSet* old_duplicates = old.find_flagged("duplicate_facet")) {
        std::vector<std::uint32_t> kept_ids;
        for (const auto f : old_duplicates->ids) {
            const std::uint32_t g = map.empty() ? f : map[f];
            if (g != invalid_id && !std::binary_search(keys.begin(), keys.end(), sorted_key(T0[f])))
                kept_ids.push_back(g);
        }
        duplicate.ids.resize(kept_ids.size() + fresh_duplicates.size());
        std::merge(kept_ids.begin(), kept_ids.end(), fresh_duplicates.begin(), fresh_duplicates.end(),
                   duplicate.ids.begin());
    } else
        duplicate.ids = std::move(fresh_duplicates);
    d.duplicate_facets = duplicate.ids.size();

    std::vector<ElementSet> sets;
    for (auto* set : {&boundary, &nonmanifold, &inconsistent, &degenerate, &duplicate, &high_aspect, &slivers})
        sets.push_back(std::move(*set));
    finish_report(d, std::move(sets));
    d.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
}

} // namespace engine
