# Built once the readers land (the tests come with them).
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/read_test.cpp")
add_executable(io_tests
  read_test.cpp
  write_test.cpp
)
# zlib: the tests build their own gzip and ZIP (3MF) fixtures in memory.
target_link_libraries(io_tests PRIVATE test_support ZLIB::ZLIB Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(io_tests)
endif()
