/* rebsim: a generation job, as `rebsim generate` runs it and as bindings call it (Sec. 2).
 *
 * A job joins what one run of the model needs beyond reb_gen_config: the characteristic order
 * from a bearing and a fault kind, the base pulse (built-in SYNTHETIC, a file, or samples),
 * the speed table (a speed file or arrays), a background, and the record of all of it that
 * `rebsim generate` writes as meta.json. The command-line program and the Python package run the
 * same job, so the same parameters give the same signal and the same meta.json, byte for byte.
 *
 * Parameters (reb_genjob_params) are the keys of meta.json's "parameters" object; as JSON text
 * they are read and written by reb_genjob_params_set_json / reb_genjob_params_json. Messages name
 * these keys ("parameters.order: must be a number", "pulse_start_s ... need pulse_file"), so that
 * each program can name its own option for them.
 *
 * meta.json (reb_genjob_meta_json), with no time stamp or host so that the same parameters give
 * the same bytes:
 *   {"rebsim_version", "model", "parameters": {...every key, resolved: the order of a bearing...},
 *    "pulse": {"source": "builtin" | "file" | "array", "synthetic": bool, "label" (synthetic) |
 *              "path" (file), "samples", "length_s", "peak"},
 *    "inputs": {"pulse_file" | "speed_file" | "background_file": {"path", "bytes", "sha256"},
 *               "pulse_array" | "background_array": {"samples", "sha256"},
 *               "speed_array": {"rows", "sha256" of the times followed by the speeds in Hz}},
 *    "summary": {"samples", "impacts", "mean_period_s" (null below two impacts), "mean_shaft_hz"},
 *    "files": {"signal", "marker", "speed", "impacts": the names `rebsim generate` writes}}
 * written by jansson with 2-space indentation and 17 significant digits, plus a final newline.
 *
 * Every function returns REB_OK or a negative REB_E* code with a one-line reb_last_error().
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_GENJOB_H
#define REBSIM_GENJOB_H

#include <stddef.h>

#include "rebsim/io.h"
#include "rebsim/synth.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The largest streaming block of `rebsim generate` in samples (about 300 MB of buffers). */
#define REB_GENJOB_BLOCK_MAX ((size_t)1 << 22)

/* Every parameter of a run (meta.json "parameters"; the key of each field in brackets). Strings
 * are owned by the struct (set them with reb_genjob_params_set_str, free with
 * reb_genjob_params_free); NULL means "not given". */
typedef struct {
    reb_gen_config cfg;       /* the model [fs_hz, duration_s, speed_profile, shaft_hz, fm_amp_hz,
                                 fm_rate_hz, fm_phase_rad, ramp_start_hz, ramp_end_hz, ramp_start_s,
                                 ramp_s, random_min_hz, random_max_hz, random_bw_hz, random_seed,
                                 speed_interp, speed_hold_ends, order, jitter, start_phase, seed,
                                 pulse_mode, amplitude, amp_power, load_zone_depth, cage_mod_depth,
                                 cage_order, amp_scatter, snr_db (null = no noise), noise_seed,
                                 background_gain]; its speed table pointers are ignored (the table
                                 comes from speed_file or from reb_genjob_inputs) */
    char *pulse_file;         /* [pulse_file] base pulse file; NULL = built-in SYNTHETIC pulse */
    double pulse_fs_hz;       /* [pulse_fs_hz] rate of a headerless or one-column pulse; 0 = file's */
    char *pulse_variable;     /* [pulse_variable] .mat variable of the pulse */
    double pulse_start_s;     /* [pulse_start_s] cut region start in s, >= 0 */
    double pulse_length_s;    /* [pulse_length_s] cut region length in s; 0 = to the end */
    int pulse_remove_dc;      /* [pulse_remove_dc] 1 = subtract the pulse's mean */
    char *speed_file;         /* [speed_file] rows (time s, speed), with speed_profile "file" */
    char *speed_unit;         /* [speed_unit] "rpm", "hz" or NULL (= from the file's header) */
    char *bearing;            /* [bearing] catalogue name (reb_bearing_lookup), with fault */
    char *fault;              /* [fault] outer, inner, ball, ball2, cage: the order of the bearing */
    double elements;          /* [elements] geometry instead of a name: > 0 = given, a whole number */
    double element_diameter;  /* [element_diameter] any length unit, as pitch_diameter */
    double pitch_diameter;    /* [pitch_diameter] */
    double contact_angle_deg; /* [contact_angle_deg] in degrees */
    int cage_order_given;     /* 1: cfg.cage_order was given and is not replaced by the bearing's FTF
                                 (not in meta.json; set by set_json for a "cage_order" key) */
    char *background_file;    /* [background_file] recording added times background_gain */
    double background_fs_hz;  /* [background_fs_hz] rate of a headerless or one-column background */
    reb_out_format format;    /* [format] "wav", "f32", "csv", "mat": the files `rebsim generate` writes */
    size_t block;             /* [block] streaming block of `rebsim generate`, 1 .. REB_GENJOB_BLOCK_MAX */
    int plot;                 /* [plot] 1 = `rebsim generate` also draws its figures */
    char *from_inputs;        /* JSON text of the "inputs" object of a meta.json read by
                                 reb_genjob_params_load_meta (checked by reb_genjob_create), or NULL */
} reb_genjob_params;

