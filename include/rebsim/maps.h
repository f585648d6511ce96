/* rebsim: maps of run-ups and coast-downs: the spectrogram (time x frequency), the rpm-frequency
 * map, the rpm-order map (from the angle-domain signal), the same of the envelope, and order
 * tracks (the amplitude of chosen orders against rpm).
 *
 * Frames. REB_MAP_FREQUENCY: STFT (stft.h) of the record in time, frames of window_s seconds
 * (bin spacing 1 / window_s Hz, or finer with zero_pad), hop (1 - overlap) window_s; each frame
 * gets its centre time and, when a speed is given, its shaft speed: the mean of speed_hz over the
 * frame's samples, in rpm. REB_MAP_ORDER: the record is first resampled to the shaft angle
 * (order.h: markers from the speed, reb_markers_reconstruct order 1, or given markers; cubic
 * time-angle map, cubic-spline interpolation; samples_per_rev angle samples per revolution), then
 * transformed in frames of window_rev revolutions (order bin 1 / window_rev, or finer with
 * zero_pad); a frame's rpm is its revolutions over its duration (the times of its first and last
 * angle samples), its time the time of its centre sample. A constant order is a horizontal line
 * in the order map however the speed changes; in the frequency map it is a line through the
 * origin of the rpm-frequency plane (f = order rpm / 60).
 *
 * Envelope maps (envelope = 1): the envelope of envelope.h (band hp_hz..bp_hi_hz in Hz, fixed in
 * Hz because it selects structural resonances, |analytic signal|, low-pass lp_hz, mean removed)
 * is computed in time first and then mapped like the signal: the envelope spectrogram and the
 * envelope order map, where the impacts of a bearing fault repeat at its characteristic order
 * (BPFO 4.88: a horizontal line at 4.88 and its harmonics in the envelope order map).
 *
 * Scaling: the one-sided amplitude of spectrum.h per frame with the window's coherent gain
 * corrected (a sine of amplitude A on a bin reads A; its RMS is A / sqrt(2)), Hann by default.
 * The resolution bandwidth is enbw x the bin spacing of the unpadded window (Hann: 1.5 / window_s
 * Hz or 1.5 / window_rev orders).
 *
 * MATLAB's rpmfreqmap and rpmordermap (Signal Processing Toolbox) compute the same kind of frames:
 * their `res` argument is the resolution bandwidth (window length = enbw / res), their amplitudes
 * are RMS by default ('Amplitude','rms'; 'peak' matches rebsim's scale) and their columns are the
 * frames, each labelled with its rpm. rebsim returns the frames with their rpm too and, with
 * reb_map_rpm_bins, a map on a uniform rpm grid (the RMS average of the frames falling in each rpm
 * bin), which stays correct when the speed is not monotone. ordertrack's map-based form corresponds
 * to reb_map_track (its Vold-Kalman form is not provided). docs/runup.md compares the two.
 *
 * Memory (allocated in create): the map (frames x bins doubles), one record-length buffer (the
 * envelope, or nothing for a raw frequency map), for ORDER maps the angle-domain signal and its
 * resampler (order.h); execute does not allocate. Deterministic.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_MAPS_H
#define REBSIM_MAPS_H

#include <stddef.h>

#include "rebsim/error.h"
#include "rebsim/spectrum.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    REB_MAP_FREQUENCY = 0, /* frames in time: spectrogram, rpm-frequency map */
    REB_MAP_ORDER          /* frames in shaft angle: rpm-order map */
} reb_map_domain;

typedef struct {
    reb_map_domain domain;
    double fs_hz;          /* sample rate in Hz (finite > 0) */
    size_t n;              /* record length in samples */
    int envelope;          /* 1: map the envelope (envelope.h) instead of the signal; default 0 */
    double hp_hz;          /* envelope band: high-pass in Hz, 0 = none; default 2000 */
    double bp_hi_hz;       /* envelope band: upper edge in Hz, 0 = none; default 0 */
    double lp_hz;          /* envelope low-pass in Hz, 0 = none; default 500 */
    int filter_order;      /* Butterworth order per pass of the envelope filters; default 4 */
    reb_window window;     /* frame window; default REB_WINDOW_HANN */
    double window_s;       /* FREQUENCY: frame length in s (>= 2 samples, <= the record); default 0.1 */
    double window_rev;     /* ORDER: frame length in shaft revolutions (> 0, >= 2 angle samples,
                              <= the angle record); default 8 */
    double overlap;        /* share of a frame overlapping the next, 0 <= overlap < 1; default 0.75 */
    unsigned zero_pad;     /* transform length = zero_pad x frame length, 1..16; default 1 */
    double f_max_hz;       /* FREQUENCY: highest bin kept in Hz; 0 = automatic: lp_hz for an
                              envelope (when set), else fs_hz / 2 */
    double order_max;      /* ORDER: highest order kept; 0 = automatic: lp_hz / (mean shaft speed)
                              for an envelope (when set), else samples_per_rev / 2 */
    size_t samples_per_rev; /* ORDER: angle samples per revolution, >= 4; 0 = automatic: the
                              smallest 2^a 3^b 5^c 7^d at least the longest revolution's sample
                              count (reb_order_auto_spc: never coarser than the time grid, so no
                              aliasing) */
    reb_cancel_fn cancel;  /* cancellation (error.h): polled by execute before each of its steps
                              (envelope, angular resampling, frames); nonzero stops it with
                              REB_ECANCELED (the map then incomplete). NULL (default) = never */
    void *cancel_user;     /* passed to cancel */
} reb_map_config;

