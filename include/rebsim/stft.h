/* rebsim: short-time Fourier transform (spectrogram) with the one-sided scaling of spectrum.h.
 *
 * Frames: frame j (0 <= j < n_frames) holds the samples x[j hop .. j hop + window_len - 1],
 * multiplied by the window w (DFT-even, spectrum.h) and zero-padded to nfft >= window_len points;
 * n_frames = (n - window_len) / hop + 1 (integer division: samples after the last whole frame are
 * not used). Its time is the centre of the frame, t_j = (j hop + window_len / 2) / fs_hz (the
 * convention of scipy.signal.spectrogram and scipy.signal.stft with boundary=None, padded=False).
 * Bins: k fs_hz / nfft Hz for k = 0 .. nfft / 2; the object keeps the bins k_lo .. k_hi (the
 * range [f_lo_hz, f_hi_hz] of the config), so a map of a long record holds only the band wanted.
 *
 * Scales (X_k = sum_i w_i x_{j hop + i} exp(-2 pi j i k / nfft), FFTW r2c, unnormalised):
 *   REB_STFT_AMPLITUDE: amp = c_k |X_k| / sum_i w_i, c_k = 1 at DC and Nyquist (nfft even), else 2:
 *     a sine of amplitude A on a bin reads A in every frame (the window's coherent gain is
 *     corrected, spectrum.h); RMS amplitude = amp / sqrt(2) for k inside.
 *   REB_STFT_PSD: c_k |X_k|^2 / (fs_hz sum_i w_i^2) in x-unit^2 / Hz (one-sided, the Welch PSD of
 *     spectrum.h for one segment): the sum over the bins times fs_hz / nfft is the mean square of
 *     the windowed frame (Parseval, nfft = window_len).
 * Against scipy (tests/test_stft.c): for the Hann window, scipy.signal.stft(x, fs, 'hann',
 * nperseg=window_len, noverlap=window_len - hop, nfft=nfft, boundary=None, padded=False,
 * detrend=False) returns X_k / sum w (two-sided scaling), so amp = c_k |Zxx|; and
 * scipy.signal.spectrogram(..., scaling='density', mode='psd') equals REB_STFT_PSD.
 *
 * Resolution: bin spacing fs_hz / nfft; the resolution bandwidth (the equivalent noise bandwidth,
 * MATLAB's `res` of rpmfreqmap) is enbw fs_hz / window_len, enbw = window_len sum w^2 / (sum w)^2
 * = 1 (rectangular), 1.5 (Hann), 3.77 (flat-top): reb_stft_enbw().
 *
 * The object follows create / execute / destroy: the FFTW plan (FFTW_ESTIMATE, under the library's
 * planner lock), the window and the transform buffers are made in create; execute never allocates
 * and may run concurrently on different objects.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_STFT_H
#define REBSIM_STFT_H

#include <stddef.h>

#include "rebsim/spectrum.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { REB_STFT_AMPLITUDE = 0, REB_STFT_PSD } reb_stft_scale;

typedef struct {
    double fs_hz;       /* sample rate in Hz (finite > 0) */
    size_t n;           /* record length in samples (>= window_len) */
    size_t window_len;  /* samples per frame, 2 <= window_len <= n and <= INT_MAX */
    size_t hop;         /* samples between frame starts (>= 1); hop < window_len overlaps frames */
    size_t nfft;        /* transform length, window_len <= nfft <= INT_MAX (zero-padding); 0 = window_len */
    reb_window window;  /* default REB_WINDOW_HANN */
    reb_stft_scale scale; /* default REB_STFT_AMPLITUDE */
    double f_lo_hz;     /* lowest bin kept (the first bin at or above it); default 0 */
    double f_hi_hz;     /* highest bin kept (the last at or below it); default fs_hz / 2 (all) */
} reb_stft_config;

/* Hann window of window_len samples, hop = window_len / 4 (75 % overlap; at least 1), nfft =
 * window_len, amplitude scale, every bin. */
reb_stft_config reb_stft_config_default(double fs_hz, size_t n, size_t window_len);

typedef struct reb_stft reb_stft;

/* Returns REB_OK, REB_EINVAL (fs_hz, window_len, hop, nfft out of range, window or scale unknown,
 * n < window_len, f_lo_hz > f_hi_hz or no bin between them, NaN limits), REB_ENOMEM,
 * REB_EINTERNAL (FFTW could not plan). *out is NULL on failure. */
int reb_stft_create(reb_stft **out, const reb_stft_config *cfg);

size_t reb_stft_frames(const reb_stft *s);      /* n_frames */
size_t reb_stft_bins(const reb_stft *s);        /* bins kept per frame: k_hi - k_lo + 1 */
size_t reb_stft_first_bin(const reb_stft *s);   /* k_lo */
double reb_stft_df_hz(const reb_stft *s);       /* fs_hz / nfft */
double reb_stft_f0_hz(const reb_stft *s);       /* k_lo fs_hz / nfft: frequency of the first kept bin */
double reb_stft_time_s(const reb_stft *s, size_t j); /* t_j, the frame centre in s */
double reb_stft_dt_s(const reb_stft *s);        /* hop / fs_hz */
double reb_stft_enbw(const reb_stft *s);        /* equivalent noise bandwidth of the window, bins */
const reb_stft_config *reb_stft_config_of(const reb_stft *s);

/* out[j * bins + b] = the scaled value of bin k_lo + b of frame j, for every frame (row-major,
 * frames x bins: reb_stft_frames() * reb_stft_bins() values, caller-owned). x[n] is not modified.
 * Returns REB_OK, REB_EINVAL (a NaN or infinite sample of a used frame; its index in the message).
 * Does not allocate. */
int reb_stft_execute(reb_stft *s, const double *x, double *out);

/* Frames j0 .. j0 + n_frames - 1 only, into out[n_frames * bins] (for maps of long records in
 * blocks): x is the whole record as for execute. REB_EINVAL also when the range passes the last
 * frame. Does not allocate. */
int reb_stft_execute_frames(reb_stft *s, const double *x, size_t j0, size_t n_frames, double *out);

void reb_stft_destroy(reb_stft *s); /* accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
