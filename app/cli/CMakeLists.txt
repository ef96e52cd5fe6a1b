find_package(CLI11 REQUIRED)
add_executable(surfmend-cli main.cpp)
target_link_libraries(surfmend-cli PRIVATE surfmend::engine CLI11::CLI11 surfmend_warnings)
