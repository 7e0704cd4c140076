// The batched triangle kernel, the portable build: no instruction-set flag beyond the target's
// baseline (SSE2's two lanes on x86-64). Selected at run time by triangle_batch.cpp; see
// triangle_batch_kernel.inc.
#define TRIDEM_KERNEL_LANES 2
#define TRIDEM_KERNEL_ENTRY triangle_batch_kernel_scalar
#if defined(__SSE2__)
#include <immintrin.h>
#define TRIDEM_KERNEL_MAX(a, b) _mm_max_pd(a, b)
#define TRIDEM_KERNEL_MIN(a, b) _mm_min_pd(a, b)
#endif
#include "triangle_batch_kernel.inc"
