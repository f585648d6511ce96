/* rebsim: the analysis of Sec. 3 of Jablonski 2022 as one object (reb_pipeline).
 *
 * One run takes a signal, any subset of speed information (marker sources) and optional ground
 * truth, and computes, in this order:
 *   1. marker sets (Sec. 3.2.1-3.2.3): pre-generated markers (times, or a 0/1 marker array),
 *      markers from a tacho pulse train, markers reconstructed from a shaft speed array at the
 *      shaft rate (Formula 3: sin(2 pi theta)) and the bearing rate (Formula 4: sin(2 pi order
 *      theta)), or exact markers of a constant speed, and the same two reconstructions from the
 *      speed estimated from the signal itself (no tacho: tacholess.h); for each, the speed from
 *      the markers and, with a true speed, the speed and timing errors (Fig. 19);
 *   2. the full-resolution spectrum of the record (Sec. 3.1), the spectral mask of the base pulse
 *      trimmed to the mean impact period with the comparison (Sec. 3.1.1), optionally a Welch
 *      average;
 *   3. optionally the cepstral pre-whitening of the record and the envelope's band chosen by the
 *      fast kurtogram (config.prewhiten, config.band; docs/diagnose.md); the envelope and the
 *      envelope spectrum (Sec. 3.1.2), the fault lines (harmonics, prominence, sharpness), the
 *      strongest line, and optionally the fault-class evidence (config.diagnose);
 *   4. per marker set, angular resampling and the envelope order spectrum (Sec. 3.2.4-3.2.5) with
 *      the sharpness of each fault-order harmonic, and optionally its fault-class evidence.
 * It fills a report (reb_pipeline_report: every number of rebsim analyze's summary.json) and hands
 * out every array as a table with its axis and units (reb_results_table of results.h): streamed to
 * an emit callback as soon as it is computed (the array is freed after the call, so memory stays
 * bounded: e.g. rebsim analyze writes it to a result file there), and/or retained in the object.
 * reb_pipeline_summary_json gives the summary as JSON text, the same for every caller.
 *
 * Decisions the library makes (the defaults every program shares):
 *   - mean shaft speed: the mean of the speed array, else rpm / 60, else the mean of the speed from
 *     the vibration, else from the pre-generated, then the tacho markers:
 *     (m - 1) / (marker order (t_last - t_first)); the fault frequency is
 *     the fault order times it, and the envelope cut-offs become orders by dividing by it;
 *   - samples per cycle (order.spc = 0): reb_order_auto_spc of the markers used;
 *   - sharpness: the share of the energy within +/- sharpness_band_order (0.25) order of h x the
 *     fault order that lies within one bin of the largest bin there (envelope spectrum: the band
 *     is 0.25 x the mean shaft speed around h x the fault frequency, one Hz bin), for h = 1 ..
 *     fault.lines.harmonics (default 5: the smearing of reconstructed markers grows with h and
 *     shows at 3x-5x, Sec. 3.2.5); with it the band's noise floor (its median) and whether the
 *     largest bin is above it (order.h: reb_sharpness_measure). A marker set's fundamental whose
 *     largest bin is not above the floor gets a note: its "peak" is a noise bin, not the line
 *     (the Hz envelope spectrum's only the flag: under a fluctuating speed it is rarely a line). On long records
 *     the sharpness of any line whose phase wanders against the markers falls (order.h: it is
 *     the share within one bin, and bins narrow as 1 / record length);
 *   - mask: period = the mean interval of the true impacts, else 1 / fault frequency; bands found
 *     as the runs of mask bins within floor_db (20 dB) of the mask maximum;
 *   - tacho: threshold (min + max) / 2 and hysteresis (max - min) / 10 of the tacho array;
 *   - FFT-friendly lengths (fft_exact = 0): no transform the chain plans has a prime factor above
 *     7. The time record is trimmed to its first n' samples, n' the largest even 2^a 3^b 5^c 7^d
 *     <= n (at most some 0.5 % of a long record, the tail); each angle-domain record to its first
 *     c' cycles, c' the largest 7-smooth number <= m - 1 (the cycles of m markers), so that it
 *     still spans whole marker cycles (pre-generated markers keep the fault order on a bin). The
 *     report states the lengths, bins and cycles used (samples_used, cycles_used, order_bin) and
 *     every planned length (transforms). A given order.samples_per_cycle or Welch segment must be
 *     7-smooth then. The mask's transform has the length of the mean impact period (round(T fs)
 *     samples: its resolution is the point of Sec. 3.1.1) whatever its factors; it is a few hundred
 *     samples. fft_exact = 1 keeps every sample and cycle (transforms of any length, at FFTW's
 *     speed for them).
 *
 * Memory (the caller's signal aside): one work buffer of 8 (L + 2) bytes and the amplitudes of
 * its spectrum (4 L), L the longest record of the chain (n', or the longest angle-domain record),
 * plus small arrays (markers, checkpoints, a few blocks of scratch per thread). The band-selected
 * record is transformed in place into its Hilbert transform and recomputed block by block to form
 * the envelope (envelope.h); the tables are handed out from this buffer. With retain, the copies
 * are kept in addition. Input arrays other than the signal (speed, tacho, marker array) are
 * needed only in step 1: the input's release callback says when a caller may free them.
 *
 * Threads: every stage runs on up to `threads` threads (transforms, resampling, filter segments,
 * envelope blocks; the marker sets one after the other, each on all threads); the results are
 * the same bits at any thread count. Callbacks (emit, progress, release) are called one at a time
 * from the thread that called reb_pipeline_run, in a fixed order.
 *
 * Errors: every function returns REB_OK or a negative REB_E* code with a one-line message in
 * reb_last_error(); a configuration or input field out of range names the field
 * ("envelope.hp_hz: 12500 Hz is at or above the Nyquist frequency 12500 Hz"), so that a program
 * can name its own option instead. The library never prints.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_ANALYSIS_H
#define REBSIM_ANALYSIS_H

#include <stddef.h>

#include "rebsim/bearing.h"
#include "rebsim/diagnose.h"
#include "rebsim/envelope.h"
#include "rebsim/kurtogram.h"
#include "rebsim/error.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"
#include "rebsim/results.h"
#include "rebsim/spectrum.h"
#include "rebsim/tacholess.h"

#ifdef __cplusplus
extern "C" {
#endif

#define REB_PIPELINE_MAX_BANDS 32

/* Band selection of the envelope (reb_pipeline_config.band.select). */
enum { REB_PIPELINE_BAND_FIXED = 0, REB_PIPELINE_BAND_KURTOGRAM = 1 };

