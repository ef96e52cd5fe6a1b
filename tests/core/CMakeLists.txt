add_executable(core_tests
  report_test.cpp
  edges_test.cpp
  progress_test.cpp
)
target_link_libraries(core_tests PRIVATE test_support engine_exact Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(core_tests)
