# The engine: no GL, GLFW or ImGui here (the engine_is_headless test checks it).
# One static library per stage group; surfmend::engine links them all.

add_library(engine_core STATIC
  src/core/progress.cpp
  src/core/report.cpp
  src/core/report_json.cpp
  src/core/soup.cpp
  src/core/edges.cpp
  src/core/memory.cpp
  src/core/incidence.cpp
)
target_include_directories(engine_core PUBLIC include)
target_link_libraries(engine_core PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE surfmend_warnings)

# Exact predicates through CGAL, in their own translation units: PRIVATE keeps -frounding-math
# and CGAL's compile cost out of every other file.
add_library(engine_exact STATIC src/core/predicates.cpp)
target_link_libraries(engine_exact PUBLIC engine_core PRIVATE CGAL::CGAL surfmend_warnings)

add_library(engine_io STATIC
  src/io/read.cpp
  src/io/read_stl.cpp
  src/io/read_obj.cpp
  src/io/read_off.cpp
  src/io/read_msh.cpp
  src/io/read_ply.cpp
  src/io/read_dxf.cpp
  src/io/read_3mf.cpp
  src/io/detail/read_common.cpp
  src/io/write.cpp
)
target_link_libraries(engine_io PUBLIC engine_core PRIVATE ZLIB::ZLIB surfmend_warnings)

add_library(engine_repair STATIC
  src/repair/weld.cpp
  src/repair/diagnose.cpp
  src/repair/aspect.cpp
  src/repair/sticking.cpp
  src/repair/overlap.cpp
  src/repair/gaps.cpp
  src/repair/fill_loop.cpp
  src/repair/orient.cpp
  src/repair/detail/surface_ops.cpp
  src/repair/detail/mutable_surface.cpp
)
target_include_directories(engine_repair PRIVATE src/repair src)
target_link_libraries(engine_repair PUBLIC engine_core PRIVATE engine_exact surfmend_warnings)

add_library(engine_features STATIC src/features/detect_features.cpp)
target_link_libraries(engine_features PUBLIC engine_core PRIVATE surfmend_warnings)

# The advancing-front surface mesher (size field, fronts, improvement, quality report).
add_library(engine_mesher STATIC
  src/mesher/size_field.cpp
  src/mesher/advancing_front.cpp
  src/mesher/mesh_quality.cpp
  src/mesher/untangle.cpp
  src/mesher/remesh.cpp
  src/mesher/detail/bvh.cpp
)
# The quality report's self-intersection count uses the exact test of src/intersect/.
target_include_directories(engine_mesher PRIVATE src)
target_link_libraries(engine_mesher PUBLIC engine_features PRIVATE engine_intersect surfmend_warnings)

# Repair II (union of intersecting parts): the exact arrangement in src/intersect/, one CGAL
# phase per translation unit so a change rebuilds one of them; the CGAL autorefinement fallback.
add_library(engine_intersect STATIC
  src/repair/intersections.cpp
  src/repair/intersections_cgal.cpp
  src/repair/separate.cpp
  src/intersect/arrangement.cpp
  src/intersect/walls.cpp
  src/intersect/self_check.cpp
  src/intersect/slivers.cpp
  src/intersect/curves.cpp
)
target_include_directories(engine_intersect PRIVATE src)
target_link_libraries(engine_intersect PUBLIC engine_core PRIVATE engine_repair CGAL::CGAL surfmend_warnings)

add_library(engine_pipeline STATIC src/pipeline.cpp)
target_link_libraries(engine_pipeline PUBLIC engine_repair engine_intersect PRIVATE surfmend_warnings)

# Analysis helpers for the viewer (per-vertex deviation); reuse the mesher's BVH, change nothing in it.
add_library(engine_analysis STATIC src/analysis/deviation.cpp src/analysis/clearance.cpp)
target_include_directories(engine_analysis PRIVATE src)
target_link_libraries(engine_analysis PUBLIC engine_core PRIVATE engine_mesher surfmend_warnings)

add_library(engine INTERFACE)
target_link_libraries(engine INTERFACE engine_core engine_io engine_repair engine_intersect
                      engine_features engine_mesher engine_pipeline engine_analysis)
add_library(surfmend::engine ALIAS engine)
