add_executable(mesher_tests
  detect_features_test.cpp
  advancing_front_test.cpp
)
target_link_libraries(mesher_tests PRIVATE surfmend::engine
                      Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_tests PRIVATE
  SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_tests PROPERTIES TIMEOUT 300)

# Session 8: the narrow rule's own floor below h_min; the untangle pass.
add_executable(mesher_session8_tests session8_test.cpp)
target_include_directories(mesher_session8_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session8_tests PRIVATE surfmend::engine engine_mesher engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session8_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session8_tests PROPERTIES TIMEOUT 300)

# Session 9: the other patches' triangles in the front and ear tests.
add_executable(mesher_session9_tests session9_test.cpp)
target_include_directories(mesher_session9_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session9_tests PRIVATE surfmend::engine engine_mesher engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session9_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session9_tests PROPERTIES TIMEOUT 300)

# Session 10: features and size on needle backgrounds (strips cut off, boundary wiggles).
add_executable(mesher_session10_features_tests session10_features_test.cpp)
target_link_libraries(mesher_session10_features_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session10_features_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session10_features_tests PROPERTIES TIMEOUT 300)

# Session 11: ears and front triangles over a neighbour patch (ledges narrower than h).
add_executable(mesher_session11_tests session11_test.cpp)
target_include_directories(mesher_session11_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session11_tests PRIVATE surfmend::engine engine_mesher engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session11_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session11_tests PROPERTIES TIMEOUT 300)

# Session 12: the improvement phase's exact crossing guard near the fronts' trouble spots.
add_executable(mesher_session12_tests session12_test.cpp)
target_link_libraries(mesher_session12_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session12_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session12_tests PROPERTIES TIMEOUT 300)

# Session 12: the Hausdorff distance (snapping to background vertices, the crease floor).
add_executable(mesher_session12_hausdorff_tests session12_hausdorff_test.cpp)
target_link_libraries(mesher_session12_hausdorff_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session12_hausdorff_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session12_hausdorff_tests PROPERTIES TIMEOUT 300)

# Session 12: the intersection-safe remesher and the mesher's fallback to it.
add_executable(mesher_remesh_tests remesh_test.cpp)
target_include_directories(mesher_remesh_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_remesh_tests PRIVATE surfmend::engine engine_mesher engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_remesh_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_remesh_tests PROPERTIES TIMEOUT 300)

# Session 13: tips of thin cones become corners.
add_executable(mesher_session13_tests session13_test.cpp)
target_include_directories(mesher_session13_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session13_tests PRIVATE surfmend::engine engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session13_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session13_tests PROPERTIES TIMEOUT 300)

# Session 14: sheets closer than the float32 spacing and the rounding of the mesh to float32.
add_executable(mesher_session14_fold_tests session14_fold_test.cpp)
target_include_directories(mesher_session14_fold_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session14_fold_tests PRIVATE surfmend::engine engine_intersect Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session14_fold_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session14_fold_tests PROPERTIES TIMEOUT 300)

# Session 15: background vertices the mesh cuts off inserted as nodes.
add_executable(mesher_session15_tests session15_test.cpp)
target_link_libraries(mesher_session15_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session15_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session15_tests PROPERTIES TIMEOUT 300)

add_executable(mesher_session16_tests session16_test.cpp)
target_link_libraries(mesher_session16_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session16_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session16_tests PROPERTIES TIMEOUT 300)

# Session 19: long edges split in good triangles; wide creases below the feature angle.
add_executable(mesher_session19_tests session19_test.cpp)
target_link_libraries(mesher_session19_tests PRIVATE surfmend::engine test_support Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session19_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session19_tests PROPERTIES TIMEOUT 300)

add_executable(mesher_session20_tests session20_test.cpp)
target_link_libraries(mesher_session20_tests PRIVATE surfmend::engine test_support Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session20_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session20_tests PROPERTIES TIMEOUT 300)

# Session 21: near contacts (engine/analysis/clearance.h); pinch copies through the float rounding.
add_executable(mesher_session21_tests session21_test.cpp)
target_link_libraries(mesher_session21_tests PRIVATE surfmend::engine test_support Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_session21_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_session21_tests PROPERTIES TIMEOUT 300)

# Session 22: the multi-level grid of the other patches' triangles.
add_executable(mesher_session22_tests session22_test.cpp)
target_include_directories(mesher_session22_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(mesher_session22_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(mesher_session22_tests PROPERTIES TIMEOUT 300)
