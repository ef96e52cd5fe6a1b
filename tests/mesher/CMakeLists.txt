add_executable(mesher_tests
  detect_features_test.cpp
  advancing_front_test.cpp
)
# Built against the engine stages it needs only (not the readers, which are merged later).
target_link_libraries(mesher_tests PRIVATE engine_core engine_repair engine_mesher
                      Catch2::Catch2WithMain surfmend_warnings)
target_compile_definitions(mesher_tests PRIVATE
  SURFMEND_SHARED_DIR="${SURFMEND_SHARED_DIR}")
catch_discover_tests(mesher_tests PROPERTIES TIMEOUT 300)
