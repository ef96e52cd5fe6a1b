# surfmend: the GLFW + Dear ImGui 1.86 + OpenGL 3.3 core viewer (STACK.md §2-§4).
include(${CMAKE_CURRENT_SOURCE_DIR}/viewer_core.cmake)

find_package(glfw3 3.3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui) # core + prebuilt glfw/opengl3 backends, -lstb
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy) # our own GL calls
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)     # stbi_write_png (implementation in libstb.so)

# shaders/*.glsl -> one header of raw string literals, rebuilt when a shader changes.
set(SURFMEND_SHADERS
  ${PROJECT_SOURCE_DIR}/shaders/mesh.vert.glsl
  ${PROJECT_SOURCE_DIR}/shaders/mesh.frag.glsl
  ${PROJECT_SOURCE_DIR}/shaders/lines.vert.glsl
  ${PROJECT_SOURCE_DIR}/shaders/lines.frag.glsl
  ${PROJECT_SOURCE_DIR}/shaders/pick.vert.glsl
  ${PROJECT_SOURCE_DIR}/shaders/pick.frag.glsl
)
set(_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(_shader_header ${_generated_dir}/viewer/embedded_shaders.h)
string(REPLACE ";" "|" _shader_inputs "${SURFMEND_SHADERS}")
add_custom_command(
  OUTPUT ${_shader_header}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_shader_header} -DINPUTS=${_shader_inputs}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${SURFMEND_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

add_executable(surfmend
  main.cpp
  options.cpp
  viewer.cpp
  ui_driver.cpp
  panels/file_browser.cpp
  panels/mesher_panel.cpp
  panels/side_panel.cpp
  panels/tools_panel.cpp
  render/mesh_cache.cpp
  render/picker.cpp
  render/renderer.cpp
  render/scene_target.cpp
  render/screenshot.cpp
  render/shaders.cpp
  ${_shader_header}
)
target_include_directories(surfmend PRIVATE ${_generated_dir})
target_compile_definitions(surfmend PRIVATE SURFMEND_VERSION="${PROJECT_VERSION}")
target_link_libraries(surfmend PRIVATE
  surfmend_viewer_core
  CLI11::CLI11
  PkgConfig::IMGUI PkgConfig::EPOXY PkgConfig::STB glfw
  Threads::Threads ${CMAKE_DL_LIBS}
  surfmend_warnings)
