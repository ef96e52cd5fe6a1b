#include "engine/features/detect_features.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>
#include <string>

#include "engine/core/error.h"

namespace engine {

namespace {

constexpr double pi = 3.14159265358979323846;

// Union-find root of x, halving the path on the way (the patch grouping and the strip cut).
std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x)
{
    while (parent[x] != x)
    {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

double angle_between(const Vec3& a, const Vec3& b)
{
    const double la = glm::length(a), lb = glm::length(b);
    if (!(la > 0.0) || !(lb > 0.0))
        return 0.0;
    return std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0, 1.0));
}

Vec3 facet_normal(const IndexedSoup& s, std::size_t f)
{
    const Tri& t = s.triangles[f];
    const Vec3 n = glm::cross(s.positions[t[1]] - s.positions[t[0]],
                              s.positions[t[2]] - s.positions[t[0]]);
    const double l = glm::length(n);
    return l > 0.0 ? n / l : Vec3(0.0);
}

// Vertex -> incident edges, CSR.
struct VertexEdges
{
    std::vector<std::uint32_t> offsets, ids;
    VertexEdges(const EdgeTable& edges, std::size_t vertex_count)
    {
        offsets.assign(vertex_count + 1, 0);
        for (const auto& e : edges.edges)
        {
            ++offsets[e.v0 + 1];
            ++offsets[e.v1 + 1];
        }
        for (std::size_t v = 0; v < vertex_count; ++v)
            offsets[v + 1] += offsets[v];
        ids.resize(offsets.back());
        std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
        for (std::uint32_t e = 0; e < edges.edges.size(); ++e)
        {
            ids[fill[edges.edges[e].v0]++] = e;
            ids[fill[edges.edges[e].v1]++] = e;
        }
    }
};

std::uint32_t other_end(const EdgeTable& edges, std::uint32_t e, std::uint32_t v)
{
    return edges.edges[e].v0 == v ? edges.edges[e].v1 : edges.edges[e].v0;
}

// Turning angle at v of the path u -> v -> w.
double turning(const IndexedSoup& s, std::uint32_t u, std::uint32_t v, std::uint32_t w)
{
    return angle_between(s.positions[v] - s.positions[u], s.positions[w] - s.positions[v]);
}

void add_pair(ElementSet& set, const EdgeTable& edges, std::uint32_t e)
{
    set.ids.push_back(edges.edges[e].v0);
    set.ids.push_back(edges.edges[e].v1);
}

// Corners, curves and patches from the per-edge feature flags (the part an edit redoes).
void build_graph(const IndexedSoup& s, Features& out, const FeatureOptions& options,
                 Progress& progress)
{
    const EdgeTable& edges = out.edges;
    const std::size_t nv = s.vertex_count();
    const VertexEdges ve(edges, nv);
    const double corner_angle = options.corner_angle_degrees * pi / 180.0;

    // Corners: feature valence other than 2, or a sharp turn between the two feature edges.
    std::vector<std::uint32_t> valence(nv, 0);
    for (std::uint32_t e = 0; e < edges.size(); ++e)
        if (out.feature[e])
        {
            ++valence[edges.edges[e].v0];
            ++valence[edges.edges[e].v1];
        }
    out.corner.assign(nv, 0);
    for (std::uint32_t v = 0; v < nv; ++v)
    {
        if (valence[v] == 0)
            continue;
        if (valence[v] != 2)
        {
            out.corner[v] = 1;
            continue;
        }
        std::uint32_t ends[2], k = 0;
        for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
            if (out.feature[ve.ids[i]] && k < 2)
                ends[k++] = other_end(edges, ve.ids[i], v);
        if (turning(s, ends[0], v, ends[1]) > corner_angle)
            out.corner[v] = 1;
    }
    progress.throw_if_stopped();

    // Curves: walk from every corner along unvisited feature edges to the next corner; what is
    // left are loops without a corner.
    out.curves.clear();
    out.curve_of_edge.assign(edges.size(), invalid_id);
    auto walk = [&](std::uint32_t start, std::uint32_t first_edge)
    {
        FeatureCurve c;
        c.vertices.push_back(start);
        std::uint32_t v = start, e = first_edge;
        const std::uint32_t id = static_cast<std::uint32_t>(out.curves.size());
        for (std::size_t guard = 0; guard <= edges.size(); ++guard)
        {
            out.curve_of_edge[e] = id;
            c.edges.push_back(e);
            v = other_end(edges, e, v);
            c.vertices.push_back(v);
            if (out.corner[v] || v == start)
                break;
            std::uint32_t next = invalid_id;
            for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
            {
                const std::uint32_t f = ve.ids[i];
                if (out.feature[f] && out.curve_of_edge[f] == invalid_id)
                {
                    next = f;
                    break;
                }
            }
            if (next == invalid_id)
                break;
            e = next;
        }
        c.closed = !out.corner[start] && c.vertices.back() == start;
        out.curves.push_back(std::move(c));
    };
    for (std::uint32_t v = 0; v < nv; ++v)
    {
        if (!out.corner[v])
            continue;
        for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
        {
            const std::uint32_t e = ve.ids[i];
            if (out.feature[e] && out.curve_of_edge[e] == invalid_id)
                walk(v, e);
        }
    }
    for (std::uint32_t e = 0; e < edges.size(); ++e)
        if (out.feature[e] && out.curve_of_edge[e] == invalid_id)
            walk(edges.edges[e].v0, e);
    progress.throw_if_stopped();

    // Patches: facets joined across smooth two-facet edges (union-find, smaller root wins).
    const std::size_t nf = s.facet_count();
    std::vector<std::uint32_t> parent(nf);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t x) { return find_root(parent, x); };
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (out.feature[e] || edges.use_count(e) != 2)
            continue;
        const std::uint32_t a = find(EdgeTable::facet(edges.uses[edges.offsets[e]]));
        const std::uint32_t b = find(EdgeTable::facet(edges.uses[edges.offsets[e] + 1]));
        if (a != b)
            parent[std::max(a, b)] = std::min(a, b);
    }
    out.patch_of_facet.assign(nf, invalid_id);
    std::vector<std::uint32_t> label(nf, invalid_id);
    out.patch_count = 0;
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const std::uint32_t r = find(f);
        if (label[r] == invalid_id)
            label[r] = static_cast<std::uint32_t>(out.patch_count++);
        out.patch_of_facet[f] = label[r];
    }

    // Report.
    StageReport& rep = out.report;
    rep.flagged.clear();
    ElementSet ridge{"ridge_edge", ElementType::Edge, "edges whose dihedral angle makes a ridge", {}, {}};
    ElementSet boundary{"boundary_edge", ElementType::Edge, "edges used by one facet (feature)", {}, {}};
    ElementSet nonmanifold{"nonmanifold_edge", ElementType::Edge,
                           "edges used by more than two facets (feature)", {}, {}};
    ElementSet partb{"part_boundary_edge", ElementType::Edge, "edges between two parts (feature)", {}, {}};
    std::size_t nfeat = 0;
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        const std::uint8_t b = out.feature[e];
        if (!b)
            continue;
        ++nfeat;
        if (b & (feature_ridge | feature_user))
            add_pair(ridge, edges, e);
        if (b & feature_boundary)
            add_pair(boundary, edges, e);
        if (b & (feature_nonmanifold | feature_inconsistent))
            add_pair(nonmanifold, edges, e);
        if (b & feature_part)
            add_pair(partb, edges, e);
    }
    ElementSet corners{"corner", ElementType::Vertex, "corners of the feature graph", {}, {}};
    for (std::uint32_t v = 0; v < nv; ++v)
        if (out.corner[v])
            corners.ids.push_back(v);
    ElementSet curves{"feature_curve", ElementType::Vertex, "feature curves, corner to corner", {}, {0}};
    std::size_t closed = 0;
    for (const auto& c : out.curves)
    {
        curves.ids.insert(curves.ids.end(), c.vertices.begin(), c.vertices.end());
        curves.offsets.push_back(static_cast<std::uint32_t>(curves.ids.size()));
        closed += c.closed ? 1 : 0;
    }
    ElementSet patches{"patch", ElementType::Facet, "facet regions bounded by feature curves", {}, {}};
    {
        std::vector<std::uint32_t> count(out.patch_count + 1, 0);
        for (std::uint32_t f = 0; f < nf; ++f)
            ++count[out.patch_of_facet[f] + 1];
        for (std::size_t p = 0; p < out.patch_count; ++p)
            count[p + 1] += count[p];
        patches.offsets = count;
        patches.ids.resize(nf);
        for (std::uint32_t f = 0; f < nf; ++f)
            patches.ids[count[out.patch_of_facet[f]]++] = f;
    }
    rep.set_count("feature_edges", static_cast<double>(nfeat));
    rep.set_count("ridges", static_cast<double>(ridge.ids.size() / 2));
    rep.set_count("corners", static_cast<double>(corners.ids.size()));
    rep.set_count("curves", static_cast<double>(out.curves.size()));
    rep.set_count("closed_curves", static_cast<double>(closed));
    rep.set_count("patches", static_cast<double>(out.patch_count));
    for (ElementSet* set : {&ridge, &boundary, &nonmanifold, &partb, &corners, &curves, &patches})
        rep.flagged.push_back(std::move(*set));
}

