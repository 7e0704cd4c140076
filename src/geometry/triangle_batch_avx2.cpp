// The batched triangle kernel, AVX2 (4 lanes), compiled with -mavx2 -mfma (no contraction:
// -ffp-contract=off). Selected at run time by triangle_batch.cpp; see triangle_batch_kernel.inc.
#define TRIDEM_KERNEL_LANES 4
#define TRIDEM_KERNEL_ENTRY triangle_batch_kernel_avx2
#include <immintrin.h>
#define TRIDEM_KERNEL_MAX(a, b) _mm256_max_pd(a, b)
#define TRIDEM_KERNEL_MIN(a, b) _mm256_min_pd(a, b)
#include "triangle_batch_kernel.inc"
