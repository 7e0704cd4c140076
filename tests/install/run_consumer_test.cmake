# Installs the built tridem into a scratch prefix, then configures, builds and runs a tiny outside
# project that uses find_package(tridem CONFIG REQUIRED) and links tridem::tridem.
# Run as: cmake -DTRIDEM_SOURCE_DIR=.. -DTRIDEM_BINARY_DIR=.. -DWORK_DIR=.. -P run_consumer_test.cmake
foreach(var TRIDEM_SOURCE_DIR TRIDEM_BINARY_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "${var} is not set")
  endif()
endforeach()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGV}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()

run(${CMAKE_COMMAND} --install ${TRIDEM_BINARY_DIR} --prefix ${prefix})
if(NOT EXISTS ${prefix}/include/tridem/tridem.hpp)
  message(FATAL_ERROR "headers not installed")
endif()
set(generator_args)
if(CMAKE_GENERATOR)
  set(generator_args -G ${CMAKE_GENERATOR})
endif()
run(${CMAKE_COMMAND} -S ${TRIDEM_SOURCE_DIR}/tests/install/consumer -B ${WORK_DIR}/build
    ${generator_args} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