// Sliver patches: a patch whose mean width 2·area/perimeter is below `width` (a strip left
// between two ridges by a T-junction repair, a chamfer remnant, a fin of one thin facet) cannot
// be meshed at any useful size without slivers, and its curves force nodes far closer than h
// onto both its sides. Merge it into its largest neighbour by dropping the plain ridge edges
// between them (never a boundary, non-manifold, part or user edge). Returns the facets of the
// merged slivers and the edges dropped; the graph is rebuilt by the caller.
std::pair<std::vector<std::uint32_t>, std::vector<std::uint32_t>>
suppress_slivers(const IndexedSoup& s, Features& out, double width)
{
    std::vector<std::uint32_t> facets, dropped;
    if (!(width > 0.0) || out.patch_count < 2)
        return {facets, dropped};
    const EdgeTable& edges = out.edges;
    const std::size_t nf = s.facet_count(), np = out.patch_count;
    std::vector<double> area(np, 0.0), perimeter(np, 0.0);
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const Tri& t = s.triangles[f];
        area[out.patch_of_facet[f]] +=
            0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]));
    }
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (!out.feature[e])
            continue;
        const double len = glm::length(s.positions[edges.edges[e].v1] - s.positions[edges.edges[e].v0]);
        std::uint32_t seen[2] = {invalid_id, invalid_id};
        for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
        {
            const std::uint32_t p = out.patch_of_facet[EdgeTable::facet(edges.uses[u])];
            if (p == seen[0] || p == seen[1])
                continue;
            perimeter[p] += len;
            seen[seen[0] == invalid_id ? 0 : 1] = p;
        }
    }
    if (std::getenv("SURFMEND_FEATURES_DEBUG"))
        for (std::size_t p = 0; p < np; ++p)
            if (2.0 * area[p] < 20.0 * width * perimeter[p])
                std::fprintf(stderr, "patch %zu: area %.4g perimeter %.4g mean width %.4g (limit %.4g)\n", p,
                             area[p], perimeter[p], 2.0 * area[p] / perimeter[p], width);
    // The neighbour each sliver joins: the one it shares the longest plain ridge with (then the
    // larger). Joining across the strip's long side removes that side's curve; the largest
    // neighbour was often the one at the strip's end (thingi10k/61460: a 30-long strip 0.0085
    // wide joined its neighbour across a 0.003 end edge and kept both long curves, so it was
    // still meshed as a strip of 1° triangles).
    std::map<std::pair<std::uint32_t, std::uint32_t>, double> shared; // (sliver, neighbour) -> length
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (out.feature[e] != feature_ridge || edges.use_count(e) != 2)
            continue;
        const std::uint32_t p = out.patch_of_facet[EdgeTable::facet(edges.uses[edges.offsets[e]])];
        const std::uint32_t q = out.patch_of_facet[EdgeTable::facet(edges.uses[edges.offsets[e] + 1])];
        if (p == q)
            continue;
        const double len = glm::length(s.positions[edges.edges[e].v1] - s.positions[edges.edges[e].v0]);
        for (const auto& [x, y] : {std::pair{p, q}, std::pair{q, p}})
            if (perimeter[x] > 0.0 && 2.0 * area[x] < width * perimeter[x] && area[y] > area[x])
                shared[{x, y}] += len;
    }
    std::vector<std::uint32_t> join(np, invalid_id);
    std::vector<double> join_len(np, 0.0);
    for (const auto& [xy, len] : shared)
    {
        const auto [x, y] = xy;
        if (join[x] == invalid_id || len > 1.0001 * join_len[x] ||
            (len >= 0.9999 * join_len[x] && area[y] > area[join[x]]))
        {
            join[x] = y;
            join_len[x] = len;
        }
    }
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (out.feature[e] != feature_ridge || edges.use_count(e) != 2)
            continue;
        const std::uint32_t p = out.patch_of_facet[EdgeTable::facet(edges.uses[edges.offsets[e]])];
        const std::uint32_t q = out.patch_of_facet[EdgeTable::facet(edges.uses[edges.offsets[e] + 1])];
        if ((join[p] == q) || (join[q] == p))
        {
            out.feature[e] = 0;
            dropped.push_back(e);
        }
    }
    if (std::getenv("SURFMEND_FEATURES_DEBUG"))
        for (std::size_t p = 0; p < np; ++p)
            if (perimeter[p] > 0.0 && 2.0 * area[p] < width * perimeter[p])
            {
                std::map<std::pair<int, int>, double> by;
                for (std::uint32_t e = 0; e < edges.size(); ++e)
                {
                    if (!out.feature[e])
                        continue;
                    bool mine = false;
                    int other = -1;
                    for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
                    {
                        const std::uint32_t q = out.patch_of_facet[EdgeTable::facet(edges.uses[u])];
                        if (q == p)
                            mine = true;
                        else
                            other = static_cast<int>(q);
                    }
                    if (mine)
                        by[{out.feature[e], other}] += glm::length(s.positions[edges.edges[e].v1] - s.positions[edges.edges[e].v0]);
                }
                std::fprintf(stderr, "sliver patch %zu joins %d:", p, join[p] == invalid_id ? -1 : static_cast<int>(join[p]));
                for (const auto& [k, len] : by)
                    std::fprintf(stderr, " [kind %d to %d: %.4g]", k.first, k.second, len);
                std::fprintf(stderr, "\n");
            }
    for (std::uint32_t f = 0; f < nf; ++f)
        if (join[out.patch_of_facet[f]] != invalid_id)
            facets.push_back(f);
    return {facets, dropped};
}

