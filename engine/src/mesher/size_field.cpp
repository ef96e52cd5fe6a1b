#include "engine/mesher/size_field.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <queue>
#include <tuple>
#include <unordered_map>

#include "engine/core/error.h"
#include "core/detail/cell_index.h"

namespace engine {

namespace {

constexpr double pi = 3.14159265358979323846;

// Size allowed by a curvature radius R under the options (chord deviation, elements/radian).
double curvature_size(double radius, double tol, double per_radian)
{
    double h = 1e300;
    if (tol > 0.0)
        h = std::min(h, std::sqrt(6.0 * radius * tol)); // triangle centre: ~h²/(6R)
    if (per_radian > 0.0)
        h = std::min(h, radius / per_radian);
    return h;
}

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q)
{
    const Vec3 d = b - a;
    const double dd = glm::dot(d, d);
    const double t = dd > 0.0 ? std::clamp(glm::dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
    q = a + t * d;
    return glm::length(p - q);
}

// Width of each patch at its boundary vertices: the distance from a boundary vertex to the
// nearest boundary edge of the same patch that faces it across the patch (both in-plane inward
// normals point at each other within 60°). Only distances below h_max / factor matter, so a
// hashed grid of edge midpoints with that cell size bounds the work. Returns vertices limited.
std::size_t narrow_patches(const IndexedSoup& s, const Features& features, double factor,
                           double h_max, double wiggle_factor, double wiggle_width, std::vector<double>& h,
                           Progress& progress)
{
    const EdgeTable& edges = features.edges;
    struct BEdge
    {
        std::uint32_t a, b, patch;
        Vec3 inward;
    };
    std::vector<BEdge> be;
    for (std::uint32_t e = 0; e < edges.size(); ++e)
    {
        if (!features.feature[e])
            continue;
        for (std::uint32_t u = edges.offsets[e]; u < edges.offsets[e + 1]; ++u)
        {
            const std::uint32_t f = EdgeTable::facet(edges.uses[u]);
            const int c = EdgeTable::corner(edges.uses[u]);
            const Tri& t = s.triangles[f];
            // A needle's own normal is noise: its in-plane direction comes from the facet that
            // stands for it (the mesher's patch there), or it is left out.
            const std::uint32_t nf = features.normal_facet.empty() ? f : features.normal_facet[f];
            if (nf == invalid_id)
                continue;
            const Tri& tn = s.triangles[nf];
            const Vec3 n = glm::cross(s.positions[tn[1]] - s.positions[tn[0]], s.positions[tn[2]] - s.positions[tn[0]]);
            const Vec3 d = s.positions[t[(c + 1) % 3]] - s.positions[t[c]];
            Vec3 in = glm::cross(n, d);
            const double l = glm::length(in);
            if (!(l > 0.0))
                continue;
            be.push_back({t[c], t[(c + 1) % 3], features.patch_of_facet[f], in / l});
        }
    }
    if (be.empty())
        return 0;
    const double reach = h_max / factor;
    const double cell = std::max(reach, 1e-300);
    auto key = [&](const Vec3& p)
    {
        const auto i = [&](double x) { return static_cast<std::uint64_t>(::engine::detail::cell_floor(x / cell) & 0x1fffff); };
        return (i(p.x) << 42) | (i(p.y) << 21) | i(p.z);
    };
    // Each edge goes into every cell it passes through (sampled at cell/2), so a query looks
    // at the 27 cells around the vertex only.
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    for (std::uint32_t i = 0; i < be.size(); ++i)
    {
        const Vec3 a = s.positions[be[i].a], b = s.positions[be[i].b];
        const int n = static_cast<int>(std::min(1e6, std::ceil(2.0 * glm::length(b - a) / cell))) + 1;
        std::uint64_t last = ~0ull;
        for (int k = 0; k <= n; ++k)
        {
            const std::uint64_t c = key(glm::mix(a, b, static_cast<double>(k) / n));
            if (c != last)
                grid[c].push_back(i);
            last = c;
        }
    }
    std::vector<std::uint32_t> seen(be.size(), 0);
    std::uint32_t stamp = 0;
    // Session 10: a facing edge closer than wiggle_width that the patch boundary reaches from v
    // within wiggle_factor × their distance is the end of a strip far too thin to mesh across
    // at any size the field allows (a chamfer 0.015 wide at h_min 0.21): asking for h_min along
    // it only makes more slivers. The boundary graph per vertex:
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> around; // vertex -> ids in be
    if (wiggle_factor > 0.0)
        for (std::uint32_t i = 0; i < be.size(); ++i)
        {
            around[be[i].a].push_back(i);
            around[be[i].b].push_back(i);
        }
    std::unordered_map<std::uint32_t, double> reached; // vertex -> boundary path length from v
    using Item = std::pair<double, std::uint32_t>;
    auto wiggle = [&](std::uint32_t v, std::uint32_t patch, const BEdge& target, double d)
    {
        const double limit = wiggle_factor * d;
        reached.clear();
        std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
        queue.push({0.0, v});
        reached[v] = 0.0;
        std::size_t work = 0;
        while (!queue.empty() && ++work < 4096)
        {
            const auto [dv, x] = queue.top();
            queue.pop();
            if (dv > reached[x])
                continue;
            if (x == target.a || x == target.b)
                return true;
            const auto it = around.find(x);
            if (it == around.end())
                continue;
            for (const std::uint32_t i : it->second)
            {
                if (be[i].patch != patch)
                    continue;
                const std::uint32_t y = be[i].a == x ? be[i].b : be[i].a;
                const double dy = dv + glm::length(s.positions[y] - s.positions[x]);
                if (dy > limit)
                    continue;
                const auto r = reached.find(y);
                if (r == reached.end() || dy < r->second)
                {
                    reached[y] = dy;
                    queue.push({dy, y});
                }
            }
        }
        return false;
    };
    // Inward direction at each (vertex, patch): sum over its boundary edges in that patch.
    std::unordered_map<std::uint64_t, std::vector<Vec3>> vin;
    for (const BEdge& e : be)
        for (const std::uint32_t v : {e.a, e.b})
            vin[(static_cast<std::uint64_t>(v) << 32) | e.patch].push_back(e.inward);
    std::size_t limited = 0;
    std::size_t step = 0;
    const int span = 1;
    for (const auto& [k, inv] : vin)
    {
        if ((++step & 1023u) == 0)
            progress.throw_if_stopped();
        const std::uint32_t v = static_cast<std::uint32_t>(k >> 32);
        const std::uint32_t patch = static_cast<std::uint32_t>(k & 0xffffffffu);
        ++stamp;
        const Vec3& p = s.positions[v];
        double best = reach;
        std::uint32_t best_edge = invalid_id;
        for (int dz = -span; dz <= span; ++dz)
            for (int dy = -span; dy <= span; ++dy)
                for (int dx = -span; dx <= span; ++dx)
                {
                    const auto it = grid.find(key(p + cell * Vec3(dx, dy, dz)));
                    if (it == grid.end())
                        continue;
                    for (const std::uint32_t i : it->second)
                    {
                        if (seen[i] == stamp)
                            continue;
                        seen[i] = stamp;
                        const BEdge& e = be[i];
                        if (e.patch != patch || e.a == v || e.b == v)
                            continue;
                        Vec3 q;
                        const double d = point_segment_distance(p, s.positions[e.a], s.positions[e.b], q);
                        if (!(d > 0.0) || d >= best)
                            continue;
                        // Facing: the two sides' inward normals nearly opposite (so a concave
                        // corner, whose sides meet at ~90°, is not a narrow region) and each
                        // pointing at the other side.
                        const Vec3 u = (q - p) / d;
                        if (glm::dot(-u, e.inward) <= 0.5)
                            continue;
                        for (const Vec3& in : inv)
                            if (glm::dot(u, in) > 0.5 && glm::dot(in, e.inward) < -0.7 &&
                                !(d < wiggle_width && wiggle(v, patch, e, d)))
                            {
                                best = d;
                                best_edge = i;
                                break;
                            }
                    }
                }
        if (best < reach && factor * best < h[v])
        {
            if (std::getenv("SURFMEND_SIZE_DEBUG"))
                std::fprintf(stderr, "narrow v%u patch %u: %.4g to edge %u-%u\n", v, patch, best, be[best_edge].a,
                             be[best_edge].b);
            h[v] = factor * best;
            ++limited;
        }
    }
    return limited;
}

} // namespace

SizeOptions uniform_size(double h)
{
    SizeOptions o;
    o.h = h;
    o.h_max = h;
    o.chord_tolerance = 0.0;
    o.elements_per_radian = 1.5;
    o.curve_curvature = true;
    o.min_segments_closed_curve = 3;
    o.gradation = 0.3;
    return o;
}

SizeField compute_size_field(const IndexedSoup& s, const Features& features,
                             const SizeOptions& options, Progress& progress)
{
    if (features.patch_of_facet.size() != s.facet_count())
        throw InvalidInput("compute_size_field: the features do not belong to this surface");
    return compute_size_field(s, features, build_vertex_incidence(s.triangles, s.vertex_count()),
                              options, progress);
}

SizeField compute_size_field(const IndexedSoup& s, const Features& features,
                             const VertexIncidence& incidence, const SizeOptions& options,
                             Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    if (features.patch_of_facet.size() != s.facet_count())
        throw InvalidInput("compute_size_field: the features do not belong to this surface");
    for (const double x : {options.h, options.h_min, options.h_max, options.chord_tolerance,
                           options.elements_per_radian, options.gradation, options.curve_tolerance, options.narrow_h_min})
        if (!std::isfinite(x))
            throw InvalidInput("compute_size_field: options must be finite");
    progress.begin_phase("size field", 4);
    const Box3 box = bounding_box(s.positions);
    const double diag = box.empty() ? 1.0 : std::max(box.diagonal(), 1e-300);
    SizeField out;
    out.report.stage = "size_field";
    out.h = options.h > 0.0 ? options.h : 0.02 * diag;
    out.h_max = options.h_max > 0.0 ? std::max(options.h_max, out.h) : out.h;
    out.h_min = options.h_min > 0.0 ? std::min(options.h_min, out.h) : out.h / 10.0;
    const double tol = options.chord_tolerance * diag;
    out.curve_tolerance = std::max(options.curve_tolerance, 0.0) * diag;
    const std::size_t nv = s.vertex_count(), nf = s.facet_count();
    out.vertex_h.assign(nv, out.h);
    std::vector<double>& h = out.vertex_h;
    std::size_t limited = 0;
    const bool needles = features.needle.size() == nf;
    auto is_needle = [&](std::uint32_t f) { return needles && features.needle[f] != 0; };
    // SURFMEND_SIZE_DEBUG: which rule set each vertex's size before gradation.
    const bool debug = std::getenv("SURFMEND_SIZE_DEBUG") != nullptr;
    std::vector<char> why(debug ? nv : 0, '-');
    auto limit = [&](std::uint32_t v, double x, char rule)
    {
        if (x < h[v])
        {
            h[v] = x;
            if (debug)
                why[v] = rule;
        }
    };

    if (tol > 0.0 || options.elements_per_radian > 0.0)
    {
        // Angle-weighted normal of each facet corner, averaged over the facets of the same
        // patch around the vertex: smooth inside a patch, never across a feature.
        if (incidence.vertex_count() != nv)
            throw InvalidInput("compute_size_field: the incidence does not belong to this surface");
        std::vector<std::uint32_t> ring; // the corners of one vertex, sorted by patch
        std::vector<Vec3> corner_normal(3 * nf, Vec3(0.0));
        std::vector<Vec3> weighted(3 * nf);
        for (std::uint32_t f = 0; f < nf; ++f)
        {
            const Tri& t = s.triangles[f];
            Vec3 n = glm::cross(s.positions[t[1]] - s.positions[t[0]],
                                s.positions[t[2]] - s.positions[t[0]]);
            const double l = glm::length(n);
            n = l > 0.0 ? n / l : Vec3(0.0);
            if (is_needle(f))
                n = Vec3(0.0); // noise: the other facets around the vertex give its normal
            for (int c = 0; c < 3; ++c)
            {
                const Vec3 e1 = s.positions[t[(c + 1) % 3]] - s.positions[t[c]];
                const Vec3 e2 = s.positions[t[(c + 2) % 3]] - s.positions[t[c]];
                const double l1 = glm::length(e1), l2 = glm::length(e2);
                const double ang = (l1 > 0 && l2 > 0)
                                       ? std::acos(std::clamp(glm::dot(e1, e2) / (l1 * l2), -1.0, 1.0))
                                       : 0.0;
                weighted[3 * f + static_cast<std::uint32_t>(c)] = ang * n;
            }
        }
        for (std::uint32_t v = 0; v < nv; ++v)
        {
            ring.assign(incidence.corners.begin() + incidence.begin(v),
                        incidence.corners.begin() + incidence.end(v));
            const auto b = ring.begin(), e = ring.end();
            std::sort(b, e, [&](std::uint32_t x, std::uint32_t y)
                      { return features.patch_of_facet[x / 3] < features.patch_of_facet[y / 3]; });
            for (auto i = b; i != e;)
            {
                auto j = i;
                Vec3 sum(0.0);
                const std::uint32_t p = features.patch_of_facet[*i / 3];
                while (j != e && features.patch_of_facet[*j / 3] == p)
                    sum += weighted[*j++];
                const double l = glm::length(sum);
                const Vec3 n = l > 0.0 ? sum / l : Vec3(0.0);
                for (auto k = i; k != j; ++k)
                    corner_normal[*k] = n;
                i = j;
            }
        }
        progress.advance();
        progress.throw_if_stopped();
        // Curvature across each smooth edge from the change of the patch normal along it:
        // κ ≈ 2 sin(θ/2) / |x_v − x_w|. Along the long edges of thin CAD facets the normals
        // agree and κ ≈ 0; across them the short edges see the true curvature.
        const EdgeTable& edges = features.edges;
        for (std::uint32_t e = 0; e < edges.size(); ++e)
        {
            if (features.feature[e] || edges.use_count(e) != 2)
                continue;
            const std::uint32_t use = edges.uses[edges.offsets[e]];
            const std::uint32_t f = EdgeTable::facet(use);
            const int c = EdgeTable::corner(use);
            const Vec3& n0 = corner_normal[3 * f + static_cast<std::uint32_t>(c)];
            const Vec3& n1 = corner_normal[3 * f + static_cast<std::uint32_t>((c + 1) % 3)];
            const std::uint32_t a = s.triangles[f][c], b = s.triangles[f][(c + 1) % 3];
            if (tol > 0.0)
            {
                // A crease below the feature angle: a triangle of size h across a fold of
                // angle θ between two flat facets leaves them by up to ~h·θ/4, so
                // h <= 4 tol / θ (soft CAD edges, coarse tessellations; vertex normals
                // average such a fold away).
                const std::uint32_t f2 = EdgeTable::facet(edges.uses[edges.offsets[e] + 1]);
                const Tri& t1 = s.triangles[f];
                const Tri& t2 = s.triangles[f2];
                const Vec3 m1 = glm::cross(s.positions[t1[1]] - s.positions[t1[0]], s.positions[t1[2]] - s.positions[t1[0]]);
                const Vec3 m2 = glm::cross(s.positions[t2[1]] - s.positions[t2[0]], s.positions[t2[2]] - s.positions[t2[0]]);
                const double l1 = glm::length(m1), l2 = glm::length(m2);
                if (l1 > 0.0 && l2 > 0.0)
                {
                    // Across a needle fan: the angle between the facets on its two sides, at
                    // one end edge (detect_features), not the needles' noise.
                    const double theta =
                        (is_needle(f) || is_needle(f2))
                            ? features.dihedral_degrees[e] * pi / 180.0
                            : std::acos(std::clamp(glm::dot(m1, m2) / (l1 * l2), -1.0, 1.0));
                    if (theta > 1e-3)
                    {
                        // The floor: 0.3 h, or cff·tol/θ (session 12) where both facets are
                        // wider across the crease than that (a triangle over a narrower
                        // facet leaves it by ~its width·θ only: chamfer strips, needle fans).
                        const double cff = options.crease_floor_factor;
                        const double elen = glm::length(s.positions[a] - s.positions[b]);
                        const double width = elen > 0.0 ? std::min(l1, l2) / elen : 0.0;
                        const double floor = cff > 0.0 && width * theta > cff * tol
                                                 ? std::min(0.3 * out.h, cff * tol / theta)
                                                 : 0.3 * out.h;
                        const double hc = std::max(5.0 * tol / theta, floor);
                        for (const std::uint32_t v : {a, b})
                            limit(v, hc, 'c');
                    }
                }
            }
            const double len = glm::length(s.positions[a] - s.positions[b]);
            const double dn = glm::length(n0 - n1);
            if (!(len > 0.0) || !(dn > 1e-9) || glm::dot(n0, n0) == 0.0 || glm::dot(n1, n1) == 0.0)
                continue;
            const double kappa = dn / len;
            const double hc = curvature_size(1.0 / kappa, tol, options.elements_per_radian);
            for (const std::uint32_t v : {a, b})
                limit(v, hc, 'k');
        }
        progress.advance();
        progress.throw_if_stopped();
    }

    // Feature curves: their own curvature (turning angle over the adjacent segment lengths)
    // and a minimum number of segments on closed curves.
    // The size at v from the turn u -> v -> w of a curve (0: straight, or a corner-like kink).
    auto turn_of = [&](std::uint32_t u, std::uint32_t v, std::uint32_t w, double& radius)
    {
        const Vec3 d0 = s.positions[v] - s.positions[u], d1 = s.positions[w] - s.positions[v];
        const double l0 = glm::length(d0), l1 = glm::length(d1);
        if (!(l0 > 0.0) || !(l1 > 0.0))
            return 0.0;
        const double turn = std::acos(std::clamp(glm::dot(d0, d1) / (l0 * l1), -1.0, 1.0));
        radius = turn > 0.0 ? 0.5 * (l0 + l1) / turn : 0.0;
        return turn;
    };
    auto turning_size = [&](std::uint32_t u, std::uint32_t v, std::uint32_t w)
    {
        double radius = 0.0;
        const double turn = turn_of(u, v, w, radius);
        if (turn < 1e-6 || turn > pi / 3.0) // straight, or a corner-like kink: not curvature
            return;
        limit(v, curvature_size(radius, tol, options.elements_per_radian), 't');
    };
    for (const FeatureCurve& c : features.curves)
    {
        const std::size_t n = c.vertices.size();
        double length = 0.0;
        for (std::size_t i = 0; i + 1 < n; ++i)
            length += glm::length(s.positions[c.vertices[i + 1]] - s.positions[c.vertices[i]]);
        const bool loop = c.vertices.front() == c.vertices.back();
        if (loop && options.min_segments_closed_curve > 0)
        {
            const double cap = length / options.min_segments_closed_curve;
            for (const std::uint32_t v : c.vertices)
                limit(v, cap, 's');
        }
        if (!options.curve_curvature || (tol <= 0.0 && options.elements_per_radian <= 0.0))
            continue;
        for (std::size_t i = 0; i < n; ++i)
        {
            if (i > 0 && i + 1 < n)
                turning_size(c.vertices[i - 1], c.vertices[i], c.vertices[i + 1]);
            else if (loop && n > 3)
                turning_size(c.vertices[n - 2], c.vertices[i], c.vertices[1]);
        }
    }
    // The same at a corner where exactly two curves end and turn by no more than a kink (the
    // corner angle is below pi/3), next to a curved part (one of its two neighbours along them
    // turns by 5° or more): a rim whose fillet is cut by a 45° corner (gearwheel.bin's lightening
    // holes at z = 8) is as curved there as one curve through it. Without it the corner kept the
    // crease rule's 0.3 h while the other end of the wall's facets had the fillet's size, and at
    // h = 1 the wall's triangles cut the fillet by 0.136 % of the diagonal. Between straight
    // sides (the 45° corners of Creality-ender3_bed's letters: +41 % triangles) it is a kink.
    if (options.corner_curvature && options.curve_curvature && (tol > 0.0 || options.elements_per_radian > 0.0))
    {
        // Per vertex: the neighbours along the curves that end there and theirs (loops through
        // a corner are handled above); past two curves, none.
        constexpr std::uint32_t none = invalid_id, many = invalid_id - 1;
        std::vector<std::array<std::uint32_t, 4>> ends(nv, {none, none, none, none});
        for (const FeatureCurve& c : features.curves)
        {
            const std::size_t n = c.vertices.size();
            if (n < 2 || c.vertices.front() == c.vertices.back())
                continue;
            const std::uint32_t after_front = n > 2 ? c.vertices[2] : none, after_back = n > 2 ? c.vertices[n - 3] : none;
            for (const auto& [v, u, uu] : {std::tuple{c.vertices.front(), c.vertices[1], after_front},
                                           std::tuple{c.vertices.back(), c.vertices[n - 2], after_back}})
            {
                auto& e = ends[v];
                if (e[0] == none)
                    e[0] = u, e[2] = uu;
                else if (e[1] == none)
                    e[1] = u, e[3] = uu;
                else
                    e[0] = many;
            }
        }
        const double curved = 5.0 * pi / 180.0;
        for (std::uint32_t v = 0; v < nv; ++v)
        {
            const auto& e = ends[v];
            if (e[0] == none || e[0] == many || e[1] == none || e[0] == e[1])
                continue;
            double r = 0.0;
            const bool next_to_curve = (e[2] != none && turn_of(v, e[0], e[2], r) >= curved) ||
                                       (e[3] != none && turn_of(v, e[1], e[3], r) >= curved);
            if (next_to_curve)
                turning_size(e[0], v, e[1]);
        }
    }
    // The narrow rule may go below h_min down to narrow_h_min when that is set smaller: a
    // strip narrower than h_min cannot be meshed across with good triangles at h_min
    // (thingi10k/1004825: 99.40 % of the triangles >= 30° at h / 10, 99.9 % with h / 100 for
    // the narrow rule), while curvature below h_min only costs accuracy. Not the default: on
    // the corpus at diagonal/40 it fires on 40-odd models (CAD slivers) and made two worse
    // (thingi10k/61459: 2 -> 406 crossing pairs; libigl/camelhead 0 -> 3).
    const double narrow_floor = options.narrow_h_min > 0.0 ? std::min(out.h_min, options.narrow_h_min) : out.h_min;
    std::vector<double> before_narrow; // only when the narrow rule has a floor of its own
    if (options.narrow_factor > 0.0)
    {
        if (narrow_floor < out.h_min)
            before_narrow = h;
        const std::vector<double> pre = debug ? h : std::vector<double>();
        limited += narrow_patches(s, features, options.narrow_factor, out.h_max, options.narrow_wiggle_factor,
                                  options.narrow_wiggle_factor > 0.0 ? options.narrow_wiggle_width * out.h_min : 0.0,
                                  h, progress);
        for (std::size_t v = 0; v < pre.size(); ++v)
            if (h[v] < pre[v])
                why[v] = 'n';
    }
    double lowest = out.h_min;
    std::size_t narrow_below = 0;
    for (std::uint32_t v = 0; v < nv; ++v)
    {
        if (h[v] < out.h)
            ++limited;
        const bool narrow = !before_narrow.empty() && h[v] < before_narrow[v] && h[v] < out.h_min;
        h[v] = std::clamp(h[v], narrow ? narrow_floor : out.h_min, out.h_max);
        if (narrow)
        {
            ++narrow_below;
            lowest = std::min(lowest, h[v]);
        }
    }
    out.h_min = lowest; // what the field holds: the mesher's budgets and floors start from it
    out.report.set_count("narrow_below_h_min_vertices", static_cast<double>(narrow_below));
    progress.advance();
    progress.throw_if_stopped();

    // Gradation: Dijkstra from every vertex at once, relaxing h(w) <= h(v) + g·|v − w| along
    // background edges (graph distance >= Euclidean, so this is slightly permissive).
    if (options.gradation > 0.0)
    {
        const EdgeTable& edges = features.edges;
        std::vector<std::uint32_t> off(nv + 1, 0), adj;
        for (const auto& e : edges.edges)
        {
            ++off[e.v0 + 1];
            ++off[e.v1 + 1];
        }
        for (std::size_t v = 0; v < nv; ++v)
            off[v + 1] += off[v];
        adj.resize(off.back());
        std::vector<std::uint32_t> fill(off.begin(), off.end() - 1);
        for (const auto& e : edges.edges)
        {
            adj[fill[e.v0]++] = e.v1;
            adj[fill[e.v1]++] = e.v0;
        }
        using Item = std::pair<double, std::uint32_t>;
        std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
        for (std::uint32_t v = 0; v < nv; ++v)
            if (h[v] < out.h_max)
                queue.push({h[v], v});
        std::size_t steps = 0;
        while (!queue.empty())
        {
            const auto [hv, v] = queue.top();
            queue.pop();
            if (hv > h[v])
                continue;
            if ((++steps & 4095u) == 0)
                progress.throw_if_stopped();
            for (std::uint32_t i = off[v]; i < off[v + 1]; ++i)
            {
                const std::uint32_t w = adj[i];
                const double cand = hv + options.gradation * glm::length(s.positions[w] - s.positions[v]);
                if (cand < h[w])
                {
                    h[w] = cand;
                    queue.push({cand, w});
                }
            }
        }
    }
    progress.advance();
    if (debug)
        for (std::uint32_t v = 0; v < nv; ++v)
            if (why[v] != '-' || h[v] < 0.5 * out.h)
                std::fprintf(stderr, "size v%u (%.6g %.6g %.6g) rule %c h %.4g\n", v, s.positions[v].x,
                             s.positions[v].y, s.positions[v].z, why[v], h[v]);

    double hmin = 1e300, hsum = 0.0;
    for (const double x : h)
    {
        hmin = std::min(hmin, x);
        hsum += x;
    }
    out.report.set_count("h", out.h);
    out.report.set_count("h_min", out.h_min);
    out.report.set_count("h_max", out.h_max);
    out.report.set_count("chord_tolerance", tol);
    out.report.set_count("vertex_h_min", nv ? hmin : 0.0);
    out.report.set_count("vertex_h_mean", nv ? hsum / static_cast<double>(nv) : 0.0);
    out.report.set_count("curvature_limited_vertices", static_cast<double>(limited));
    out.report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

} // namespace engine
