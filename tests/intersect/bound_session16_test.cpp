// Session 16: the union's work bound. A closed surface whose vertex positions were shuffled (what
// a mutated index list does to a PLY: long random facets across the box, each crossing hundreds
// of others) is passed through in about a second instead of cut for minutes; real assemblies,
// the densest of the corpus included, still go through the union.
#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/intersections.h"
#include "fixtures.h"

using namespace engine;

namespace {

// Stops once a wall-clock deadline has passed: without the bound the union of the soups below
// runs for minutes, and the test then fails with Cancelled after this long instead.
class Deadline final : public Progress
{
public:
    explicit Deadline(double seconds)
        : end_(std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                      std::chrono::duration<double>(seconds)))
    {
    }
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return std::chrono::steady_clock::now() > end_; }

private:
    std::chrono::steady_clock::time_point end_;
};

// Icosphere of radius 20: 20 * 4^levels facets, closed and outward.
IndexedSoup icosphere(int levels)
{
    IndexedSoup s;
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    s.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto middle = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            auto [it, fresh] = mid.try_emplace(key, static_cast<std::uint32_t>(s.positions.size()));
            if (fresh)
                s.positions.push_back((s.positions[a] + s.positions[b]) * 0.5);
            return it->second;
        };
        std::vector<Tri> next;
        for (const auto& f : s.triangles) {
            const std::uint32_t ab = middle(f[0], f[1]), bc = middle(f[1], f[2]), ca = middle(f[2], f[0]);
            next.push_back({f[0], ab, ca});
            next.push_back({ab, f[1], bc});
            next.push_back({ca, bc, f[2]});
            next.push_back({ab, bc, ca});
        }
        s.triangles = std::move(next);
    }
    for (auto& p : s.positions)
        p = glm::normalize(p) * 20.0;
    return s;
}

// The same facets on shuffled vertex positions (a fixed LCG, so every platform gets the same
// soup): still closed and balanced by index, so every facet takes part in the arrangement.
IndexedSoup scrambled(IndexedSoup s)
{
    std::uint64_t x = 0x2545f4914f6cdd1dULL;
    for (std::size_t i = s.positions.size() - 1; i > 0; --i) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        std::swap(s.positions[i], s.positions[static_cast<std::size_t>((x >> 33) % (i + 1))]);
    }
    return s;
}

} // namespace

TEST_CASE("remove_intersections: a scrambled closed soup is passed through by the work bound, in seconds",
          "[repair][intersections][bound]")
{
    const IndexedSoup in = scrambled(icosphere(3)); // 1 280 facets
    Deadline deadline(10.0);
    IntersectionResult r;
    REQUIRE_NOTHROW(r = remove_intersections(in, {}, deadline));
    const auto& rep = r.report;
    CHECK(rep.count("pair_bound_exceeded") == 1);
    CHECK(rep.count("failed") == 1);
    CHECK_FALSE(r.all_fixed);
    CHECK(rep.count("arrangement_facets") == 1280);
    CHECK(rep.count("meeting_pairs") > 12 * 1280);
    CHECK(rep.count("pairs_per_facet") > 12.0);
    CHECK(rep.count("max_pairs_per_facet") == 12.0);
    CHECK(r.surface.positions == in.positions);
    CHECK(r.surface.triangles == in.triangles);
    REQUIRE(rep.warnings.size() == 1);
    CHECK(rep.warnings[0].find("per facet") != std::string::npos);
    CHECK(rep.warnings[0].find("the surface is passed through unchanged") != std::string::npos);
    const ElementSet* unresolved = rep.find_flagged("unresolved_facet");
    REQUIRE(unresolved != nullptr);
    CHECK(unresolved->ids.size() > 1000);
    CHECK(unresolved->ids.back() < in.facet_count());
}

TEST_CASE("run_repair: the scrambled soup's union child returns it unchanged with the bound's report",
          "[repair][intersections][bound][pipeline]")
{
    const TriangleSoup raw = fixtures::to_soup(scrambled(icosphere(3)));
    RepairOptions o = fixtures::stl_repair_options();
    o.until = "orient";
    const RepairRun before = run_repair(raw, o);
    o.until = "";
    Deadline deadline(10.0);
    RepairRun run;
    REQUIRE_NOTHROW(run = run_repair(raw, o, deadline));
    const StageReport& rep = run.reports.back();
    REQUIRE(rep.stage == "intersections");
    CHECK(rep.count("pair_bound_exceeded") == 1);
    CHECK(rep.count("failed") == 1);
    CHECK(rep.count("touching_edges_before") == 0); // no separation of a surface passed through
    CHECK(run.surface.positions == before.surface.positions);
    CHECK(run.surface.triangles == before.surface.triangles);
    REQUIRE(!rep.warnings.empty());
    CHECK(rep.warnings[0].find("passed through unchanged") != std::string::npos);
}

TEST_CASE("remove_intersections: the work bound is an option (two crossing cubes, bound 0.1 per facet)",
          "[repair][intersections][bound]")
{
    IndexedSoup in;
    fixtures::append_part(in, fixtures::cube_surface({0, 0, 0}, 1.0), 0, "a");
    fixtures::append_part(in, fixtures::cube_surface({0.5, 0.5, 0.5}, 1.0), 1, "b");
    const IntersectionResult united = remove_intersections(in);
    CHECK(united.report.count("pair_bound_exceeded") == 0);
    CHECK(united.report.count("facets_cut") > 0);
    IntersectionOptions o;
    o.max_pairs_per_facet = 0.1;
    const IntersectionResult refused = remove_intersections(in, o);
    CHECK(refused.report.count("pair_bound_exceeded") == 1);
    CHECK(refused.report.count("max_pairs_per_facet") == 0.1);
    CHECK(refused.surface.triangles == in.triangles);
}

TEST_CASE("run_repair: the corpus' densest assembly (openscad-nonmanifold-crash, 5 pairs per facet) is united",
          "[repair][intersections][bound][corpus]")
{
    const TriangleSoup raw = read_model(fixtures::corpus("manifold/openscad-nonmanifold-crash.obj.stl"));
    const RepairRun run = fixtures::repaired_as_stl(raw);
    const StageReport& rep = run.reports.back();
    REQUIRE(rep.stage == "intersections");
    CHECK(rep.count("pair_bound_exceeded") == 0);
    CHECK(rep.count("failed") == 0);
    CHECK(rep.count("facets_cut") > 1000);
    CHECK(rep.count("pairs_per_facet") > 4.0); // the bound (12) is 2.4 times further
    CHECK(rep.count("pairs_per_facet") < 6.0);
}