// Needle fans (session 10). A needle facet's normal is mostly rounding noise; the fan of
// needles between two ordinary facets is crossed through the needles' long edges.
struct Fans
{
    const IndexedSoup& s;
    const EdgeTable& edges;
    const std::vector<std::uint8_t>& needle;
    std::vector<std::uint32_t> facet_edge; // 3 per facet: the edge from corner c to c+1, or invalid_id
    std::vector<double> length;            // per edge

    Fans(const IndexedSoup& surface, const EdgeTable& table, const std::vector<std::uint8_t>& needles)
        : s(surface), edges(table), needle(needles)
    {
        facet_edge.assign(3 * s.facet_count(), invalid_id);
        length.resize(edges.size());
        for (std::uint32_t e = 0; e < edges.size(); ++e)
        {
            length[e] = glm::length(s.positions[edges.edges[e].v1] - s.positions[edges.edges[e].v0]);
            for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
                facet_edge[3 * EdgeTable::facet(edges.uses[u]) + static_cast<std::uint32_t>(EdgeTable::corner(edges.uses[u]))] = e;
        }
    }
    // An edge a fan may be crossed through: two facets of one part, traversed oppositely.
    bool crossable(std::uint32_t e) const
    {
        if (e == invalid_id || edges.use_count(e) != 2)
            return false;
        const std::uint32_t u0 = edges.uses[edges.offsets[e]], u1 = edges.uses[edges.offsets[e] + 1];
        return traverses_forward(s.triangles, u0) != traverses_forward(s.triangles, u1) &&
               s.part_of(EdgeTable::facet(u0)) == s.part_of(EdgeTable::facet(u1));
    }
    std::uint32_t across(std::uint32_t e, std::uint32_t f) const
    {
        const std::uint32_t f0 = EdgeTable::facet(edges.uses[edges.offsets[e]]);
        return f0 == f ? EdgeTable::facet(edges.uses[edges.offsets[e] + 1]) : f0;
    }
    // From facet f entered through edge e: while f is a needle, leave it through its longest
    // other edge. Returns the first non-needle facet and the edge it was entered through, or
    // invalid ids (a boundary, a loop around a fan's pole, too many needles).
    std::pair<std::uint32_t, std::uint32_t> cross(std::uint32_t f, std::uint32_t e) const
    {
        for (int step = 0; step < 64; ++step)
        {
            if (!needle[f])
                return {f, e};
            std::uint32_t x = invalid_id;
            for (std::uint32_t c = 0; c < 3; ++c)
            {
                const std::uint32_t y = facet_edge[3 * f + c];
                if (y != invalid_id && y != e && (x == invalid_id || length[y] > length[x]))
                    x = y;
            }
            if (!crossable(x))
                break;
            const std::uint32_t g = across(x, f);
            if (g == f)
                break;
            f = g;
            e = x;
        }
        return {invalid_id, invalid_id};
    }
};

std::vector<std::uint8_t> find_needles(const IndexedSoup& s, double height)
{
    std::vector<std::uint8_t> needle(s.facet_count(), 0);
    if (!(height > 0.0))
        return needle;
    for (std::size_t f = 0; f < s.facet_count(); ++f)
    {
        const Tri& t = s.triangles[f];
        const Vec3 &a = s.positions[t[0]], &b = s.positions[t[1]], &c = s.positions[t[2]];
        const double l = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
        const double twice_area = glm::length(glm::cross(b - a, c - a));
        needle[f] = (l > 0.0 && twice_area < height * l) ? 1 : 0;
    }
    return needle;
}

