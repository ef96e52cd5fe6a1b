#include "engine/repair/overlap.h"

#include <algorithm>
#include <array>
#include <memory>
#include <unordered_map>
#include <chrono>
#include <cmath>

#include "detail/surface_ops.h"
#include "engine/core/edges.h"

namespace engine {

namespace {

using detail::element_set;

// The largest double-sided fin removed as a whole, as a share of the surface's area, and the
// height / longest edge every facet of it must stay below (a fin of slivers: an artefact of
// rounding or meshing, not a thin part modelled as a sheet; openfoam/motorBike has 4 032 pairs
// of normal facets in such fins, 1.3 % of its area, which stay).
constexpr double kMaxFinAreaShare = 0.005;
constexpr double kMaxFinHeightRatio = 0.05;

// Step 1: facets on the same vertex set. Returns the keep mask.
std::vector<char> remove_duplicates(const IndexedSoup& s, StageReport& report,
                                    std::vector<std::uint32_t>& kept_dups,
                                    std::vector<std::uint32_t>& opposed_flagged,
                                    std::size_t& dup_removed, std::size_t& opposed_removed,
                                    std::size_t& fin_facets_removed, bool remove_fins,
                                    bool consistent_sides, const EdgeTable*& table_used,
                                    EdgeTable& built)
{
    const auto& T = s.triangles;
    const std::size_t nf = T.size();
    std::vector<char> keep(nf, 1);
    struct Key
    {
        std::array<std::uint32_t, 3> v;
        std::uint32_t f;
    };
    std::vector<Key> keys;
    keys.reserve(nf);
    for (std::size_t f = 0; f < nf; ++f) {
        auto v = T[f];
        if (detail::has_repeated_vertex(v))
            continue;
        std::sort(v.begin(), v.end());
        keys.push_back({v, static_cast<std::uint32_t>(f)});
    }
    std::sort(keys.begin(), keys.end(),
              [](const Key& a, const Key& b) { return a.v < b.v || (a.v == b.v && a.f < b.f); });
    // Orientation of a facet relative to its sorted vertex triple: even permutation = +.
    auto positive = [&](std::uint32_t f) {
        const auto& t = T[f];
        const std::uint32_t m = std::min({t[0], t[1], t[2]});
        const int c = t[0] == m ? 0 : (t[1] == m ? 1 : 2);
        return t[static_cast<std::size_t>((c + 1) % 3)] < t[static_cast<std::size_t>((c + 2) % 3)];
    };
    std::vector<std::pair<std::uint32_t, std::uint32_t>> opposed; // (positive, negative) kept
    std::vector<char> two_sided(nf, 0); // its vertex set is there in both orientations
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j].v == keys[i].v)
            ++j;
        if (j - i > 1) {
            std::uint32_t first_pos = invalid_id, first_neg = invalid_id;
            for (std::size_t k = i; k < j; ++k) {
                const std::uint32_t f = keys[k].f;
                std::uint32_t& first = positive(f) ? first_pos : first_neg;
                if (first == invalid_id)
                    first = f;
                else {
                    keep[f] = 0; // an exact copy of `first`: same vertices, same orientation
                    ++dup_removed;
                    kept_dups.push_back(first);
                }
            }
            if (first_pos != invalid_id && first_neg != invalid_id) {
                opposed.push_back({first_pos, first_neg});
                for (std::size_t k = i; k < j; ++k)
                    two_sided[keys[k].f] = 1;
            }
        }
        i = j;
    }
    if (opposed.empty())
        return keep;
    // Opposed pairs: decide from the other facets on their edges. The table is handed back so
    // the zone step derives its own from it instead of building another.
    if (!table_used) {
        built = build_edge_table(T, s.positions.size());
        table_used = &built;
    }
    const EdgeTable& table = *table_used;
    std::vector<std::uint32_t> slot_edge(3 * nf, invalid_id);
    for (std::size_t e = 0; e < table.size(); ++e)
        for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
            const auto u = table.uses[k];
            slot_edge[3 * EdgeTable::facet(u) + static_cast<std::uint32_t>(EdgeTable::corner(u))] =
                static_cast<std::uint32_t>(e);
        }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> wall_candidates;
    for (const auto& [fp, fn] : opposed) {
        int even = 0, odd = 0, agree_p = 0, agree_n = 0;
        for (int c = 0; c < 3; ++c) {
            const auto e = slot_edge[3 * fp + static_cast<std::uint32_t>(c)];
            const bool fp_forward = traverses_forward(T, fp * 4 + static_cast<std::uint32_t>(c));
            int others = 0;
            for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
                const auto u = table.uses[k];
                const auto g = EdgeTable::facet(u);
                if (g == fp || g == fn || !keep[g])
                    continue;
                ++others;
                (traverses_forward(T, u) != fp_forward ? agree_p : agree_n)++;
            }
            (others % 2 == 0 ? even : odd)++;
        }
        if (even == 3) {
            wall_candidates.push_back({fp, fn}); // decided below, once all candidates are known
        } else if (odd == 3 && agree_p != agree_n) {
            keep[agree_p > agree_n ? fn : fp] = 0;
            opposed_removed += 1;
        } else {
            opposed_flagged.push_back(fp);
            opposed_flagged.push_back(fn);
        }
    }
    // A candidate is an internal wall (both sides go) only if, with every candidate removed,
    // each of its edges still has at least two facets: two solids glued face to face. A
    // double-sided sheet fails this (its edges would be left bare) and keeps one side.
    // An edge left with no facet at all is no edge: a double-sided fin (candidates joined through
    // such edges) that hangs off the rest of the surface, every edge of which keeps two facets or
    // none, has no inside either and goes as a whole (`manifold/Offset1.obj.stl`: fins one float32
    // step thick that its rounding made exact opposite copies; one side kept is a flap whose back
    // face is the only fill of its rim). A group with no edge on the rest of the surface is a
    // double-sided sheet on its own (a render model drawn from both sides) and keeps one side, as
    // does a fin holding more than `kMaxFinAreaShare` of the surface's area.
    for (const auto& [fp, fn] : wall_candidates)
        keep[fp] = keep[fn] = 0;
    const std::size_t nc = wall_candidates.size();
    std::vector<std::array<int, 3>> left_of(nc);
    std::unordered_map<std::uint32_t, std::uint32_t> bare_edge_owner; // edge -> first candidate
    detail::UnionFind fin(nc);
    for (std::size_t i = 0; i < nc; ++i) {
        const auto fp = wall_candidates[i].first;
        for (int c = 0; c < 3; ++c) {
            const auto e = slot_edge[3 * fp + static_cast<std::uint32_t>(c)];
            int left = 0;
            for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k)
                left += keep[EdgeTable::facet(table.uses[k])] ? 1 : 0;
            left_of[i][static_cast<std::size_t>(c)] = left;
            if (left == 0) {
                const auto [it, fresh] = bare_edge_owner.insert({e, static_cast<std::uint32_t>(i)});
                if (!fresh)
                    fin.unite(it->second, static_cast<std::uint32_t>(i));
            }
        }
    }
    // Per group: attached (an edge keeps two facets or more), open (an edge keeps one), area.
    std::vector<char> attached(nc, 0), open(nc, 0);
    std::vector<double> fin_area(nc, 0.0);
    std::vector<char> thick(nc, 0); // a facet of the group is not a sliver
    double total = 0.0;
    for (std::size_t f = 0; f < nf; ++f)
        total += detail::facet_area(s.positions, T[f]);
    for (std::size_t i = 0; i < nc; ++i) {
        const auto g = fin.find(static_cast<std::uint32_t>(i));
        for (const int left : left_of[i]) {
            attached[g] = attached[g] || left >= 2;
            open[g] = open[g] || (left > 0 && left < 2);
        }
        const Tri& t = T[wall_candidates[i].first];
        const double a = detail::facet_area(s.positions, t);
        fin_area[g] += a;
        double longest = 0.0;
        for (int c = 0; c < 3; ++c)
            longest = std::max(longest, glm::length(s.positions[t[static_cast<std::size_t>((c + 1) % 3)]] -
                                                    s.positions[t[static_cast<std::size_t>(c)]]));
        thick[g] = thick[g] || !(2.0 * a < kMaxFinHeightRatio * longest * longest);
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> restore;
    for (std::size_t i = 0; i < nc; ++i) {
        const auto g = fin.find(static_cast<std::uint32_t>(i));
        bool wall = true, bare = false;
        for (const int left : left_of[i]) {
            wall = wall && left >= 2;
            bare = bare || left < 2;
        }
        const bool fin_goes =
            remove_fins && !open[g] && attached[g] && !thick[g] && fin_area[g] <= kMaxFinAreaShare * total;
        if (bare && !fin_goes)
            restore.push_back(wall_candidates[i]);
        else {
            opposed_removed += 2;
            fin_facets_removed += wall ? 0 : 2;
        }
    }
    // One side of each such pair stays. In a render model drawn from both sides (a connected
    // component every facet of which is there in both orientations) the sides must agree with
    // each other: taking each pair's side on its own (the first by vertex order) made a
    // non-orientable sheet of `trimesh/chair_model.obj.stl` (`orient` flagged 86 edges, `gaps`
    // found no loop on its rim). There the choice is propagated breadth-first across the edges
    // that keep exactly two facets afterwards, each kept side traversing such an edge against
    // the facet beside it: from the facets that stay anyway, then from the first pair left.
    // Double-sided sheets attached to one-sided surface (baffles and thin parts of
    // `openfoam/motorBike`) keep the old choice: with agreeing sides `gaps` walks their rims
    // and fills them (one fill of 34 550 facets, 7 % of the area, crossing the surface).
    const std::size_t nr = restore.size();
    std::vector<char> render_model(nr, 0);
    if (consistent_sides && nr > 0) {
        detail::UnionFind comp(s.positions.size());
        for (std::size_t f = 0; f < nf; ++f)
            if (!detail::has_repeated_vertex(T[f])) {
                comp.unite(T[f][0], T[f][1]);
                comp.unite(T[f][0], T[f][2]);
            }
        std::vector<char> one_sided(s.positions.size(), 0);
        for (std::size_t f = 0; f < nf; ++f)
            if (!two_sided[f] && !detail::has_repeated_vertex(T[f]))
                one_sided[comp.find(T[f][0])] = 1;
        for (std::size_t i = 0; i < nr; ++i)
            render_model[i] = one_sided[comp.find(T[restore[i].first][0])] ? 0 : 1;
    }
    std::vector<std::uint32_t> pair_of(nf, invalid_id);
    for (std::size_t i = 0; i < nr; ++i)
        pair_of[restore[i].first] = pair_of[restore[i].second] = static_cast<std::uint32_t>(i);
    // Per pair and edge of its positive facet: the one other facet or pair on the edge once the
    // choice is made (fixed facet f as f, pair j as nf + j), or invalid_id if not exactly one.
    // The direction (+1 forward) in which the positive facet and that neighbour traverse it.
    struct Across
    {
        std::uint32_t other = invalid_id;
        int dir_self = 0, dir_other = 0;
    };
    std::vector<std::array<Across, 3>> across(nr);
    for (std::size_t i = 0; i < nr; ++i) {
        const auto fp = restore[i].first;
        for (int c = 0; c < 3; ++c) {
            const auto e = slot_edge[3 * fp + static_cast<std::uint32_t>(c)];
            Across a;
            a.dir_self = traverses_forward(T, fp * 4 + static_cast<std::uint32_t>(c)) ? 1 : -1;
            int occupants = 1; // the pair itself
            for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
                const auto u = table.uses[k];
                const auto g = EdgeTable::facet(u);
                const auto j = pair_of[g];
                if (j == i)
                    continue;
                if (j != invalid_id) {
                    if (g != restore[j].first)
                        continue; // the pair counts once, by its positive facet
                    a.other = static_cast<std::uint32_t>(nf + j);
                } else if (keep[g]) {
                    a.other = g;
                } else {
                    continue;
                }
                a.dir_other = traverses_forward(T, u) ? 1 : -1;
                ++occupants;
            }
            if (occupants != 2)
                a.other = invalid_id;
            across[i][static_cast<std::size_t>(c)] = a;
        }
    }
    std::vector<int> side(nr); // +1: the positive facet stays, -1: the negative one, 0: open
    for (std::size_t i = 0; i < nr; ++i)
        side[i] = render_model[i] ? 0 : 1;
    std::vector<std::uint32_t> queue;
    for (std::size_t i = 0; i < nr; ++i)
        for (const auto& a : across[i])
            if (side[i] == 0 && a.other != invalid_id && a.other < nf) {
                side[i] = -a.dir_other * a.dir_self; // kept side runs against the fixed facet
                queue.push_back(static_cast<std::uint32_t>(i));
            }
    for (std::size_t seed = 0;; ++seed) {
        for (std::size_t q = 0; q < queue.size(); ++q) {
            const auto i = queue[q];
            for (const auto& a : across[i]) {
                if (a.other == invalid_id || a.other < nf)
                    continue;
                const auto j = a.other - static_cast<std::uint32_t>(nf);
                if (side[j] != 0)
                    continue;
                side[j] = -side[i] * a.dir_self * a.dir_other;
                queue.push_back(j);
            }
        }
        while (seed < nr && side[seed] != 0)
            ++seed;
        if (seed >= nr)
            break;
        side[seed] = 1;
        queue.assign(1, static_cast<std::uint32_t>(seed));
    }
    std::size_t agreed = 0, turned = 0;
    for (std::size_t i = 0; i < nr; ++i) {
        keep[side[i] < 0 ? restore[i].second : restore[i].first] = 1;
        opposed_removed += 1;
        agreed += render_model[i] ? 1 : 0;
        turned += side[i] < 0 ? 1 : 0;
    }
    if (agreed > 0) {
        report.set_count("sheet_sides_agreed", static_cast<double>(agreed));
        report.set_count("sheet_sides_turned", static_cast<double>(turned));
    }
    return keep;
}

} // namespace

