# Compiler flags shared by every tridem target.
include(GNUInstallDirs)

# Determinism (SPEC §5): no fused multiply-add contraction, so the same source gives the same
# bits whatever the optimiser decides. Applied to every target of this project.
add_compile_options(-ffp-contract=off)

# Copies and zeroing of up to 512 bytes (a patch, a contact, a contact element) as unrolled
# moves, larger ones through the C library: GCC's generic tuning emits `rep movs` / `rep stos`
# for such structs, whose start-up cost (tens of cycles) was ~5-10 % of the peers' sphere
# hopper step (docs/performance.md). Memory moves only: the same bits.
include(CheckCXXCompilerFlag)
set(TRIDEM_STRINGOP_FLAGS -mmemcpy-strategy=unrolled_loop:512:noalign,libcall:-1:noalign
                          -mmemset-strategy=unrolled_loop:512:noalign,libcall:-1:noalign)
check_cxx_compiler_flag("${TRIDEM_STRINGOP_FLAGS}" TRIDEM_HAS_STRINGOP_STRATEGY)
if(TRIDEM_HAS_STRINGOP_STRATEGY)
  add_compile_options(${TRIDEM_STRINGOP_FLAGS})
endif()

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
