# Compiler flags shared by every tridem target.
include(GNUInstallDirs)

# Determinism (SPEC §5): no fused multiply-add contraction, so the same source gives the same
# bits whatever the optimiser decides. Applied to every target of this project.
add_compile_options(-ffp-contract=off)

if(TRIDEM_SIMD STREQUAL "avx2")
  add_compile_options(-mavx2 -mfma)
elseif(TRIDEM_SIMD STREQUAL "avx512")
  add_compile_options(-mavx512f -mavx512dq -mavx512vl -mavx2 -mfma)
elseif(TRIDEM_SIMD STREQUAL "native")
  add_compile_options(-march=native)
elseif(NOT TRIDEM_SIMD STREQUAL "none")
  message(FATAL_ERROR "TRIDEM_SIMD must be none, avx2, avx512 or native, not '${TRIDEM_SIMD}'")
endif()

if(TRIDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

function(tridem_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
endfunction()

# libFuzzer needs the code under test instrumented for coverage, not only the harness.
if(TRIDEM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
