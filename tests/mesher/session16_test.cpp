// Session 16: a two-edge front loop on a curve edge that the triangles on both sides were made
// around (openfoam/propellerTip.obj.stl at diagonal/40) is no hole.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

TEST_CASE("mesher: a curve edge meshed around on both sides is not reported as a hole (propellerTip)",
          "[mesher][corpus]")
{
    // Session 15 kept every two-edge loop a->b->a with no triangle on its edge as a hole (right on
    // the fuzz campaign's needle, where neither side of the curve was meshed). On propellerTip four
    // such loops had nothing else of the front at either end: the mesh was closed and clean, and
    // the CLI exited 1 on four "could not be closed" warnings (the mesh yardstick lost the model).
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/openfoam/propellerTip.obj.stl";
    REQUIRE(std::filesystem::exists(path));
    RepairOptions ro;
    ro.intersections.round_to_float = false; // as `surfmend-cli mesh`
    const RepairRun rr = run_repair(read_model(path), ro);
    MeshOptions o;
    o.size.h = 0.00741975319; // the yardstick's diagonal/40, as the CLI gets it (%.9g)
    o.round_to_float = true;  // an STL output
    o.hausdorff = false;
    const MeshResult r = mesh_surface(rr.surface, o);
    std::size_t holes = 0;
    for (const std::string& w : r.report.warnings)
        holes += w.find("could not be closed") != std::string::npos ? 1 : 0;
    CAPTURE(r.report.warnings);
    CHECK(holes == 0);
    CHECK(r.report.count("curve_edges_not_followed") >= 1);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(r.quality.self_intersecting_pairs == 0);
}
