# surfmend-bench: read + weld throughput and peak memory against OpenMesh's STL reader and
# admesh (docs/benchmarks.md). It prints figures; it is not a test and CI never runs it.
# `ninja bench` makes the 2 M-facet STL in the build dir if absent and runs it on the corpus.
# CONFIG: CGAL puts its own FindOpenMesh.cmake on CMAKE_MODULE_PATH, which fails here.
find_package(OpenMesh CONFIG REQUIRED)

# Debian's python3 has numpy (python3-numpy); a pyenv one on PATH may not.
if(EXISTS /usr/bin/python3)
  set(_surfmend_python /usr/bin/python3)
else()
  find_program(_surfmend_python python3)
endif()
set(SURFMEND_BENCH_PYTHON "${_surfmend_python}" CACHE FILEPATH "python3 with numpy for the bench scripts")
# The shared/ folder beside the checkout, as tests/CMakeLists.txt finds it (same cache variable).
if(NOT DEFINED SURFMEND_SHARED_DIR)
  get_filename_component(_surfmend_shared "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
  set(SURFMEND_SHARED_DIR "${_surfmend_shared}" CACHE PATH "the shared/ folder (corpus, tools)")
endif()
set(SURFMEND_BENCH_MESHSTATS ${SURFMEND_SHARED_DIR}/tools/meshstats.py CACHE FILEPATH
    "meshstats.py: converts the non-STL corpus models and backs scripts/make_big_stl.py")
set(SURFMEND_BENCH_MODELS ${SURFMEND_SHARED_DIR}/data/models CACHE PATH "the shared model corpus")
find_program(SURFMEND_BENCH_ADMESH admesh PATHS /usr/bin)
if(NOT SURFMEND_BENCH_ADMESH)
  set(SURFMEND_BENCH_ADMESH /usr/bin/admesh)
endif()

add_executable(surfmend-bench
  main.cpp
  process.cpp
  ours_run.cpp
  openmesh_run.cpp
)
target_link_libraries(surfmend-bench PRIVATE surfmend::engine OpenMeshCore
                      nlohmann_json::nlohmann_json surfmend_warnings)
target_compile_definitions(surfmend-bench PRIVATE
  SURFMEND_BENCH_ADMESH="${SURFMEND_BENCH_ADMESH}"
  SURFMEND_BENCH_PYTHON="${SURFMEND_BENCH_PYTHON}"
  SURFMEND_BENCH_MESHSTATS="${SURFMEND_BENCH_MESHSTATS}")

# The >= 2 M-facet binary STL: propellerTip (33 432 facets) split 1 -> 4 three times.
get_filename_component(_meshstats_dir "${SURFMEND_BENCH_MESHSTATS}" DIRECTORY)
set(SURFMEND_BENCH_BIG_STL ${CMAKE_CURRENT_BINARY_DIR}/propellerTip-x64.stl)
add_custom_command(
  OUTPUT ${SURFMEND_BENCH_BIG_STL}
  COMMAND ${SURFMEND_BENCH_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make_big_stl.py
          ${SURFMEND_BENCH_MODELS}/openfoam/propellerTip.obj.stl ${SURFMEND_BENCH_BIG_STL}
          --min-facets 2000000 --meshstats ${_meshstats_dir}
  DEPENDS ${PROJECT_SOURCE_DIR}/scripts/make_big_stl.py
  COMMENT "Making the 2 M-facet benchmark STL"
  VERBATIM)

add_custom_target(bench
  COMMAND surfmend-bench --repeat 3 --json ${CMAKE_BINARY_DIR}/bench-results.json
          ${SURFMEND_BENCH_BIG_STL}
          ${SURFMEND_BENCH_MODELS}/openfoam/motorBike.obj.gz
          ${SURFMEND_BENCH_MODELS}/openfoam/buildings.obj.gz
          ${SURFMEND_BENCH_MODELS}/trimesh/counter.unitsmm.STL
  DEPENDS surfmend-bench ${SURFMEND_BENCH_BIG_STL}
  USES_TERMINAL
  VERBATIM)
