# libFuzzer targets for the mesh loaders. Configure with
#   CXX=clang++ cmake -B build-fuzz -DTRIDEM_FUZZ=ON -DTRIDEM_SANITIZE=ON
# and run e.g.  build-fuzz/fuzz/mesh_loader_fuzz fuzz/corpus -max_total_time=60
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TRIDEM_FUZZ needs clang (libFuzzer); set CXX=clang++")
endif()
add_executable(mesh_loader_fuzz mesh_loader_fuzz.cpp)
target_compile_options(mesh_loader_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(mesh_loader_fuzz PRIVATE -fsanitize=fuzzer)
target_link_libraries(mesh_loader_fuzz PRIVATE tridem::tridem)
