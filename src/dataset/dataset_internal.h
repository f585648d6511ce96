/* Private structures of the dataset module. Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_DATASET_INTERNAL_H
#define REB_DATASET_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/dataset.h"

/* Parameters that a spec may set, in the fixed order in which random values are drawn (the draw
 * order is part of the reproducibility contract: never reorder, only append). */
enum {
    REB__P_FS_HZ = 0,
    REB__P_DURATION_S,
    REB__P_SPEED,
    REB__P_SHAFT_HZ,
    REB__P_FM_AMP_HZ,
    REB__P_FM_RATE_HZ,
    REB__P_FM_PHASE_RAD,
    REB__P_END_HZ,
    REB__P_RANDOM_SPREAD_HZ,
    REB__P_RANDOM_BW_HZ,
    REB__P_ORDER,
    REB__P_JITTER,
    REB__P_START_PHASE,
    REB__P_SNR_DB,
    REB__P_SEVERITY,
    REB__P_AMP_SCATTER,
    REB__P_LOAD_ZONE_DEPTH,
    REB__P_PULSE,
    REB__P_PULSE_MODE,
    REB__P_AMP_MODE,
    REB__P_BACKGROUND_GAIN,
    REB__P_COUNT
};

typedef enum { REB__V_FIXED = 0, REB__V_GRID, REB__V_UNIFORM, REB__V_NORMAL, REB__V_CHOICE } reb__vkind;

/* How one parameter is chosen. Enumerated parameters hold the enum value as a double. */
typedef struct {
    reb__vkind kind;
    double a, b;          /* fixed: a; uniform [a, b]; normal: truncated to [a, b] */
    double mean, std;     /* normal */
    double *values;       /* grid / choice, n values (owned) */
    size_t n;
} reb__pval;

typedef struct {
    char name[32];
    int fault;            /* REB_DS_HEALTHY or reb_fault_kind */
    size_t examples;
    size_t first;         /* global index of its first example */
    size_t grid_points;   /* product of its grid sizes (1 without grids) */
    reb__pval p[REB__P_COUNT];
} reb__class;

typedef struct {
    int builtin;          /* 1: built-in pulse named name; 0: file path */
    char *name;           /* built-in name or resolved file path (owned) */
    double fs_hz;         /* file: rate to resample to (0 = keep the file's) */
} reb__pulse_src;

typedef enum { REB__LAW_LINEAR = 0, REB__LAW_EXPONENTIAL, REB__LAW_STEP } reb__law;

typedef struct {
    double duration_s;    /* total length */
    double block_s;       /* streaming block length */
    double window_s;      /* label window length */
    reb__law law;
    double onset_s;       /* severity 0 before this time */
    double severity_start, severity_end; /* at onset and at the end */
    double *step_t_s, *step_level; size_t n_steps; /* step law */
    double failure_s;     /* the end of life used for the remaining useful life (= duration_s) */
} reb__rtf;

struct reb_dataset_spec {
    uint64_t seed;
    size_t chunk;
    size_t n_classes;
    reb__class *classes;
    size_t count;
    size_t n_pulses;
    reb__pulse_src *pulses;
    int has_background;
    reb__pulse_src background; /* recorded healthy-machine signal (a file) */
    char *canonical;
    int fixed_length;     /* every example has the same n_samples -> 2D /signals */
    size_t n_samples_fixed;
    int is_rtf;
    reb__rtf rtf;         /* with is_rtf: classes[0] holds the parameters of the run */
};

/* Parameter names (spec keys) and names of enumerated values. */
const char *reb__ds_param_name(int p);
const char *reb__ds_speed_name(int kind);
const char *reb__ds_pulse_mode_name(int mode);
const char *reb__ds_amp_mode_name(int mode);
const char *reb__ds_fault_name(int fault);

/* Draw the parameters of local example j of class c with a generator seeded by seed. */
int reb__ds_params_draw(const reb_dataset_spec *spec, size_t c, size_t j, uint64_t seed,
                        reb_ds_params *out);

/* Chunk file name "data-%06zu.h5" into buf. */
void reb__ds_chunk_name(char *buf, size_t len, size_t chunk);

/* Every key of the JSON object obj must be in allowed (NULL-terminated): else REB_EINVAL
 * "spec: PATH.KEY: unknown key" (path "" at the top level). obj is a json_t. */
struct json_t;
int reb__ds_check_keys(const struct json_t *obj, const char *path, const char *const *allowed);

/* Read the whole file path into a new NUL-terminated buffer *text (caller frees with free()); what
 * names the file in the messages ("spec"). Returns REB_OK, REB_EIO (cannot open or read it: message
 * with the path), REB_ENOMEM; *text is NULL on failure. */
int reb__ds_read_file(const char *path, const char *what, char **text);

#endif
