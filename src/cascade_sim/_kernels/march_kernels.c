/* Compiled inner loops of cascade_sim's exact time march (see march.py and contact.py).
 *
 * cs_scan: the recurrence r_{k+1} = Phi r_k + w_k with Phi block-diagonal (blocks of any
 * size, stored row-major one after the other) and, when G is given, the input projection
 * fused into the step: w_k = G v_k with G (n x m, row-major) and v_k the k-th row of V
 * (time-major, m columns: the held input samples and their increments).  Without G, V
 * holds w_k itself (n columns).  R receives the states r_1 .. r_nt (time-major, n each);
 * r holds r_0 on entry and r_nt on return.
 *
 * Plain C99, no allocation, no global state: the python side owns every array.
 */
#include <stddef.h>

void cs_scan(int n, int nblk, const int *off, const double *phi, const int *poff,
             int m, const double *G, const double *V, int nt, double *r, double *R)
{
    double w[8];
    for (int k = 0; k < nt; ++k) {
        const double *v = V + (size_t)k * (size_t)(G ? m : n);
        const double *x = k ? R + (size_t)(k - 1) * (size_t)n : r;
        double *out = R + (size_t)k * (size_t)n;
        for (int b = 0; b < nblk; ++b) {
            const int i0 = off[b], s = off[b + 1] - off[b];
            const double *P = phi + poff[b];
            /* w for the rows of this block */
            for (int i = 0; i < s && i < 8; ++i) {
                double acc = 0.0;
                if (G) {
                    const double *g = G + (size_t)(i0 + i) * (size_t)m;
                    for (int c = 0; c < m; ++c) acc += g[c] * v[c];
                } else {
                    acc = v[i0 + i];
                }
                w[i] = acc;
            }
            if (s == 1) {
                out[i0] = P[0] * x[i0] + w[0];
            } else if (s == 2) {
                const double a = x[i0], c = x[i0 + 1];
                out[i0] = P[0] * a + P[1] * c + w[0];
                out[i0 + 1] = P[2] * a + P[3] * c + w[1];
            } else {
                for (int i = 0; i < s; ++i) {
                    double acc;
                    if (i < 8) {
                        acc = w[i];
                    } else if (G) {
                        const double *g = G + (size_t)(i0 + i) * (size_t)m;
                        acc = 0.0;
                        for (int c = 0; c < m; ++c) acc += g[c] * v[c];
                    } else {
                        acc = v[i0 + i];
                    }
                    const double *row = P + (size_t)i * (size_t)s;
                    for (int j = 0; j < s; ++j) acc += row[j] * x[i0 + j];
                    out[i0 + i] = acc;
                }
            }
        }
    }
    if (nt > 0)
        for (int i = 0; i < n; ++i) r[i] = R[(size_t)(nt - 1) * (size_t)n + i];
}

/*
 * cs_scan_modal: the same recurrence for a modal form in split layout, the layout that lets
 * the compiler vectorise the step over the modes: coordinates [p_0..p_{n2-1}, q_0..q_{n2-1},
 * s_0..s_{n1-1}] (the two coordinates of each 2x2 block n2 apart, then the 1x1 blocks), Phi
 * as five arrays one after the other, P00 P01 P10 P11 (n2 each) and P (n1), so that
 *
 *     p' = P00 p + P01 q + w_p,   q' = P10 p + P11 q + w_q,   s' = P s + w_s,
 *
 * the same operations in the same order as cs_scan's 2x2 and 1x1 blocks (no FMA contraction:
 * -std=c99 keeps -ffp-contract=off), hence the same numbers.  G, when given, is stored column
 * by column (m x n, Gc[c n + j]), w = sum_c Gc[c] v_c accumulated from 0 in c order as in
 * cs_scan; without G, V holds w itself.  R's rows are ldr apart (ldr >= n: the caller may keep
 * other columns beside the states, e.g. the inputs of the feedthrough).  work: n doubles.
 */
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) && !defined(__clang__) && !defined(CS_NO_CLONES)
/* CS_NO_CLONES: the build's retry where the toolchain or the loader has no target_clones /
 * ifunc (an old GCC, musl); the same numbers, one -O2 version.
 * GCC: vectorised at -O3 (the library's -O2 vectorises only loops of known length; -O3 for
 * the whole file made cs_scan 1.8x slower), one clone per vector width, picked at load */
#define CS_CLONES __attribute__((optimize("O3"), target_clones("avx512f", "avx2", "default")))
#else /* clang vectorises at -O2 */
#define CS_CLONES
#endif

CS_CLONES
void cs_scan_modal(int n2, int n1, const double *restrict phi, int m, const double *restrict Gc,
                   const double *restrict V, int nt, double *restrict r, double *restrict R,
                   int ldr, double *restrict work)
{
    const int n = 2 * n2 + n1;
    const double *P00 = phi, *P01 = phi + n2, *P10 = phi + 2 * n2, *P11 = phi + 3 * n2;
    const double *Ps = phi + 4 * n2;
    for (int k = 0; k < nt; ++k) {
        const double *restrict v = V + (size_t)k * (size_t)(Gc ? m : n);
        const double *restrict x = k ? R + (size_t)(k - 1) * (size_t)ldr : r;
        double *restrict out = R + (size_t)k * (size_t)ldr;
        const double *restrict w = v;
        if (Gc && m == 2) {  /* one input held by FOH (an impact): the projection fused in the step */
            const double v0 = v[0], v1 = v[1];
            const double *restrict g0 = Gc, *restrict g1 = Gc + n;
            for (int i = 0; i < n2; ++i) {
                const double a = x[i], c = x[n2 + i];
                double wp = 0.0, wq = 0.0;
                wp += g0[i] * v0;
                wp += g1[i] * v1;
                wq += g0[n2 + i] * v0;
                wq += g1[n2 + i] * v1;
                out[i] = P00[i] * a + P01[i] * c + wp;
                out[n2 + i] = P10[i] * a + P11[i] * c + wq;
            }
            const int o = 2 * n2;
            for (int i = 0; i < n1; ++i) {
                double ws = 0.0;
                ws += g0[o + i] * v0;
                ws += g1[o + i] * v1;
                out[o + i] = Ps[i] * x[o + i] + ws;
            }
            continue;
        }
        if (Gc) {
            for (int j = 0; j < n; ++j) work[j] = 0.0;
            for (int c = 0; c < m; ++c) {
                const double vc = v[c];
                const double *restrict g = Gc + (size_t)c * (size_t)n;
                for (int j = 0; j < n; ++j) work[j] += g[j] * vc;
            }
            w = work;
        }
        for (int i = 0; i < n2; ++i) {
            const double a = x[i], c = x[n2 + i];
            out[i] = P00[i] * a + P01[i] * c + w[i];
            out[n2 + i] = P10[i] * a + P11[i] * c + w[n2 + i];
        }
        const int o = 2 * n2;
        for (int i = 0; i < n1; ++i) out[o + i] = Ps[i] * x[o + i] + w[o + i];
    }
    if (nt > 0)
        for (int i = 0; i < n; ++i) r[i] = R[(size_t)(nt - 1) * (size_t)ldr + i];
}
