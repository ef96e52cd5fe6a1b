// Repair II, the previous method kept as a fallback: CGAL 5.5's experimental autorefinement
// (it takes ~40 s and ~1 GB to compile); the interface is plain engine types.
#include "intersect/cgal_autorefine.h"
#include "intersect/arrangement.h"
#include "engine/repair/diagnose.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <tuple>

namespace engine::intersect {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SMesh = CGAL::Surface_mesh<Point>;
using VD = SMesh::Vertex_index;
using FD = SMesh::Face_index;
using HD = SMesh::Halfedge_index;
using ED = SMesh::Edge_index;
namespace PMP = CGAL::Polygon_mesh_processing;

Point to_point(const Vec3& p) { return {p.x, p.y, p.z}; }

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

// Components of triangles sharing a vertex (the definition of "shell" used by diagnose()).
std::vector<std::uint32_t> components(const std::vector<std::array<std::size_t, 3>>& tris,
                                      std::size_t vertex_count, std::uint32_t& count)
{
    std::vector<std::uint32_t> parent(vertex_count);
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& t : tris)
        for (int c = 1; c < 3; ++c) {
            const auto a = find_root(parent, static_cast<std::uint32_t>(t[0]));
            const auto b = find_root(parent, static_cast<std::uint32_t>(t[static_cast<std::size_t>(c)]));
            if (a != b)
                parent[std::max(a, b)] = std::min(a, b);
        }
    std::vector<std::uint32_t> id_of_root(vertex_count, invalid_id);
    std::vector<std::uint32_t> comp(tris.size());
    count = 0;
    for (std::size_t f = 0; f < tris.size(); ++f) {
        const auto r = find_root(parent, static_cast<std::uint32_t>(tris[f][0]));
        if (id_of_root[r] == invalid_id)
            id_of_root[r] = count++;
        comp[f] = id_of_root[r];
    }
    return comp;
}

// Renumbers the vertices of \p polys (global ids into \p points) locally, appending their points
// to \p pts. \p local is scratch of points.size() entries, all invalid_id on entry and on exit.
void localize(std::vector<std::array<std::size_t, 3>>& polys, const std::vector<Point>& points,
              std::vector<Point>& pts, std::vector<std::uint32_t>& local)
{
    std::vector<std::size_t> touched;
    for (auto& poly : polys)
        for (auto& v : poly) {
            if (local[v] == invalid_id) {
                local[v] = static_cast<std::uint32_t>(pts.size());
                pts.push_back(points[v]);
                touched.push_back(v);
            }
            v = local[v];
        }
    for (const auto v : touched)
        local[v] = invalid_id;
}

// What the corefinement visitor records; shared because CGAL copies visitors by value.
struct VisitorState
{
    SMesh::Property_map<FD, std::uint32_t> source;
    std::uint32_t current_source = invalid_id;
    std::set<std::uint32_t> cut;
    Progress* progress = nullptr;
    mutable std::uint64_t ticks = 0;
    void tick() const
    {
        if ((++ticks & 255u) == 0)
            progress->throw_if_stopped();
    }
};

// Keeps the input facet id on every sub-facet and polls for a stop request while CGAL works.
// Throwing Cancelled from here is safe: CGAL only edits our private copy of the surface.
struct TrackingVisitor : PMP::Corefinement::Default_visitor<SMesh>
{
    std::shared_ptr<VisitorState> state;
    void before_subface_creations(FD f_old, SMesh&)
    {
        state->current_source = state->source[f_old];
        state->cut.insert(state->current_source);
        state->tick();
    }
    void after_subface_created(FD f_new, SMesh&) { state->source[f_new] = state->current_source; }
    void progress_filtering_intersections(double) const { state->tick(); }
    void triangulating_faces_step() const { state->tick(); }
    void intersection_of_coplanar_faces_step() const { state->tick(); }
    void edge_face_intersections_step() const { state->tick(); }
};

// Solid angle of triangle (a, b, c) seen from p, signed by orientation (Van Oosterom and
// Strackee); the sum over a closed outward surface / 4 pi is its winding number at p.
double solid_angle(const Vec3& p, const Vec3& a0, const Vec3& b0, const Vec3& c0)
{
    const Vec3 a = a0 - p, b = b0 - p, c = c0 - p;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
    // p (nearly) in the triangle's plane and inside it: the winding number jumps here
    if (std::abs(num) <= 1e-12 * la * lb * lc && den <= 0.0)
        return std::nan("");
    return 2.0 * std::atan2(num, den);
}

