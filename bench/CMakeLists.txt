find_package(benchmark CONFIG REQUIRED)

# Benchmarks are separate executables printing figures (never timed tests).
add_executable(closest_points_bench closest_points_bench.cpp)
target_link_libraries(closest_points_bench PRIVATE tridem::tridem benchmark::benchmark)

# The whole step: granulates (or spheres) settling in a box.
add_executable(settle_bench settle_bench.cpp)
target_link_libraries(settle_bench PRIVATE tridem::tridem)

# The batched exact triangle kernel at every level against the scalar reference.
add_executable(kernel_bench kernel_bench.cpp)
target_link_libraries(kernel_bench PRIVATE tridem::tridem benchmark::benchmark)
