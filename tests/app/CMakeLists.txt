# Viewer tests. app_tests: the GL-free half (draw arrays, camera, scripts, jobs), headless.
# The window tests need the surfmend target, xvfb-run, ImageMagick and python3.
include(${PROJECT_SOURCE_DIR}/app/viewer/viewer_core.cmake)

add_executable(app_tests
  camera_test.cpp
  draw_data_test.cpp
  job_test.cpp
  load_test.cpp
  script_test.cpp
)
target_link_libraries(app_tests PRIVATE surfmend_viewer_core test_support Catch2::Catch2WithMain
                      surfmend_warnings)
catch_discover_tests(app_tests)

if(NOT SURFMEND_BUILD_APP)
  return()
endif()

find_program(XVFB_RUN xvfb-run)
find_program(IMAGEMAGICK_CONVERT convert)
find_package(Python3 COMPONENTS Interpreter)
if(NOT XVFB_RUN)
  message(STATUS "xvfb-run not found: the viewer window tests are skipped")
  return()
endif()

set(VIEWER_TEST_MODEL ${PROJECT_SOURCE_DIR}/assets/octagonal_pocket.stl)
if(NOT EXISTS ${VIEWER_TEST_MODEL})
  # Until the asset is in the tree: the same file from the shared corpus.
  set(VIEWER_TEST_MODEL ${SURFMEND_SHARED_DIR}/data/models/trimesh/octagonal_pocket.stl)
  message(STATUS "assets/octagonal_pocket.stl missing: viewer tests use ${VIEWER_TEST_MODEL}")
endif()
set(VIEWER_BOUNDARY_EDGES 54) # of octagonal_pocket.stl
set(XVFB ${XVFB_RUN} -a -s "-screen 0 1280x800x24")
set(EXPECT_EXIT ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
set(CHECK_SCREENSHOT ${CMAKE_CURRENT_SOURCE_DIR}/check_screenshot.py --convert ${IMAGEMAGICK_CONVERT})
set(can_check_pixels FALSE)
if(Python3_Interpreter_FOUND AND IMAGEMAGICK_CONVERT)
  set(can_check_pixels TRUE)
else()
  message(STATUS "python3 or ImageMagick missing: viewer screenshots are written but not checked")
endif()

# Open the model, write a screenshot (+ .json sidecar), exit 0.
set(shot ${CMAKE_CURRENT_BINARY_DIR}/viewer_screenshot.png)
add_test(NAME viewer_screenshot
         COMMAND ${XVFB} $<TARGET_FILE:surfmend> ${VIEWER_TEST_MODEL} --screenshot ${shot})
set_tests_properties(viewer_screenshot PROPERTIES LABELS gui TIMEOUT 120
                     FIXTURES_SETUP viewer_screenshot_png)
if(can_check_pixels)
  add_test(NAME viewer_screenshot_pixels
           COMMAND ${Python3_EXECUTABLE} ${CHECK_SCREENSHOT} ${shot}
                   --expect-boundary-edges ${VIEWER_BOUNDARY_EDGES} --expect-wireframe off)
  set_tests_properties(viewer_screenshot_pixels PROPERTIES LABELS gui TIMEOUT 120
                       FIXTURES_REQUIRED viewer_screenshot_png)
endif()

# A script: two views, wireframe on and off, two screenshots.
set(script_z ${CMAKE_CURRENT_BINARY_DIR}/viewer_script_z.png)
set(script_iso ${CMAKE_CURRENT_BINARY_DIR}/viewer_script_iso.png)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/viewer_script.txt
"# written by tests/app/CMakeLists.txt
open ${VIEWER_TEST_MODEL}
view z
wireframe on
screenshot ${script_z}
view iso
wireframe off
screenshot ${script_iso}
quit
")
add_test(NAME viewer_script
         COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${CMAKE_CURRENT_BINARY_DIR}/viewer_script.txt)
set_tests_properties(viewer_script PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_SETUP viewer_script_png)
if(can_check_pixels)
  add_test(NAME viewer_script_pixels_z
           COMMAND ${Python3_EXECUTABLE} ${CHECK_SCREENSHOT} ${script_z}
                   --expect-boundary-edges ${VIEWER_BOUNDARY_EDGES} --expect-wireframe on)
  add_test(NAME viewer_script_pixels_iso
           COMMAND ${Python3_EXECUTABLE} ${CHECK_SCREENSHOT} ${script_iso}
                   --expect-boundary-edges ${VIEWER_BOUNDARY_EDGES} --expect-wireframe off)
  set_tests_properties(viewer_script_pixels_z viewer_script_pixels_iso PROPERTIES
                       LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_script_png)
endif()

# An unreadable model: exit 2, the reader's one-line message on stderr.
add_test(NAME viewer_unreadable_model
         COMMAND ${EXPECT_EXIT} 2 "^surfmend: .*no_such_model\\.stl"
                 ${XVFB} $<TARGET_FILE:surfmend> ${CMAKE_CURRENT_BINARY_DIR}/no_such_model.stl
                 --screenshot ${CMAKE_CURRENT_BINARY_DIR}/viewer_unreadable.png)
set_tests_properties(viewer_unreadable_model PROPERTIES LABELS gui TIMEOUT 120)

# A script with an unknown command: exit 2 naming file and line, before any window opens.
set(bad_script ${CMAKE_CURRENT_BINARY_DIR}/viewer_unknown_command.txt)
file(WRITE ${bad_script} "open ${VIEWER_TEST_MODEL}\nview iso\nfrobnicate 3\nquit\n")
add_test(NAME viewer_script_unknown_command
         COMMAND ${EXPECT_EXIT} 2 "viewer_unknown_command\\.txt:3: unknown command 'frobnicate'"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${bad_script})
set_tests_properties(viewer_script_unknown_command PROPERTIES LABELS gui TIMEOUT 120)

# No X display at all: one clear line and exit 2 (GLFW 3.3 has no headless platform).
add_test(NAME viewer_no_display
         COMMAND ${EXPECT_EXIT} 2 "^surfmend: cannot open a window: .*DISPLAY"
                 env -u DISPLAY -u WAYLAND_DISPLAY $<TARGET_FILE:surfmend> ${VIEWER_TEST_MODEL}
                 --screenshot ${CMAKE_CURRENT_BINARY_DIR}/viewer_no_display.png)
set_tests_properties(viewer_no_display PROPERTIES LABELS gui TIMEOUT 120)
