# surfmend-mesh-bench MODEL.stl H: runs the mesher and prints triangles, seconds per phase,
# triangles/s and shape figures. Not a test; CI never runs it.
add_executable(surfmend-mesh-bench main.cpp)
target_link_libraries(surfmend-mesh-bench PRIVATE surfmend::engine surfmend_warnings)
