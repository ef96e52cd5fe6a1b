// The exact-weld diagnosis must agree with the independent checker (../shared/tools/meshstats.py)
// whose figures are in ../shared/data/models/MANIFEST.json, on every file of the corpus.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

namespace {

nlohmann::json manifest()
{
    return nlohmann::json::parse(fixtures::read_file(fixtures::corpus("MANIFEST.json")));
}

// stl-models/broken/* are malformed on purpose; meshstats reads them with a regex that groups
// every three `vertex` lines into a facet whatever the `facet`/`endloop` structure says, so its
// counts there describe its own reading, not the file. Our reader's handling of those files is
// tested one by one in tests/io.
bool is_malformed_on_purpose(const std::string& file)
{
    return file.rfind("stl-models/broken/", 0) == 0;
}

} // namespace

TEST_CASE("diagnose: exact-weld counts equal MANIFEST.json on the whole corpus", "[repair][corpus]")
{
    const auto models = manifest();
    REQUIRE(models.size() >= 200);
    std::size_t checked = 0;
    for (const auto& entry : models) {
        const std::string file = entry["file"];
        if (is_malformed_on_purpose(file))
            continue;
        const auto& st = entry["stats"];
        {
            INFO(file);
            const TriangleSoup raw = read_model(fixtures::corpus(file));
            CHECK(raw.facet_count() == st["facets"].get<std::size_t>());
            if (raw.facet_count() != st["facets"].get<std::size_t>())
                continue;
            RepairOptions options;
            options.until = "weld";
            const RepairRun run = run_repair(raw, options);
            const Diagnosis d = diagnose(run.surface);
            CHECK(d.vertices == st["verts_welded"].get<std::size_t>());
            CHECK(d.boundary_edges == st["boundary_edges"].get<std::size_t>());
            CHECK(d.nonmanifold_edges == st["nonmanifold_edges"].get<std::size_t>());
            CHECK(d.inconsistent_edges == st["inconsistent_edges"].get<std::size_t>());
            CHECK(d.shells == st["components"].get<std::size_t>());
            CHECK(d.degenerate_facets == st["degenerate"].get<std::size_t>());
            CHECK(d.duplicate_facets == st["duplicate_facets"].get<std::size_t>());
            if (st.contains("slivers"))
                CHECK(d.slivers == st["slivers"].get<std::size_t>());
            if (st.contains("area"))
                CHECK(d.area == Approx(st["area"].get<double>()).epsilon(1e-9));
            if (st.contains("bbox_min") && d.facets > 0) {
                CHECK(d.bbox.min.x == st["bbox_min"][0].get<double>());
                CHECK(d.bbox.max.z == st["bbox_max"][2].get<double>());
            }
            ++checked;
        }
    }
    CHECK(checked >= 190);
}