/* Long arrays a run may leave out of its tables (flags of reb_pipeline_config.arrays). */
enum {
    REB_PIPELINE_ENVELOPE = 1 << 0,     /* the envelope time series ("envelope", n' samples) */
    REB_PIPELINE_ORDER_SIGNAL = 1 << 1, /* each angle-domain signal ("order_signal") */
    REB_PIPELINE_MARKER_WAVE = 1 << 2,  /* each reconstructed set's sin(2 pi order theta) ("marker_wave") */
    REB_PIPELINE_ARRAYS_DEFAULT = REB_PIPELINE_ENVELOPE | REB_PIPELINE_ORDER_SIGNAL
};

typedef struct {
    /* sizeof(reb_pipeline_config), set by reb_pipeline_config_default; reb_pipeline_create refuses
     * another value (a program or binding built against another version of this header). */
    size_t struct_size;
    double fs_hz;     /* sample rate of the signal in Hz, > 0 */

    struct {
        reb_window window;    /* window of every spectrum of the chain (signal, envelope, orders);
                                 default REB_WINDOW_NONE (the paper's full-resolution spectra) */
        size_t welch_segment; /* > 0: also the Welch amplitude average of the signal, segments of
                                 this many samples (2 .. n), 50 % overlap, Hann window unless
                                 window says otherwise ("spectrum_welch"); 0 = off (default) */
    } spectrum;

    struct {
        double period_s;      /* mean impact period in s; NaN (default) = the mean interval of the
                                 true impacts, else 1 / fault frequency; > 0 when given */
        reb_band bands[REB_PIPELINE_MAX_BANDS]; /* resonance bands compared, 0 <= lo < hi <= fs/2 */
        size_t n_bands;       /* 0 (default) = found: runs of mask bins within floor_db of the max */
        double floor_db;      /* 0 < floor_db <= 300; default 20 */
    } mask;

    /* Sec. 3.1.2: hp_hz, bp_hi_hz, lp_hz (Hz), order, lp_order, kind, remove_mean of envelope.h;
     * its n, fs_hz and window are set by the pipeline. Default reb_envelope_config_default. */
    reb_envelope_config envelope;

    struct {
        double order;         /* characteristic order (events per shaft revolution), > 0; NaN
                                 (default) = from bearing + kind when has_bearing, else none */
        int has_bearing;      /* 1: the order is that of kind on bearing (then order must be NaN) */
        reb_bearing_geometry bearing;
        reb_fault_kind kind;
        reb_line_config lines; /* harmonics 1..1000, tol_rel in [0, 0.5), tol_bins in [0, 1000],
                                  band_rel in (0, 10]; default reb_line_config_default with
                                  harmonics 5 (envelope lines and every set's fault orders) */
    } fault;

    struct {
        double threshold;     /* trigger level; NaN (default) = (min + max) / 2 of the tacho */
        double hysteresis;    /* re-arm distance >= 0; NaN (default) = (max - min) / 10 */
        int falling;          /* 1: trigger on the falling slope; default 0 */
        unsigned pulses_per_rev; /* >= 1; default 1 */
    } tacho;

    struct {
        size_t samples_per_cycle; /* angle samples per marker cycle, >= 2 (7-smooth unless
                                     fft_exact); 0 (default) = reb_order_auto_spc */
        reb_order_interp interp;  /* default REB_ORDER_CSPLINE */
        reb_angle_map map;        /* default REB_MAP_LINEAR (the paper's) */
        double antialias_hz;      /* low-pass before resampling, 0 (default) = off, < fs/2 */
        int antialias_order;      /* 1..16, default 8 */
        double sharpness_band_order; /* half band of the sharpness measure in orders, (0, 10];
                                        default 0.25 */
        int track;                /* 1 (default): order tracking per marker set; 0: the marker sets
                                     and their speeds only, no angle-domain records */
    } order;

    /* Band selection (docs/diagnose.md). REB_PIPELINE_BAND_FIXED demodulates envelope.hp_hz ..
     * envelope.bp_hi_hz. REB_PIPELINE_BAND_KURTOGRAM demodulates the band the fast kurtogram
     * (kurtogram.h) chooses on the record (the pre-whitened one with prewhiten = 1; its first
     * max_samples): `levels` levels, the criterion (for the envelope-spectrum criterion up to the
     * envelope's lp_hz), among the bands at least min_bw_hz wide with edges in [f_lo_hz, f_hi_hz].
     * The envelope's hp_hz and bp_hi_hz (and the order tracking's) become the band's edges (0 for
     * an edge at DC or at Nyquist); lp_hz and the filter orders stay. The map is the table
     * "kurtogram" (reb_kurtogram_table). */
    struct {
        int select;               /* REB_PIPELINE_BAND_FIXED (default) or REB_PIPELINE_BAND_KURTOGRAM */
        reb_kurtogram_criterion criterion; /* default REB_KURTOGRAM_ENVELOPE_SPECTRUM: Antoni's
                                     kurtosis (REB_KURTOGRAM_KURTOSIS) misses resonances that ring
                                     longer than the time between impacts (kurtogram.h) */
        unsigned levels;          /* 1..16 and within the samples' limit; 0 (default) = 7 or the most
                                     the samples allow */
        double min_bw_hz;         /* >= 0; NaN (default) = 2 x envelope.lp_hz (0 without a low-pass) */
        double f_lo_hz;           /* >= 0; NaN (default) = envelope.lp_hz */
        double f_hi_hz;           /* > f_lo_hz, or 0 = Nyquist; NaN (default) = fs_hz / 2.56 (the
                                     analyser convention for the band below the anti-alias filter) */
        size_t max_samples;       /* samples the kurtogram reads, >= 256; 0 (default) = 2^21 (about
                                     64 bytes each) */
    } band;

    /* Cepstral pre-whitening (prewhiten.h) of the record before the band selection, the envelope
     * and the order tracking (a float32 copy of n' samples); the spectrum, mask and Welch average
     * stay those of the record. 0 (default) or 1. */
    int prewhiten;

    /* Fault-class evidence (diagnose.h) of the envelope spectrum and of each envelope order
     * spectrum, when enable = 1 and the mean shaft speed is known: the four classes of the bearing
     * (diagnose.bearing with has_bearing, else fault.bearing with fault.has_bearing), and the comb
     * of the fault (with a fault order: the class comb of fault.kind on fault.bearing, else its
     * harmonics alone), each with its score. cfg: as reb_diag_config_default; the pipeline sets
     * shaft_rate (the mean shaft speed in Hz; 1 in orders) and, when f_max is 0, f_max = 0.8 x
     * envelope.lp_hz (in orders divided by the mean shaft speed; 0.4 fs_hz without a low-pass). */
    struct {
        int enable;               /* 0 (default) or 1 */
        int has_bearing;          /* 1: the classes of `bearing` (no fault kind needed) */
        reb_bearing_geometry bearing;
        reb_diag_config cfg;
    } diagnose;

    int fft_exact;     /* 0 (default): FFT-friendly lengths (above); 1: every sample and cycle */
    unsigned threads;  /* 0 (default) = every online core; else 1 .. 256 */

    /* Tables: emit(ctx, t) is called for each table when it is computed (t and its arrays valid
     * during the call only); a negative return stops the run with that code. retain = 1 keeps a
     * copy of every table in the object (reb_pipeline_table). arrays: REB_PIPELINE_* flags of the
     * long series to make at all (default REB_PIPELINE_ARRAYS_DEFAULT); the other tables are
     * always made. */
    int (*emit)(void *ctx, const reb_results_table *t);
    void *emit_ctx;
    int retain;
    unsigned arrays;

    /* Progress: called after each stage with the fraction of the work done (0..1, increasing) and
     * the stage's name ("envelope", "order tracking: shaft markers", ...). NULL = none. */
    void (*progress)(void *ctx, double fraction, const char *stage);
    void *progress_ctx;

    /* Cancellation (error.h): cancel(cancel_user) is polled between stages and before each table
     * is emitted (marker sets, record spectrum, envelope, each order set: at most a stage of work,
     * well under a second per minute of a 25 kHz record, between two polls); nonzero stops the run
     * with REB_ECANCELED (message "analysis cancelled ..."), the report empty as after any failure.
     * The object stays usable: the next run is unaffected. NULL (default) = never. */
    reb_cancel_fn cancel;
    void *cancel_user;
} reb_pipeline_config;

