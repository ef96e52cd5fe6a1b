# surfmend-mesh-bench MODEL.stl H: runs the mesher and prints triangles, seconds per phase,
# triangles/s and shape figures. Not a test; CI never runs it. It reads and writes binary STL
# itself until the engine readers are merged.
add_executable(surfmend-mesh-bench main.cpp)
target_link_libraries(surfmend-mesh-bench PRIVATE engine_core engine_repair engine_mesher surfmend_warnings)
