find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

# The hopper variants `tridem study symmetry` runs, built into the tool (it runs from any folder)
# and re-embedded whenever a scenario file changes.
set(TRIDEM_STUDY_SCENARIOS
    ${PROJECT_SOURCE_DIR}/scenarios/hopper_spheres.toml
    ${PROJECT_SOURCE_DIR}/scenarios/hopper_spheres_nonuniform.toml
    ${PROJECT_SOURCE_DIR}/scenarios/hopper_granulates.toml
    ${PROJECT_SOURCE_DIR}/scenarios/hopper_granulates_nonuniform.toml)
string(REPLACE ";" "|" TRIDEM_STUDY_SCENARIO_LIST "${TRIDEM_STUDY_SCENARIOS}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/study_scenarios.hpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/study_scenarios.hpp
          -DNAMESPACE=tridem::cli::study_scenarios "-DFILES=${TRIDEM_STUDY_SCENARIO_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${TRIDEM_STUDY_SCENARIOS} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the study's scenario files"
  VERBATIM)

# The command-line tool, built as build/tridem.
add_executable(tridem_cli
  tridem/main.cpp
  tridem/mesh_commands.cpp
  tridem/run_command.cpp
  tridem/runner.cpp
  tridem/study_command.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/study_scenarios.hpp)
set_target_properties(tridem_cli PROPERTIES OUTPUT_NAME tridem
                                            RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tridem_cli PRIVATE tridem::tridem CLI11::CLI11 fmt::fmt
                                         nlohmann_json::nlohmann_json)
target_include_directories(tridem_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
tridem_set_warnings(tridem_cli)