/* Defaults for a signal at fs_hz (the values above), struct_size set. */
reb_pipeline_config reb_pipeline_config_default(double fs_hz);

typedef struct {
    size_t struct_size; /* sizeof(reb_pipeline_input), set by reb_pipeline_input_init */

    /* The signal: n >= 4 samples at the configuration's fs_hz, as doubles x or float32 x_f32
     * (exactly one of the two; float32 halves the caller's memory and gives the same results as
     * the same values in double). Finite samples. */
    const double *x;
    const float *x_f32;
    size_t n;
    const char *unit;   /* unit of the signal's values ("g"); NULL = "" (not stated) */

    /* Speed information (any subset; each gives marker sets labelled as noted): */
    const double *marker_times_s; /* "pregenerated": marker times in s, strictly increasing, */
    size_t n_marker_times;        /*   within the record; or */
    const double *marker_array;   /* "pregenerated": [n] 1.0 at each pulse start (>= 0.5 = marker) */
    double marker_order;          /* marker cycles per revolution of those; NaN = the fault order */
    const double *tacho;          /* "tacho": [n] a tacho pulse train (configuration's tacho) */
    const double *speed_hz;       /* "shaft" and (with a fault order) "bearing": [n] shaft speed in
                                     Hz on the signal's grid, markers reconstructed (Formulas 3, 4) */
    double rpm;                   /* "shaft" and "bearing": a constant speed in rev/min, > 0 (not
                                     with speed_hz); NaN = none */
    const reb_tacholess_config *tacholess; /* "vibration_shaft" and (with a fault order)
                                     "vibration_bearing": markers reconstructed (Formulas 3, 4) from
                                     the shaft speed estimated from the signal itself with this
                                     configuration (tacholess.h; its fs_hz and n are the run's, an
                                     order that is not > 0 means the fault order, a NULL cancel
                                     the run's cfg.cancel); its speed is a
                                     table ("tacholess/speed", "tacholess/ridge") and, with a true
                                     speed, compared with it (report.tacholess_*). Memory: the
                                     estimator's own envelope and buffers (about 24 bytes per sample,
                                     plus 8 for a float32 signal's double copy) for the marker step
                                     only. NULL = none */

    /* Ground truth (optional): the true shaft speed [n] in Hz (may be speed_hz itself) for the
     * marker sets' speed errors; true impact times in s for the timing errors of the sets whose
     * marker order is the fault order, and the mask period. */
    const double *true_speed_hz;
    const double *impact_times_s;
    size_t n_impacts;

    /* The base pulse at fs_hz for the spectral mask (Sec. 3.1.1); NULL = no mask. */
    const double *pulse;
    size_t n_pulse;

    /* Called once per input array (speed_hz, tacho, marker_array, true_speed_hz) when the run no
     * longer needs it (after the marker sets), so that a caller may free it. NULL = none. */
    void (*release)(void *ctx, const double *array);
    void *release_ctx;
} reb_pipeline_input;

