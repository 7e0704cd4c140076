find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# One executable per test file; tests mirror src/ (STYLE §11).
function(tridem_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tridem::tridem GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE
    TRIDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TRIDEM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

tridem_add_test(math_test math/math_test.cpp)
tridem_add_test(triangle_mesh_test geometry/triangle_mesh_test.cpp)
tridem_add_test(mesh_validation_test geometry/mesh_validation_test.cpp)
tridem_add_test(mass_properties_test geometry/mass_properties_test.cpp)
tridem_add_test(generators_test geometry/generators_test.cpp)
tridem_add_test(closest_points_test geometry/closest_points_test.cpp)
tridem_add_test(triangle_batch_test geometry/triangle_batch_test.cpp)
tridem_add_test(convex_separation_test geometry/convex_separation_test.cpp)
tridem_add_test(mesh_io_test io/mesh_io_test.cpp)
tridem_add_test(mesh_io_fuzz_test io/mesh_io_fuzz_test.cpp)
tridem_add_test(bvh_test collision/bvh_test.cpp)
tridem_add_test(broad_phase_test collision/broad_phase_test.cpp)
tridem_add_test(narrow_phase_test collision/narrow_phase_test.cpp)
tridem_add_test(material_test contact/material_test.cpp)
tridem_add_test(contact_law_test contact/contact_law_test.cpp)
tridem_add_test(integrator_test dynamics/integrator_test.cpp)
find_package(OpenMP REQUIRED)
tridem_add_test(world_test world/world_test.cpp)
tridem_add_test(impact_test world/impact_test.cpp)
tridem_add_test(friction_test world/friction_test.cpp)
tridem_add_test(rest_test world/rest_test.cpp)
tridem_add_test(determinism_test world/determinism_test.cpp OpenMP::OpenMP_CXX)
tridem_add_test(fixed_point_test world/fixed_point_test.cpp)
tridem_add_test(work_shares_test world/work_shares_test.cpp OpenMP::OpenMP_CXX)
tridem_add_test(vtk_writer_test output/vtk_writer_test.cpp)
tridem_add_test(png_renderer_test output/png_renderer_test.cpp)
tridem_add_test(figures_test output/figures_test.cpp PkgConfig::CAIRO)
tridem_add_test(scenario_test scene/scenario_test.cpp)
tridem_add_test(build_world_test scene/build_world_test.cpp)
tridem_add_test(hopper_test scene/hopper_test.cpp)
# The VTK files read back by a real reader (python3-vtk, from Debian).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME output.vtk_read_back
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/output/read_vtk.py
                 $<TARGET_FILE:vtk_writer_test> ${CMAKE_CURRENT_BINARY_DIR}/vtk_read_back)

# The command-line tool, run as a user would.
if(TRIDEM_BUILD_APPS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME cli.mesh_commands
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_mesh_commands.py
                   $<TARGET_FILE:tridem_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  add_test(NAME cli.run_command
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_run_command.py
                   $<TARGET_FILE:tridem_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli_run_work
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.run_command PROPERTIES TIMEOUT 600)
  add_test(NAME cli.study_command
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_study_command.py
                   $<TARGET_FILE:tridem_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli_study_work)
  set_tests_properties(cli.study_command PROPERTIES TIMEOUT 900)
endif()

# An outside CMake project finds the installed library and links tridem::tridem.
add_test(NAME install.find_package_consumer
         COMMAND ${CMAKE_COMMAND}
                 -DTRIDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DTRIDEM_BINARY_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
                 "-DCMAKE_GENERATOR=${CMAKE_GENERATOR}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer_test.cmake)
set_tests_properties(install.find_package_consumer PROPERTIES TIMEOUT 300)

# The sources follow .clang-format (enforced, STYLE §12).
find_program(TRIDEM_CLANG_FORMAT NAMES clang-format clang-format-14 REQUIRED)
add_test(NAME format.clang_format
         COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${TRIDEM_CLANG_FORMAT}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/format_check.cmake)

# Under TRIDEM_SANITIZE the tool's own runs must not fail on fontconfig's process-wide caches.
if(TRIDEM_SANITIZE AND TRIDEM_BUILD_APPS)
  set_tests_properties(cli.mesh_commands cli.run_command cli.study_command PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
tridem_add_test(allocation_test world/allocation_test.cpp)
