#include "engine/repair/orient.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "detail/surface_ops.h"
#include "engine/core/edges.h"

namespace engine {

namespace {

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983).
double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la;
    return 2.0 * std::atan2(num, den);
}

} // namespace

OrientResult orient_surface(const IndexedSoup& surface, const OrientOptions& options,
                            Progress& progress, const EdgeTable* input_edges)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "orient_surface");
    OrientResult result;
    StageReport& report = result.report;
    report.stage = "orient";
    IndexedSoup s = surface;
    const auto& P = s.positions;
    auto& T = s.triangles;
    const std::size_t nf = T.size();
    progress.begin_phase("orient: zones", nf);
    progress.throw_if_stopped();

    EdgeTable table = detail::usable_edges(input_edges, surface) ? *input_edges : build_edge_table(T, P.size());
    {
        const detail::Adjacency strict = detail::pair_edges(s, table, true);
        std::size_t zones = 0;
        detail::facet_components(strict, nf, zones);
        report.set_count("zones_before", static_cast<double>(zones));
    }
    const detail::Adjacency adj = detail::pair_edges(s, table, false);

    // Breadth-first parity propagation: flip[g] = flip[f] xor (f, g traverse the edge alike).
    std::vector<std::uint8_t> flip(nf, 0);
    std::vector<std::uint32_t> shell(nf, invalid_id), queue;
    std::vector<char> shell_open;
    std::vector<std::uint32_t> bad_edges;
    std::uint32_t shells = 0;
    for (std::uint32_t seed = 0; seed < nf; ++seed) {
        if (shell[seed] != invalid_id)
            continue;
        shell[seed] = shells;
        shell_open.push_back(0);
        queue.assign(1, seed);
        for (std::size_t qi = 0; qi < queue.size(); ++qi) {
            const std::uint32_t f = queue[qi];
            for (std::uint32_t c = 0; c < 3; ++c) {
                const std::uint32_t o = adj.across[3 * f + c];
                if (o == invalid_id) {
                    if (!detail::has_repeated_vertex(T[f]))
                        shell_open[shells] = 1;
                    continue;
                }
                const std::uint32_t g = o / 3, d = o % 3;
                const bool alike = T[f][c] == T[g][d];
                const std::uint8_t want = static_cast<std::uint8_t>(flip[f] ^ (alike ? 1 : 0));
                if (shell[g] == invalid_id) {
                    shell[g] = shells;
                    flip[g] = want;
                    queue.push_back(g);
                } else if (flip[g] != want && f < g) {
                    bad_edges.push_back(T[f][c]);
                    bad_edges.push_back(T[f][(c + 1) % 3]);
                }
            }
        }
        ++shells;
        if ((shells & 1023u) == 0)
            progress.throw_if_stopped();
    }
    // Per shell, flip the smaller area.
    std::vector<double> area_flip(shells, 0.0), area_keep(shells, 0.0);
    for (std::size_t f = 0; f < nf; ++f)
        (flip[f] ? area_flip : area_keep)[shell[f]] += detail::facet_area(P, T[f]);
    for (std::size_t f = 0; f < nf; ++f)
        if (area_flip[shell[f]] > area_keep[shell[f]])
            flip[f] ^= 1;
    // Never worse than the input: a shell whose propagated orientation leaves more edges
    // inconsistent than it had (a non-orientable pairing) keeps its own orientation.
    {
        std::vector<long> before(shells, 0), after(shells, 0);
        for (std::uint32_t f = 0; f < nf; ++f)
            for (std::uint32_t c = 0; c < 3; ++c) {
                const std::uint32_t o = adj.across[3 * f + c];
                if (o == invalid_id || o / 3 <= f)
                    continue;
                const bool alike = T[f][c] == T[o / 3][o % 3];
                before[shell[f]] += alike ? 1 : 0;
                after[shell[f]] += (alike != ((flip[f] ^ flip[o / 3]) != 0)) ? 1 : 0;
            }
        for (std::uint32_t f = 0; f < nf; ++f)
            if (after[shell[f]] > before[shell[f]])
                flip[f] = 0;
    }
    auto oriented = [&](std::size_t f) {
        Tri t = T[f];
        if (flip[f])
            std::swap(t[1], t[2]);
        return t;
    };

    // Outside check on closed shells.
    std::size_t closed = 0, cavities = 0, turned = 0;
    std::vector<std::uint32_t> open_shell_facets;
    if (options.outward) {
        progress.begin_phase("orient: outside check", shells);
        std::vector<Box3> box(shells);
        std::vector<Vec3> centre(shells, Vec3(0.0));
        std::vector<double> count(shells, 0.0), volume(shells, 0.0), best_area(shells, -1.0);
        std::vector<std::uint32_t> first_facet(shells, invalid_id), probe(shells, invalid_id);
        std::vector<std::vector<std::uint32_t>> facets_of(shells);
        for (std::uint32_t f = 0; f < nf; ++f) {
            const auto sh = shell[f];
            facets_of[sh].push_back(f);
            if (first_facet[sh] == invalid_id)
                first_facet[sh] = f;
            for (const auto v : T[f]) {
                box[sh].add(P[v]);
                centre[sh] += P[v];
                count[sh] += 1.0;
            }
            const double a = detail::facet_area(P, T[f]);
            if (a > best_area[sh]) {
                best_area[sh] = a;
                probe[sh] = f;
            }
        }
        for (std::uint32_t sh = 0; sh < shells; ++sh)
            centre[sh] /= std::max(1.0, count[sh]);
        for (std::uint32_t f = 0; f < nf; ++f) {
            const Tri t = oriented(f);
            const Vec3 o = centre[shell[f]];
            volume[shell[f]] += glm::dot(P[t[0]] - o, glm::cross(P[t[1]] - o, P[t[2]] - o)) / 6.0;
        }
        std::vector<std::uint8_t> turn(shells, 0);
        for (std::uint32_t sh = 0; sh < shells; ++sh) {
            if (shell_open[sh]) {
                open_shell_facets.push_back(first_facet[sh]);
                continue;
            }
            ++closed;
            if (volume[sh] < 0.0)
                turn[sh] = 1;
        }
        // Nesting depth among closed shells. A shell counts as inside another only if its box
        // lies within the other's box and every probe (its largest facet's centre plus centres
        // spread over its facets) has winding number above 1/2: shells that merely intersect
        // disagree between probes and stay outward (the intersections stage unites them).
        constexpr std::size_t probes_per_shell = 8;
        for (std::uint32_t sh = 0; sh < shells; ++sh) {
            if (shell_open[sh] || probe[sh] == invalid_id)
                continue;
            progress.throw_if_stopped();
            std::vector<Vec3> qs;
            auto add_probe = [&](std::uint32_t f) {
                const Tri pt = T[f];
                qs.push_back((P[pt[0]] + P[pt[1]] + P[pt[2]]) / 3.0);
            };
            add_probe(probe[sh]);
            const auto& mine = facets_of[sh];
            const std::size_t stride = std::max<std::size_t>(1, mine.size() / probes_per_shell);
            for (std::size_t i = stride / 2; i < mine.size() && qs.size() <= probes_per_shell; i += stride)
                add_probe(mine[i]);
            int depth = 0;
            for (std::uint32_t other = 0; other < shells; ++other) {
                if (other == sh || shell_open[other])
                    continue;
                const Box3& b = box[other];
                const Box3& a = box[sh];
                if (a.min.x < b.min.x || a.min.y < b.min.y || a.min.z < b.min.z || a.max.x > b.max.x ||
                    a.max.y > b.max.y || a.max.z > b.max.z)
                    continue;
                bool all_inside = true;
                for (const Vec3& q : qs) {
                    double w = 0.0;
                    for (const auto f : facets_of[other]) {
                        const Tri t = oriented(f);
                        w += solid_angle(P[t[0]] - q, P[t[1]] - q, P[t[2]] - q);
                    }
                    w /= 4.0 * std::numbers::pi;
                    if (volume[other] < 0.0)
                        w = -w; // as it will be once turned outward
                    if (!(w > 0.5)) {
                        all_inside = false;
                        break;
                    }
                }
                if (all_inside)
                    ++depth;
            }
            if (depth % 2 == 1) {
                ++cavities;
                turn[sh] = volume[sh] > 0.0 ? 1 : 0; // a cavity faces inward
            }
        }
        for (std::size_t f = 0; f < nf; ++f)
            if (turn[shell[f]])
                flip[f] ^= 1;
        for (std::uint32_t sh = 0; sh < shells; ++sh)
            turned += turn[sh];
    } else {
        for (std::uint32_t sh = 0; sh < shells; ++sh)
            closed += shell_open[sh] ? 0 : 1;
    }

    std::vector<std::uint32_t> flipped;
    EdgeTable after_table; // of the output
    for (std::size_t f = 0; f < nf; ++f)
        if (flip[f]) {
            std::swap(T[f][1], T[f][2]);
            flipped.push_back(static_cast<std::uint32_t>(f));
        }
    {
        // Same undirected edges as before: only the corners of the flipped facets changed, and
        // reversing (t0, t1, t2) to (t0, t2, t1) moves the edge of corner c to corner 2 - c.
        EdgeTable& after = after_table;
        after = std::move(table);
        for (auto& u : after.uses)
            if (flip[EdgeTable::facet(u)])
                u = (u & ~3u) | static_cast<std::uint32_t>(2 - EdgeTable::corner(u));
        const detail::Adjacency strict = detail::pair_edges(s, after, true);
        std::size_t zones = 0;
        detail::facet_components(strict, nf, zones);
        report.set_count("zones_after", static_cast<double>(zones));
    }
    if (!flipped.empty())
        detail::element_set(report.changed, "flipped_facet", ElementType::Facet,
                            "facets whose corner order was reversed")
            .ids = flipped;
    if (!open_shell_facets.empty())
        detail::element_set(report.flagged, "open_shell", ElementType::Facet,
                            "one facet of each open shell: its outside is not defined")
            .ids = open_shell_facets;
    if (!bad_edges.empty())
        detail::element_set(report.flagged, "non_orientable", ElementType::Edge,
                            "edges where no consistent orientation exists (Möbius-like shell)")
            .ids = bad_edges;
    report.set_count("shells", shells);
    report.set_count("closed_shells", static_cast<double>(closed));
    report.set_count("cavities", static_cast<double>(cavities));
    report.set_count("shells_turned", static_cast<double>(turned));
    report.set_count("flipped_facets", static_cast<double>(flipped.size()));
    detail::report_totals(report, surface, s, 0, 0);
    result.edges = std::move(after_table);
    result.surface = std::move(s);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
