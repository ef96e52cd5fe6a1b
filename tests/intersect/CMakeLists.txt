add_executable(intersect_tests intersections_test.cpp)
target_link_libraries(intersect_tests PRIVATE test_support Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(intersect_tests)

# Corpus benchmark and independent checks (a plain executable, not a timed test): the stage on
# one model against CGAL's corefinement union of the same parts, both timed in the same run.
add_executable(intersect_bench intersect_bench.cpp)
target_link_libraries(intersect_bench PRIVATE surfmend::engine CGAL::CGAL surfmend_warnings)