/* An empty input (every pointer NULL, marker_order and rpm NaN), struct_size set. */
void reb_pipeline_input_init(reb_pipeline_input *in);

/* ---- the report: every number of summary.json (valid until the next run or destroy) ---- */

typedef struct {
    unsigned harmonic;     /* h = 1, 2, ... */
    double nominal;        /* h x the fault frequency (Hz) or order */
    int found;             /* 0: the harmonic lies beyond the spectrum (then the rest is 0) */
    double peak;           /* the largest bin within the search tolerance (line finder) */
    double interpolated;   /* refined by a parabola through the log-amplitudes (line finder) */
    double amplitude;      /* line finder amplitude (envelope), or the sharpness peak's (orders) */
    double prominence;     /* amplitude / median over the prominence band (envelope lines) */
    double sharpness;      /* 0..1, see the header comment; NaN when not measurable */
    double sharpness_peak; /* position of the largest bin within the sharpness band */
    double peak_to_mean;   /* that bin's amplitude / the band's mean amplitude */
    double peak_amplitude; /* that bin's amplitude */
    double noise_floor;    /* lower median amplitude of the flanks beside the band (order.h) */
    double floor_threshold; /* the factor over the floor a noise maximum exceeds with probability 0.01 */
    int above_floor;       /* 1: peak_amplitude >= floor_threshold x noise_floor, a line; 0: the peak is
                              not above the band's noise floor, peak and sharpness describe noise (a
                              note says so for a marker set's fundamental); NaN sharpness gives 0 */
} reb_pipeline_line;

