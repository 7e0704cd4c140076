find_package(benchmark CONFIG REQUIRED)

# Benchmarks are separate executables printing figures (never timed tests).
add_executable(closest_points_bench closest_points_bench.cpp)
target_link_libraries(closest_points_bench PRIVATE tridem::tridem benchmark::benchmark)
