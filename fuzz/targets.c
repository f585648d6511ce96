/* Fuzz targets: the readers and parsers of rebsim, each driven as the program drives it
 * (see targets.h). SPDX-License-Identifier: GPL-3.0-or-later */
#include "targets.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "dataset/dataset_internal.h"
#include "rebsim/dataset.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/rebsim.h"

/* The most samples a target generates for one input ("a short generation"). */
#define FUZZ_GEN_SAMPLES 16384
/* The most samples a reader's output may be resampled to (libsamplerate is slow per sample). */
#define FUZZ_RESAMPLE_MAX 20000

/* ---- scratch files: one folder per process, removed at exit */

static char scratch_dir[4096];
static const char *const scratch_names[] = {"in.wav", "in.f32", "in.f64", "in.csv", "in.mat", "in.npy", NULL};

static void scratch_cleanup(void)
{
    char p[4200];
    for (size_t i = 0; scratch_names[i]; i++) {
        snprintf(p, sizeof p, "%s/%s", scratch_dir, scratch_names[i]);
        unlink(p);
    }
    rmdir(scratch_dir);
}

static const char *scratch_folder(void)
{
    if (!scratch_dir[0]) {
        /* memory-backed when there: a file is written for every input */
        const char *t = getenv("REB_FUZZ_TMP");
        if (!t || !*t) t = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR");
        snprintf(scratch_dir, sizeof scratch_dir, "%s/rebsim-fuzz-XXXXXX", t && *t ? t : "/tmp");
        if (!mkdtemp(scratch_dir)) {
            perror("rebsim fuzz: mkdtemp");
            abort();
        }
        atexit(scratch_cleanup);
    }
    return scratch_dir;
}

/* The input as the file `name` (one of scratch_names) in the scratch folder; its path (static). */
static const char *scratch_file(const uint8_t *data, size_t size, const char *name)
{
    static char path[4200];
    snprintf(path, sizeof path, "%s/%s", scratch_folder(), name);
    FILE *f = fopen(path, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror("rebsim fuzz: scratch file");
        abort();
    }
    return path;
}

/* A NUL-terminated copy of the input (text parsers); caller frees. */
static char *text_copy(const uint8_t *data, size_t size)
{
    char *t = malloc(size + 1);
    if (!t) abort();
    memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

/* What every successful read promises: samples, a finite rate > 0, every sample finite. */
static void read_checked(const char *path, const reb_read_options *o, size_t *n, double *fs)
{
    reb_signal s;
    if (n) *n = 0;
    if (reb_signal_read(&s, path, o) != REB_OK) return;
    if (s.n == 0 || !(s.fs_hz > 0) || !isfinite(s.fs_hz)) abort();
    for (size_t i = 0; i < s.n; i++)
        if (!isfinite(s.x[i])) abort();
    if (n) *n = s.n;
    if (fs) *fs = s.fs_hz;
    reb_signal_free(&s);
}

/* Which of the extra option sets an input runs with: a hash of its bytes, so that an input always
 * takes the same path (libFuzzer's coverage feedback stays stable) and one run stays cheap. */
static unsigned pick_of(const uint8_t *data, size_t size)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < size && i < 256; i++) h = (h ^ data[i]) * 16777619u;
    return (unsigned)((h ^ (uint32_t)size) % 3u);
}

/* The option sets a signal reader is run with: as read, and one of a cut, DC removal on another
 * channel, resampling as `rebsim generate --pulse` does (when the result stays small). */
static void read_variants(const char *path, reb_file_kind kind, double fs_hz, unsigned pick)
{
    reb_read_options o = reb_read_options_default();
    o.kind = kind;
    o.fs_hz = fs_hz;
    size_t n = 0;
    double fs = 0;
    read_checked(path, &o, &n, &fs);
    reb_read_options c = o;
    if (pick == 0) {
        c.start_s = 1e-3;
        c.length_s = 2e-3;
    } else if (pick == 1) {
        c.remove_dc = 1;
        c.channel = 1;
        read_checked(path, &c, NULL, NULL);
        c.channel = 0;
    } else {
        if (!(n > 0 && fs > 0 && (double)n * 22050.0 / fs <= FUZZ_RESAMPLE_MAX)) return;
        c.resample_to_hz = 22050.0;
    }
    read_checked(path, &c, NULL, NULL);
}

/* ---- a short generation through the streaming synthesiser */

/* The built-in pulse at fs, computed once per rate (it costs a few ms). */
static const double *builtin_pulse(double fs_hz, size_t *n)
{
    static double *x = NULL, at_fs = 0;
    static size_t nx = 0;
    if (x && at_fs == fs_hz) {
        *n = nx;
        return x;
    }
    free(x);
    x = NULL;
    if (reb_pulse_builtin(fs_hz, &x, &nx) != REB_OK) return NULL;
    at_fs = fs_hz;
    *n = nx;
    return x;
}

