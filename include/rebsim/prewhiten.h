/* rebsim: cepstral pre-whitening (R. B. Randall, N. Sawalhi, "A new method for separating discrete
 * components from a signal", Sound and Vibration 45(5), 2011, 6-9; N. Sawalhi, R. B. Randall,
 * "Signal pre-whitening using cepstrum editing (liftering) to enhance fault detection in rolling
 * element bearings", COMADEM 2011).
 *
 * Setting the whole real cepstrum of x to zero (except quefrency 0) makes its log amplitude
 * spectrum constant and keeps its phase: with X_k the DFT of x[n],
 *     Y_k = X_k / |X_k|   (0 < k < n/2),    Y_0 = 0,  Y_n/2 = 0 (n even),  Y_k = 0 where X_k = 0,
 *     y_i = (1 / sqrt(M)) sum over the full spectrum of Y_k exp(2 pi j i k / n),
 * M the number of non-zero bins of the full (two-sided) spectrum, so that mean(y^2) = 1 exactly
 * (Parseval). Every discrete component (shaft
 * harmonics, gear mesh, electrical lines) and every resonance is flattened to the same level, so
 * what stays salient is what is impulsive: a train of impacts keeps its phase coherence across
 * frequency and shows as impulses in y, whose envelope spectrum then shows the fault lines with the
 * discrete components removed. DC is removed. y is dimensionless (unit mean square). Bins that hold
 * only round-off (a band-limited record's stop band) are raised to the same level as the others:
 * that is the method; band-limit y afterwards (the envelope's band-pass) if needed.
 *
 * Object: create plans the transforms (the analysis chain's real-transform engine: FFTW plans of
 * about sqrt(n) for large even n, docs/analysis.md) and holds one buffer of n + 2 doubles; execute
 * never allocates and may run in several threads on different objects at once. The analysis
 * pipeline (analysis.h, prewhiten = 1) whitens its record the same way, in its own work buffer.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_PREWHITEN_H
#define REBSIM_PREWHITEN_H

#include <stddef.h>

#include "rebsim/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct reb_prewhiten reb_prewhiten;

/* Plan the whitening of records of n samples, 4 <= n <= INT_MAX.
 * Returns REB_OK, REB_EINVAL (n out of range), REB_ENOMEM, REB_EINTERNAL (FFTW could not plan). */
int reb_prewhiten_create(reb_prewhiten **out, size_t n);

/* y[n] = the whitened x[n] (see above); x == y allowed; both owned by the caller.
 * Returns REB_OK, REB_EINVAL (a NaN or infinite sample: its index in the message), REB_ENODATA
 * (x is constant: nothing but DC to whiten). Does not allocate. */
int reb_prewhiten_execute(reb_prewhiten *p, const double *x, double *y);

size_t reb_prewhiten_n(const reb_prewhiten *p);
void reb_prewhiten_destroy(reb_prewhiten *p); /* accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
