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

} // namespace

TEST_CASE("remove_intersections: a scrambled closed soup is passed through by the work bound, in seconds",
          "[repair][intersections][bound]")
{
    const IndexedSoup in = fixtures::scrambled(fixtures::icosphere(3)); // 1 280 facets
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
    const TriangleSoup raw = fixtures::to_soup(fixtures::scrambled(fixtures::icosphere(3)));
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