/* Validate cfg (shortened to FUZZ_GEN_SAMPLES) and stream it in blocks of at most block samples;
 * every output sample must be finite. */
static void short_generation(reb_gen_config cfg, size_t block)
{
    if (reb_gen_config_validate(&cfg) != REB_OK) return;
    if (cfg.duration_s * cfg.fs_hz > FUZZ_GEN_SAMPLES) {
        cfg.duration_s = FUZZ_GEN_SAMPLES / cfg.fs_hz;
        if (reb_gen_config_validate(&cfg) != REB_OK) return;
    }
    size_t np = 0;
    const double *pulse = builtin_pulse(cfg.fs_hz, &np);
    if (!pulse) return;
    reb_synth *s = NULL;
    if (reb_synth_create(&s, &cfg, pulse, np) != REB_OK) return;
    if (block > 4096) block = 4096;
    if (block < 1) block = 1;
    double *y = malloc(block * sizeof *y), *m = malloc(block * sizeof *m), *v = malloc(block * sizeof *v);
    reb_impact *imp = malloc(block * sizeof *imp);
    if (!y || !m || !v || !imp) abort();
    for (size_t total = 0;;) {
        size_t got = 0, ni = 0;
        if (reb_synth_next(s, y, m, v, block, imp, block, &got, &ni) != REB_OK || got == 0) break;
        for (size_t i = 0; i < got; i++)
            if (!isfinite(y[i]) || !isfinite(m[i]) || !isfinite(v[i]) || v[i] < 0) abort();
        total += got;
        if (total > FUZZ_GEN_SAMPLES) abort(); /* the stream holds round(duration * fs) samples */
    }
    free(y);
    free(m);
    free(v);
    free(imp);
    reb_synth_destroy(s);
}

/* ---- the targets */

/* Any audio file libsndfile reads (WAV, AIFF, FLAC, CAF, ...: libsndfile finds the format from the
 * content), as `--pulse`, `--background` and `rebsim analyze` read it. */
static int fuzz_audio(const uint8_t *data, size_t size)
{
    read_variants(scratch_file(data, size, "in.wav"), REB_FILE_SNDFILE, 0, pick_of(data, size));
    return 0;
}

/* Headerless little-endian float32 and float64 (the same bytes as both). */
static int fuzz_raw(const uint8_t *data, size_t size)
{
    const unsigned pick = pick_of(data, size);
    read_variants(scratch_file(data, size, "in.f32"), REB_FILE_F32, 1000.0, pick);
    read_variants(scratch_file(data, size, "in.f64"), REB_FILE_F64, 1000.0, pick);
    return 0;
}

/* Text tables: reb_table_read, and signals from them (time column or --fs, named column). */
static int fuzz_text(const uint8_t *data, size_t size)
{
    const char *path = scratch_file(data, size, "in.csv");
    reb_table t;
    if (reb_table_read(&t, path) == REB_OK) {
        if (t.n_rows == 0 || t.n_cols == 0 || !t.data || !t.line) abort();
        for (size_t r = 1; r < t.n_rows; r++)
            if (t.line[r] <= t.line[r - 1]) abort();
        if (t.names) (void)reb_table_column(&t, t.names[t.n_cols - 1]);
        reb_table_free(&t);
    }
    const unsigned pick = pick_of(data, size);
    read_variants(path, REB_FILE_TEXT, 0, pick);
    read_variants(path, REB_FILE_TEXT, 1000.0, pick);
    reb_read_options o = reb_read_options_default();
    o.kind = REB_FILE_TEXT;
    o.variable = "x";
    read_checked(path, &o, NULL, NULL);
    return 0;
}

/* Speed files as `rebsim generate --speed-file` reads them, the profile made from the rows, and a
 * short generation at that speed. */