// Angle at corner a of triangle (a, b, c), floating point: only used to choose between two
// valid triangulations, never for validity.
double angle_at(const Point& a, const Point& b, const Point& c)
{
    const K::Vector_3 u = b - a, v = c - a;
    const double nu = std::sqrt(u.squared_length()), nv = std::sqrt(v.squared_length());
    if (!(nu > 0.0) || !(nv > 0.0))
        return 0.0;
    return std::acos(std::clamp((u * v) / (nu * nv), -1.0, 1.0));
}

// Paper step 6 without moving a vertex: flips edges inside cut input facets (both sides pieces
// of the same facet, so the flip stays in its plane) towards Delaunay, which removes the
// stretched facets the cut created. Intersection edges (constrained) are never flipped.
std::size_t improve_cut_facets(SMesh& mesh, const SMesh::Property_map<FD, std::uint32_t>& source,
                               const SMesh::Property_map<ED, bool>& constrained,
                               const std::set<std::uint32_t>& cut, Progress& progress)
{
    std::size_t flips = 0;
    for (int pass = 0; pass < 8; ++pass) {
        std::size_t pass_flips = 0;
        for (ED e : mesh.edges()) {
            if (constrained[e] || mesh.is_border(e))
                continue;
            const HD h = mesh.halfedge(e), o = mesh.opposite(h);
            const FD f1 = mesh.face(h), f2 = mesh.face(o);
            if (source[f1] != source[f2] || !cut.count(source[f1]))
                continue;
            const VD a = mesh.source(h), b = mesh.target(h);
            const VD c = mesh.target(mesh.next(h)), d = mesh.target(mesh.next(o));
            if (c == d || mesh.halfedge(c, d).is_valid())
                continue;
            const Point &pa = mesh.point(a), &pb = mesh.point(b), &pc = mesh.point(c),
                        &pd = mesh.point(d);
            // The quad must be strictly convex at a and b: exact, in the common plane.
            if (!CGAL::coplanar(pa, pb, pc, pd))
                continue;
            if (CGAL::coplanar_orientation(pc, pd, pa, pb) != CGAL::NEGATIVE)
                continue;
            if (CGAL::collinear(pc, pd, pa) || CGAL::collinear(pc, pd, pb))
                continue;
            // Delaunay criterion: flip when the opposite angles sum to more than pi.
            if (angle_at(pc, pa, pb) + angle_at(pd, pa, pb) <= M_PI + 1e-9)
                continue;
            CGAL::Euler::flip_edge(h, mesh);
            ++pass_flips;
        }
        flips += pass_flips;
        progress.throw_if_stopped();
        if (pass_flips == 0)
            break;
    }
    return flips;
}

} // namespace

