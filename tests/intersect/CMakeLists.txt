add_executable(intersect_tests intersections_test.cpp arrangement_test.cpp)
# arrangement_test uses the stage's own exact self-intersection check (src/intersect/)
target_include_directories(intersect_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_tests PRIVATE test_support engine_intersect Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_tests)

# Corpus benchmark and independent checks (a plain executable, not a timed test): the stage on
# one model against CGAL's corefinement union of the same parts, both timed in the same run.
add_executable(intersect_bench intersect_bench.cpp)
target_link_libraries(intersect_bench PRIVATE surfmend::engine CGAL::CGAL surfmend_warnings)

# Diagnosis aid (not a test): what the float32 rounding and the separation leave on one model.
add_executable(intersect_probe intersect_probe.cpp)
target_include_directories(intersect_probe PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_probe PRIVATE surfmend::engine CGAL::CGAL surfmend_warnings)

# Session 7: float32 output of corpus models (second union of the rounded surface; separation
# where a short edge keeps four facets).
add_executable(intersect_rounding_tests rounding_session7_test.cpp)
target_include_directories(intersect_rounding_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_rounding_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_rounding_tests)

# Session 8: the pair test's projection certificate and the grid broad phase against plain
# all-pairs 3D tests (random coplanar-heavy pairs, a folded grid with huge facets, corpus models).
add_executable(intersect_pair_tests pair_test_session8.cpp)
target_include_directories(intersect_pair_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_pair_tests PRIVATE test_support surfmend::engine CGAL::CGAL Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_pair_tests)

# Session 8: open shells re-oriented across their non-manifold edges, then united.
add_executable(intersect_reorient_tests reorient_session8_test.cpp)
target_include_directories(intersect_reorient_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_reorient_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_reorient_tests)

# Session 9: layers glued without their contact face closed before the union.
add_executable(intersect_layers_tests layers_session9_test.cpp)
target_include_directories(intersect_layers_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_layers_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_layers_tests)

# Session 10: dents where solids still touch after the separation's vertex moves; opposite facet
# pairs on touching edges.
add_executable(intersect_separate_tests separate_session10_test.cpp)
target_include_directories(intersect_separate_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_separate_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_separate_tests)

# Session 11: internal walls (leftover contact faces between glued bodies) taken out before the
# union.
add_executable(intersect_walls_tests walls_session11_test.cpp)
target_include_directories(intersect_walls_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_walls_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_walls_tests)

# Session 13: slivers' long edges flipped where the facet across is coplanar (the stage's last pass).
add_executable(intersect_slivers_tests slivers_session13_test.cpp)
target_include_directories(intersect_slivers_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(intersect_slivers_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_slivers_tests)

# Session 16: the union's work bound (a scrambled soup passed through in seconds, the corpus'
# densest assembly still united).
add_executable(intersect_bound_tests bound_session16_test.cpp)
target_link_libraries(intersect_bound_tests PRIVATE test_support surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_bound_tests)
