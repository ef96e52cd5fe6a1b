add_executable(repair_tests
  weld_test.cpp
  diagnose_test.cpp
  stages_test.cpp
)
target_link_libraries(repair_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair_tests)

# The whole corpus against MANIFEST.json (reads every model: a few seconds in Release).
add_executable(corpus_tests corpus_test.cpp)
target_link_libraries(corpus_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(corpus_tests PROPERTIES TIMEOUT 900)

# The issue's corpus set, repaired and diagnosed (needs ../shared; about 10 s in Release).
add_executable(repair_corpus_tests repair_corpus_test.cpp)
target_link_libraries(repair_corpus_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair_corpus_tests PROPERTIES TIMEOUT 600)

# The repair branch's developer tool (reads STL with the test-only reader): corpus script, bench.
add_executable(repair_tool repair_tool.cpp)
target_link_libraries(repair_tool PRIVATE test_support surfmend_warnings)

# rediagnose() == diagnose() after each kind of hand edit, on corpus models (branch viewer6).
add_executable(rediagnose_tests rediagnose_test.cpp)
target_link_libraries(rediagnose_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(rediagnose_tests)

# diagnose_written(): what a written file holds, joined by position, self-intersections counted.
add_executable(written_tests written_test.cpp)
target_link_libraries(written_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(written_tests)

# Session 8 fixes on the corpus files they were made for (repair8a).
add_executable(repair8_tests session8_test.cpp)
target_link_libraries(repair8_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair8_tests PROPERTIES TIMEOUT 600)

# fill_loop(): one chosen loop filled by the gaps stage's filler, checked on the whole surface
# (viewer9; generated fixtures and two corpus holes).
add_executable(fill_loop_tests fill_loop_test.cpp)
target_link_libraries(fill_loop_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(fill_loop_tests)

# Session 9 fixes on the corpus files they were made for (repair9a).
add_executable(repair9_tests session9_test.cpp)
target_link_libraries(repair9_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair9_tests PROPERTIES TIMEOUT 600)

# Session 10 fixes (repair10b): double-sided fins in overlap, on fixtures and the corpus file.
add_executable(repair10_tests session10_test.cpp)
target_link_libraries(repair10_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair10_tests PROPERTIES TIMEOUT 600)

# Session 11 (repair11): double-sided sheets keep sides that agree, on a fixture and the corpus file.
add_executable(repair11_tests session11_test.cpp)
target_link_libraries(repair11_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(repair11_tests PROPERTIES TIMEOUT 600)