static int fuzz_speed(const uint8_t *data, size_t size)
{
    const char *path = scratch_file(data, size, "in.csv");
    const unsigned pick = pick_of(data, size);
    for (int pass = 0; pass < 2; pass++) {
        double *t = NULL, *hz = NULL;
        size_t n = 0;
        if (reb_speed_file_read(path, pass ? "rpm" : NULL, &t, &hz, &n) != REB_OK) continue;
        if (n == 0 || !t || !hz) abort();
        for (size_t i = 0; i < n; i++)
            if (!isfinite(t[i]) || !isfinite(hz[i]) || hz[i] < 0 || (i && !(t[i] > t[i - 1]))) abort();
        const double dur = fmin(fmax(t[n - 1], 1e-3), 10.0);
        for (int interp = 0; interp < 2; interp++) {
            if (interp != (int)(pick & 1u)) continue; /* one interpolation per input, by its hash */
            reb_speed_config sc = reb_speed_config_default();
            sc.kind = REB_SPEED_TABLE;
            sc.table_t_s = t;
            sc.table_hz = hz;
            sc.table_n = n;
            sc.interp = interp ? REB_INTERP_LINEAR : REB_INTERP_MONOTONE;
            sc.hold_ends = 1;
            reb_speed *sp = NULL;
            if (reb_speed_create(&sp, &sc, dur) != REB_OK) continue;
            double a_half = reb_speed_angle_rev(sp, 0.5 * dur), a_end = reb_speed_angle_rev(sp, dur);
            if (!(a_half >= 0) || !(a_end >= a_half) || !isfinite(a_end) || !(reb_speed_hz(sp, 0.5 * dur) >= 0)) abort();
            double at = 0;
            int rc = reb_speed_time_at_angle(sp, 0.5 * a_end, 0.0, &at);
            if (rc == REB_OK && !(at >= 0.0 && at <= dur)) abort();
            reb_speed_destroy(sp);
            reb_gen_config g = reb_gen_config_default();
            g.speed = sc;
            g.duration_s = fmin(dur, 0.02);
            if (pass == 0) short_generation(g, 1024); /* the profile is the same in both passes */
        }
        free(t);
        free(hz);
    }
    return 0;
}

/* MATLAB files (v4, v5, compressed v7, v7.3 header): the only array, a named one, with a rate. */
static int fuzz_mat(const uint8_t *data, size_t size)
{
    const char *path = scratch_file(data, size, "in.mat");
    read_variants(path, REB_FILE_MAT, 0, pick_of(data, size));
    reb_read_options o = reb_read_options_default();
    o.kind = REB_FILE_MAT;
    o.variable = "signal";
    read_checked(path, &o, NULL, NULL);
    o.fs_hz = 25000;
    read_checked(path, &o, NULL, NULL);
    return 0;
}

/* NumPy .npy files. */
static int fuzz_npy(const uint8_t *data, size_t size)
{
    const char *path = scratch_file(data, size, "in.npy");
    const unsigned pick = pick_of(data, size);
    read_variants(path, REB_FILE_NPY, 0, pick);
    read_variants(path, REB_FILE_NPY, 1000.0, pick);
    return 0;
}

/* Dataset specs: parsing, the canonical text (which must parse back to itself), every example's
 * parameters at the edges, a manifest row, and a short generation of example 0 when it needs no
 * file. */
static int fuzz_spec(const uint8_t *data, size_t size)
{
    char *text = text_copy(data, size);
    reb_dataset_spec *spec = NULL;
    if (reb_dataset_spec_parse(&spec, text, scratch_folder()) != REB_OK) {
        free(text);
        return 0;
    }
    free(text);
    const char *canon = reb_dataset_spec_canonical(spec);
    reb_dataset_spec *again = NULL;
    if (reb_dataset_spec_parse(&again, canon, scratch_folder()) != REB_OK) {
        fprintf(stderr, "canonical spec does not parse: %s\n%s\n", reb_last_error(), canon);
        abort();
    }
    if (strcmp(canon, reb_dataset_spec_canonical(again)) != 0) abort();
    reb_dataset_spec_destroy(again);
    const size_t n = reb_dataset_spec_count(spec);
    if (reb_dataset_spec_n_chunks(spec) * reb_dataset_spec_chunk(spec) < n) abort();
    for (size_t c = 0; c < reb_dataset_spec_n_classes(spec); c++)
        if (!reb_dataset_spec_class_name(spec, c)) abort();
    if (reb_dataset_spec_is_rtf(spec)) {
        double d = spec->rtf.duration_s;
        for (int k = 0; k <= 4; k++) {
            double sev = reb_dataset_rtf_severity(spec, d * k / 4.0);
            if (!isfinite(sev) || sev < 0) abort();
        }
    }
    const size_t probe[3] = {0, n / 2, n ? n - 1 : 0};
    char row[8192];
    for (int k = 0; n && k < 3; k++) {
        reb_ds_params p;
        if (reb_dataset_example_params(spec, probe[k], &p) != REB_OK) abort();
        if (p.example != probe[k] || p.class_index >= reb_dataset_spec_n_classes(spec)) abort();
        (void)reb_dataset_manifest_row(row, sizeof row, spec, &p, "data-000000.h5", 0, 0, 0);
    }
    int files = spec->has_background;
    for (size_t k = 0; k < spec->n_pulses; k++) files |= !spec->pulses[k].builtin;
    reb_ds_params p0;
    if (n && !files && reb_dataset_example_params(spec, 0, &p0) == REB_OK && p0.n_samples <= FUZZ_GEN_SAMPLES) {
        reb_ds_generator *g = NULL;
        if (reb_ds_generator_create(&g, spec) == REB_OK) {
            reb_ds_example ex;
            if (reb_ds_generate(g, 0, &ex) == REB_OK) {
                if (ex.n_samples != p0.n_samples || reb_dataset_checksum(ex.samples, ex.n_samples) != ex.checksum) abort();
                for (size_t i = 0; i < ex.n_samples; i++)
                    if (!isfinite(ex.samples[i])) abort();
                reb_ds_example_free(&ex);
            }
            reb_ds_generator_destroy(g);
        }
    }
    reb_dataset_spec_destroy(spec);
    return 0;
}

