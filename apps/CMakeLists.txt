find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

# The command-line tool, built as build/tridem.
add_executable(tridem_cli
  tridem/main.cpp
  tridem/mesh_commands.cpp
  tridem/run_command.cpp
  tridem/runner.cpp)
set_target_properties(tridem_cli PROPERTIES OUTPUT_NAME tridem
                                            RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tridem_cli PRIVATE tridem::tridem CLI11::CLI11 fmt::fmt
                                         nlohmann_json::nlohmann_json)
tridem_set_warnings(tridem_cli)