OverlapResult remove_overlaps(const IndexedSoup& surface, const OverlapOptions& options,
                              Progress& progress, const EdgeTable* input_edges)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "remove_overlaps");
    if (!(options.tolerance >= 0.0) || !std::isfinite(options.tolerance))
        throw InvalidInput("remove_overlaps: tolerance must be finite and >= 0");
    OverlapResult result;
    StageReport& report = result.report;
    report.stage = "overlap";

    // 1. Duplicates.
    progress.begin_phase("overlap: duplicate facets", 0);
    std::vector<std::uint32_t> kept_dups, opposed_flagged;
    std::size_t dup_removed = 0, opposed_removed = 0, fin_facets_removed = 0;
    std::vector<char> keep(surface.facet_count(), 1);
    // The input's table: given, or built by remove_duplicates if it needs one.
    EdgeTable built0;
    const EdgeTable* table0 = detail::usable_edges(input_edges, surface) ? input_edges : nullptr;
    if (options.remove_duplicates)
        keep = remove_duplicates(surface, report, kept_dups, opposed_flagged, dup_removed,
                                 opposed_removed, fin_facets_removed, options.remove_fins,
                                 options.consistent_sides, table0, built0);
    std::vector<std::uint32_t> id1;
    IndexedSoup s1 = detail::keep_facets(surface, keep, &id1);
    detail::remap_ids(kept_dups, id1);
    std::sort(kept_dups.begin(), kept_dups.end());
    kept_dups.erase(std::unique(kept_dups.begin(), kept_dups.end()), kept_dups.end());
    detail::remap_ids(opposed_flagged, id1);
    progress.throw_if_stopped();

    // 2. Zones through the paper's edges.
    progress.begin_phase("overlap: zones", s1.facet_count());
    const auto& P = s1.positions;
    EdgeTable table = table0 ? remap_edge_table(*table0, id1) : build_edge_table(s1.triangles, P.size());
    built0 = EdgeTable{};
    const detail::Adjacency adj = detail::pair_edges(s1, table, true);
    std::size_t zone_count = 0;
    const auto zone = detail::facet_components(adj, s1.facet_count(), zone_count);
    std::vector<double> zone_area(zone_count, 0.0);
    for (std::size_t f = 0; f < s1.facet_count(); ++f)
        zone_area[zone[f]] += detail::facet_area(P, s1.triangles[f]);
    report.set_count("zones_before", static_cast<double>(zone_count));

    // 3. Zones that share a node pair where one of them has a one-facet edge.
    detail::UnionFind zone_groups(zone_count);
    std::vector<char> candidate(zone_count, 0);
    std::vector<std::uint32_t> within_zone; // vertex pairs, ids of s1 (same vertices as output)
    for (std::size_t e = 0; e < table.size(); ++e) {
        const std::uint32_t n = table.use_count(e);
        if (n < 3)
            continue; // two uses the same way is an orientation problem (Fig. 10b), not overlap
        bool open = false;
        for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
            const auto u = table.uses[k];
            if (adj.across[3 * EdgeTable::facet(u) + static_cast<std::uint32_t>(EdgeTable::corner(u))] ==
                invalid_id)
                open = true;
        }
        if (!open)
            continue;
        const auto z0 = zone[EdgeTable::facet(table.uses[table.offsets[e]])];
        bool several = false;
        for (std::uint32_t k = table.offsets[e]; k < table.offsets[e + 1]; ++k) {
            const auto z = zone[EdgeTable::facet(table.uses[k])];
            if (z != z0) {
                zone_groups.unite(z0, z);
                candidate[z0] = candidate[z] = 1;
                several = true;
            }
        }
        if (!several) {
            // The overlapping facets ended up in one zone (coincident facets paired across):
            // the zone test cannot separate them. Reported, not touched.
            within_zone.push_back(table.edges[e].v0);
            within_zone.push_back(table.edges[e].v1);
        }
    }
    std::vector<char> keep2(s1.facet_count(), 1);
    std::vector<std::uint32_t> removed_zone_vertices, removed_zone_offsets{0};
    std::vector<std::uint32_t> kept_overlap_facets, kept_overlap_offsets{0};
    std::size_t zones_removed = 0;
    if (options.remove_covered_zones) {
        std::vector<std::vector<std::uint32_t>> zone_facets(zone_count);
        for (std::size_t f = 0; f < s1.facet_count(); ++f)
            if (candidate[zone[f]])
                zone_facets[zone[f]].push_back(static_cast<std::uint32_t>(f));
        std::vector<std::vector<std::uint32_t>> groups(zone_count);
        for (std::uint32_t z = 0; z < zone_count; ++z)
            if (candidate[z])
                groups[zone_groups.find(z)].push_back(z);
        const double tol = options.tolerance * bounding_box(P).diagonal();
        std::unordered_map<std::uint32_t, std::unique_ptr<detail::FacetGrid>> grids;
        auto grid_of = [&](std::uint32_t z) -> const detail::FacetGrid& {
            auto& gptr = grids[z];
            if (!gptr) {
                double edge_sum = 0.0;
                for (const auto f : zone_facets[z])
                    edge_sum += std::sqrt(2.0 * detail::facet_area(P, s1.triangles[f]));
                const double cell =
                    std::max(tol, 2.0 * edge_sum / std::max<std::size_t>(1, zone_facets[z].size()));
                gptr = std::make_unique<detail::FacetGrid>(s1, zone_facets[z], cell);
            }
            return *gptr;
        };
        for (auto& g : groups) {
            if (g.size() < 2)
                continue;
            progress.throw_if_stopped();
            std::sort(g.begin(), g.end(), [&](std::uint32_t a, std::uint32_t b) {
                return zone_area[a] > zone_area[b] || (zone_area[a] == zone_area[b] && a < b);
            });
            // Kept zones of this group; a zone's grid is built once and shared by every group
            // it is kept in (a big zone meets many small ones).
            std::vector<std::uint32_t> kept_zones{g[0]};
            auto near_kept = [&](const Vec3& p) {
                for (const auto z : kept_zones)
                    if (grid_of(z).near(p, tol))
                        return true;
                return false;
            };
            for (std::size_t i = 1; i < g.size(); ++i) {
                const auto& zf = zone_facets[g[i]];
                bool covered = true;
                for (std::size_t k = 0; k < zf.size() && covered; ++k) {
                    const auto& t = s1.triangles[zf[k]];
                    const Vec3 centroid = (P[t[0]] + P[t[1]] + P[t[2]]) / 3.0;
                    covered = near_kept(centroid) && near_kept(P[t[0]]) && near_kept(P[t[1]]) &&
                              near_kept(P[t[2]]);
                }
                if (covered) {
                    ++zones_removed;
                    std::vector<std::uint32_t> verts;
                    for (const auto f : zf) {
                        keep2[f] = 0;
                        for (const auto v : s1.triangles[f])
                            verts.push_back(v);
                    }
                    std::sort(verts.begin(), verts.end());
                    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
                    removed_zone_vertices.insert(removed_zone_vertices.end(), verts.begin(), verts.end());
                    removed_zone_offsets.push_back(static_cast<std::uint32_t>(removed_zone_vertices.size()));
                } else {
                    // Not on the kept zone: keep it, and let it count as kept geometry too.
                    kept_overlap_facets.insert(kept_overlap_facets.end(), zf.begin(), zf.end());
                    kept_overlap_offsets.push_back(static_cast<std::uint32_t>(kept_overlap_facets.size()));
                    kept_zones.push_back(g[i]);
                }
            }
        }
    }
    std::vector<std::uint32_t> id2;
    IndexedSoup s2 = detail::keep_facets(s1, keep2, &id2);
    detail::remap_ids(kept_dups, id2);
    detail::remap_ids(opposed_flagged, id2);
    {
        // Remap grouped facet ids (kept zones are never removed, so no group shrinks).
        for (auto& f : kept_overlap_facets)
            f = id2[f];
    }
    progress.throw_if_stopped();

    // 4. Split vertices into one copy per fan.
    std::vector<std::uint32_t> split_ids, split_offsets{0};
    std::vector<std::uint32_t> left_edges;
    // s2 is s1 less the removed zones: its table follows from s1's.
    EdgeTable t2 = zones_removed == 0 ? std::move(table) : remap_edge_table(table, id2);
    if (options.split_nonmanifold) {
        progress.begin_phase("overlap: non-manifold split", s2.facet_count());
        auto& T = s2.triangles;
        const detail::Adjacency a2 = detail::pair_edges(s2, t2, false);
        for (std::size_t e = 0; e < t2.size(); ++e) {
            if (t2.use_count(e) < 3)
                continue;
            for (std::uint32_t k = t2.offsets[e]; k < t2.offsets[e + 1]; ++k) {
                const auto u = t2.uses[k];
                if (a2.across[3 * EdgeTable::facet(u) + static_cast<std::uint32_t>(EdgeTable::corner(u))] ==
                    invalid_id) {
                    left_edges.push_back(t2.edges[e].v0);
                    left_edges.push_back(t2.edges[e].v1);
                    break;
                }
            }
        }
        auto split = detail::split_fans(s2, a2);
        const auto& copies_of = split.copies;
        const auto& renamed = split.renamed;
        for (const auto& group : copies_of) {
            split_ids.insert(split_ids.end(), group.begin(), group.end());
            split_offsets.push_back(static_cast<std::uint32_t>(split_ids.size()));
        }
        report.set_count("vertices_split", static_cast<double>(copies_of.size()));
        // Split corners now name new vertices: only their edges are sorted again.
        if (!copies_of.empty())
            t2 = update_edge_table(t2, T, renamed);
    }
    result.edges = std::move(t2);

    // Report.
    if (!kept_dups.empty())
        element_set(report.changed, "duplicate_kept", ElementType::Facet,
                    "facets whose exact copies (same vertices, same orientation) were removed")
            .ids = kept_dups;
    if (!removed_zone_offsets.empty() && removed_zone_offsets.size() > 1) {
        auto& es = element_set(report.changed, "removed_zone", ElementType::Vertex,
                               "vertices of each removed zone, which lay on a larger zone");
        es.ids = removed_zone_vertices;
        es.offsets = removed_zone_offsets;
    }
    if (split_offsets.size() > 1) {
        auto& es = element_set(report.changed, "split_vertex", ElementType::Vertex,
                               "a non-manifold vertex, then the copies made for its other fans");
        es.ids = split_ids;
        es.offsets = split_offsets;
    }
    if (!opposed_flagged.empty())
        element_set(report.flagged, "opposed_duplicate", ElementType::Facet,
                    "pairs of facets on the same vertices in opposite orientations, kept")
            .ids = opposed_flagged;
    if (kept_overlap_offsets.size() > 1) {
        auto& es = element_set(report.flagged, "overlap_kept", ElementType::Facet,
                               "zones sharing node pairs with a larger zone but not lying on it");
        es.ids = kept_overlap_facets;
        es.offsets = kept_overlap_offsets;
    }
    if (!within_zone.empty())
        element_set(report.flagged, "overlap_within_zone", ElementType::Edge,
                    "node pairs with an unpaired facet whose facets all fell in one zone (kept)")
            .ids = within_zone;
    if (!left_edges.empty())
        element_set(report.flagged, "nonmanifold_edge_left", ElementType::Edge,
                    "edges of more than two facets where a facet stayed unpaired (now open)")
            .ids = left_edges;
    report.set_count("zones_after", static_cast<double>(zone_count - zones_removed));
    report.set_count("duplicates_removed", static_cast<double>(dup_removed));
    report.set_count("opposed_facets_removed", static_cast<double>(opposed_removed));
    report.set_count("fin_facets_removed", static_cast<double>(fin_facets_removed));
    report.set_count("zones_removed", static_cast<double>(zones_removed));
    const std::size_t removed = surface.facet_count() - s2.facet_count();
    detail::report_totals(report, surface, s2, removed, 0);
    result.surface = std::move(s2);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