// Per facet, the facet whose normal stands for it (see Features::normal_facet).
void find_normal_facets(const IndexedSoup& s, Features& out)
{
    out.normal_facet.resize(s.facet_count());
    std::iota(out.normal_facet.begin(), out.normal_facet.end(), 0u);
    if (out.needle.size() != s.facet_count())
        return;
    const Fans fans(s, out.edges, out.needle);
    for (std::uint32_t f = 0; f < s.facet_count(); ++f)
    {
        if (!out.needle[f])
            continue;
        out.normal_facet[f] = invalid_id;
        // The two long edges: leave through each in turn.
        std::uint32_t e0 = invalid_id, e1 = invalid_id;
        for (std::uint32_t c = 0; c < 3; ++c)
        {
            const std::uint32_t y = fans.facet_edge[3 * f + c];
            if (y == invalid_id)
                continue;
            if (e0 == invalid_id || fans.length[y] > fans.length[e0])
            {
                e1 = e0;
                e0 = y;
            }
            else if (e1 == invalid_id || fans.length[y] > fans.length[e1])
                e1 = y;
        }
        for (const std::uint32_t enter : {e0, e1})
        {
            if (enter == invalid_id)
                continue;
            const auto [g, ge] = fans.cross(f, enter);
            (void)ge;
            if (g != invalid_id && out.patch_of_facet[g] == out.patch_of_facet[f])
            {
                out.normal_facet[f] = g;
                break;
            }
        }
    }
}

// Strips joined to a patch only through short smooth edges (session 10). A strip narrower than
// the sliver width whose long sides are ridges, but which touches a bigger patch at its end
// through an edge shorter than `cut` (thingi10k/61459 once the repair keeps its needles: a
// 0.015-wide chamfer strip 30 long hanging off a face by a 0.019 edge), is part of that patch,
// so the sliver merge (which looks at whole patches) never sees it; the size field's narrow rule
// then asks for h_min along it and the mesh makes a strip of slivers. Such strips are found as
// the components of facets joined across smooth edges of length >= cut; those with mean width
// 2·area/perimeter below `width` and perimeter above 100 × width (long, not a small facet of a
// fine mesh) get their short smooth border edges made plain ridges, so the sliver merge can
// join them across their long side. Facets thinner than `thin_width` are joined only to each
// other (session 12), so their smooth border edges to ordinary facets, long or short, are cut
// too. Returns the edges made ridges.
std::vector<std::uint32_t> cut_strips(const IndexedSoup& s, Features& out, double width, double cut, double thin_width)
{
    std::vector<std::uint32_t> made;
    if (!(width > 0.0))
        return made;
    const EdgeTable& edges = out.edges;
    const std::size_t nf = s.facet_count();
    std::vector<double> len(edges.size());
    for (std::uint32_t e = 0; e < edges.size(); ++e)
        len[e] = glm::length(s.positions[edges.edges[e].v1] - s.positions[edges.edges[e].v0]);
    std::vector<std::uint32_t> parent(nf);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t x) { return find_root(parent, x); };
    auto smooth = [&](std::uint32_t e) { return !out.feature[e] && edges.use_count(e) == 2; };
    // Thin facets (height 2·area / longest edge below thin_width) are not joined to ordinary ones
    // (session 12): a strip of caps 1 ulp wide (the seam where two stacked boxes' walls, 1 float
    // ulp apart, meet: PrusaSlicer's BIBO bed) lies in the plane of the face at its ends and is
    // joined to it through long smooth edges, so by edge length alone it is part of that face.
    // Only caps on a ridge count: caps inside a flat face (a fan triangulation's collinear
    // points, thingi10k/68435) lie in the face's plane and are part of it.
    std::vector<std::uint8_t> on_ridge(nf, 0), thin(nf, 0);
    if (thin_width > 0.0)
        for (std::uint32_t e = 0; e < edges.size(); ++e)
            if (out.feature[e] & feature_ridge)
                for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
                    on_ridge[EdgeTable::facet(edges.uses[u])] = 1;
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        if (!on_ridge[f])
            continue;
        const Tri& t = s.triangles[f];
        const Vec3 &p0 = s.positions[t[0]], &p1 = s.positions[t[1]], &p2 = s.positions[t[2]];
        const double longest = std::max({glm::length(p1 - p0), glm::length(p2 - p1), glm::length(p0 - p2)});
        const double twice_area = glm::length(glm::cross(p1 - p0, p2 - p0));
        thin[f] = longest > 0.0 && twice_area < thin_width * longest ? 1 : 0;
    }
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (!smooth(e) || len[e] < cut)
            continue;
        const std::uint32_t f0 = EdgeTable::facet(edges.uses[edges.offsets[e]]);
        const std::uint32_t f1 = EdgeTable::facet(edges.uses[edges.offsets[e] + 1]);
        if (thin[f0] != thin[f1])
            continue;
        const std::uint32_t a = find(f0);
        const std::uint32_t b = find(f1);
        if (a != b)
            parent[std::max(a, b)] = std::min(a, b);
    }
    std::vector<double> area(nf, 0.0), perimeter(nf, 0.0);
    std::vector<std::uint8_t> touches(nf, 0); // the component meets another through a short smooth edge
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const Tri& t = s.triangles[f];
        area[find(f)] += 0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]],
                                                      s.positions[t[2]] - s.positions[t[0]]));
    }
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        std::uint32_t seen[2] = {invalid_id, invalid_id};
        std::uint32_t kinds = 0;
        for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
        {
            const std::uint32_t c = find(EdgeTable::facet(edges.uses[u]));
            if (c == seen[0] || c == seen[1])
                continue;
            if (kinds < 2)
                seen[kinds] = c;
            ++kinds;
        }
        if (kinds == 1 && smooth(e))
            continue; // inside a component
        for (std::uint32_t k = 0; k < std::min<std::uint32_t>(kinds, 2); ++k)
        {
            perimeter[seen[k]] += len[e];
            if (smooth(e) && kinds == 2)
                touches[seen[k]] = 1;
        }
    }
    auto strip = [&](std::uint32_t c)
    { return touches[c] && 2.0 * area[c] < width * perimeter[c] && perimeter[c] > 100.0 * width; };
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (!smooth(e))
            continue;
        const std::uint32_t a = find(EdgeTable::facet(edges.uses[edges.offsets[e]]));
        const std::uint32_t b = find(EdgeTable::facet(edges.uses[edges.offsets[e] + 1]));
        if (a != b && (strip(a) || strip(b)))
        {
            out.feature[e] = feature_ridge;
            made.push_back(e);
        }
    }
    return made;
}

