add_executable(repair_tests
  weld_test.cpp
  diagnose_test.cpp
)
target_link_libraries(repair_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair_tests)

if(TARGET engine_io)
# The whole corpus against MANIFEST.json (reads every model: a few seconds in Release).
add_executable(corpus_tests corpus_test.cpp)
target_link_libraries(corpus_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(corpus_tests PROPERTIES TIMEOUT 900)
endif()
