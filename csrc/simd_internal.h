/* simd_internal.h - how the hot loops are compiled; core-internal. */
#ifndef PK_SIMD_INTERNAL_H
#define PK_SIMD_INTERNAL_H

/* Hot loops are compiled twice, for AVX2 and for the baseline,
 * and picked at load time (ifunc). Both give the same bits: the build keeps
 * floating-point contraction off (-std=c99 / -ffp-contract=off), and the
 * SIMD loops do each disk's and pair's arithmetic in the scalar order. */
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && defined(__has_attribute)
#if __has_attribute(target_clones) && !defined(PK_NO_CLONES)
#define PK_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef PK_SIMD_CLONES
#define PK_SIMD_CLONES
#endif

#endif
