// The batched triangle kernel, AVX-512 F/DQ/VL (8 lanes), compiled with -mavx512f -mavx512dq
// -mavx512vl. Selected at run time by triangle_batch.cpp; see triangle_batch_kernel.inc.
#define TRIDEM_KERNEL_LANES 8
#define TRIDEM_KERNEL_ENTRY triangle_batch_kernel_avx512
#include <immintrin.h>
#define TRIDEM_KERNEL_MAX(a, b) _mm512_max_pd(a, b)
#define TRIDEM_KERNEL_MIN(a, b) _mm512_min_pd(a, b)
// GCC 12 warns about the deliberately undefined pass-through operand inside _mm512_min_pd.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "triangle_batch_kernel.inc"
#pragma GCC diagnostic pop