/* Fault-class evidence of one spectrum (diagnose.h). */
typedef struct {
    int done;                /* 1: diagnosed (diagnose.enable and a mean shaft speed) */
    int has_classes;         /* the four classes (a bearing: diagnose's or fault's) */
    reb_diag_report classes; /* scores, threshold -log10(alpha / n_tested), verdict */
    int has_fault_comb;      /* the fault's comb (a fault order) */
    reb_diag_comb fault_comb;
    reb_diag_comb_result fault;
    double fault_threshold;  /* -log10(alpha): the one-comb test */
    int fault_detected;      /* fault.score > fault_threshold */
} reb_pipeline_diagnosis;

typedef enum {
    REB_SET_PREGENERATED = 0, /* "pregenerated" */
    REB_SET_TACHO,            /* "tacho" */
    REB_SET_SHAFT,            /* "shaft": Formula 3, or a constant speed */
    REB_SET_BEARING,          /* "bearing": Formula 4, or a constant speed */
    REB_SET_VIBRATION_SHAFT,  /* "vibration_shaft": Formula 3 on the speed from the vibration */
    REB_SET_VIBRATION_BEARING /* "vibration_bearing": Formula 4 on the speed from the vibration */
} reb_pipeline_set_kind;

typedef struct {
    reb_pipeline_set_kind kind;
    const char *label;       /* "pregenerated", "tacho", "shaft", "bearing", "vibration_shaft",
                                "vibration_bearing" */
    size_t markers;          /* m */
    double marker_order;     /* marker cycles per shaft revolution */
    double mean_shaft_hz;    /* (m - 1) / (marker_order (t_last - t_first)) */
    int has_speed_error;     /* with a true speed: */
    double speed_rms_error_hz, speed_max_error_hz;
    size_t timing_compared;  /* true impacts compared (0: no timing numbers) */
    double timing_mean_error_s, timing_rms_error_s, timing_max_error_s;
    int tracked;             /* order tracking done (needs the mean shaft speed) */
    size_t samples_per_cycle;
    size_t cycles, cycles_used; /* m - 1, and the cycles the angle-domain record spans */
    size_t angle_samples;    /* cycles_used x samples_per_cycle */
    double revolutions;      /* cycles_used / marker_order */
    double order_bin;        /* 1 / revolutions */
    size_t n_fault_orders;   /* harmonics (with a fault order) */
    const reb_pipeline_line *fault_orders;
    const reb_pipeline_diagnosis *diagnosis; /* of the envelope order spectrum (axis in orders);
                                                NULL when not tracked */
} reb_pipeline_set;

