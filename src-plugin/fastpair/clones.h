// PERICRACK_CLONES: a kernel function cloned for AVX-512 and AVX2 next to the baseline, the clone
// picked at load time (x86-64; elsewhere the baseline only).
#ifndef PERICRACK_FASTPAIR_CLONES_H
#define PERICRACK_FASTPAIR_CLONES_H

#if defined(__x86_64__) || defined(_M_X64)
#define PERICRACK_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PERICRACK_CLONES
#endif

#endif