// Tips of thin cones (FeatureOptions::apex_angle_sum_degrees): two cuts from each tip, along
// the pair of its edges farthest apart in direction, each followed over the edge that turns
// least on to a vertex with a feature edge. Returns the edges it made features.
std::vector<std::uint32_t> cut_apexes(const IndexedSoup& s, Features& out, const FeatureOptions& options)
{
    std::vector<std::uint32_t> made;
    if (!(options.apex_angle_sum_degrees > 0.0))
        return made;
    const EdgeTable& edges = out.edges;
    const VertexEdges ve(edges, s.vertex_count());
    std::vector<double> sum(s.vertex_count(), 0.0);
    for (const Tri& t : s.triangles)
        for (int k = 0; k < 3; ++k)
        {
            const Vec3& p = s.positions[t[k]];
            const Vec3 u = s.positions[t[(k + 1) % 3]] - p, w = s.positions[t[(k + 2) % 3]] - p;
            if (glm::length(u) > 0.0 && glm::length(w) > 0.0)
                sum[t[k]] += angle_between(u, w);
        }
    const double limit = options.apex_angle_sum_degrees * pi / 180.0;
    auto on_feature = [&](std::uint32_t v)
    {
        for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
            if (out.feature[ve.ids[i]])
                return true;
        return false;
    };
    const double max_turn = 45.0 * pi / 180.0;
    for (std::uint32_t v = 0; v < s.vertex_count(); ++v)
    {
        if (ve.offsets[v + 1] - ve.offsets[v] < 3 || !(sum[v] < limit) || on_feature(v))
            continue;
        // Every incident edge must have two facets (a manifold tip).
        bool manifold = true;
        for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
            manifold = manifold && edges.use_count(ve.ids[i]) == 2;
        if (!manifold)
            continue;
        // The fan in order: edge, facet, edge... with the angle at v summed up to each edge;
        // the two cuts split the tip's angle in halves as nearly as the edges allow.
        std::vector<std::uint32_t> fan_edges;
        std::vector<double> at_edge;
        {
            std::uint32_t e = ve.ids[ve.offsets[v]];
            std::uint32_t f = EdgeTable::facet(edges.uses[edges.offsets[e]]);
            double acc = 0.0;
            const std::size_t n = ve.offsets[v + 1] - ve.offsets[v];
            while (fan_edges.size() < n)
            {
                fan_edges.push_back(e);
                at_edge.push_back(acc);
                const Tri& t = s.triangles[f];
                const int k = t[0] == v ? 0 : t[1] == v ? 1 : 2;
                acc += angle_between(s.positions[t[(k + 1) % 3]] - s.positions[v], s.positions[t[(k + 2) % 3]] - s.positions[v]);
                // The other edge of f at v, then the facet across it.
                const std::uint32_t w = other_end(edges, e, v) == t[(k + 1) % 3] ? t[(k + 2) % 3] : t[(k + 1) % 3];
                std::uint32_t next = invalid_id;
                for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
                    if (other_end(edges, ve.ids[i], v) == w)
                        next = ve.ids[i];
                if (next == invalid_id || next == fan_edges.front())
                    break;
                const std::uint32_t u0 = EdgeTable::facet(edges.uses[edges.offsets[next]]);
                const std::uint32_t u1 = EdgeTable::facet(edges.uses[edges.offsets[next] + 1]);
                e = next;
                f = u0 == f ? u1 : u0;
            }
            if (fan_edges.size() != n) // not one closed fan (a pinched vertex)
                continue;
        }
        std::uint32_t e1 = invalid_id, e2 = invalid_id;
        double best_split = 1e300;
        for (std::size_t i = 0; i < fan_edges.size(); ++i)
            for (std::size_t j = i + 1; j < fan_edges.size(); ++j)
            {
                const double off = std::abs(at_edge[j] - at_edge[i] - 0.5 * sum[v]);
                if (off < best_split)
                    best_split = off, e1 = fan_edges[i], e2 = fan_edges[j];
            }
        if (e1 == invalid_id)
            continue;
        std::vector<std::uint32_t> path;
        bool arrived = true;
        for (const std::uint32_t first : {e1, e2})
        {
            std::uint32_t prev = v, e = first, at = other_end(edges, first, v);
            path.push_back(first);
            int steps = 1;
            while (!on_feature(at))
            {
                if (steps++ >= options.apex_walk_steps)
                {
                    arrived = false;
                    break;
                }
                std::uint32_t best = invalid_id;
                double best_turn = max_turn;
                for (std::uint32_t i = ve.offsets[at]; i < ve.offsets[at + 1]; ++i)
                {
                    const std::uint32_t c = ve.ids[i];
                    if (c == e || edges.use_count(c) != 2)
                        continue;
                    const double t = turning(s, prev, at, other_end(edges, c, at));
                    if (t < best_turn)
                        best_turn = t, best = c;
                }
                if (best == invalid_id || std::find(path.begin(), path.end(), best) != path.end())
                {
                    arrived = false;
                    break;
                }
                path.push_back(best);
                prev = at;
                e = best;
                at = other_end(edges, best, at);
            }
            if (!arrived)
                break;
        }
        if (!arrived)
            continue;
        for (const std::uint32_t e : path)
            if (!out.feature[e])
            {
                out.feature[e] = feature_apex;
                made.push_back(e);
            }
    }
    return made;
}

void check_surface(const IndexedSoup& s)
{
    for (const Tri& t : s.triangles)
        for (const std::uint32_t v : t)
            if (v >= s.positions.size())
                throw InvalidInput("detect_features: a triangle refers to vertex " +
                                   std::to_string(v) + " of " + std::to_string(s.positions.size()));
    if (!s.part.empty() && s.part.size() != s.triangles.size())
        throw InvalidInput("detect_features: part has the wrong size");
}

} // namespace