typedef struct {
    const char *what;        /* "record", "mask", "welch segment", "angle record: shaft", ... */
    size_t n;                /* transform length */
    size_t factor1, factor2; /* four-step factors of n / 2 (0: one FFTW plan of n) */
} reb_pipeline_transform;

typedef struct {
    double fs_hz;
    size_t samples;          /* n */
    size_t samples_used;     /* n': the time-domain transforms' length */
    double duration_s;       /* n / fs_hz */
    double fault_order;      /* NaN: none */
    double mean_shaft_hz;    /* NaN: no speed information */
    const char *mean_shaft_source; /* "speed", "rpm", "vibration", "pregenerated markers", "tacho
                                      markers", "" */
    double rpm;              /* the input's constant speed, NaN: none */
    double fault_hz;         /* fault_order x mean_shaft_hz, NaN: unknown */
    double bin_hz;           /* fs_hz / n' */
    int has_welch;
    size_t welch_segment, welch_segments;
    double welch_bin_hz;
    struct {
        double hp_hz, bp_hi_hz, lp_hz;
        int filter_order, lp_order, squared;
        int has_strongest;   /* the strongest line between 2 bins and lp_hz (or Nyquist) */
        double strongest_hz, strongest_amplitude;
        size_t n_lines;      /* fault harmonics (with a fault frequency) */
        const reb_pipeline_line *lines;
    } envelope;
    int has_tacholess;       /* the input's tacholess speed was estimated: */
    double tacholess_order;  /*   the order tracked */
    reb_tacholess_report tacholess;
    int tacholess_has_error; /*   with a true speed, its error over the record and over the span
                                  between the first and last STFT frame centres */
    reb_tacholess_error tacholess_error, tacholess_span_error;
    int has_mask;
    double mask_period_s, mask_resolution_hz;
    const char *mask_period_source; /* "impacts", "fault frequency", "given" */
    size_t mask_samples;     /* round(period fs_hz): the pulse's trimmed length */
    /* the dominant resonance as the mask sees it: its largest bin above DC, and the run of bins
     * around it within 10 dB of it (the resonance's extent at the mask's resolution) */
    double mask_peak_hz, mask_peak_lo_hz, mask_peak_hi_hz;
    reb_mask_report mask;
    size_t n_sets;
    const reb_pipeline_set *sets;
    size_t n_transforms;
    const reb_pipeline_transform *transforms;
    size_t n_notes;          /* what was skipped and why, one line each ("order tracking skipped:
                                no speed information (markers, tacho, speed or rpm)") */
    const char *const *notes;
    struct {
        int kurtogram;       /* 1: the band was chosen by the kurtogram (the rest set) */
        reb_kurtogram_criterion criterion;
        unsigned levels;
        size_t samples;      /* samples the kurtogram read */
        double min_bw_hz, f_lo_hz, f_hi_hz; /* the selection limits (f_hi_hz: 0 = Nyquist) */
        reb_kurtogram_band chosen;
    } band;
    int prewhitened;         /* 1: the envelope and order tracking ran on the pre-whitened record */
    reb_pipeline_diagnosis diagnosis; /* of the envelope spectrum (axis in Hz) */
    /* The diagnosis the verdict is read from (docs/diagnose.md; summary.json "diagnosis"), NULL
     * when no spectrum got the four classes: the envelope order spectrum of the tacho markers,
     * else of the pre-generated markers, else of the shaft markers of a speed array, else of the
     * shaft markers of the speed from the vibration (the order axis follows a varying speed; the
     * Hz axis smears its lines), else the envelope spectrum in Hz (a constant rpm, or no marker
     * set tracked). verdict_set: that marker set, NULL for the envelope spectrum. */
    const reb_pipeline_diagnosis *verdict;
    const reb_pipeline_set *verdict_set;
} reb_pipeline_report;

