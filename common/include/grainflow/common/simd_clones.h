#pragma once
// GRAINFLOW_SIMD_CLONES before a function definition makes the compiler emit an AVX2 copy
// beside the portable one and pick it at load time on processors that have AVX2 (function
// multiversioning through an ELF ifunc). The portable build stays runnable everywhere; a
// build for the local machine (GRAINFLOW_NATIVE) needs no clones. AVX2 does not bring
// FMA with it, so a clone rounds every operation as the portable copy does: loops
// written with lane-wise vector types give the same bits in either copy.

// ThreadSanitizer runs the ifunc resolvers before it is set up and crashes at load, so
// a TSan build keeps the portable copy only.
#if defined(__SANITIZE_THREAD__)
#define GRAINFLOW_NO_IFUNC 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define GRAINFLOW_NO_IFUNC 1
#endif
#endif

#if defined(__x86_64__) && defined(__ELF__) && !defined(__AVX2__) && \
    !defined(GRAINFLOW_NO_IFUNC) && (defined(__GNUC__) || defined(__clang__))
#define GRAINFLOW_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define GRAINFLOW_SIMD_CLONES
#endif
