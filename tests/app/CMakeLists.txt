# Viewer tests. app_tests: the GL-free half (draw arrays, camera, scripts, jobs), headless.
# The window tests need the surfmend target, Xvfb (tests/app/xvfb_run.sh), ImageMagick and python3.
include(${PROJECT_SOURCE_DIR}/app/viewer/viewer_core.cmake)

add_executable(app_tests
  camera_test.cpp
  draw_data_test.cpp
  draw_update_test.cpp
  edits_test.cpp
  frame_stats_test.cpp
  history_test.cpp
  job_test.cpp
  load_test.cpp
  mesher_test.cpp
  overlays_test.cpp
  script_test.cpp
  selection_test.cpp
)
target_link_libraries(app_tests PRIVATE surfmend_viewer_core test_support Catch2::Catch2WithMain
                      surfmend_warnings)
catch_discover_tests(app_tests)

# One edit's re-diagnosis, full vs incremental (a benchmark, not a test):
#   rediagnose_bench MODEL [REPEAT]   (see app/viewer/README.md for the 2.1 M-facet figures)
add_executable(rediagnose_bench rediagnose_bench.cpp)
target_link_libraries(rediagnose_bench PRIVATE surfmend_viewer_core surfmend_warnings)

if(NOT SURFMEND_BUILD_APP)
  return()
endif()

find_program(XVFB_SERVER Xvfb)
find_program(IMAGEMAGICK_CONVERT convert)
find_package(Python3 COMPONENTS Interpreter)
if(NOT XVFB_SERVER)
  message(STATUS "Xvfb not found: the viewer window tests are skipped")
  return()
endif()

set(VIEWER_TEST_MODEL ${PROJECT_SOURCE_DIR}/assets/octagonal_pocket.stl)
if(NOT EXISTS ${VIEWER_TEST_MODEL})
  # Until the asset is in the tree: the same file from the shared corpus.
  set(VIEWER_TEST_MODEL ${SURFMEND_SHARED_DIR}/data/models/trimesh/octagonal_pocket.stl)
  message(STATUS "assets/octagonal_pocket.stl missing: viewer tests use ${VIEWER_TEST_MODEL}")
endif()
set(VIEWER_BOUNDARY_EDGES 54) # of octagonal_pocket.stl
# xvfb_run.sh, not xvfb-run -a: the latter can hang on a loaded machine (see the script).
set(XVFB ${CMAKE_CURRENT_SOURCE_DIR}/xvfb_run.sh)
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

# --- Edits, undo/redo, picking, stages and export, end to end (issue 6, slice 2) ------------
# A corpus model with one hole of 7 boundary edges (MANIFEST.md: thingi10k/36075.stl).
set(EDIT_MODEL ${SURFMEND_SHARED_DIR}/data/models/thingi10k/36075.stl)
# meshstats.py needs numpy: prefer Debian's python3 (a pyenv python may lack it).
find_program(MESHSTATS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MESHSTATS_PYTHON)
  set(MESHSTATS_PYTHON ${Python3_EXECUTABLE})
endif()
set(MESHSTATS ${SURFMEND_SHARED_DIR}/tools/meshstats.py)
set(CHECK_SESSION ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_session.py
    --meshstats ${MESHSTATS} --python ${MESHSTATS_PYTHON} --convert ${IMAGEMAGICK_CONVERT})
