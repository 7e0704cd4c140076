// The batched triangle kernel, AVX-512 F/DQ/VL (8 lanes), compiled with -mavx512f -mavx512dq
// -mavx512vl. Selected at run time by triangle_batch.cpp; see triangle_batch_kernel.inc.
#define TRIDEM_KERNEL_LANES 8
#define TRIDEM_KERNEL_ENTRY triangle_batch_kernel_avx512
#include "triangle_batch_kernel.inc"
