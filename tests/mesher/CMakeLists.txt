add_executable(mesher_tests
  detect_features_test.cpp
  advancing_front_test.cpp
)
target_link_libraries(mesher_tests PRIVATE surfmend::engine
                      Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_tests PRIVATE
  SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_tests PROPERTIES TIMEOUT 300)
