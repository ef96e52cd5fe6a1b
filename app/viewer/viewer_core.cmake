# The GL-free half of the viewer (document, loading, draw arrays, camera, scripts, capture
# report). Included from app/viewer/CMakeLists.txt and from tests/app/CMakeLists.txt, so the
# headless tests build even with SURFMEND_BUILD_APP=OFF.
include_guard(GLOBAL)

set(_viewer_dir "${CMAKE_CURRENT_LIST_DIR}")
add_library(surfmend_viewer_core STATIC
  ${_viewer_dir}/camera.cpp
  ${_viewer_dir}/capture_report.cpp
  ${_viewer_dir}/document.cpp
  ${_viewer_dir}/draw_data.cpp
  ${_viewer_dir}/draw_update.cpp
  ${_viewer_dir}/edits.cpp
  ${_viewer_dir}/files.cpp
  ${_viewer_dir}/history.cpp
  ${_viewer_dir}/load.cpp
  ${_viewer_dir}/mesher.cpp
  ${_viewer_dir}/overlays.cpp
  ${_viewer_dir}/script.cpp
  ${_viewer_dir}/selection.cpp
  ${_viewer_dir}/session.cpp
)
# Sources include "viewer/<file>.h".
target_include_directories(surfmend_viewer_core PUBLIC "${_viewer_dir}/..")
target_link_libraries(surfmend_viewer_core
  PUBLIC surfmend::engine glm::glm Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json surfmend_warnings)
