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
        for (const auto v : t)
            if (v >= P.size())
                throw InvalidInput("diagnose: a triangle refers to vertex " + std::to_string(v) +
                                   " of " + std::to_string(P.size()));

    Diagnosis d;
    d.facets = nf;
    d.parts = surface.part_count();
    StageReport& report = d.report;
    report.stage = "diagnose";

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
    ElementSet boundary{"boundary_edge", ElementType::Edge, "edges used by exactly one facet", {}, {}};
    ElementSet nonmanifold{"nonmanifold_edge", ElementType::Edge, "edges used by more than two facets", {}, {}};
    ElementSet inconsistent{"inconsistent_edge", ElementType::Edge,
                            "edges whose two facets traverse them in the same direction", {}, {}};
    for (std::size_t e = 0; e < edges.size(); ++e) {
        const auto n = edges.use_count(e);
        ElementSet* target = nullptr;
        if (n == 1)
            target = &boundary;
        else if (n > 2)
            target = &nonmanifold;
        else if (traverses_forward(T, edges.uses[edges.offsets[e]]) ==
                 traverses_forward(T, edges.uses[edges.offsets[e] + 1]))
            target = &inconsistent;
        if (target) {
            target->ids.push_back(edges.edges[e].v0);
            target->ids.push_back(edges.edges[e].v1);
        }
    }
    d.boundary_edges = boundary.item_count();
    d.nonmanifold_edges = nonmanifold.item_count();
    d.inconsistent_edges = inconsistent.item_count();

    // Shells: facets connected through shared vertices (union-find on vertices).
    progress.begin_phase("diagnose: shells", 0);
    progress.throw_if_stopped();
    {
        std::vector<std::uint32_t> parent(P.size());
        std::iota(parent.begin(), parent.end(), 0u);
        for (const auto& t : T)
            for (int c = 1; c < 3; ++c) {
                const auto a = find_root(parent, t[0]);
                const auto b = find_root(parent, t[static_cast<std::size_t>(c)]);
                if (a != b)
                    parent[std::max(a, b)] = std::min(a, b);
            }
        std::vector<std::uint32_t> shell_of_root(P.size(), invalid_id);
        d.shell_of_facet.resize(nf);
        for (std::size_t f = 0; f < nf; ++f) {
            const auto r = find_root(parent, T[f][0]);
            if (shell_of_root[r] == invalid_id)
                shell_of_root[r] = static_cast<std::uint32_t>(d.shells++);
            d.shell_of_facet[f] = shell_of_root[r];
        }
    }

    // Per-facet geometry: degenerate (exact), high aspect (eq. 4), slivers, area, volume.
    progress.begin_phase("diagnose: facets", nf);
    ElementSet degenerate{"degenerate_facet", ElementType::Facet,
                          "facets with a repeated vertex or three exactly collinear corners", {}, {}};
    ElementSet high_aspect{"high_aspect_facet", ElementType::Facet,
                           "facets failing the paper's aspect-ratio test (eq. 4)", {}, {}};
    ElementSet slivers{"sliver_facet", ElementType::Facet,
                       "non-degenerate facets thinner than the sliver ratio", {}, {}};
    const double cos_alpha = std::cos(options.alpha_degrees * 3.14159265358979323846 / 180.0);
    for (std::uint32_t f = 0; f < nf; ++f) {
        if ((f & 0xffff) == 0) {
            progress.throw_if_stopped();
            progress.advance(std::min<std::size_t>(0x10000, nf - f));
        }
        const auto& t = T[f];
        const Vec3 &a = P[t[0]], &b = P[t[1]], &c = P[t[2]];
        const Vec3 cr = glm::cross(b - a, c - a);
        const double dbl_area = glm::length(cr);
        d.area += 0.5 * dbl_area;
        d.signed_volume += glm::dot(a, glm::cross(b, c)) / 6.0;
        const bool topo = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
        const bool degen = topo || collinear_exact(a, b, c);
        if (degen)
            degenerate.ids.push_back(f);
        if (is_high_aspect(a, b, c, cos_alpha))
            high_aspect.ids.push_back(f);
        if (!topo && dbl_area > 0.0) {
            const double l2 = std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
            if (l2 > 0.0 && dbl_area / l2 < options.sliver_ratio)
                slivers.ids.push_back(f);
        }
    }
    d.degenerate_facets = degenerate.ids.size();
    d.high_aspect_facets = high_aspect.ids.size();
    d.slivers = slivers.ids.size();

    // Duplicate facets: the same vertex set as an earlier facet (either orientation).
    progress.begin_phase("diagnose: duplicates", 0);
    progress.throw_if_stopped();
    ElementSet duplicate{"duplicate_facet", ElementType::Facet,
                         "facets on the same three vertices as an earlier facet", {}, {}};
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
    for (auto* set : {&boundary, &nonmanifold, &inconsistent, &degenerate, &duplicate, &high_aspect, &slivers})
        if (!set->ids.empty())
            report.flagged.push_back(std::move(*set));
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
}

} // namespace engine