/* `rebsim generate --from meta.json`: the parameters, the bearing order, a written meta.json that
 * must read back, and a short generation (files named in it are not opened). */
/* A generation job of at most FUZZ_GEN_SAMPLES samples streamed to its end, every sample checked,
 * and its meta.json made. */
static void short_job(reb_genjob_params *p)
{
    if (p->cfg.duration_s * p->cfg.fs_hz > FUZZ_GEN_SAMPLES) p->cfg.duration_s = FUZZ_GEN_SAMPLES / p->cfg.fs_hz;
    reb_genjob *j = NULL;
    if (reb_genjob_params_validate(p) != REB_OK || reb_genjob_create(&j, p, NULL) != REB_OK) return;
    size_t block = p->block > 4096 ? 4096 : p->block;
    double *y = malloc(block * sizeof *y), *m = malloc(block * sizeof *m), *v = malloc(block * sizeof *v);
    reb_impact *imp = malloc(block * sizeof *imp);
    if (!y || !m || !v || !imp) abort();
    size_t total = 0;
    for (;;) {
        size_t got = 0, ni = 0;
        if (reb_genjob_next(j, y, m, v, block, imp, block, &got, &ni) != REB_OK || got == 0) break;
        for (size_t i = 0; i < got; i++)
            if (!isfinite(y[i]) || !isfinite(m[i]) || !isfinite(v[i]) || v[i] < 0) abort();
        total += got;
        if (total > FUZZ_GEN_SAMPLES) abort(); /* the stream holds round(duration * fs) samples */
    }
    size_t len = 0;
    if (total == reb_genjob_length(j) && reb_genjob_meta_json(j, NULL, 0, &len) != REB_ERANGE) abort();
    free(y);
    free(m);
    free(v);
    free(imp);
    reb_genjob_destroy(j);
}

static int fuzz_meta(const uint8_t *data, size_t size)
{
    json_error_t jerr;
    json_t *meta = json_loadb((const char *)data, size, 0, &jerr);
    if (!meta) return 0;
    const json_t *params = json_object_get(meta, "parameters");
    char *text = json_is_object(params) ? json_dumps(params, JSON_COMPACT) : NULL;
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    if (text && reb_genjob_params_set_json(&p, text) == REB_OK) {
        /* what generate writes into meta.json must be what --from accepts */
        size_t len = 0;
        if (reb_genjob_params_json(&p, NULL, 0, &len) == REB_ERANGE) {
            char *back = malloc(len + 1);
            reb_genjob_params q;
            reb_genjob_params_init(&q);
            if (!back || reb_genjob_params_json(&p, back, len + 1, &len) != REB_OK) abort();
            if (reb_genjob_params_set_json(&q, back) != REB_OK) {
                fprintf(stderr, "meta.json written from parameters does not read back: %s\n", reb_last_error());
                abort();
            }
            reb_genjob_params_free(&q);
            free(back);
        }
        const int files = p.pulse_file || p.background_file || p.cfg.speed.kind == REB_SPEED_TABLE;
        if (!files) short_job(&p);
    }
    free(text);
    reb_genjob_params_free(&p);
    json_decref(meta);
    return 0;
}

const reb_fuzz_target reb_fuzz_targets[] = {
    {"audio", fuzz_audio, 0, "audio files through libsndfile (reb_signal_read, kind sndfile)"},
    {"raw", fuzz_raw, 0, "headerless little-endian float32 and float64 (reb_signal_read)"},
    {"text", fuzz_text, 1, "text tables (reb_table_read) and signals from them"},
    {"speed", fuzz_speed, 1, "speed files (reb_speed_file_read), the profile, a short generation"},
    {"mat", fuzz_mat, 0, "MATLAB files (structure check, then libmatio)"},
    {"npy", fuzz_npy, 0, "NumPy .npy files"},
    {"spec", fuzz_spec, 1, "dataset specs (reb_dataset_spec_parse), example parameters, example 0"},
    {"meta", fuzz_meta, 1, "generate --from meta.json (reb_genjob_params_set_json), a short generation job"},
    {NULL, NULL, 0, NULL},
};

const reb_fuzz_target *reb_fuzz_find(const char *name)
{
    for (const reb_fuzz_target *t = reb_fuzz_targets; t->name; t++)
        if (strcmp(t->name, name) == 0) return t;
    return NULL;
}