std::uint32_t find_edge(const EdgeTable& edges, std::uint32_t v0, std::uint32_t v1)
{
    if (v0 > v1)
        std::swap(v0, v1);
    const auto it = std::lower_bound(edges.edges.begin(), edges.edges.end(), v0,
                                     [&](const EdgeTable::Edge& e, std::uint32_t)
                                     { return e.v0 < v0 || (e.v0 == v0 && e.v1 < v1); });
    if (it == edges.edges.end() || it->v0 != v0 || it->v1 != v1)
        return invalid_id;
    return static_cast<std::uint32_t>(it - edges.edges.begin());
}

namespace {

// How far the plane of facet f goes on away from edge e, up to `width`: a walk over the facets
// whose normals are within 1° of f's (not chained: a curved surface ends the walk within about
// R/57), as far as 3·width from the edge's midpoint and over at most 4 096 facets, measuring the
// distance of their corners from the edge's line. Returns true once a corner is `width` away.
bool plane_goes_on(const IndexedSoup& s, const std::vector<Vec3>& normal, const Fans& fans, std::uint32_t f,
                   std::uint32_t e, double width, std::vector<std::uint32_t>& mark, std::uint32_t stamp,
                   std::vector<std::uint32_t>& stack, std::uint64_t& visits)
{
    const EdgeTable& edges = fans.edges;
    const Vec3 p0 = s.positions[edges.edges[e].v0];
    const Vec3 dir = s.positions[edges.edges[e].v1] - p0;
    const double len = glm::length(dir);
    if (!(len > 0.0))
        return false;
    const Vec3 d = dir / len;
    const Vec3 mid = p0 + 0.5 * dir;
    const double cos_tol = std::cos(pi / 180.0), reach2 = 9.0 * width * width, width2 = width * width;
    auto off_line2 = [&](const Vec3& x)
    {
        const Vec3 w = x - p0;
        const Vec3 q = w - glm::dot(w, d) * d;
        return glm::dot(q, q);
    };
    stack.clear();
    stack.push_back(f);
    mark[f] = stamp;
    std::size_t visited = 0;
    while (!stack.empty() && visited < 4096)
    {
        const std::uint32_t g = stack.back();
        stack.pop_back();
        ++visited;
        ++visits;
        for (const std::uint32_t v : s.triangles[g])
            if (off_line2(s.positions[v]) >= width2)
                return true;
        for (int c = 0; c < 3; ++c)
        {
            const std::uint32_t ge = fans.facet_edge[3 * g + static_cast<std::uint32_t>(c)];
            if (ge == invalid_id || edges.use_count(ge) != 2)
                continue;
            const std::uint32_t q = fans.across(ge, g);
            if (q == g || mark[q] == stamp || glm::dot(normal[q], normal[f]) < cos_tol)
                continue;
            const Tri& t = s.triangles[q];
            const Vec3 centre = (s.positions[t[0]] + s.positions[t[1]] + s.positions[t[2]]) / 3.0;
            if (glm::dot(centre - mid, centre - mid) > reach2)
                continue;
            mark[q] = stamp;
            stack.push_back(q);
        }
    }
    return false;
}

// The candidate edges (between the wide-crease and the feature angle) where both facets' planes
// go on for `width` become ridges; returns them. The walks together visit at most
// 32 · facets + 65 536 facets (a model with many creases between large planes of tiny facets
// stays linear); candidates left when that runs out stay smooth and are counted.
std::vector<std::uint32_t> wide_creases(const IndexedSoup& s, Features& out, const std::vector<Vec3>& normal,
                                        const Fans& fans, const std::vector<std::uint32_t>& candidates, double width)
{
    std::vector<std::uint32_t> made;
    out.report.set_count("wide_crease_candidates", static_cast<double>(candidates.size()));
    if (candidates.empty())
        return made;
    const EdgeTable& edges = out.edges;
    std::vector<std::uint32_t> mark(s.facet_count(), 0), stack;
    std::uint32_t stamp = 0;
    std::uint64_t visits = 0;
    const std::uint64_t budget = 32 * std::uint64_t{s.facet_count()} + 65536;
    std::size_t unchecked = 0;
    for (const std::uint32_t e : candidates)
    {
        if (visits >= budget)
        {
            ++unchecked;
            continue;
        }
        const std::uint32_t f0 = EdgeTable::facet(edges.uses[edges.offsets[e]]);
        const std::uint32_t f1 = EdgeTable::facet(edges.uses[edges.offsets[e] + 1]);
        if (plane_goes_on(s, normal, fans, f0, e, width, mark, ++stamp, stack, visits) &&
            plane_goes_on(s, normal, fans, f1, e, width, mark, ++stamp, stack, visits))
        {
            out.feature[e] |= feature_ridge;
            made.push_back(e);
        }
    }
    out.report.set_count("wide_crease_walk_visits", static_cast<double>(visits));
    // (A count, not a warning: the mesh is no worse for it, and a warning makes the CLI exit 1.)
    out.report.set_count("wide_crease_unchecked", static_cast<double>(unchecked));
    return made;
}

} // namespace