typedef struct reb_pipeline reb_pipeline;

/* Check cfg (every field; the message names the field) and make the object.
 * Returns REB_OK, REB_EINVAL, REB_ENOMEM. */
int reb_pipeline_create(reb_pipeline **out, const reb_pipeline_config *cfg);

/* Run the chain on in (checked: lengths, ranges, finite samples). May be called again with
 * another input; the report and retained tables then describe the last run.
 * Returns REB_OK; REB_EINVAL (an input field out of range, NaN samples, too few markers,
 * inconsistent sources, a fault order with no speed information to turn it into a frequency);
 * REB_ENODATA (no marker in a marker array or tacho); REB_ERANGE (markers outside the record);
 * REB_ENOMEM; REB_EINTERNAL; REB_ECANCELED (cfg.cancel asked to stop); or the code returned by emit.
 * After a failure the report is empty. */
int reb_pipeline_run(reb_pipeline *p, const reb_pipeline_input *in);

/* The numbers of the last successful run (owned by p). Never NULL. */
const reb_pipeline_report *reb_pipeline_report_get(const reb_pipeline *p);

/* Retained tables (cfg.retain): their count, table i (NULL beyond), or the one named (group NULL
 * or "" = top level; NULL when absent). Owned by p, valid until the next run or destroy. */
size_t reb_pipeline_table_count(const reb_pipeline *p);
const reb_results_table *reb_pipeline_table(const reb_pipeline *p, size_t i);
const reb_results_table *reb_pipeline_table_find(const reb_pipeline *p, const char *group, const char *name);

/* The summary of the last run as JSON text (indent 2, 12 significant digits, a final newline):
 * the report's numbers under today's summary.json keys, the sharpness definition in words, the
 * transforms and notes. input_json: NULL, or the text of a JSON object whose members are put
 * first (what the caller knows about its inputs: file names...). *out is freed with reb_free.
 * Returns REB_OK, REB_EINVAL (input_json not an object), REB_ENOMEM. */
int reb_pipeline_summary_json(const reb_pipeline *p, const char *input_json, char **out);

void reb_pipeline_destroy(reb_pipeline *p); /* accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
