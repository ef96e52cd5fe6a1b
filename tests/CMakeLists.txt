find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Shared fixtures and corpus helpers (generated meshes, the path of ../shared/data/models).
# The default is ../shared beside the checkout; -DSURFMEND_SHARED_DIR=... overrides it (a git
# worktree elsewhere). A normal variable of the same name would hide the cache entry.
get_filename_component(_surfmend_shared_default "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
set(SURFMEND_SHARED_DIR "${_surfmend_shared_default}" CACHE PATH "the shared/ folder (corpus, tools)")
add_library(test_support STATIC support/fixtures.cpp support/diagnosis_check.cpp)
target_include_directories(test_support PUBLIC support)
target_compile_definitions(test_support PUBLIC
  SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}"
  SURFMEND_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SURFMEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_support PUBLIC surfmend::engine Catch2::Catch2)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(repair)
add_subdirectory(intersect)
add_subdirectory(mesher)
add_subdirectory(cli)
add_subdirectory(app)