/* Defaults: reb_gen_config_default() (the paper's case), the built-in pulse, format wav, block
 * 65536, no plot, nothing else given. Does not allocate. */
void reb_genjob_params_init(reb_genjob_params *p);
/* Free the strings p owns and initialise it again. Accepts NULL. */
void reb_genjob_params_free(reb_genjob_params *p);
/* Replace an owned string field by a copy of value (NULL clears it). REB_OK or REB_ENOMEM (field
 * unchanged). */
int reb_genjob_params_set_str(char **field, const char *value);

/* For bindings that do not know the struct's layout: a new initialised params (destroy frees it
 * and its strings; accepts NULL). REB_OK or REB_ENOMEM. */
int reb_genjob_params_create(reb_genjob_params **out);
void reb_genjob_params_destroy(reb_genjob_params *p);

/* Set parameters from JSON text: an object of the keys above, as meta.json's "parameters"
 * (numbers for the double keys; an integer or a decimal string for the seeds; strings or null for
 * the string keys; names for speed_profile, speed_interp, pulse_mode, amplitude, format; null for
 * snr_db = no noise). Keys not present keep their value; a "cage_order" key sets cage_order_given.
 * Returns REB_OK, REB_EFORMAT (not JSON, not an object: jansson's text and line), REB_EINVAL
 * ("parameters.KEY: unknown key" or "parameters.KEY: must be ..."; keys before it are set),
 * REB_ENOMEM. */
int reb_genjob_params_set_json(reb_genjob_params *p, const char *json_text);

/* Reproduce a run: the "parameters" of the meta.json file at path (cage_order_given cleared, as
 * with no option given) and its "inputs" record kept in p->from_inputs, so that reb_genjob_create
 * refuses an input file whose SHA-256 has changed. Returns REB_OK, REB_EIO / REB_EFORMAT
 * ("PATH: jansson's text (line N)"), REB_EINVAL ("PATH: parameters.KEY: ..."), REB_ENOMEM. */
int reb_genjob_params_load_meta(reb_genjob_params *p, const char *path);

/* Forget the recorded input key ("pulse_file", "speed_file", "background_file") of a loaded
 * meta.json: the file was named again and is not compared. REB_OK (also when not recorded) or
 * REB_ENOMEM. */
int reb_genjob_params_forget_input(reb_genjob_params *p, const char *key);

/* p's parameters as a JSON object (the "parameters" of meta.json, unresolved: the order is the
 * bearing's only after reb_genjob_create, see reb_genjob_meta_json), written into buf[cap]
 * NUL-terminated; *len = its length without the NUL (also when it does not fit). Returns REB_OK,
 * REB_ERANGE (cap <= *len: call again with a larger buffer), REB_EINVAL (a string that is not
 * UTF-8, naming the key), REB_ENOMEM. buf may be NULL when cap is 0. */
int reb_genjob_params_json(const reb_genjob_params *p, char *buf, size_t cap, size_t *len);

/* Check every parameter without reading a file: the bearing or geometry and fault (resolved on a
 * copy), the model (reb_gen_config_validate; the speed table is checked by reb_genjob_create),
 * speed_profile "file" without a speed_file is accepted here (the rows may come as arrays),
 * speed_unit "rpm" or "hz", pulse options without pulse_file, block and format ranges, strings
 * that meta.json can hold (UTF-8). REB_OK, REB_EINVAL or REB_ERANGE, naming the key. */