/* The defaults above for a map of the given domain of n samples at fs_hz. */
reb_map_config reb_map_config_default(reb_map_domain domain, double fs_hz, size_t n);

typedef struct reb_map reb_map;

/* A map of records of cfg->n samples. speed_hz[n] is the shaft speed in Hz at t = i / fs_hz (>= 0,
 * finite; copied where needed): optional (NULL) for FREQUENCY maps (then frames have no rpm and
 * NaN is reported), required for ORDER maps (markers are reconstructed from it).
 * Returns REB_OK, REB_EINVAL (a field out of range, named in the message; a NaN or negative
 * speed; an ORDER map without a speed, or whose shaft makes fewer than two revolutions or fewer
 * revolutions than one frame), REB_ENOMEM, REB_EINTERNAL (FFTW could not plan). */
int reb_map_create(reb_map **out, const reb_map_config *cfg, const double *speed_hz);

/* An ORDER map from markers t_s[m] (strictly increasing, inside the record), marker_order marker
 * cycles per shaft revolution (1: a once-per-revolution tacho; the characteristic order for
 * pre-generated markers). Same codes. */
int reb_map_create_markers(reb_map **out, const reb_map_config *cfg, const double *t_s, size_t m,
                           double marker_order);

/* Compute the map of x[n] (not modified). Returns REB_OK, REB_EINVAL (a NaN or infinite
 * sample) or REB_ECANCELED (cfg.cancel asked to stop; execute may be called again). Does not
 * allocate. */
int reb_map_execute(reb_map *m, const double *x);

size_t reb_map_frames(const reb_map *m);
size_t reb_map_bins(const reb_map *m);
/* Bin b lies at reb_map_bin0(m) + b * reb_map_bin_step(m): Hz (FREQUENCY) or orders (ORDER). */
double reb_map_bin0(const reb_map *m);
double reb_map_bin_step(const reb_map *m);
/* The map: frames x bins, row-major (value of frame j, bin b at [j * bins + b]); borrowed, valid
 * until the next execute or destroy. */
const double *reb_map_data(const reb_map *m);
/* Frame centre times in s and frame speeds in rpm (NaN without a speed), [frames], borrowed. */
const double *reb_map_frame_time_s(const reb_map *m);
const double *reb_map_frame_rpm(const reb_map *m);
/* Equivalent noise bandwidth of the frame window in bins of the unpadded frame (stft.h). */
double reb_map_enbw(const reb_map *m);
/* ORDER maps: the angle samples per revolution used; 0 for FREQUENCY maps. */
size_t reb_map_samples_per_rev(const reb_map *m);
const reb_map_config *reb_map_config_of(const reb_map *m);

/* The map on a uniform rpm grid: out[r * bins + b] (r < n_rpm) = sqrt(mean of the squared values
 * of the frames whose rpm lies within half a step of rpm_lo + r rpm_step), NaN where no frame does;
 * count[n_rpm] (may be NULL) the frames of each rpm bin. rpm_step > 0, n_rpm >= 1.
 * Returns REB_OK, REB_EINVAL (bad grid; a map without frame speeds). Allocates nothing. */
int reb_map_rpm_bins(const reb_map *m, double rpm_lo, double rpm_step, size_t n_rpm, double *out, size_t *count);

/* Order track: amp[frames] = the amplitude of the component at `order` in each frame,
 *   sqrt(sum of value^2 over the bins within half_width of its position / (enbw zero_pad)),
 * its position being `order` (ORDER maps) or order x the frame's shaft speed in Hz (FREQUENCY maps
 * with a speed): with the main lobe inside the half-width, a sine reads its amplitude wherever it
 * falls between bins (Hann, flat-top: within 0.1 %; the rectangular window leaks a few % beyond
 * any half-width). half_width in bins of the map, 0 = automatic: the window's main lobe plus one
 * bin (2, 3, 6 for none, Hann, flat-top), times zero_pad.
 * A position beyond the last bin gives NaN. Returns REB_OK, REB_EINVAL (order not > 0; a FREQUENCY
 * map without speeds). Allocates nothing. */
int reb_map_track(const reb_map *m, double order, size_t half_width, double *amp);

void reb_map_destroy(reb_map *m); /* accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