Features detect_features(const IndexedSoup& s, const FeatureOptions& options, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    check_surface(s);
    progress.begin_phase("features", 3);
    Features out;
    out.report.stage = "detect_features";
    out.edges = build_edge_table(s.triangles, s.vertex_count());
    const EdgeTable& edges = out.edges;
    const std::size_t ne = edges.size();
    std::vector<Vec3> normal(s.facet_count());
    for (std::size_t f = 0; f < s.facet_count(); ++f)
        normal[f] = facet_normal(s, f);
    progress.advance();
    progress.throw_if_stopped();

    out.feature.assign(ne, 0);
    out.suppressed.assign(ne, 0);
    out.dihedral_degrees.assign(ne, 0.0f);
    const double start = options.feature_angle_degrees * pi / 180.0;
    const double cont = options.continue_angle_degrees * pi / 180.0;
    const double diagonal = bounding_box(s.positions).diagonal();
    out.needle = find_needles(s, options.needle_height_fraction * diagonal);
    const Fans fans(s, edges, out.needle);
    const double wide_angle = options.wide_crease_angle_degrees * pi / 180.0;
    const double wide_width = options.wide_crease_width_fraction * diagonal;
    std::vector<std::uint32_t> wide_candidates;
    for (std::uint32_t e = 0; e < ne; ++e)
    {
        const std::uint32_t n = edges.use_count(e);
        if (n == 1)
        {
            out.feature[e] = feature_boundary;
            continue;
        }
        if (n > 2)
        {
            out.feature[e] = feature_nonmanifold;
            continue;
        }
        const std::uint32_t u0 = edges.uses[edges.offsets[e]], u1 = edges.uses[edges.offsets[e] + 1];
        const std::uint32_t f0 = EdgeTable::facet(u0), f1 = EdgeTable::facet(u1);
        if (traverses_forward(s.triangles, u0) == traverses_forward(s.triangles, u1))
            out.feature[e] |= feature_inconsistent;
        if (options.part_boundaries && s.part_of(f0) != s.part_of(f1))
            out.feature[e] |= feature_part;
        double a = 0.0;
        if (!out.needle[f0] && !out.needle[f1])
            a = angle_between(normal[f0], normal[f1]);
        else if (out.needle[f0] != out.needle[f1])
        {
            // One end edge of a needle fan: the angle between the facets on its two sides. The
            // fan's other end edge sees the same pair; the end with the smaller facet id keeps
            // it (so the fan gives one ridge, not two a needle's width apart). Edges between two
            // needles are smooth.
            const std::uint32_t good = out.needle[f0] ? f1 : f0, thin = out.needle[f0] ? f0 : f1;
            const auto [far, far_edge] = fans.cross(thin, e);
            if (far != invalid_id && far != good)
            {
                a = angle_between(normal[good], normal[far]);
                if (far < good)
                {
                    const std::uint32_t back_needle = fans.across(far_edge, far);
                    const auto [back, back_edge] = fans.cross(back_needle, far_edge);
                    if (back == good && back_edge == e)
                        a = 0.0;
                }
            }
        }
        out.dihedral_degrees[e] = static_cast<float>(a * 180.0 / pi);
        if (a > start)
            out.feature[e] |= feature_ridge;
        // Wide-crease candidates: smooth so far (a part or inconsistent edge is a feature
        // already), between two ordinary facets (an angle measured across a needle fan stays
        // that fan's business).
        else if (a > wide_angle && wide_width > 0.0 && out.feature[e] == 0 && !out.needle[f0] && !out.needle[f1])
            wide_candidates.push_back(e);
    }
    const std::vector<std::uint32_t> wide_edges = wide_creases(s, out, normal, fans, wide_candidates, wide_width);
    progress.advance();
    progress.throw_if_stopped();

    // Hysteresis: prolong open ridge chains through edges above the continue threshold that go
    // on in nearly the same direction (a crease that fades out is not cut into pieces).
    if (cont < start)
    {
        const VertexEdges ve(edges, s.vertex_count());
        const double max_turn = options.continue_turn_degrees * pi / 180.0;
        std::vector<std::uint32_t> todo;
        for (std::uint32_t e = 0; e < ne; ++e)
            if (out.feature[e] & feature_ridge)
                todo.push_back(e);
        auto ridge_valence = [&](std::uint32_t v)
        {
            std::uint32_t k = 0;
            for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
                k += out.feature[ve.ids[i]] ? 1 : 0;
            return k;
        };
        while (!todo.empty())
        {
            const std::uint32_t e = todo.back();
            todo.pop_back();
            for (int end = 0; end < 2; ++end)
            {
                const std::uint32_t v = end ? edges.edges[e].v1 : edges.edges[e].v0;
                const std::uint32_t u = other_end(edges, e, v);
                if (ridge_valence(v) != 1)
                    continue;
                std::uint32_t best = invalid_id;
                double best_turn = max_turn;
                for (std::uint32_t i = ve.offsets[v]; i < ve.offsets[v + 1]; ++i)
                {
                    const std::uint32_t c = ve.ids[i];
                    if (out.feature[c] || edges.use_count(c) != 2 ||
                        out.dihedral_degrees[c] * pi / 180.0 <= cont)
                        continue;
                    const double t = turning(s, u, v, other_end(edges, c, v));
                    if (t < best_turn)
                    {
                        best_turn = t;
                        best = c;
                    }
                }
                if (best != invalid_id)
                {
                    out.feature[best] |= feature_ridge;
                    todo.push_back(best);
                }
            }
        }
    }
    progress.advance();
    const std::vector<std::uint32_t> apex_edges = cut_apexes(s, out, options);
    const double width = options.sliver_width_fraction * diagonal;
    ElementSet cut{"strip_cut_edge", ElementType::Edge,
                   "short smooth edges made ridges to cut a strip narrower than the sliver width off a patch", {}, {}};
    std::vector<std::uint32_t> cut_edges;
    if (options.strip_cut_fraction > 0.0)
        cut_edges = cut_strips(s, out, width, options.strip_cut_fraction * diagonal,
                               options.strip_thin_facet_fraction * width);
    build_graph(s, out, options, progress);
    // Merge sliver patches into their neighbours (a few rounds: a merge can leave a new sliver
    // only where two slivers met), then report what was merged.
    ElementSet sliver{"sliver_patch", ElementType::Facet,
                      "facets of sliver patches merged into a neighbour (mean width below the limit)", {}, {}};
    ElementSet dropped{"sliver_ridge_edge", ElementType::Edge,
                       "ridge edges dropped to merge a sliver patch into its neighbour", {}, {}};
    for (int round = 0; round < 3; ++round)
    {
        auto [facets, edges_dropped] = suppress_slivers(s, out, width);
        if (edges_dropped.empty())
            break;
        sliver.ids.insert(sliver.ids.end(), facets.begin(), facets.end());
        for (const std::uint32_t e : edges_dropped)
            add_pair(dropped, out.edges, e);
        build_graph(s, out, options, progress);
    }
    std::sort(sliver.ids.begin(), sliver.ids.end());
    sliver.ids.erase(std::unique(sliver.ids.begin(), sliver.ids.end()), sliver.ids.end());
    // A cut whose strip the sliver merge did not join anywhere only added curves and corners
    // (manifold/Generic_Twin_left: 280 cuts, 329 -> 546 corners): it is undone.
    if (!cut_edges.empty())
    {
        std::vector<std::uint8_t> merged(s.facet_count(), 0);
        for (const std::uint32_t f : sliver.ids)
            merged[f] = 1;
        bool undone = false;
        for (const std::uint32_t e : cut_edges)
        {
            bool joined = false;
            for (std::uint32_t u = out.edges.offsets[e]; u < out.edges.offsets[e + 1]; ++u)
                joined = joined || merged[EdgeTable::facet(out.edges.uses[u])];
            if (joined || out.feature[e] != feature_ridge)
                add_pair(cut, out.edges, e);
            else
            {
                out.feature[e] = 0;
                undone = true;
            }
        }
        if (undone)
            build_graph(s, out, options, progress);
    }
    find_normal_facets(s, out);
    out.report.set_count("needle_facets",
                         static_cast<double>(std::count(out.needle.begin(), out.needle.end(), std::uint8_t{1})));
    out.report.set_count("sliver_patch_facets", static_cast<double>(sliver.ids.size()));
    if (std::getenv("SURFMEND_FEATURES_DUMP"))
    {
        for (std::uint32_t f = 0; f < s.facet_count(); ++f)
            std::fprintf(stderr, "dumpf %u %u %u %u %u\n", f, s.triangles[f][0], s.triangles[f][1], s.triangles[f][2],
                         out.patch_of_facet[f]);
        for (std::uint32_t e = 0; e < out.edges.size(); ++e)
            if (out.feature[e])
                std::fprintf(stderr, "dumpe %u %u %d %.2f\n", out.edges.edges[e].v0, out.edges.edges[e].v1, out.feature[e],
                             out.dihedral_degrees[e]);
        for (std::uint32_t v = 0; v < s.vertex_count(); ++v)
            std::fprintf(stderr, "dumpv %u %.9g %.9g %.9g %d\n", v, s.positions[v].x, s.positions[v].y, s.positions[v].z,
                         out.corner[v]);
    }
    out.report.set_count("strip_cut_edges", static_cast<double>(cut.ids.size() / 2));
    // The edges a rule made features that are features still (the sliver merge may have dropped
    // some), as a changed set, and their number as a count.
    auto still_features = [&](const char* name, const char* description, const std::vector<std::uint32_t>& made,
                              const char* count)
    {
        ElementSet set{name, ElementType::Edge, description, {}, {}};
        for (const std::uint32_t e : made)
            if (out.feature[e])
                add_pair(set, out.edges, e);
        out.report.set_count(count, static_cast<double>(set.ids.size() / 2));
        return set;
    };
    ElementSet apex = still_features("apex_cut_edge",
                                     "smooth edges made features to cut the tip of a thin cone (it becomes a corner)",
                                     apex_edges, "apex_cut_edges");
    ElementSet wide = still_features(
        "wide_crease_edge", "edges below the feature angle made ridges: both facets' planes go on for the wide-crease width",
        wide_edges, "wide_crease_edges");
    out.report.changed.push_back(std::move(wide));
    out.report.changed.push_back(std::move(cut));
    out.report.changed.push_back(std::move(apex));
    out.report.changed.push_back(std::move(sliver));
    out.report.changed.push_back(std::move(dropped));
    out.report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

Features edit_features(const IndexedSoup& s, const Features& before, const FeatureEdit& edit,
                       const FeatureOptions& options)
{
    const auto t0 = std::chrono::steady_clock::now();
    check_surface(s);
    if (before.feature.size() != before.edges.size() || before.edges.size() == 0)
        throw InvalidInput("edit_features: the features do not belong to this surface");
    Features out;
    out.edges = before.edges;
    out.feature = before.feature;
    out.suppressed = before.suppressed;
    out.dihedral_degrees = before.dihedral_degrees;
    out.needle = before.needle;
    out.report.stage = "edit_features";
    ElementSet added{"added_feature_edge", ElementType::Edge, "edges made features by the user", {}, {}};
    ElementSet removed{"removed_feature_edge", ElementType::Edge, "features removed by the user", {}, {}};
    const std::uint8_t structural = feature_boundary | feature_nonmanifold | feature_inconsistent;

    auto add = [&](std::uint32_t e)
    {
        if (out.feature[e] == 0)
            add_pair(added, out.edges, e);
        out.feature[e] |= feature_user;
        out.suppressed[e] = 0;
    };
    auto remove = [&](std::uint32_t e)
    {
        if (out.feature[e] & structural)
        {
            out.report.warnings.push_back(
                "edge " + std::to_string(out.edges.edges[e].v0) + "-" +
                std::to_string(out.edges.edges[e].v1) +
                " is a boundary or non-manifold edge and stays a feature");
            return;
        }
        if (out.feature[e] != 0)
            add_pair(removed, out.edges, e);
        out.feature[e] = 0;
        out.suppressed[e] = 1;
    };
    auto lookup = [&](std::uint32_t a, std::uint32_t b)
    {
        const std::uint32_t e =
            (a < s.vertex_count() && b < s.vertex_count()) ? find_edge(out.edges, a, b) : invalid_id;
        if (e == invalid_id)
            out.report.warnings.push_back("no edge " + std::to_string(a) + "-" +
                                          std::to_string(b) + " in the surface");
        return e;
    };
    for (const auto& [a, b] : edit.add_edges)
        if (const std::uint32_t e = lookup(a, b); e != invalid_id)
            add(e);
    for (const auto& [a, b] : edit.remove_edges)
        if (const std::uint32_t e = lookup(a, b); e != invalid_id)
            remove(e);
    for (const std::uint32_t c : edit.remove_curves)
    {
        if (c >= before.curves.size())
        {
            out.report.warnings.push_back("no curve " + std::to_string(c));
            continue;
        }
        for (const std::uint32_t e : before.curves[c].edges)
            remove(e);
    }
    for (const std::uint32_t c : edit.add_curves)
    {
        if (c >= before.curves.size())
        {
            out.report.warnings.push_back("no curve " + std::to_string(c));
            continue;
        }
        for (const std::uint32_t e : before.curves[c].edges)
            add(e);
    }
    build_graph(s, out, options, no_progress());
    find_normal_facets(s, out);
    out.report.changed.push_back(std::move(added));
    out.report.changed.push_back(std::move(removed));
    out.report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

} // namespace engine
