/* rebsim program: every parameter of `rebsim generate`, as options and as meta.json.
 *
 * The same structure is filled from the command line and from a meta.json written earlier
 * (`--from`), so that a run can be reproduced bit for bit.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_GEN_PARAMS_H
#define REB_GEN_PARAMS_H

#include <jansson.h>
#include <stdint.h>

#include "rebsim/rebsim.h"

#define GEN_BLOCK_MAX ((size_t)1 << 22) /* samples per streaming block (about 300 MB of buffers) */

typedef struct {
    reb_gen_config cfg;        /* library configuration (speed table pointers filled later) */
    /* base pulse */
    char *pulse_path;          /* NULL = built-in synthetic pulse */
    double pulse_fs_hz;        /* for headerless/one-column pulse files; 0 = from the file */
    char *pulse_variable;      /* .mat variable */
    double pulse_start_s;      /* cut region start */
    double pulse_length_s;     /* cut region length; 0 = to the end */
    int pulse_remove_dc;
    /* speed file */
    char *speed_path;          /* non-NULL with cfg.speed.kind == REB_SPEED_TABLE */
    char *speed_unit;          /* "rpm", "hz" or NULL (= from the header) */
    /* characteristic order from a bearing, when given */
    char *bearing;             /* catalogue name, or NULL */
    char *fault;               /* fault kind name with bearing or geometry */
    double geom_n, geom_d, geom_D, geom_angle_deg; /* explicit geometry (geom_n > 0 = given) */
    int cage_order_given;      /* --cage-order given: do not replace it by the bearing's FTF */
    /* background */
    char *background_path;
    double background_fs_hz;   /* for a headerless or one-column background file; 0 = from the file */
    /* output */
    char *format;              /* "wav", "f32", "csv", "mat" */
    size_t block;              /* streaming block in samples, 1 .. GEN_BLOCK_MAX */
    int plot;                  /* --plot: the figures are part of the output set (deterministic) */
    /* --from: the "inputs" record of that meta.json (path, bytes, sha256 per input file), minus the
     * inputs named again on the command line; NULL when not reproducing. Owned. */
    json_t *from_inputs;
} gen_params;

/* Names of the enumerated values, indexed by value, NULL-terminated: the same words on the command
 * line and in meta.json. */
extern const char *const gen_speed_names[];  /* reb_speed_kind */
extern const char *const gen_interp_names[]; /* reb_interp */
extern const char *const gen_mode_names[];   /* reb_pulse_mode */
extern const char *const gen_amp_names[];    /* reb_amp_mode */

void gen_params_init(gen_params *p);
void gen_params_free(gen_params *p);
/* Replace a string field (copy). */
void gen_params_set_str(char **field, const char *value);

/* Everything that defines the output, as a JSON object (caller owns the reference). */
json_t *gen_params_to_json(const gen_params *p);
/* Fill p from a meta.json object; 0 or -1 with a message in err (names the key). */
int gen_params_from_json(gen_params *p, const json_t *meta, char *err, size_t err_len);
/* The characteristic order (and the cage order, unless given) from the named bearing or geometry
 * and fault, when one is named: 0, or -1 with a one-line message in err naming the option. */
int gen_params_resolve_order(gen_params *p, char *err, size_t err_len);

#endif
