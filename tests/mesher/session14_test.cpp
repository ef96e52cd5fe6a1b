// Session 14: the size field at a corner where two feature curves meet at a kink below pi/3.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/size_field.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

TEST_CASE("size field: a corner between two curves turning by less than pi/3 gets the rim's curvature size "
          "(gearwheel.bin's lightening holes)",
          "[mesher][size][corpus]")
{
    const std::string path =
        std::string(SURFMEND_SHARED_DIR) + "/data/models/stl-models/objects/gearwheel.bin.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    MeshOptions o;
    o.size.h = 1.0; // the peer table's coarser size (diagonal 59.5)

    // The aspect stage collapses one fillet vertex of each hole's top rim, so the rim turns by
    // 45° at the next vertex: a corner (corner_angle 40°), where two curves end. Its size was the
    // crease rule's 0.3 h; the same vertex at the bottom rim, inside a curve, had 0.13.
    const Features f = detect_features(rr.surface, o.features);
    const SizeField sf = compute_size_field(rr.surface, f, o.size);
    const Vec3 top_corner{11.8655, 14.507, 8.0};
    std::uint32_t v = invalid_id;
    for (std::uint32_t i = 0; i < rr.surface.vertex_count(); ++i)
        if (glm::length(rr.surface.positions[i] - top_corner) < 1e-3)
            v = i;
    REQUIRE(v != invalid_id);
    CHECK(f.corner[v] == 1);
    CHECK(sf.vertex_h[v] < 0.15);

    // End to end: the wall's triangles no longer cut the fillets (0.136 % of the diagonal before).
    const MeshResult r = mesh_surface(rr.surface, o);
    CAPTURE(r.quality.hausdorff_relative, r.quality.triangles);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(r.quality.hausdorff_relative < 0.001);
}
