// SGP_VECTOR_CLONES: a function whose plain loops the compiler vectorises, compiled on x86-64 for the widest vectors
// the CPU has (AVX-512, AVX2, SSE2), one chosen at load time; on AArch64 the compiler's NEON loops (every arm64 CPU
// has them). The same operations in every clone, so the same results. Internal to the core library.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__)
#define SGP_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SGP_VECTOR_CLONES
#endif
