/* Real discrete Fourier transforms of the analysis chain, in place, on 2 cores, in little memory.
 * Private, not installed.
 *
 * Conventions as FFTW's r2c / c2r (unnormalised): forward X_k = sum_i x_i exp(-2 pi j i k / n),
 * k = 0 .. n/2; inverse x_i = sum over the full Hermitian spectrum of X_k exp(+2 pi j i k / n), i.e.
 * n times the original record. The buffer holds reb__rfft_buflen(n) = 2 (n/2 + 1) doubles: the real
 * record in its first n, or the spectrum in the engine's layout (reach bins through the functions
 * below, never by index).
 *
 * Why not one FFTW r2c plan and one c2r plan of n: measured on the project machine at n = 23.6 M,
 * each such plan takes 0.7-1.1 s to make and keeps ~8 bytes of twiddle factors per sample, the two
 * do not share them, and a 2-thread FFTW plan is not always bit-identical to the 1-thread one. For
 * a large even n with n/2 = N1 x N2 (both near sqrt(n/2)) the engine runs the n/2-point complex DFT
 * of z_m = x_2m + j x_2m+1 as the four-step algorithm (Bailey 1990): N1 FFTW transforms of length
 * N2 over the columns (strided, in place: FFTW buffers them; columns of more than 4096 points are
 * first gathered into a scratch per worker, where FFTW's buffering is slower), the twiddle factors
 * W^(n1 k2) (applied to each row while it is in cache), N2 transforms of length N1 over the rows,
 * and the O(n) split between the complex and the real spectrum. FFTW does every butterfly; its plans
 * are of length ~sqrt(n) (milliseconds, kilobytes), the twiddles come from two tables of ~sqrt(n)
 * entries (W = hi[e >> s] lo[e & (L-1)], accurate to a few ulp), and the work splits into
 * independent columns and rows: the same result at any thread count, bit for bit, because the
 * decomposition depends on n only. The spectrum then lies "transposed" (X_k with k = k2 + N2 k1 at
 * complex position k1 + N1 k2), which the inverse undoes; no transposition pass is made. Odd n,
 * small n and n/2 without a balanced factorisation use FFTW's r2c / c2r plans of n (natural order).
 *
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_RFFT_INTERNAL_H
#define REB_RFFT_INTERNAL_H

#include <stddef.h>

typedef struct reb__rfft reb__rfft;

/* Doubles of an in-place buffer: 2 (n / 2 + 1). */
size_t reb__rfft_buflen(size_t n);
/* An aligned buffer of reb__rfft_buflen(n) doubles (fftw_malloc; not touched, not zeroed), NULL
 * with the message set when out of memory; free with reb__rfft_buf_free. */
double *reb__rfft_buf_alloc(size_t n);
void reb__rfft_buf_free(double *b);

/* Plan the transforms of length n (2 <= n <= INT_MAX for the FFTW path) for up to `threads`
 * workers. Returns REB_OK, REB_EINVAL, REB_ENOMEM, REB_EINTERNAL. */
int reb__rfft_create(reb__rfft **out, size_t n, unsigned threads);
/* Tests: reb__rfft_create with the four-step's columns gathered (gather = 1) or transformed in place
 * (0) whatever their length; -1 chooses by length, as reb__rfft_create. The same bits either way. */
int reb__rfft_create_path(reb__rfft **out, size_t n, unsigned threads, int gather);
void reb__rfft_destroy(reb__rfft *t);
size_t reb__rfft_n(const reb__rfft *t);
/* 1 when the four-step path is used (then *n1, *n2 its factors, may be NULL). */
int reb__rfft_fourstep(const reb__rfft *t, size_t *n1, size_t *n2);

/* buf: real record -> spectrum (layout above). threads <= the create's. */
void reb__rfft_forward(reb__rfft *t, double *buf, unsigned threads);
/* buf: spectrum -> n x the real record (the spectrum is destroyed). */
void reb__rfft_inverse(reb__rfft *t, double *buf, unsigned threads);
/* Hilbert transform in the spectrum: X_k <- -j X_k for 0 < k < n/2, X_0 and (n even) X_n/2 <- 0. */
void reb__rfft_hilbert(reb__rfft *t, double *buf, unsigned threads);
/* buf: real record x -> n H{x}: forward, reb__rfft_hilbert and inverse, the same bits; the
 * four-step path does the three spectrum passes between them (split, rotation, split) as one. */
void reb__rfft_hilbert_transform(reb__rfft *t, double *buf, unsigned threads);
/* Cepstral pre-whitening in the spectrum (prewhiten.h): X_k <- X_k / |X_k| for 0 < k < n/2 (0 where
 * X_k = 0), X_0 and (n even) X_n/2 <- 0. Returns the number of non-zero bins of the two-sided
 * spectrum (each interior bin twice), M of prewhiten.h. One thread (a pass over the bins). */
size_t reb__rfft_unit(reb__rfft *t, double *buf);
/* amp[k] = c_k |X_k| / sum_w, k = 0 .. n/2, c_k = 1 at DC and (n even) Nyquist, else 2: the
 * one-sided amplitude scaling of spectrum.h. amp (natural order) must not overlap buf. */
void reb__rfft_amplitude(reb__rfft *t, const double *buf, double sum_w, double *amp, unsigned threads);
/* reb__rfft_forward then reb__rfft_amplitude, the same bits; the four-step path with rows of up to
 * 4096 points takes the split straight to the amplitudes (one pass over the spectrum instead of
 * two). buf's contents are then undefined (not the spectrum). */
void reb__rfft_forward_amplitude(reb__rfft *t, double *buf, double sum_w, double *amp, unsigned threads);
/* X_k of the spectrum in buf (0 <= k <= n/2). */
void reb__rfft_bin(const reb__rfft *t, const double *buf, size_t k, double *re, double *im);

#endif