IntersectionResult remove_intersections_cgal(const IndexedSoup& input, const IntersectionOptions& options,
                                        Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    const auto& P = input.positions;
    const auto& T = input.triangles;
    for (const auto& t : T)
        for (const auto v : t)
            if (v >= P.size())
                throw InvalidInput("remove_intersections: a triangle refers to vertex " +
                                   std::to_string(v) + " of " + std::to_string(P.size()));

    IntersectionResult result;
    StageReport& report = result.report;
    report.stage = "intersections";
    report.set_count("input_facets", static_cast<double>(T.size()));

    progress.begin_phase("intersections: parts", T.size());
    progress.throw_if_stopped();

    // The union is defined for closed, manifold, oriented parts, and CGAL's autorefinement can
    // crash (not throw) outside that precondition: a surface Repair I could not close is passed
    // through untouched and the report says why, rather than risking the process.
    {
        const Diagnosis d = diagnose(input);
        if (d.boundary_edges > 0 || d.nonmanifold_edges > 0 || d.inconsistent_edges > 0) {
            result.surface = input;
            result.all_fixed = false;
            report.set_count("skipped", 1);
            report.set_count("output_facets", static_cast<double>(T.size()));
            report.warnings.push_back("intersections: skipped, the surface is not closed and manifold (" +
                                      std::to_string(d.boundary_edges) + " boundary, " +
                                      std::to_string(d.nonmanifold_edges) + " non-manifold, " +
                                      std::to_string(d.inconsistent_edges) + " inconsistent edges)");
            report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            return result;
        }
    }

    // Parts: the input's part ids, or, with a single part, its shells. Each part gets its own
    // copy of its vertices, so parts that merely touch become separate closed meshes whose
    // contact the corefinement finds like any other intersection.
    std::vector<std::uint32_t> group(T.size());
    std::size_t group_count = 0;
    {
        std::vector<std::array<std::size_t, 3>> tris(T.size());
        for (std::size_t f = 0; f < T.size(); ++f)
            tris[f] = {T[f][0], T[f][1], T[f][2]};
        std::uint32_t shells = 0;
        const auto shell = components(tris, P.size(), shells);
        report.set_count("shells", shells);
        if (input.part_count() > 1 || !options.shells_as_parts) {
            for (std::size_t f = 0; f < T.size(); ++f)
                group[f] = input.part_of(f);
            group_count = input.part_count();
        } else {
            group = shell;
            group_count = shells;
        }
    }
    report.set_count("parts", static_cast<double>(group_count));

    // Degenerate facets have no area: dropping them loses no surface, and corefinement needs
    // none. Then the polygon soup, facets ordered by part, vertices duplicated per part.
    std::vector<std::uint32_t> order;
    std::size_t degenerate = 0;
    for (std::size_t f = 0; f < T.size(); ++f) {
        if (CGAL::collinear(to_point(P[T[f][0]]), to_point(P[T[f][1]]), to_point(P[T[f][2]])))
            ++degenerate;
        else
            order.push_back(static_cast<std::uint32_t>(f));
    }
    report.set_count("degenerate_dropped", static_cast<double>(degenerate));
    // Facets on the same three vertices (within a part): what bounds volume is their net
    // orientation, so an opposite pair (a zero-thickness double wall) goes and same-oriented
    // copies are kept once. CGAL's intersection code crashes on such pairs.
    {
        auto key = [&](std::uint32_t f) {
            auto t = T[f];
            std::sort(t.begin(), t.end());
            return std::make_tuple(group[f], t[0], t[1], t[2]);
        };
        std::vector<std::uint32_t> sorted = order;
        std::sort(sorted.begin(), sorted.end(),
                  [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
        std::vector<char> drop(T.size(), 0);
        std::size_t dropped = 0;
        for (std::size_t i = 0; i < sorted.size();) {
            std::size_t j = i + 1;
            while (j < sorted.size() && key(sorted[j]) == key(sorted[i]))
                ++j;
            if (j - i > 1) {
                // orientation relative to the first: an even permutation of its corners
                const auto& first = T[sorted[i]];
                std::vector<std::uint32_t> same, other;
                for (std::size_t k = i; k < j; ++k) {
                    const auto& t = T[sorted[k]];
                    const bool even = (t[0] == first[0] && t[1] == first[1]) ||
                                      (t[0] == first[1] && t[1] == first[2]) ||
                                      (t[0] == first[2] && t[1] == first[0]);
                    (even ? same : other).push_back(sorted[k]);
                }
                auto& keep = same.size() >= other.size() ? same : other;
                const bool keep_one = same.size() != other.size();
                for (const auto f : same)
                    drop[f] = 1;
                for (const auto f : other)
                    drop[f] = 1;
                if (keep_one)
                    drop[keep.front()] = 0;
                dropped += (j - i) - (keep_one ? 1 : 0);
            }
            i = j;
        }
        if (dropped > 0)
            order.erase(std::remove_if(order.begin(), order.end(),
                                       [&](std::uint32_t f) { return drop[f] != 0; }),
                        order.end());
        report.set_count("duplicate_facets_dropped", static_cast<double>(dropped));
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return group[a] < group[b]; });
    std::vector<Point> points;
    std::vector<std::array<std::size_t, 3>> polygons;
    polygons.reserve(order.size());
    {
        std::vector<std::uint32_t> local(P.size(), invalid_id), owner(P.size(), invalid_id);
        for (const auto f : order) {
            std::array<std::size_t, 3> poly{};
            for (int c = 0; c < 3; ++c) {
                const auto v = T[f][static_cast<std::size_t>(c)];
                if (owner[v] != group[f]) {
                    owner[v] = group[f];
                    local[v] = static_cast<std::uint32_t>(points.size());
                    points.push_back(to_point(P[v]));
                }
                poly[static_cast<std::size_t>(c)] = local[v];
            }
            polygons.push_back(poly);
        }
    }
    // Non-manifold vertices/edges inside a part: let CGAL duplicate them. Polygons keep their
    // order (they may be reversed only where the input orientation was inconsistent).
    // A part that is not a manifold closed surface breaks the precondition (Repair I makes it
    // one); CGAL 5.5's intersection code can crash on such parts, so they are joined uncut.
    std::vector<char> group_unresolved(group_count, 0);
    for (std::size_t i = 0; i < polygons.size();) {
        std::size_t j = i;
        while (j < polygons.size() && group[order[j]] == group[order[i]])
            ++j;
        const std::vector<std::array<std::size_t, 3>> sub(polygons.begin() + static_cast<std::ptrdiff_t>(i),
                                                          polygons.begin() + static_cast<std::ptrdiff_t>(j));
        if (!PMP::is_polygon_soup_a_polygon_mesh(sub)) {
            group_unresolved[group[order[i]]] = 1;
            report.warnings.push_back("part " + std::to_string(group[order[i]]) +
                                      " is not a manifold surface: left uncut");
        }
        i = j;
    }
    if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
        const std::size_t before = points.size();
        PMP::orient_polygon_soup(points, polygons);
        report.set_count("vertices_duplicated_nonmanifold",
                         static_cast<double>(points.size() - before));
        report.warnings.push_back("input was not a manifold polygon mesh per part; "
                                  "non-manifold vertices/edges were split before the union");
    }

    // Input shells, each its own closed mesh, for the winding-number test of shells that no
    // intersection curve touches (a part wholly inside another, a cavity).
    std::uint32_t shell_count = 0;
    const auto shell_of_poly = components(polygons, points.size(), shell_count);
    std::vector<std::uint32_t> shell_of_input(T.size(), invalid_id);
    for (std::size_t i = 0; i < order.size(); ++i)
        shell_of_input[order[i]] = shell_of_poly[i];

    // One closed mesh per part, carrying the input facet id of every face.
    std::vector<SMesh> group_mesh(group_count);
    {
        std::vector<std::vector<std::array<std::size_t, 3>>> polys(group_count);
        std::vector<std::vector<std::uint32_t>> sources(group_count);
        for (std::size_t i = 0; i < polygons.size(); ++i) {
            polys[group[order[i]]].push_back(polygons[i]);
            sources[group[order[i]]].push_back(order[i]);
        }
        std::vector<std::uint32_t> local(points.size(), invalid_id);
        for (std::size_t g = 0; g < group_count; ++g) {
            std::vector<Point> pts;
            localize(polys[g], points, pts, local);
            SMesh& m = group_mesh[g];
            PMP::polygon_soup_to_polygon_mesh(pts, polys[g], m);
            auto src = m.add_property_map<FD, std::uint32_t>("f:source", invalid_id).first;
            m.add_property_map<ED, bool>("e:constrained", false);
            std::size_t i = 0; // polygon_soup_to_polygon_mesh adds faces in polygon order
            for (FD f : m.faces())
                src[f] = sources[g][i++];
        }
    }
    auto empty_mesh = [] {
        SMesh m;
        m.add_property_map<FD, std::uint32_t>("f:source", invalid_id);
        m.add_property_map<ED, bool>("e:constrained", false);
        return m;
    };

    // Box and orientation of every input shell now; its mesh (for the exact ray test) only when
    // a shell that no curve touches needs it.
    std::vector<SMesh> shell_mesh(shell_count);
    std::vector<CGAL::Bbox_3> shell_box(shell_count);
    std::vector<int> shell_sign(shell_count, 1);
    std::vector<std::vector<std::size_t>> shell_polys(shell_count);
    {
        std::vector<double> volume(shell_count, 0.0);
        for (std::size_t i = 0; i < polygons.size(); ++i) {
            const auto s = shell_of_poly[i];
            shell_polys[s].push_back(i);
            const auto &a = points[polygons[i][0]], &b = points[polygons[i][1]],
                       &c = points[polygons[i][2]];
            volume[s] += CGAL::scalar_product(a - CGAL::ORIGIN,
                                              CGAL::cross_product(b - CGAL::ORIGIN, c - CGAL::ORIGIN));
            shell_box[s] += a.bbox() + b.bbox() + c.bbox();
        }
        for (std::uint32_t s = 0; s < shell_count; ++s)
            shell_sign[s] = volume[s] < 0.0 ? -1 : 1;
    }
    auto make_shell_mesh = [&](std::uint32_t s) -> const SMesh& {
        if (shell_mesh[s].is_empty()) {
            std::vector<std::array<std::size_t, 3>> polys;
            for (const auto i : shell_polys[s])
                polys.push_back(polygons[i]);
            std::vector<Point> pts;
            std::vector<std::uint32_t> local(points.size(), invalid_id);
            localize(polys, points, pts, local);
            PMP::polygon_soup_to_polygon_mesh(pts, polys, shell_mesh[s]);
        }
        return shell_mesh[s];
    };
    progress.advance(T.size());
    auto lap = [&, last = t0](const char* name) mutable {
        const auto now = std::chrono::steady_clock::now();
        report.set_count(name, std::chrono::duration<double>(now - last).count());
        last = now;
    };
    lap("seconds_prepare");

    // Intersect, re-triangulate, classify and stitch (CGAL's autorefinement: exact predicates
    // with exact constructions of the intersection points, rounded to double at the end).
    progress.begin_phase("intersections: cut", 0);
    progress.throw_if_stopped();
    auto state = std::make_shared<VisitorState>();
    state->progress = &progress;
    std::size_t removed_pieces = 0;
    // Autorefines \p m in place (intersect, re-triangulate, drop inside patches, stitch).
    auto refine = [&](SMesh& m) {
        state->source = m.property_map<FD, std::uint32_t>("f:source").first;
        TrackingVisitor visitor;
        visitor.state = state;
        const bool fixed = PMP::experimental::autorefine_and_remove_self_intersections(
            m, CGAL::parameters::visitor(visitor).edge_is_constrained_map(
                   m.property_map<ED, bool>("e:constrained").first));
        removed_pieces += m.number_of_removed_faces();
        m.collect_garbage();
        return fixed;
    };
    SMesh mesh = empty_mesh();
    for (std::size_t g = 0; g < group_count; ++g)
        if (!group_unresolved[g])
            mesh.join(group_mesh[g]);
    try {
        result.all_fixed = refine(mesh);
    } catch (const Cancelled&) {
        throw;
    } catch (const std::exception& e) {
        // CGAL 5.5 refuses three facets meeting in one point that is no vertex of theirs (e.g.
        // coplanar faces of two parts crossed by a third). Between two parts that are each
        // free of such points it cannot happen, so add the parts one at a time.
        report.warnings.push_back(std::string("all parts at once: ") + e.what() +
                                  "; the union was built part by part");
        report.set_count("part_by_part", 1.0);
        state->cut.clear();
        removed_pieces = 0;
        result.all_fixed = true;
        mesh = empty_mesh();
        for (std::size_t g = 0; g < group_count; ++g) {
            progress.throw_if_stopped();
            if (group_unresolved[g])
                continue;
            SMesh backup = mesh;
            const auto cut_backup = state->cut;
            const auto removed_backup = removed_pieces;
            mesh.join(group_mesh[g]);
            try {
                result.all_fixed = refine(mesh) && result.all_fixed;
            } catch (const Cancelled&) {
                throw;
            } catch (const std::exception& e2) {
                // Set the part aside and join it uncut at the end (nothing lost), so the parts
                // after it can still be merged; say so.
                mesh = std::move(backup);
                state->cut = cut_backup;
                removed_pieces = removed_backup;
                group_unresolved[g] = 1;
                result.all_fixed = false;
                report.warnings.push_back("part " + std::to_string(g) + " left uncut: " + e2.what());
            }
        }
    }
    for (std::size_t g = 0; g < group_count; ++g)
        if (group_unresolved[g])
            mesh.join(group_mesh[g]);
    if (std::count(group_unresolved.begin(), group_unresolved.end(), 1) > 0)
        result.all_fixed = false;
    progress.throw_if_stopped();
    lap("seconds_refine");
    auto source = mesh.property_map<FD, std::uint32_t>("f:source").first;
    auto constrained = mesh.property_map<ED, bool>("e:constrained").first;
    report.set_count("facets_cut", static_cast<double>(state->cut.size()));
    report.set_count("pieces_removed_inside", static_cast<double>(removed_pieces));

    // Components of the result (through edges); those no curve touches are classified by the
    // exact winding number of all other input shells at an interior point of one facet.
    progress.begin_phase("intersections: classify", 0);
    std::vector<std::uint32_t> comp_of_face(mesh.number_of_faces() + mesh.number_of_removed_faces(),
                                            invalid_id);
    std::vector<FD> comp_seed;
    std::vector<char> comp_touched;
    for (FD f : mesh.faces()) {
        if (comp_of_face[f.idx()] != invalid_id)
            continue;
        const auto id = static_cast<std::uint32_t>(comp_seed.size());
        comp_seed.push_back(f);
        comp_touched.push_back(0);
        std::vector<FD> stack{f};
        comp_of_face[f.idx()] = id;
        while (!stack.empty()) {
            const FD g = stack.back();
            stack.pop_back();
            for (HD h : CGAL::halfedges_around_face(mesh.halfedge(g), mesh)) {
                if (constrained[mesh.edge(h)])
                    comp_touched[id] = 1;
                const FD n = mesh.face(mesh.opposite(h));
                if (n.is_valid() && comp_of_face[n.idx()] == invalid_id) {
                    comp_of_face[n.idx()] = id;
                    stack.push_back(n);
                }
            }
        }
    }
    std::vector<char> comp_keep(comp_seed.size(), 1);
    std::size_t shells_removed = 0;
    {
        std::vector<std::unique_ptr<CGAL::Side_of_triangle_mesh<SMesh, K>>> side(shell_count);
        for (std::size_t c = 0; c < comp_seed.size(); ++c) {
            if (comp_touched[c])
                continue;
            const FD f = comp_seed[c];
            const auto own = shell_of_input[source[f]];
            if (group_unresolved[group[source[f]]])
                continue; // an uncut part may stick out of what contains its centroid
            const HD h = mesh.halfedge(f);
            const Point q = CGAL::centroid(mesh.point(mesh.source(h)), mesh.point(mesh.target(h)),
                                           mesh.point(mesh.target(mesh.next(h))));
            int winding = 0;
            for (std::uint32_t s = 0; s < shell_count; ++s) {
                if (s == own || !CGAL::do_overlap(shell_box[s], q.bbox()))
                    continue;
                if (!CGAL::is_closed(make_shell_mesh(s)))
                    continue;
                if (!side[s])
                    side[s] = std::make_unique<CGAL::Side_of_triangle_mesh<SMesh, K>>(shell_mesh[s]);
                if ((*side[s])(q) == CGAL::ON_BOUNDED_SIDE)
                    winding += shell_sign[s];
            }
            // A facet is on the union's boundary iff the winding on its front side is 0 and
            // on its back side 1: for an outward shell that is winding 0 of the others, for
            // a cavity (inward shell) winding 1 of the others.
            const int needed = shell_sign[own] > 0 ? 0 : 1;
            if (winding != needed) {
                comp_keep[c] = 0;
                ++shells_removed;
            }
            progress.throw_if_stopped();
        }
    }
    for (FD f : mesh.faces())
        if (!comp_keep[comp_of_face[f.idx()]])
            ++removed_pieces;
    report.set_count("shells_removed_inside", static_cast<double>(shells_removed));
    report.set_count("pieces_removed_inside", static_cast<double>(removed_pieces));

    // Independent check of the classification: at the centroid of sampled input facets that no
    // curve cut, the generalized winding number of all other input facets says whether the
    // facet bounds the union (winding 0 in front, 1 behind). If CGAL's patch classification
    // disagrees anywhere (seen on folded self-intersecting shells), nothing is removed: the
    // input is returned as it is and the report says the intersections are unresolved.
    {
        std::vector<char> kept(T.size(), 0);
        for (FD f : mesh.faces())
            if (comp_keep[comp_of_face[f.idx()]])
                kept[source[f]] = 1;
        std::vector<std::uint32_t> cand[2];
        for (const auto f : order)
            if (!state->cut.count(f) && !group_unresolved[group[f]])
                cand[kept[f] != 0 ? 1 : 0].push_back(f);
        std::vector<std::uint32_t> mismatched;
        std::size_t checked = 0;
        for (const auto& list : cand) {
            const std::size_t n = std::min<std::size_t>(list.size(), options.verify_samples / 2);
            for (std::size_t k = 0; k < n; ++k) {
                const auto f = list[k * list.size() / n];
                const Vec3 q = (P[T[f][0]] + P[T[f][1]] + P[T[f][2]]) / 3.0;
                double w = 0.0;
                // the surface CGAL saw: parts left uncut do not count
                for (const auto g : order)
                    if (g != f && !group_unresolved[group[g]])
                        w += solid_angle(q, P[T[g][0]], P[T[g][1]], P[T[g][2]]);
                const double front = w / (4.0 * M_PI) - 0.5;
                if (!std::isfinite(front) || std::abs(front - std::round(front)) > 0.25)
                    continue; // too close to another surface to tell: not evidence
                ++checked;
                if ((std::lround(front) == 0) != (kept[f] != 0))
                    mismatched.push_back(f);
            }
            progress.throw_if_stopped();
        }
        report.set_count("verified_samples", static_cast<double>(checked));
        report.set_count("verify_mismatches", static_cast<double>(mismatched.size()));
        if (!mismatched.empty()) {
            IndexedSoup& out = result.surface;
            out.part_names = input.part_names;
            std::vector<std::uint32_t> vid(P.size(), invalid_id), fid(T.size(), invalid_id);
            for (const auto f : order) {
                Tri t{};
                for (int c = 0; c < 3; ++c) {
                    auto& v = vid[T[f][static_cast<std::size_t>(c)]];
                    if (v == invalid_id) {
                        v = static_cast<std::uint32_t>(out.positions.size());
                        out.positions.push_back(P[T[f][static_cast<std::size_t>(c)]]);
                    }
                    t[static_cast<std::size_t>(c)] = v;
                }
                fid[f] = static_cast<std::uint32_t>(out.triangles.size());
                out.triangles.push_back(t);
                out.part.push_back(input.part_of(f));
                out.source_facet.push_back(input.source_of(f));
                result.input_facet.push_back(f);
            }
            ElementSet unresolved{"unresolved_facet", ElementType::Facet,
                                  "facets whose inside/outside classification failed the winding "
                                  "check; the intersections were left in place", {}, {}};
            for (const auto f : mismatched)
                unresolved.ids.push_back(fid[f]);
            report.flagged.push_back(std::move(unresolved));
            report.warnings.push_back(
                std::to_string(mismatched.size()) + " of " + std::to_string(checked) +
                " sampled facets were classified against their winding number; the input is "
                "returned with its intersections (nothing removed)");
            result.all_fixed = false;
            report.set_count("output_facets", static_cast<double>(out.triangles.size()));
            report.set_count("all_fixed", 0.0);
            report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            return result;
        }
    }
    lap("seconds_classify");
    if (options.improve_cut_facets) {
        progress.begin_phase("intersections: improve", 0);
        report.set_count("flips", static_cast<double>(improve_cut_facets(
                                      mesh, source, constrained, state->cut, progress)));
    }

    // Output: kept facets, fresh vertex ids, part and provenance from the input facet.
    progress.begin_phase("intersections: output", 0);
    IndexedSoup& out = result.surface;
    out.part_names = input.part_names;
    std::vector<std::uint32_t> out_vertex(mesh.number_of_vertices() + mesh.number_of_removed_vertices(),
                                          invalid_id);
    std::vector<std::uint32_t> out_face(comp_of_face.size(), invalid_id);
    std::map<std::array<double, 3>, std::uint32_t> vertex_of_point;
    for (FD f : mesh.faces()) {
        if (!comp_keep[comp_of_face[f.idx()]])
            continue;
        Tri t{};
        int c = 0;
        for (VD v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
            if (out_vertex[v.idx()] == invalid_id) {
                // identical exact points are one vertex (parts left uncut, split non-manifold
                // vertices); +0.0 keeps -0.0 and 0.0 together
                const Point& p = mesh.point(v);
                const std::array<double, 3> key{p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};
                auto [it, fresh] = vertex_of_point.try_emplace(
                    key, static_cast<std::uint32_t>(out.positions.size()));
                if (fresh)
                    out.positions.push_back({p.x(), p.y(), p.z()});
                out_vertex[v.idx()] = it->second;
            }
            t[static_cast<std::size_t>(c++)] = out_vertex[v.idx()];
        }
        out_face[f.idx()] = static_cast<std::uint32_t>(out.triangles.size());
        out.triangles.push_back(t);
        out.part.push_back(input.part_of(source[f]));
        out.source_facet.push_back(input.source_of(source[f]));
        result.input_facet.push_back(source[f]);
    }
    report.set_count("output_facets", static_cast<double>(out.triangles.size()));

    // Intersection curves: constrained edges between kept facets, chained into polylines that
    // end where the curve branches (degree != 2), closed loops repeating their first vertex.
    {
        std::map<std::uint32_t, std::vector<std::uint32_t>> adjacency;
        std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
        std::size_t curve_edges = 0;
        for (ED e : mesh.edges()) {
            if (!constrained[e])
                continue;
            const HD h = mesh.halfedge(e);
            const FD f1 = mesh.face(h), f2 = mesh.face(mesh.opposite(h));
            const bool k1 = f1.is_valid() && out_face[f1.idx()] != invalid_id;
            const bool k2 = f2.is_valid() && out_face[f2.idx()] != invalid_id;
            if (!k1 && !k2)
                continue;
            const auto a = out_vertex[mesh.source(h).idx()], b = out_vertex[mesh.target(h).idx()];
            adjacency[a].push_back(b);
            adjacency[b].push_back(a);
            ++curve_edges;
            if (k1 && k2) {
                // pairs of the parts as this stage sees them (shells for a single-part input)
                auto p1 = group[source[f1]], p2 = group[source[f2]];
                if (p1 != p2)
                    pairs.insert({std::min(p1, p2), std::max(p1, p2)});
            }
        }
        report.set_count("intersection_edges", static_cast<double>(curve_edges));
        ElementSet curves = intersection_curves(adjacency);
        report.set_count("curves", static_cast<double>(curves.offsets.size() - 1));
        report.flagged.push_back(std::move(curves));
        ElementSet part_pairs{"part_pair", ElementType::Part,
                              "pairs of parts whose surfaces intersect or touch (shell ids when the "
                              "input has one part)", {}, {}};
        for (const auto& [p1, p2] : pairs) {
            part_pairs.ids.push_back(p1);
            part_pairs.ids.push_back(p2);
        }
        report.set_count("intersecting_pairs", static_cast<double>(pairs.size()));
        report.flagged.push_back(std::move(part_pairs));
    }

    ElementSet cut_set{"cut_facet", ElementType::Facet,
                       "output facets that are pieces of an input facet cut by an intersection", {}, {}};
    for (std::size_t f = 0; f < result.input_facet.size(); ++f)
        if (state->cut.count(result.input_facet[f]))
            cut_set.ids.push_back(static_cast<std::uint32_t>(f));
    report.changed.push_back(std::move(cut_set));

    if (!result.all_fixed) {
        // Name the facets still intersecting so the viewer can show them.
        std::vector<std::pair<FD, FD>> bad;
        PMP::self_intersections(mesh.faces(), mesh, std::back_inserter(bad));
        ElementSet unresolved{"unresolved_facet", ElementType::Facet,
                              "facets that still intersect after the union", {}, {}};
        std::set<std::uint32_t> ids;
        for (const auto& [f1, f2] : bad)
            for (FD f : {f1, f2})
                if (out_face[f.idx()] != invalid_id)
                    ids.insert(out_face[f.idx()]);
        unresolved.ids.assign(ids.begin(), ids.end());
        report.flagged.push_back(std::move(unresolved));
        report.warnings.push_back("some intersections could not be resolved (" +
                                  std::to_string(ids.size()) + " facets still intersect)");
    }
    lap("seconds_output");
    report.set_count("all_fixed", result.all_fixed ? 1.0 : 0.0);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine::intersect
