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

# The whole step on a scenario file (the hopper matrix of bench/hopper_matrix.sh), the same
# steps from the same saved state on each thread count.
add_executable(hopper_bench hopper_bench.cpp)
target_link_libraries(hopper_bench PRIVATE tridem::tridem)

# Bytes per body: spheres, copies of one shared mesh shape, meshes that are each their own shape.
add_executable(memory_bench memory_bench.cpp)
target_link_libraries(memory_bench PRIVATE tridem::tridem)

# What two threads can give on this machine (compute scaling, cache-line costs between cores).
add_executable(cores_probe cores_probe.cpp)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
target_link_libraries(cores_probe PRIVATE OpenMP::OpenMP_CXX Threads::Threads)

# The benchmarks run once as a user runs them (not a timing): bench/smoke_test.py.
if(TRIDEM_BUILD_TESTS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME bench.smoke
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.py
                   $<TARGET_FILE:hopper_bench> $<TARGET_FILE:memory_bench> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/smoke_work $<TARGET_FILE:cores_probe>)
  set_tests_properties(bench.smoke PROPERTIES TIMEOUT 600)
  if(TRIDEM_SANITIZE)
    set_tests_properties(bench.smoke PROPERTIES ENVIRONMENT "TRIDEM_SANITIZED=1")
  endif()
endif()