int reb_genjob_params_validate(const reb_genjob_params *p);

/* Samples given by the caller instead of files (all borrowed for reb_genjob_create only, copied).
 * Zero-initialise (or use reb_genjob_inputs_default) and fill what is given. */
typedef struct {
    const double *pulse;        /* base pulse samples (instead of pulse_file / the built-in one) */
    size_t n_pulse;
    double pulse_fs_hz;         /* their rate; 0 = cfg.fs_hz; else resampled to cfg.fs_hz */
    int pulse_synthetic;        /* 1: these are the built-in SYNTHETIC pulse (labelled so in meta) */
    const double *speed_t_s;    /* speed table rows (speed_profile "file", instead of speed_file) */
    const double *speed_hz;     /* shaft speed in Hz at each row */
    size_t speed_n;
    const double *background;   /* background samples (instead of background_file) */
    size_t n_background;
    double background_fs_hz;    /* their rate; 0 = cfg.fs_hz; else resampled to cfg.fs_hz */
} reb_genjob_inputs;

/* All fields zero / NULL. */
reb_genjob_inputs reb_genjob_inputs_default(void);

typedef struct reb_genjob reb_genjob;

/* Prepare a run of p (copied) with in (NULL = none): validate, resolve the bearing's order (and
 * its FTF as cage order unless cage_order_given), record every input file (path, bytes, SHA-256)
 * and array (samples, SHA-256 of its float64 little-endian bytes), compare the files with
 * p->from_inputs, read the speed table, the pulse (resampled to fs_hz with libsamplerate when the
 * rates differ) and the background, and create the generator. Nothing is generated yet.
 * Returns REB_OK or the codes of reb_genjob_params_validate, reb_speed_file_read,
 * reb_signal_read, reb_resample, reb_file_sha256, reb_synth_create and reb_synth_set_background;
 * REB_EINVAL also for a changed input file ("pulse file 'P' has changed since meta.json was
 * written ...: restore it, or give pulse_file again"), for samples given with the file key of
 * the same input, and for speed_profile "file" with neither speed_file nor rows. Messages of
 * the input stage start with "pulse: ", "speed file: " or "background: " and name the rate keys
 * (pulse_fs_hz, background_fs_hz) where a reader asks for a rate. On failure *out is NULL. */
int reb_genjob_create(reb_genjob **out, const reb_genjob_params *p, const reb_genjob_inputs *in);
/* Accepts NULL. */
void reb_genjob_destroy(reb_genjob *j);

/* The resolved parameters (order from the bearing, cage order, speed table pointers set),
 * borrowed for the job's life. */
const reb_genjob_params *reb_genjob_params_of(const reb_genjob *j);
/* The generator (FRF, speed profile, powers), borrowed for the job's life. */
const reb_synth *reb_genjob_synth(const reb_genjob *j);
/* The base pulse at fs_hz as given to the generator, borrowed; *n its samples (n may be NULL). */
const double *reb_genjob_pulse(const reb_genjob *j, size_t *n);
/* 1 when the base pulse is the built-in SYNTHETIC one (at any rate). */
int reb_genjob_pulse_synthetic(const reb_genjob *j);
/* Total samples, reb_synth_length. */
size_t reb_genjob_length(const reb_genjob *j);

/* The next block: reb_synth_next (same arguments, codes and guarantees), counting the impacts and
 * the mean period (finite periods only) for meta.json's summary. */
int reb_genjob_next(reb_genjob *j, double *signal, double *marker, double *speed_hz, size_t n_max,
                    reb_impact *impacts, size_t n_impacts_max, size_t *n_out, size_t *n_impacts_out);

/* Impacts so far; mean period in s of those with a finite period (NAN when none). */
size_t reb_genjob_impacts(const reb_genjob *j);
double reb_genjob_mean_period_s(const reb_genjob *j);

/* meta.json (layout above) of a job whose stream has ended, into buf[cap] NUL-terminated with the
 * final newline; *len its length without the NUL (also when it does not fit). Returns REB_OK,
 * REB_ERANGE (cap <= *len), REB_EINVAL (the stream has not reached the end), REB_ENOMEM. */
int reb_genjob_meta_json(const reb_genjob *j, char *buf, size_t cap, size_t *len);

#ifdef __cplusplus
}
#endif
#endif
