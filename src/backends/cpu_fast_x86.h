// The x86-64 intrinsics for the AVX2 and AVX-512 kernel files, included first by each; SGP_X86_SIMD says they
// are there (elsewhere each kernel file compiles to empty stubs).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's AVX-512 conversion intrinsics start from _mm256_undefined_si256(), which -Wmaybe-uninitialized
// reports when they are inlined (a known false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#define SGP_X86_SIMD 1
#endif
