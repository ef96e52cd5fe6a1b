# The engine: no GL, GLFW or ImGui here (the engine_is_headless test checks it).
# One static library per stage group; surfmend::engine links them all.

add_library(engine_core STATIC
  src/core/progress.cpp
  src/core/report.cpp
  src/core/report_json.cpp
  src/core/soup.cpp
  src/core/edges.cpp
)
target_include_directories(engine_core PUBLIC include)
target_link_libraries(engine_core PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE surfmend_warnings)

# Exact predicates through CGAL, in their own translation units: PRIVATE keeps -frounding-math
# and CGAL's compile cost out of every other file.
add_library(engine_exact STATIC src/core/predicates.cpp)
target_link_libraries(engine_exact PUBLIC engine_core PRIVATE CGAL::CGAL surfmend_warnings)

# The readers/writers land from another branch; until then this branch builds without them.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/read.cpp)
add_library(engine_io STATIC
  src/io/read.cpp
  src/io/read_stl.cpp
  src/io/read_obj.cpp
  src/io/read_off.cpp
  src/io/read_ply.cpp
  src/io/read_dxf.cpp
  src/io/read_3mf.cpp
  src/io/detail/read_common.cpp
  src/io/write.cpp
)
target_link_libraries(engine_io PUBLIC engine_core PRIVATE ZLIB::ZLIB surfmend_warnings)
endif()

add_library(engine_repair STATIC
  src/repair/weld.cpp
  src/repair/diagnose.cpp
)
target_link_libraries(engine_repair PUBLIC engine_core PRIVATE engine_exact surfmend_warnings)

# Repair II (union of intersecting parts): all of its CGAL in one translation unit.
add_library(engine_intersect STATIC src/repair/intersections.cpp)
target_link_libraries(engine_intersect PUBLIC engine_core PRIVATE CGAL::CGAL surfmend_warnings)

add_library(engine_pipeline STATIC src/pipeline.cpp)
target_link_libraries(engine_pipeline PUBLIC engine_repair engine_intersect PRIVATE surfmend_warnings)

add_library(engine INTERFACE)
target_link_libraries(engine INTERFACE engine_core $<TARGET_NAME_IF_EXISTS:engine_io> engine_repair
                      engine_intersect engine_pipeline)
add_library(surfmend::engine ALIAS engine)
