add_executable(mesher_tests
  detect_features_test.cpp
  advancing_front_test.cpp
)
target_link_libraries(mesher_tests PRIVATE surfmend::engine
                      Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_tests PRIVATE
  SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_tests PROPERTIES TIMEOUT 300)

# Session 8: the narrow rule's own floor below h_min.
add_executable(mesher_size_tests size_session8_test.cpp)
target_link_libraries(mesher_size_tests PRIVATE surfmend::engine Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_size_tests PRIVATE SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_size_tests PROPERTIES TIMEOUT 300)