set(edit_dir ${CMAKE_CURRENT_BINARY_DIR}/edit_session)
file(MAKE_DIRECTORY ${edit_dir})
file(WRITE ${edit_dir}/session.txt
"# written by tests/app/CMakeLists.txt: hand-fix a hole, with undo and redo
open ${EDIT_MODEL}
export ${edit_dir}/before.stl
expect-facets 165
fill-hole 0
expect-facets 170
screenshot ${edit_dir}/filled.png
undo
expect-facets 165
redo
expect-facets 170
select facets 10 11
flip
select facets 10 11
flip
select facets 3
delete
expect-facets 169
undo
undo
undo
expect-facets 170
redo
redo
undo
undo
run weld
run diagnose
step-back
step-forward
expect-facets 170
pick 315 400
screenshot ${edit_dir}/picked.png
select none
export ${edit_dir}/fixed.stl
export ${edit_dir}/fixed.obj
export-report ${edit_dir}/fixed.json
# diagnose, weld, fill: back to the load
undo
undo
undo
expect-facets 165
export ${edit_dir}/after_undo.stl
quit
")
add_test(NAME viewer_edit_session
         COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${edit_dir}/session.txt)
set_tests_properties(viewer_edit_session PROPERTIES LABELS gui TIMEOUT 120
                     FIXTURES_SETUP viewer_edit_session_files)
if(can_check_pixels AND MESHSTATS_PYTHON)
  add_test(NAME viewer_edit_exported_closed
           COMMAND ${CHECK_SESSION} stats ${edit_dir}/fixed.stl --expect boundary_edges=0
                   --expect nonmanifold_edges=0 --expect inconsistent_edges=0 --expect facets=170)
  add_test(NAME viewer_edit_exported_obj_closed
           COMMAND ${CHECK_SESSION} stats ${edit_dir}/fixed.obj --expect boundary_edges=0 --expect facets=170)
  add_test(NAME viewer_edit_undo_restores_facets
           COMMAND ${CHECK_SESSION} same-facets ${edit_dir}/before.stl ${edit_dir}/after_undo.stl)
  add_test(NAME viewer_edit_pick_pixels
           COMMAND ${CHECK_SESSION} selection ${edit_dir}/picked.png --expect-selected 1)
  add_test(NAME viewer_edit_report_json
           COMMAND ${Python3_EXECUTABLE} -c
                   "import json,sys; j=json.load(open(sys.argv[1])); r=j['reports'][-1]; sys.exit(0 if r['stage']=='diagnose' and r['counts']['boundary_edges']==0 else 1)"
                   ${edit_dir}/fixed.json)
  # the fill was re-diagnosed incrementally (derive_edited_model), and counted the same facets
  add_test(NAME viewer_edit_rediagnosed
           COMMAND ${Python3_EXECUTABLE} -c
                   "import json,sys; m=json.load(open(sys.argv[1]))['model']; sys.exit(0 if m['rediagnosed'] is True and m['facets']==170 and m['step'].startswith('fill hole') else 1)"
                   ${edit_dir}/filled.png.json)
  set_tests_properties(viewer_edit_exported_closed viewer_edit_exported_obj_closed
                       viewer_edit_undo_restores_facets viewer_edit_pick_pixels viewer_edit_report_json
                       viewer_edit_rediagnosed PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_edit_session_files)
endif()

# Box select and grow by zone select the whole (single-shell) model; the count is in the sidecar.
set(box_script ${edit_dir}/box.txt)
file(WRITE ${box_script} "open ${EDIT_MODEL}\nbox 5 5 625 795\nselect zone\nscreenshot ${edit_dir}/box.png\nquit\n")
add_test(NAME viewer_box_select COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${box_script})
set_tests_properties(viewer_box_select PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_SETUP viewer_box_png)
if(can_check_pixels)
  add_test(NAME viewer_box_select_pixels
           COMMAND ${CHECK_SESSION} selection ${edit_dir}/box.png --expect-selected 165 --min-pixels 2000)
  set_tests_properties(viewer_box_select_pixels PROPERTIES LABELS gui TIMEOUT 120
                       FIXTURES_REQUIRED viewer_box_png)
endif()

# Never over the input file: a script that exports onto its model stops with exit 2.
configure_file(${EDIT_MODEL} ${edit_dir}/input_copy.stl COPYONLY)
file(WRITE ${edit_dir}/overwrite.txt "open ${edit_dir}/input_copy.stl\nexport ${edit_dir}/input_copy.stl\n")
add_test(NAME viewer_export_refuses_input
         COMMAND ${EXPECT_EXIT} 2 "overwrite\\.txt:2: .*input_copy\\.stl is the input file"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${edit_dir}/overwrite.txt)
# An edit that does not apply: exit 2 naming the line.
file(WRITE ${edit_dir}/bad_edit.txt "open ${EDIT_MODEL}\nmerge 1 999999\n")
add_test(NAME viewer_script_bad_edit
         COMMAND ${EXPECT_EXIT} 2 "bad_edit\\.txt:2: merge vertices 1 999999: vertex 999999 does not exist"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${edit_dir}/bad_edit.txt)
set_tests_properties(viewer_export_refuses_input viewer_script_bad_edit PROPERTIES LABELS gui TIMEOUT 120)

# A click in the diagnostics list, by script: frame the hole and highlight it.
file(WRITE ${edit_dir}/show.txt "open ${EDIT_MODEL}\nshow hole 0\nscreenshot ${edit_dir}/show_hole.png\nshow sliver_facet 0\nscreenshot ${edit_dir}/show_sliver.png\nquit\n")
add_test(NAME viewer_show_item COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${edit_dir}/show.txt)
set_tests_properties(viewer_show_item PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_SETUP viewer_show_png)
if(can_check_pixels)
  add_test(NAME viewer_show_item_pixels
           COMMAND ${CHECK_SESSION} selection ${edit_dir}/show_hole.png --min-pixels 100)
  set_tests_properties(viewer_show_item_pixels PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_show_png)
endif()

# --- The mesher panel, end to end (issue 6 §6-7) ---------------------------------------------
# A clean CAD-like model that meshes closed in well under a second at size 2 (> 4096 triangles,
# so the mesher publishes a snapshot during the fronts and the preview has something to show).
set(MESH_MODEL ${SURFMEND_SHARED_DIR}/data/models/trimesh/20mm-xyz-cube.stl)
set(mesh_dir ${CMAKE_CURRENT_BINARY_DIR}/mesh_session)
file(MAKE_DIRECTORY ${mesh_dir})
file(WRITE ${mesh_dir}/session.txt
"# written by tests/app/CMakeLists.txt: mesh with a held preview, judge, export, undo, cancel
open ${MESH_MODEL}
expect-facets 260
wireframe on
mesh 2 angle 35 curvature 4e-4 gradation 0.3 pause-at improvement
screenshot ${mesh_dir}/preview.png
resume
expect-closed
wireframe off
color deviation
screenshot ${mesh_dir}/deviation.png
color quality
screenshot ${mesh_dir}/quality.png
color shaded
screenshot ${mesh_dir}/features.png
export ${mesh_dir}/mesh.stl
export-report ${mesh_dir}/mesh.json
undo
expect-facets 260
# cancelled while held: the document stays as it was
mesh 1 pause-at fronts
cancel
expect-facets 260
# and a run that is not held, for the frame times while it meshes
mesh 2
expect-closed
screenshot ${mesh_dir}/final.png
quit
")
add_test(NAME viewer_mesh_session COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${mesh_dir}/session.txt)
set_tests_properties(viewer_mesh_session PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_mesh_files)
if(can_check_pixels AND MESHSTATS_PYTHON)
  set(CHECK_MESH ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_mesh.py --convert ${IMAGEMAGICK_CONVERT})
  add_test(NAME viewer_mesh_preview COMMAND ${CHECK_MESH} preview ${mesh_dir}/preview.png --phase improvement)
  add_test(NAME viewer_mesh_deviation_pixels COMMAND ${CHECK_MESH} colormap ${mesh_dir}/deviation.png --mode deviation)
  add_test(NAME viewer_mesh_quality_pixels COMMAND ${CHECK_MESH} colormap ${mesh_dir}/quality.png --mode quality)
  add_test(NAME viewer_mesh_feature_pixels COMMAND ${CHECK_MESH} features ${mesh_dir}/features.png)
  add_test(NAME viewer_mesh_report COMMAND ${CHECK_MESH} report ${mesh_dir}/mesh.json ${mesh_dir}/deviation.png)
  add_test(NAME viewer_mesh_exported_closed
           COMMAND ${CHECK_SESSION} stats ${mesh_dir}/mesh.stl --expect boundary_edges=0
                   --expect nonmanifold_edges=0 --expect inconsistent_edges=0)
  set_tests_properties(viewer_mesh_preview viewer_mesh_deviation_pixels viewer_mesh_quality_pixels
                       viewer_mesh_feature_pixels viewer_mesh_report viewer_mesh_exported_closed
                       PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_mesh_files)
endif()
# A mesher phase that does not exist: exit 2 before any window opens.
file(WRITE ${mesh_dir}/bad_phase.txt "open ${MESH_MODEL}\nmesh 2 pause-at frobnicate\n")
add_test(NAME viewer_mesh_bad_phase
         COMMAND ${EXPECT_EXIT} 2 "bad_phase\\.txt:2: unknown mesher phase 'frobnicate'"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${mesh_dir}/bad_phase.txt)
set_tests_properties(viewer_mesh_bad_phase PROPERTIES LABELS gui TIMEOUT 120)

# Features: detect, remove a whole curve (undoable), the report says what changed; then mesh
# with the edited features.
file(WRITE ${mesh_dir}/features.txt
"# written by tests/app/CMakeLists.txt
open ${MESH_MODEL}
detect-features 35
screenshot ${mesh_dir}/features_detected.png
curve-remove 0
screenshot ${mesh_dir}/features_removed.png
export-report ${mesh_dir}/features_removed.json
undo
screenshot ${mesh_dir}/features_undo.png
# the mesher takes the features as they are: detected ...
mesh 2
expect-closed
screenshot ${mesh_dir}/meshed_detected.png
undo
# ... and hand-edited
curve-remove 0
mesh 2
screenshot ${mesh_dir}/meshed_edited.png
quit
")
add_test(NAME viewer_features_session COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${mesh_dir}/features.txt)
set_tests_properties(viewer_features_session PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_features_files)
if(can_check_pixels)
  add_test(NAME viewer_features_pixels COMMAND ${CHECK_MESH} features ${mesh_dir}/features_detected.png)
  add_test(NAME viewer_features_edit
           COMMAND ${CHECK_MESH} feature-edit ${mesh_dir}/features_detected.png ${mesh_dir}/features_removed.png
                   ${mesh_dir}/features_undo.png ${mesh_dir}/features_removed.json)
  add_test(NAME viewer_features_used_by_mesher
           COMMAND ${CHECK_MESH} features-used ${mesh_dir}/meshed_detected.png ${mesh_dir}/meshed_edited.png
                   ${mesh_dir}/features_detected.png ${mesh_dir}/features_removed.png)
  set_tests_properties(viewer_features_pixels viewer_features_edit viewer_features_used_by_mesher PROPERTIES LABELS gui TIMEOUT 120
                       FIXTURES_REQUIRED viewer_features_files)
endif()

# --- A scripted hand-fix session (issue 6, Testing §3) ----------------------------------------
# thingi10k/55581.stl (session 9: the intersections stage now closes its glued layers, so
# run-all makes it clean; the session runs the stages before it, which leave the mess below).
# The automatic repair up to orient leaves a messy region, two clusters of
# overlapping slivers and inner walls at y = -0.6 .. -1.2 beside the bore (scripts/yardstick.py:
# not clean; meshstats after the repair: 2 boundary, 28 non-manifold edges, 4 duplicate facets,
# 7 self-intersecting pairs; session 6: the gaps stage now removes 4 lone facets first). By hand:
# weld the split vertices again, delete the 66 facets on
# non-manifold / open / inconsistent edges (session 9 ids; 62 + 2 hanging ones before), let the
# gaps stage fill the holes, mesh, export. The expect-facets lines stop the script
# with a clear message if the automatic stages change the ids the selections name.
set(HANDFIX_MODEL ${SURFMEND_SHARED_DIR}/data/models/thingi10k/55581.stl)
set(handfix_dir ${CMAKE_CURRENT_BINARY_DIR}/handfix_session)
file(MAKE_DIRECTORY ${handfix_dir})
file(WRITE ${handfix_dir}/session.txt
"# written by tests/app/CMakeLists.txt
open ${HANDFIX_MODEL}
run aspect
run sticking
run overlap
run gaps
run orient
run weld
expect-facets 258
select facets 1 26 27 28 30 31 32 47 48 49 50 51 52 53 54 55 57 59 61 64 65 66 67 68 69 70 71 73 74 75 76 86 88 90 92 93 94 95 124 126 129 137 142 154 166 171 175 177 179 180 181 182 185 186 187 188 189 214 215 216 217 222 223 233 237 257
delete
expect-facets 192
run gaps
expect-closed
export ${handfix_dir}/fixed.stl
mesh 1.5
expect-closed
color deviation
screenshot ${handfix_dir}/meshed.png
export ${handfix_dir}/meshed.stl
export-report ${handfix_dir}/meshed.json
quit
")
add_test(NAME viewer_handfix_session COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${handfix_dir}/session.txt)
set_tests_properties(viewer_handfix_session PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_handfix_files)
if(can_check_pixels AND MESHSTATS_PYTHON)
  # Clean by meshstats, self-intersections included (no --no-si).
  foreach(stage fixed meshed)
    add_test(NAME viewer_handfix_${stage}_clean
             COMMAND ${CHECK_SESSION} stats ${handfix_dir}/${stage}.stl --si --expect boundary_edges=0
                     --expect nonmanifold_edges=0 --expect inconsistent_edges=0 --expect duplicate_facets=0
                     --expect degenerate=0 --expect si_pairs=0 --expect components=1)
  endforeach()
  add_test(NAME viewer_handfix_deviation_pixels COMMAND ${CHECK_MESH} colormap ${handfix_dir}/meshed.png --mode deviation)
  set_tests_properties(viewer_handfix_fixed_clean viewer_handfix_meshed_clean viewer_handfix_deviation_pixels
                       PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_REQUIRED viewer_handfix_files)
endif()

# Session 9: the viewer's run-all on 55581 exported as STL is as clean as `surfmend-cli repair`
# writes it (the union rounds every point float32 cannot hold, as the CLI asks for STL output;
# before, the float32 file had 5 crossing pairs).
file(WRITE ${handfix_dir}/runall_export.txt
"# written by tests/app/CMakeLists.txt
open ${HANDFIX_MODEL}
run-all
expect-closed
export ${handfix_dir}/runall.stl
quit
")
add_test(NAME viewer_runall_export COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${handfix_dir}/runall_export.txt)
set_tests_properties(viewer_runall_export PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_runall_files)
if(can_check_pixels AND MESHSTATS_PYTHON)
  add_test(NAME viewer_runall_export_clean
           COMMAND ${CHECK_SESSION} stats ${handfix_dir}/runall.stl --si --expect boundary_edges=0
                   --expect nonmanifold_edges=0 --expect inconsistent_edges=0 --expect degenerate=0
                   --expect si_pairs=0)
  set_tests_properties(viewer_runall_export_clean PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_runall_files)
endif()

# --- Colour by part / zone / shell, and the before/after toggle of a stage (issue 6) ---------
# Two unit cubes 4 apart, one STL solid each: seen along z they are two squares on the middle
# row of the view, left part 0, right part 1. Coloured on the loaded surface and again on a
# repair stage's output.
set(PARTS_MODEL ${SURFMEND_SHARED_DIR}/data/models/trimesh/two_objects_mixed_case_names.stl)
set(colors_dir ${CMAKE_CURRENT_BINARY_DIR}/colors_session)
file(MAKE_DIRECTORY ${colors_dir})
file(WRITE ${colors_dir}/groups.txt
"# written by tests/app/CMakeLists.txt
open ${PARTS_MODEL}
view z
screenshot ${colors_dir}/shaded.png
color part
screenshot ${colors_dir}/part.png
color shell
screenshot ${colors_dir}/shell.png
run weld
color zone
screenshot ${colors_dir}/zone_weld.png
color part
screenshot ${colors_dir}/part_weld.png
# one facet of the left cube flipped: a zone of its own, the shells stay two
select facets 0
flip
color zone
screenshot ${colors_dir}/zone_flipped.png
# the diagnostics' zone list, largest area first: the right cube, the left one less the
# flipped facet, the flipped facet
color shaded
show zone 0
screenshot ${colors_dir}/zone_item_0.png
show zone 2
screenshot ${colors_dir}/zone_item_2.png
quit
")
add_test(NAME viewer_color_groups COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${colors_dir}/groups.txt)
set_tests_properties(viewer_color_groups PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_SETUP viewer_color_files)

# A box without its top (a square gap of 4 edges): the gaps stage fills it. Before = its input
# with the gap flagged; after = its output with the new facets tinted.
set(GAP_MODEL ${CMAKE_CURRENT_SOURCE_DIR}/open_top_box.stl)
file(WRITE ${colors_dir}/before_after.txt
"# written by tests/app/CMakeLists.txt
open ${GAP_MODEL}
view z
run gaps
expect-closed
show-before on
screenshot ${colors_dir}/gap_before.png
show-before off
screenshot ${colors_dir}/gap_after.png
quit
")
add_test(NAME viewer_before_after COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${colors_dir}/before_after.txt)
set_tests_properties(viewer_before_after PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_SETUP viewer_before_after_files)
# show-before on a model no stage made: exit 2.
file(WRITE ${colors_dir}/bad_before.txt "open ${GAP_MODEL}\nshow-before on\nquit\n")
add_test(NAME viewer_show_before_without_stage
         COMMAND ${EXPECT_EXIT} 2 "bad_before\\.txt:2: show-before: the model was not made by a stage run"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${colors_dir}/bad_before.txt)
set_tests_properties(viewer_show_before_without_stage PROPERTIES LABELS gui TIMEOUT 120)

if(can_check_pixels)
  set(CHECK_COLORS ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_colors.py --convert ${IMAGEMAGICK_CONVERT})
  add_test(NAME viewer_color_shaded_pixels COMMAND ${CHECK_COLORS} shaded ${colors_dir}/shaded.png)
  add_test(NAME viewer_color_part_pixels COMMAND ${CHECK_COLORS} groups ${colors_dir}/part.png --mode part --count 2)
  add_test(NAME viewer_color_shell_pixels COMMAND ${CHECK_COLORS} groups ${colors_dir}/shell.png --mode shell --count 2)
  add_test(NAME viewer_color_zone_stage_pixels
           COMMAND ${CHECK_COLORS} groups ${colors_dir}/zone_weld.png --mode zone --count 2)
  add_test(NAME viewer_color_part_stage_pixels
           COMMAND ${CHECK_COLORS} groups ${colors_dir}/part_weld.png --mode part --count 2)
  add_test(NAME viewer_color_zone_flipped
           COMMAND ${CHECK_COLORS} groups ${colors_dir}/zone_flipped.png --mode zone --count 3 --runs-expect 1 2)
  add_test(NAME viewer_show_zone_pixels
           COMMAND ${CHECK_SESSION} selection ${colors_dir}/zone_item_0.png --expect-selected 12 --min-pixels 2000)
  add_test(NAME viewer_show_zone_single
           COMMAND ${CHECK_SESSION} selection ${colors_dir}/zone_item_2.png --expect-selected 1 --min-pixels 0)
  set_tests_properties(viewer_color_shaded_pixels viewer_color_part_pixels viewer_color_shell_pixels
                       viewer_color_zone_stage_pixels viewer_color_part_stage_pixels viewer_color_zone_flipped
                       viewer_show_zone_pixels viewer_show_zone_single
                       PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_color_files)
  add_test(NAME viewer_before_after_pixels
           COMMAND ${CHECK_COLORS} before-after ${colors_dir}/gap_before.png ${colors_dir}/gap_after.png --stage gaps)
  set_tests_properties(viewer_before_after_pixels PROPERTIES LABELS gui TIMEOUT 120
                       FIXTURES_REQUIRED viewer_before_after_files)
endif()

# --- A large model (issue 6 §1): a coarse stand-in while the camera turns --------------------
# A generated closed cube of 480 000 facets (above lod_min_facets, draw_data.h). `orbit` turns
# the camera every frame: with the stand-in (the default) fewer than half the facets are drawn,
# with `lod off` all of them; the screenshots at rest draw the whole surface. The frame times
# are printed (`surfmend: orbit: ...`), not asserted.
set(large_dir ${CMAKE_CURRENT_BINARY_DIR}/large_model)
file(MAKE_DIRECTORY ${large_dir})
add_test(NAME viewer_large_model_make
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_fine_cube.py ${large_dir}/fine_cube.stl 200)
set_tests_properties(viewer_large_model_make PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_large_stl)
file(WRITE ${large_dir}/session.txt
"# written by tests/app/CMakeLists.txt
open ${large_dir}/fine_cube.stl
expect-facets 480000
orbit 6 4
screenshot ${large_dir}/coarse.png
lod off
orbit 3 4
screenshot ${large_dir}/full.png
quit
")
add_test(NAME viewer_large_model COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${large_dir}/session.txt)
set_tests_properties(viewer_large_model PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_REQUIRED viewer_large_stl
                     FIXTURES_SETUP viewer_large_files)
if(can_check_pixels)
  add_test(NAME viewer_large_model_coarse
           COMMAND ${CHECK_SESSION} orbit ${large_dir}/coarse.png --facets 480000 --frames 6 --coarse)
  add_test(NAME viewer_large_model_full
           COMMAND ${CHECK_SESSION} orbit ${large_dir}/full.png --facets 480000 --frames 3 --full)
  set_tests_properties(viewer_large_model_coarse viewer_large_model_full
                       PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_large_files)
endif()

# --- Work per frame while meshing and while uploading a large model (issue 6 §1, §6) ----------
# Asserted on work, not on wall time (check_frames.py prints the times). fandisk at h 0.05
# (~55 k triangles, 4 previews): the previews go to GL incrementally (a grown mesh uploads what
# it appended) and are drawn a part per frame on top of the kept picture.
find_program(IMAGEMAGICK_COMPARE compare)
set(CHECK_FRAMES ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_frames.py --convert ${IMAGEMAGICK_CONVERT}
    --compare ${IMAGEMAGICK_COMPARE})
set(FANDISK ${SURFMEND_SHARED_DIR}/data/models/common3d/fandisk.obj)
set(frames_dir ${CMAKE_CURRENT_BINARY_DIR}/frames)
file(MAKE_DIRECTORY ${frames_dir})
if(EXISTS ${FANDISK})
  file(WRITE ${frames_dir}/preview.txt
"# written by tests/app/CMakeLists.txt
open ${FANDISK}
wireframe on
mesh 0.05
screenshot ${frames_dir}/meshed.png
")
  add_test(NAME viewer_preview_frames_session
           COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${frames_dir}/preview.txt --frame-log ${frames_dir}/preview.csv)
  set_tests_properties(viewer_preview_frames_session PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_preview_frames)
  # A held preview drawn a part per frame, then the same drawn whole (--whole-preview): the
  # same picture (the wire's blending order may differ where lines cross).
  foreach(mode parts whole)
    set(flag "")
    if(mode STREQUAL "whole")
      set(flag --whole-preview)
    endif()
    file(WRITE ${frames_dir}/held_${mode}.txt
"# written by tests/app/CMakeLists.txt
open ${FANDISK}
wireframe on
mesh 0.05 pause-at improvement
wait 40
screenshot ${frames_dir}/held_${mode}.png
cancel
")
    add_test(NAME viewer_preview_held_${mode}
             COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${frames_dir}/held_${mode}.txt ${flag})
    set_tests_properties(viewer_preview_held_${mode} PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_preview_frames)
  endforeach()
  if(can_check_pixels AND IMAGEMAGICK_COMPARE)
    add_test(NAME viewer_preview_frames
             COMMAND ${CHECK_FRAMES} preview ${frames_dir}/preview.csv ${frames_dir}/meshed.png.json)
    add_test(NAME viewer_preview_parts_same_picture
             COMMAND ${CHECK_FRAMES} same-view ${frames_dir}/held_parts.png ${frames_dir}/held_whole.png)
    set_tests_properties(viewer_preview_frames viewer_preview_parts_same_picture
                         PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_preview_frames)
  endif()
endif()

# The 480 000-facet cube of viewer_large_model: its arrays (~60 MB) go to GL over several
# frames, none giving GL more than the per-frame budget plus one step, in 15 chunks of 32 768 facets.
file(WRITE ${large_dir}/upload.txt
"# written by tests/app/CMakeLists.txt
open ${large_dir}/fine_cube.stl
expect-facets 480000
screenshot ${large_dir}/uploaded.png
quit
")
add_test(NAME viewer_large_upload_session
         COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${large_dir}/upload.txt --frame-log ${large_dir}/upload.csv)
set_tests_properties(viewer_large_upload_session PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_REQUIRED viewer_large_stl
                     FIXTURES_SETUP viewer_large_upload)
if(can_check_pixels AND IMAGEMAGICK_COMPARE)
  add_test(NAME viewer_large_upload
           COMMAND ${CHECK_FRAMES} upload ${large_dir}/upload.csv ${large_dir}/uploaded.png.json --min-frames 2 --chunks 14)
  set_tests_properties(viewer_large_upload PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_large_upload)
endif()

# --- Session 7: a large model drawn a part per frame at rest; an edit's arrays updated in place --
# The 480 000-facet cube: once uploaded, no frame draws all of it (the stand-in first, then parts
# into a second picture, shown when whole); the picture made in parts is the whole-drawn one.
# Then a flip and a delete: their arrays are updated from the previous ones (update_draw_data)
# and only what changed goes to GL (check_frames.py delta: at most a quarter of the bytes of the
# same edit with --whole-arrays), with the same picture.
set(s7_dir ${CMAKE_CURRENT_BINARY_DIR}/session7)
file(MAKE_DIRECTORY ${s7_dir})
foreach(mode parts whole)
  file(WRITE ${s7_dir}/rest_${mode}.txt
"# written by tests/app/CMakeLists.txt
open ${large_dir}/fine_cube.stl
expect-facets 480000
view iso
wait 400
screenshot ${s7_dir}/rest_${mode}.png
quit
")
  set(flag "")
  if(mode STREQUAL "whole")
    set(flag --whole-preview)
  endif()
  add_test(NAME viewer_doc_parts_${mode}
           COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s7_dir}/rest_${mode}.txt ${flag}
                   --frame-log ${s7_dir}/rest_${mode}.csv)
  set_tests_properties(viewer_doc_parts_${mode} PROPERTIES LABELS gui TIMEOUT 400 FIXTURES_REQUIRED viewer_large_stl
                       FIXTURES_SETUP viewer_doc_parts)
endforeach()
# A delete shifts the facets after the first deleted one (their ids change): near the end here.
set(facets_flip "240000 240001 240002 250000")
set(facets_delete "400000 400001 450000")
foreach(mode update whole)
  foreach(edit flip delete)
    file(WRITE ${s7_dir}/${edit}_${mode}.txt
"# written by tests/app/CMakeLists.txt
open ${large_dir}/fine_cube.stl
view iso
screenshot ${s7_dir}/${edit}_${mode}_before.png
select facets ${facets_${edit}}
${edit}
wait 400
screenshot ${s7_dir}/${edit}_${mode}.png
undo
wait 400
screenshot ${s7_dir}/${edit}_${mode}_undo.png
quit
")
    set(flag "")
    if(mode STREQUAL "whole")
      set(flag --whole-arrays)
    endif()
    add_test(NAME viewer_edit_arrays_${edit}_${mode}
             COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s7_dir}/${edit}_${mode}.txt ${flag})
    set_tests_properties(viewer_edit_arrays_${edit}_${mode} PROPERTIES LABELS gui TIMEOUT 400
                         FIXTURES_REQUIRED viewer_large_stl FIXTURES_SETUP viewer_edit_arrays)
  endforeach()
endforeach()
if(can_check_pixels AND IMAGEMAGICK_COMPARE)
  add_test(NAME viewer_doc_parts
           COMMAND ${CHECK_FRAMES} doc-parts ${s7_dir}/rest_parts.csv ${s7_dir}/rest_parts.png.json --facets 480000)
  add_test(NAME viewer_doc_parts_same_picture
           COMMAND ${CHECK_FRAMES} same-view ${s7_dir}/rest_parts.png ${s7_dir}/rest_whole.png)
  set_tests_properties(viewer_doc_parts viewer_doc_parts_same_picture
                       PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_doc_parts)
  foreach(edit flip delete)
    add_test(NAME viewer_edit_arrays_${edit}
             COMMAND ${CHECK_FRAMES} delta ${s7_dir}/${edit}_update.png.json ${s7_dir}/${edit}_whole.png.json)
    add_test(NAME viewer_edit_arrays_${edit}_same_picture
             COMMAND ${CHECK_FRAMES} same-view ${s7_dir}/${edit}_update.png ${s7_dir}/${edit}_whole.png --parts none)
    # Undo (session 8): a second update upload, a fraction of the whole one, and the picture
    # before the edit again.
    add_test(NAME viewer_undo_arrays_${edit}
             COMMAND ${CHECK_FRAMES} delta ${s7_dir}/${edit}_update_undo.png.json ${s7_dir}/${edit}_whole_undo.png.json
                     --deltas 2)
    add_test(NAME viewer_undo_arrays_${edit}_same_picture
             COMMAND ${CHECK_FRAMES} same-view ${s7_dir}/${edit}_update_undo.png ${s7_dir}/${edit}_update_before.png
                     --parts none --max-fraction 0)
    set_tests_properties(viewer_edit_arrays_${edit} viewer_edit_arrays_${edit}_same_picture
                         viewer_undo_arrays_${edit} viewer_undo_arrays_${edit}_same_picture
                         PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_edit_arrays)
  endforeach()
endif()
# The 480 000-facet cube after `run weld`: the stage's input with its overlay and the zone colours
# are built on a worker (MeshCache, async_prepare_min_facets) and drawn.
file(WRITE ${s7_dir}/worker.txt
"# written by tests/app/CMakeLists.txt
open ${large_dir}/fine_cube.stl
run weld
show-before on
color zone
screenshot ${s7_dir}/worker.png
quit
")
add_test(NAME viewer_worker_arrays_session COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s7_dir}/worker.txt)
set_tests_properties(viewer_worker_arrays_session PROPERTIES LABELS gui TIMEOUT 400 FIXTURES_REQUIRED viewer_large_stl
                     FIXTURES_SETUP viewer_worker_arrays)
if(can_check_pixels)
  add_test(NAME viewer_worker_arrays COMMAND ${CHECK_FRAMES} worker ${s7_dir}/worker.png.json --facets 480000 --groups 1)
  set_tests_properties(viewer_worker_arrays PROPERTIES LABELS gui TIMEOUT 120 FIXTURES_REQUIRED viewer_worker_arrays)
endif()
# Export (issue 6 §8) to PLY, OFF and Gmsh MSH (session 18), read back by the viewer: the same
# closed surface.
file(WRITE ${s7_dir}/export.txt
"# written by tests/app/CMakeLists.txt
open ${EDIT_MODEL}
fill-hole 0
expect-facets 170
expect-closed
export ${s7_dir}/filled.ply
export ${s7_dir}/filled.off
export ${s7_dir}/filled.msh
open ${s7_dir}/filled.ply
expect-facets 170
expect-closed
open ${s7_dir}/filled.off
expect-facets 170
expect-closed
open ${s7_dir}/filled.msh
expect-facets 170
expect-closed
quit
")
add_test(NAME viewer_export_ply_off COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s7_dir}/export.txt)
set_tests_properties(viewer_export_ply_off PROPERTIES LABELS gui TIMEOUT 120)

# --- Session 8 (viewer8): a bent hole filled by the engine's gap filler, drag and drop, recent
# files ----------------------------------------------------------------------------------------
set(s8_dir ${CMAKE_CURRENT_BINARY_DIR}/session8)
file(MAKE_DIRECTORY ${s8_dir})
# The hand-fix session of 55581 (above), then the two facets on a 90-degree edge of the block
# deleted and the hole they leave, which bends round the edge, filled by hand (`fill-hole`): the
# viewer's old ear clipping on the loop's plane filled such holes with facets overlapping the
# surface. (Session 9: the session-8 holes are gone with the new stage output; this one is made.) The engine's gap filler must make
# them (FAIL_REGULAR_EXPRESSION: not the ear-clipping fallback, whose note names it), and the
# result is clean by meshstats, self-intersections included.
file(WRITE ${s8_dir}/bent_fill.txt
"# written by tests/app/CMakeLists.txt
open ${HANDFIX_MODEL}
run aspect
run sticking
run overlap
run gaps
run orient
run weld
expect-facets 258
select facets 1 26 27 28 30 31 32 47 48 49 50 51 52 53 54 55 57 59 61 64 65 66 67 68 69 70 71 73 74 75 76 86 88 90 92 93 94 95 124 126 129 137 142 154 166 171 175 177 179 180 181 182 185 186 187 188 189 214 215 216 217 222 223 233 237 257
delete
expect-facets 192
run gaps
expect-closed
expect-facets 206
select facets 97 183
delete
expect-facets 204
fill-hole 0
expect-closed
export ${s8_dir}/bent_fill.stl
undo
expect-facets 204
redo
expect-closed
quit
")
add_test(NAME viewer_fill_bent_hole COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s8_dir}/bent_fill.txt)
set_tests_properties(viewer_fill_bent_hole PROPERTIES LABELS gui TIMEOUT 300 FIXTURES_SETUP viewer_fill_bent
                     FAIL_REGULAR_EXPRESSION "ear clipping")
if(can_check_pixels AND MESHSTATS_PYTHON)
  add_test(NAME viewer_fill_bent_hole_clean
           COMMAND ${CHECK_SESSION} stats ${s8_dir}/bent_fill.stl --si --expect boundary_edges=0
                   --expect nonmanifold_edges=0 --expect inconsistent_edges=0 --expect duplicate_facets=0
                   --expect degenerate=0 --expect si_pairs=0 --expect components=1)
  set_tests_properties(viewer_fill_bent_hole_clean PROPERTIES LABELS gui TIMEOUT 120
                       FIXTURES_REQUIRED viewer_fill_bent)
endif()

# Drag and drop and recent files (issue 6 §1). `drop PATH` goes through the GLFW drop callback
# (Viewer::on_drop) and the loop's load of a dropped file; `recent N` through the File -> Recent
# files code (Viewer::open_recent). The list is the file SURFMEND_RECENT_FILE names (scripts
# persist nothing without it, so no test writes into a home directory).
set(recent_file ${s8_dir}/recent.txt)
set(RECENT_A ${VIEWER_TEST_MODEL})
set(RECENT_B ${CMAKE_CURRENT_SOURCE_DIR}/open_top_box.stl)
file(WRITE ${s8_dir}/recent_write.txt
"# written by tests/app/CMakeLists.txt
open ${RECENT_A}
expect-facets 3262
drop ${RECENT_B}
expect-facets 10
quit
")
file(WRITE ${s8_dir}/recent_expected.txt "${RECENT_B}\n${RECENT_A}\n")
file(WRITE ${s8_dir}/recent_open.txt
"# written by tests/app/CMakeLists.txt
recent 2
expect-facets 3262
screenshot ${s8_dir}/recent_a.png
recent 2
expect-facets 10
quit
")
add_test(NAME viewer_recent_reset COMMAND ${CMAKE_COMMAND} -E rm -f ${recent_file})
set_tests_properties(viewer_recent_reset PROPERTIES FIXTURES_SETUP viewer_recent_reset)
add_test(NAME viewer_drop_and_recent COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s8_dir}/recent_write.txt)
set_tests_properties(viewer_drop_and_recent PROPERTIES LABELS gui TIMEOUT 120 ENVIRONMENT SURFMEND_RECENT_FILE=${recent_file}
                     FIXTURES_REQUIRED viewer_recent_reset FIXTURES_SETUP viewer_recent_written)
add_test(NAME viewer_recent_persisted COMMAND ${CMAKE_COMMAND} -E compare_files ${recent_file} ${s8_dir}/recent_expected.txt)
set_tests_properties(viewer_recent_persisted PROPERTIES FIXTURES_REQUIRED viewer_recent_written
                     FIXTURES_SETUP viewer_recent_checked)
add_test(NAME viewer_recent_open COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s8_dir}/recent_open.txt)
set_tests_properties(viewer_recent_open PROPERTIES LABELS gui TIMEOUT 120 ENVIRONMENT SURFMEND_RECENT_FILE=${recent_file}
                     FIXTURES_REQUIRED "viewer_recent_written;viewer_recent_checked")
# A dropped file that cannot be read: the reader's one line, exit 2.
file(WRITE ${s8_dir}/drop_bad.txt "open ${RECENT_A}\ndrop ${s8_dir}/no_such_dropped.stl\nquit\n")
add_test(NAME viewer_drop_unreadable
         COMMAND ${EXPECT_EXIT} 2 "^surfmend: .*no_such_dropped\\.stl" ${XVFB} $<TARGET_FILE:surfmend> --script ${s8_dir}/drop_bad.txt)
set_tests_properties(viewer_drop_unreadable PROPERTIES LABELS gui TIMEOUT 120)
# Without SURFMEND_RECENT_FILE a script writes no list, wherever HOME and XDG_CONFIG_HOME point.
add_test(NAME viewer_recent_not_in_scripts
         COMMAND sh -c "rm -rf \"$0/home\" && mkdir -p \"$0/home\" && HOME=\"$0/home\" XDG_CONFIG_HOME=\"$0/home/xdg\" \"$@\" && test ! -e \"$0/home/.config/surfmend/recent.txt\" && test ! -e \"$0/home/xdg/surfmend/recent.txt\""
                 ${s8_dir} ${XVFB} $<TARGET_FILE:surfmend> --script ${s8_dir}/recent_write.txt)
set_tests_properties(viewer_recent_not_in_scripts PROPERTIES LABELS gui TIMEOUT 120)

# --- Session 9 (viewer9): File -> Open through the ImGui browser, clicked by the script's mouse
# ----------------------------------------------------------------------------------------------
# `click ITEM` moves ImGui's mouse onto a widget and clicks it (app/viewer/ui_driver.h): the
# menu, the browser's Up button, its list entries (scrolled to with the wheel) and its Open
# button run their own code, as for a user's clicks. From a corpus model in trimesh/: File ->
# Open (the browser starts in the model's folder), Up, thingi10k/ (111 entries: 88566.stl is
# below the visible part), the file, Open.
set(s9_dir ${CMAKE_CURRENT_BINARY_DIR}/session9)
file(MAKE_DIRECTORY ${s9_dir})
set(CORPUS_DIR ${SURFMEND_SHARED_DIR}/data/models)
set(BROWSE_START ${CORPUS_DIR}/trimesh/octagonal_pocket.stl)
set(BROWSE_MODEL thingi10k/88566.stl)
file(WRITE ${s9_dir}/browse_open.txt
"# written by tests/app/CMakeLists.txt
open ${BROWSE_START}
expect-facets 3262
click File
click File/Open...
screenshot ${s9_dir}/browse_start.png
click browser/Up
click browser/entry/thingi10k
click browser/entry/88566.stl
screenshot ${s9_dir}/browse_chosen.png
click browser/Open
screenshot ${s9_dir}/browse_opened.png
quit
")
add_test(NAME viewer_browse_open COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s9_dir}/browse_open.txt)
set_tests_properties(viewer_browse_open PROPERTIES LABELS gui TIMEOUT 180 FIXTURES_SETUP viewer_browse_open)
if(can_check_pixels)
  add_test(NAME viewer_browse_start
           COMMAND ${CHECK_SESSION} browser ${s9_dir}/browse_start.png --visible --dir-suffix trimesh)
  add_test(NAME viewer_browse_chosen
           COMMAND ${CHECK_SESSION} browser ${s9_dir}/browse_chosen.png --visible --dir-suffix thingi10k
                   --name 88566.stl)
  # The chosen model is the one loaded (its MANIFEST facet count, all drawn) and in the picture.
  add_test(NAME viewer_browse_opened
           COMMAND ${CHECK_SESSION} browser ${s9_dir}/browse_opened.png --closed --manifest ${CORPUS_DIR}/MANIFEST.json
                   --model ${BROWSE_MODEL})
  add_test(NAME viewer_browse_opened_pixels COMMAND ${CHECK_SCREENSHOT} ${s9_dir}/browse_opened.png)
  set_tests_properties(viewer_browse_start viewer_browse_chosen viewer_browse_opened viewer_browse_opened_pixels
                       PROPERTIES LABELS gui TIMEOUT 60 FIXTURES_REQUIRED viewer_browse_open)
endif()
# A file the browser lists (a model extension) that is not a model: chosen and opened through
# the browser, it gives the reader's one-line message naming it (exit 2 in a script), no crash.
# The session starts with no model: the browser opens in the working folder.
file(MAKE_DIRECTORY ${s9_dir}/browse/bad)
file(WRITE ${s9_dir}/browse/bad/not_a_model.stl "this is a text file, not an STL\n")
file(WRITE ${s9_dir}/browse_bad.txt
"# written by tests/app/CMakeLists.txt
click File
click File/Open...
click browser/entry/bad
click browser/entry/not_a_model.stl
click browser/Open
quit
")
add_test(NAME viewer_browse_not_a_model
         COMMAND ${EXPECT_EXIT} 2 "^surfmend: .*bad/not_a_model\\.stl" ${XVFB} $<TARGET_FILE:surfmend> --script ${s9_dir}/browse_bad.txt)
set_tests_properties(viewer_browse_not_a_model PROPERTIES LABELS gui TIMEOUT 120 WORKING_DIRECTORY ${s9_dir}/browse)
# An item that never shows: the click gives up with a message naming it.
file(WRITE ${s9_dir}/browse_missing.txt "click File\nclick File/Open...\nclick browser/entry/no_such_entry.stl\nquit\n")
add_test(NAME viewer_click_missing_item
         COMMAND ${EXPECT_EXIT} 2 "^surfmend: .*browse_missing\\.txt:3: click: no item 'browser/entry/no_such_entry\\.stl'"
                 ${XVFB} $<TARGET_FILE:surfmend> --script ${s9_dir}/browse_missing.txt)
set_tests_properties(viewer_click_missing_item PROPERTIES LABELS gui TIMEOUT 120 WORKING_DIRECTORY ${s9_dir}/browse)
# File -> Export through the browser (issue 6 §8): an entry clicked gives the name, Save writes
# the surface there; Save on the input file asks first, and "Keep it" writes nothing. The
# target starts as a text file each run (viewer_browse_export_reset), so only a real export
# makes it a 10-facet STL; the input must stay byte for byte the model it was copied from.
set(s9_export ${s9_dir}/export)
file(MAKE_DIRECTORY ${s9_export})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/open_top_box.stl ${s9_export}/box.stl COPYONLY)
file(WRITE ${s9_dir}/export_placeholder.txt "not yet exported\n")
file(WRITE ${s9_dir}/browse_export.txt
"# written by tests/app/CMakeLists.txt
open ${s9_export}/box.stl
expect-facets 10
click File
click File/Export...
click browser/entry/target.stl
click browser/Save
click File
click File/Export...
click browser/entry/box.stl
click browser/Save
click browser/Keep it
screenshot ${s9_dir}/browse_export.png
quit
")
add_test(NAME viewer_browse_export_reset
         COMMAND ${CMAKE_COMMAND} -E copy ${s9_dir}/export_placeholder.txt ${s9_export}/target.stl)
set_tests_properties(viewer_browse_export_reset PROPERTIES FIXTURES_SETUP viewer_browse_export_reset)
add_test(NAME viewer_browse_export COMMAND ${XVFB} $<TARGET_FILE:surfmend> --script ${s9_dir}/browse_export.txt)
set_tests_properties(viewer_browse_export PROPERTIES LABELS gui TIMEOUT 180
                     FIXTURES_REQUIRED viewer_browse_export_reset FIXTURES_SETUP viewer_browse_export)
add_test(NAME viewer_browse_export_kept_input
         COMMAND ${CMAKE_COMMAND} -E compare_files ${s9_export}/box.stl ${CMAKE_CURRENT_SOURCE_DIR}/open_top_box.stl)
set_tests_properties(viewer_browse_export_kept_input PROPERTIES LABELS gui FIXTURES_REQUIRED viewer_browse_export)
if(can_check_pixels AND MESHSTATS_PYTHON)
  add_test(NAME viewer_browse_export_written
           COMMAND ${CHECK_SESSION} stats ${s9_export}/target.stl --expect facets=10 --expect boundary_edges=4)
  set_tests_properties(viewer_browse_export_written PROPERTIES LABELS gui TIMEOUT 60
                       FIXTURES_REQUIRED viewer_browse_export)
endif()
