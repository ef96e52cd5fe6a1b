add_executable(io_tests
  read_test.cpp
  write_test.cpp
  msh_test.cpp
)
# zlib: the tests build their own gzip and ZIP (3MF) fixtures in memory.
target_link_libraries(io_tests PRIVATE test_support ZLIB::ZLIB Catch2::Catch2WithMain surfmend_warnings)
catch_discover_tests(io_tests)
