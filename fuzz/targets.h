/* Fuzz targets of rebsim: one entry point per reader and parser, shared by the libFuzzer programs
 * (fuzz/libfuzzer.c, `make fuzz`) and by the regression replay (fuzz/replay.c, run by `make test`
 * on tests/fuzz/<target>/), so that an input that once crashed or hung a target stays fixed.
 *
 * Each entry point takes the raw bytes of one input, writes them to a scratch file when the
 * reader takes a path (the readers are exercised exactly as the program calls them), runs the
 * reader or parser with a few option sets, and frees everything. It returns 0; a defect shows as a
 * crash, a sanitizer report, a leak or a hang. Results that must hold for every input (a parsed
 * spec reproduces its own canonical text, generator output is finite) are checked with abort().
 * Not thread-safe (one scratch folder per process).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_FUZZ_TARGETS_H
#define REB_FUZZ_TARGETS_H

#include <stddef.h>
#include <stdint.h>

typedef int (*reb_fuzz_fn)(const uint8_t *data, size_t size);

typedef struct {
    const char *name;  /* audio, raw, text, speed, mat, npy, spec, meta */
    reb_fuzz_fn run;
    int text;          /* 1: a text/JSON format (campaign goal 1 M executions), 0: binary (100 k) */
    const char *what;  /* one line for docs and --list */
} reb_fuzz_target;

/* The targets, terminated by an entry with name NULL. */
extern const reb_fuzz_target reb_fuzz_targets[];

/* The target named name, or NULL. */
const reb_fuzz_target *reb_fuzz_find(const char *name);

#endif
