/* The generation job (genjob.h): parameters <-> JSON, validation naming the key, inputs from files
 * and from arrays (same signal, recorded with their checksums), the reproduction check, the bearing
 * order, and meta.json of the reference case (82 impacts, mean period 0.0123 s, SYNTHETIC label).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rebsim/bearing.h"
#include "rebsim/genjob.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"
#include "support/test_util.h"

static void expect_error(int rc, int code, const char *needle)
{
    if (rc != code) fail_msg("returned %d, expected %d (%s)", rc, code, reb_last_error());
    if (!strstr(reb_last_error(), needle)) fail_msg("message '%s' lacks '%s'", reb_last_error(), needle);
}

/* The JSON text of p's parameters, newly allocated. */
static char *params_text(const reb_genjob_params *p)
{
    size_t len = 0;
    assert_int_equal(reb_genjob_params_json(p, NULL, 0, &len), REB_ERANGE);
    char *t = malloc(len + 1);
    assert_non_null(t);
    size_t len2 = 0;
    assert_int_equal(reb_genjob_params_json(p, t, len + 1, &len2), REB_OK);
    assert_int_equal(len, len2);
    assert_int_equal(strlen(t), len);
    return t;
}

static char *meta_text(const reb_genjob *j)
{
    size_t len = 0;
    assert_int_equal(reb_genjob_meta_json(j, NULL, 0, &len), REB_ERANGE);
    char *t = malloc(len + 1);
    assert_non_null(t);
    assert_int_equal(reb_genjob_meta_json(j, t, len + 1, &len), REB_OK);
    assert_true(len > 0 && t[len - 1] == '\n');
    return t;
}

typedef struct {
    size_t n, n_imp;
    double *y, *marker, *speed;
    reb_impact *imp;
} run_out;

/* Stream a job to its end in blocks of 7000 samples. */
static void run_job(reb_genjob *j, run_out *r)
{
    r->n = reb_genjob_length(j);
    r->y = test_calloc_d(r->n);
    r->marker = test_calloc_d(r->n);
    r->speed = test_calloc_d(r->n);
    r->imp = calloc(r->n, sizeof *r->imp);
    assert_non_null(r->imp);
    size_t pos = 0;
    r->n_imp = 0;
    for (;;) {
        size_t got = 0, gi = 0;
        const size_t want = r->n - pos < 7000 ? r->n - pos : 7000;
        assert_int_equal(reb_genjob_next(j, r->y + pos, r->marker + pos, r->speed + pos, want, r->imp + r->n_imp,
                                         r->n - r->n_imp, &got, &gi),
                         REB_OK);
        if (got == 0) break;
        pos += got;
        r->n_imp += gi;
    }
    assert_int_equal(pos, r->n);
}

static void run_free(run_out *r)
{
    free(r->y);
    free(r->marker);
    free(r->speed);
    free(r->imp);
}

/* Defaults are the library's (reb_gen_config_default), and JSON text round-trips every key. */
static void test_params_json_round_trip(void **state)
{
    (void)state;
    reb_genjob_params p, q;
    reb_genjob_params_init(&p);
    const reb_gen_config d = reb_gen_config_default();
    assert_true(p.cfg.fs_hz == d.fs_hz && p.cfg.impacts.order == d.impacts.order && isnan(p.cfg.snr_db));
    assert_true(p.format == REB_OUT_WAV && p.block == 65536 && !p.pulse_file);
    char *t = params_text(&p);
    assert_non_null(strstr(t, "\"order\": 4.8799999999999999"));
    assert_non_null(strstr(t, "\"snr_db\": null"));
    assert_non_null(strstr(t, "\"format\": \"wav\""));
    /* change many keys, write, read into a fresh struct: the same text */
    const char *set = "{\"fs_hz\": 48000, \"duration_s\": 2.385, \"speed_profile\": \"ramp\", \"ramp_end_hz\": 31.5,"
                      "\"seed\": \"18446744073709551615\", \"snr_db\": 7.25, \"pulse_mode\": \"overlap\","
                      "\"amplitude\": \"power\", \"bearing\": \"6205\", \"fault\": \"inner\", \"format\": \"csv\","
                      "\"block\": 1000, \"speed_interp\": \"linear\", \"cage_order\": 0.41}";
    assert_int_equal(reb_genjob_params_set_json(&p, set), REB_OK);
    assert_true(p.cfg.fs_hz == 48000.0 && p.cfg.duration_s == 2.385 && p.cfg.speed.kind == REB_SPEED_RAMP);
    assert_true(p.cfg.impacts.seed == UINT64_MAX && p.cfg.snr_db == 7.25 && p.cfg.mode == REB_PULSE_OVERLAP);
    assert_true(p.cfg.amp == REB_AMP_POWER && p.format == REB_OUT_CSV && p.block == 1000);
    assert_true(p.cage_order_given == 1 && p.cfg.cage_order == 0.41);
    assert_string_equal(p.bearing, "6205");
    char *t1 = params_text(&p);
    assert_non_null(strstr(t1, "\"seed\": \"18446744073709551615\"")); /* above 2^63: exact as a string */
    reb_genjob_params_init(&q);
    assert_int_equal(reb_genjob_params_set_json(&q, t1), REB_OK);
    char *t2 = params_text(&q);
    assert_string_equal(t1, t2);
    /* null clears a string, null snr_db is no noise */
    assert_int_equal(reb_genjob_params_set_json(&q, "{\"bearing\": null, \"snr_db\": null}"), REB_OK);
    assert_null(q.bearing);
    assert_true(isnan(q.cfg.snr_db));
    free(t);
    free(t1);
    free(t2);
    reb_genjob_params_free(&p);
    reb_genjob_params_free(&q);
    /* the heap form for bindings */
    reb_genjob_params *h = NULL;
    assert_int_equal(reb_genjob_params_create(&h), REB_OK);
    assert_true(h->cfg.duration_s == d.duration_s);
    reb_genjob_params_destroy(h);
    reb_genjob_params_destroy(NULL);
}

/* Each malformed key is refused naming it. */
static void test_params_json_errors(void **state)
{
    (void)state;
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    expect_error(reb_genjob_params_set_json(&p, "{\"frobnicate\": 1}"), REB_EINVAL, "parameters.frobnicate: unknown key");
    expect_error(reb_genjob_params_set_json(&p, "{\"order\": \"x\"}"), REB_EINVAL, "parameters.order: must be a number");
    expect_error(reb_genjob_params_set_json(&p, "{\"seed\": -3}"), REB_EINVAL, "parameters.seed: must be a non-negative");
    expect_error(reb_genjob_params_set_json(&p, "{\"seed\": \"-3\"}"), REB_EINVAL, "parameters.seed");
    expect_error(reb_genjob_params_set_json(&p, "{\"seed\": \"\"}"), REB_EINVAL, "parameters.seed");
    expect_error(reb_genjob_params_set_json(&p, "{\"pulse_mode\": \"sometimes\"}"), REB_EINVAL,
                 "parameters.pulse_mode: unknown value");
    expect_error(reb_genjob_params_set_json(&p, "{\"format\": \"ogg\"}"), REB_EINVAL, "parameters.format: unknown value");
    expect_error(reb_genjob_params_set_json(&p, "{\"block\": 0}"), REB_EINVAL, "parameters.block: must be a positive");
    expect_error(reb_genjob_params_set_json(&p, "{\"pulse_file\": 3}"), REB_EINVAL, "parameters.pulse_file: must be a string");
    expect_error(reb_genjob_params_set_json(&p, "{\"plot\": 1.5}"), REB_EINVAL, "parameters.plot: must be an integer");
    expect_error(reb_genjob_params_set_json(&p, "[1, 2]"), REB_EFORMAT, "not a JSON object");
    expect_error(reb_genjob_params_set_json(&p, "{\"order\": "), REB_EFORMAT, "parameters:");
    reb_genjob_params_free(&p);
}

/* Parameter checks name the key; the bearing resolves to its order and its FTF. */
static void test_validate_and_bearing(void **state)
{
    (void)state;
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    assert_int_equal(reb_genjob_params_validate(&p), REB_OK);
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"fault\": \"inner\"}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "fault needs bearing or a geometry");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"bearing\": \"6205\", \"elements\": 9}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "either bearing or a geometry");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"elements\": 0, \"bearing\": \"nosuch\"}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_ENODATA, "'nosuch' is not in the catalogue");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"bearing\": null, \"elements\": 9.5, \"element_diameter\": 1,"
                                                    " \"pitch_diameter\": 5}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "elements must be a whole number");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"elements\": 9, \"element_diameter\": 6}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "element diameter 6 must be smaller");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"elements\": 0, \"fault\": null, \"pulse_start_s\": 0.1}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "need pulse_file");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"pulse_start_s\": 0, \"speed_unit\": \"furlong\"}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "speed_unit 'furlong'");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"speed_unit\": null, \"block\": 4194305}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "block 4194305: must be 1 .. 4194304 samples");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"block\": 64, \"jitter\": 1}"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "jitter");
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"jitter\": 0.02}"), REB_OK);
    /* a string meta.json cannot hold (not UTF-8) is refused before anything runs */
    assert_int_equal(reb_genjob_params_set_str(&p.pulse_file, "bad\xff.wav"), REB_OK);
    expect_error(reb_genjob_params_validate(&p), REB_EINVAL, "pulse_file 'bad\\xff.wav': not valid UTF-8 (byte 3)");
    size_t len;
    expect_error(reb_genjob_params_json(&p, NULL, 0, &len), REB_EINVAL, "UTF-8");
    assert_int_equal(reb_genjob_params_set_str(&p.pulse_file, NULL), REB_OK);

    /* SKF 6205, outer race: the order is the catalogue's BPFO and the cage order its FTF */
    const reb_bearing_entry *e;
    reb_bearing_orders o;
    assert_int_equal(reb_bearing_lookup("6205", &e), REB_OK);
    assert_int_equal(reb_bearing_orders_compute(&e->geometry, &o), REB_OK);
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"bearing\": \"SKF 6205-2RS\", \"fault\": \"outer\", "
                                                    "\"duration_s\": 0.2}"), REB_OK);
    reb_genjob *j = NULL;
    assert_int_equal(reb_genjob_create(&j, &p, NULL), REB_OK);
    assert_true(reb_genjob_params_of(j)->cfg.impacts.order == o.bpfo);
    assert_true(reb_genjob_params_of(j)->cfg.cage_order == o.ftf);
    assert_near(o.bpfo, 3.5848, 1e-4);
    assert_true(p.cfg.impacts.order == 4.88); /* the caller's params are not changed */
    reb_genjob_destroy(j);
    /* a cage order given is kept */
    assert_int_equal(reb_genjob_params_set_json(&p, "{\"cage_order\": 0.25}"), REB_OK);
    assert_int_equal(reb_genjob_create(&j, &p, NULL), REB_OK);
    assert_true(reb_genjob_params_of(j)->cfg.cage_order == 0.25);
    reb_genjob_destroy(j);
    reb_genjob_params_free(&p);
}

/* The reference case through the job equals reb_synth with the built-in pulse, bit for bit, and
 * meta.json holds the paper's numbers and the SYNTHETIC label. */
static void test_reference_case_meta(void **state)
{
    (void)state;
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    reb_genjob *j = NULL;
    assert_int_equal(reb_genjob_create(&j, &p, NULL), REB_OK);
    assert_true(reb_genjob_pulse_synthetic(j));
    size_t len;
    expect_error(reb_genjob_meta_json(j, NULL, 0, &len), REB_EINVAL, "needs the whole stream");
    run_out r;
    run_job(j, &r);
    assert_int_equal(r.n, 25000);
    assert_int_equal(reb_genjob_impacts(j), r.n_imp);
    assert_true(r.n_imp >= 81 && r.n_imp <= 83);
    assert_near(reb_genjob_mean_period_s(j), 0.0123, 0.0002);

    /* the same signal from reb_synth directly */
    double *pulse;
    size_t np;
    assert_int_equal(reb_pulse_builtin(25000.0, &pulse, &np), REB_OK);
    size_t jn;
    const double *jp = reb_genjob_pulse(j, &jn);
    assert_int_equal(jn, np);
    assert_memory_equal(jp, pulse, np * sizeof *pulse);
    reb_gen_config c = reb_gen_config_default();
    reb_synth *s;
    assert_int_equal(reb_synth_create(&s, &c, pulse, np), REB_OK);
    double *y = test_calloc_d(r.n);
    reb_impact *imp = calloc(r.n, sizeof *imp);
    size_t ni = 0;
    assert_int_equal(reb_synth_run(s, y, NULL, NULL, imp, r.n, &ni), REB_OK);
    assert_memory_equal(y, r.y, r.n * sizeof *y);
    assert_int_equal(ni, r.n_imp);
    double sum = 0;
    size_t nper = 0;
    for (size_t i = 0; i < ni; i++)
        if (isfinite(imp[i].period_s)) {
            sum += imp[i].period_s;
            nper++;
        }
    assert_true(reb_genjob_mean_period_s(j) == sum / (double)nper);
    reb_synth_destroy(s);
    free(imp);
    free(y);
    free(pulse);

    char *m = meta_text(j);
    assert_non_null(strstr(m, "\"source\": \"builtin\""));
    assert_non_null(strstr(m, "\"synthetic\": true"));
    assert_non_null(strstr(m, "\"label\": \"synthetic built-in stand-in pulse (not a measurement)"));
    char want[64];
    snprintf(want, sizeof want, "\"impacts\": %zu,", r.n_imp);
    assert_non_null(strstr(m, want));
    assert_non_null(strstr(m, "\"signal\": \"signal.wav\""));
    assert_non_null(strstr(m, "\"inputs\": {}"));
    /* too small a buffer: ERANGE with the length needed */
    char small[16];
    expect_error(reb_genjob_meta_json(j, small, sizeof small, &len), REB_ERANGE, "needs");
    assert_int_equal(len, strlen(m));
    free(m);
    run_free(&r);
    reb_genjob_destroy(j);
    reb_genjob_params_free(&p);
}

/* The same samples as files or as arrays give the same signal; each input is recorded with its
 * checksum, and a changed file stops a reproduction unless it is named again. */
static void test_inputs_files_arrays_and_reproduction(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("genjob");
    char pulse_path[512], speed_path[512], bg_path[512];
    snprintf(pulse_path, sizeof pulse_path, "%s/pulse.csv", dir);
    snprintf(speed_path, sizeof speed_path, "%s/speed.csv", dir);
    snprintf(bg_path, sizeof bg_path, "%s/bg.csv", dir);
    /* a pulse and a background as CSV (shortest round-trip text: the file reads back exactly) */
    const size_t np = 3000, nb = 4000;
    double *pulse = test_calloc_d(np), *bg = test_calloc_d(nb);
    for (size_t i = 0; i < np; i++) pulse[i] = exp(-(double)i / 300.0) * sin(0.7 * (double)i + 0.25);
    for (size_t i = 0; i < nb; i++) bg[i] = 0.01 * cos(0.031 * (double)i);
    assert_int_equal(reb_signal_write(pulse_path, REB_OUT_CSV, "pulse", pulse, np, 25000.0), REB_OK);
    assert_int_equal(reb_signal_write(bg_path, REB_OUT_CSV, "bg", bg, nb, 25000.0), REB_OK);
    const double t[3] = {0.0, 0.15, 0.3}, rpm[3] = {900.0, 1000.0, 1100.0};
    double hz[3];
    FILE *f = fopen(speed_path, "w");
    assert_non_null(f);
    fprintf(f, "t_s,rpm\n");
    for (size_t i = 0; i < 3; i++) {
        fprintf(f, "%.17g,%.17g\n", t[i], rpm[i]);
        hz[i] = rpm[i] / 60.0;
    }
    fclose(f);

    reb_genjob_params p;
    reb_genjob_params_init(&p);
    char set[2048];
    snprintf(set, sizeof set,
             "{\"duration_s\": 0.3, \"speed_profile\": \"file\", \"speed_file\": \"%s\", \"pulse_file\": \"%s\","
             " \"pulse_fs_hz\": 25000, \"background_file\": \"%s\", \"background_fs_hz\": 25000,"
             " \"background_gain\": 0.5}",
             speed_path, pulse_path, bg_path);
    assert_int_equal(reb_genjob_params_set_json(&p, set), REB_OK);
    reb_genjob *jf = NULL;
    assert_int_equal(reb_genjob_create(&jf, &p, NULL), REB_OK);
    run_out rf;
    run_job(jf, &rf);
    char *mf = meta_text(jf);
    assert_non_null(strstr(mf, "\"pulse_file\": {"));
    assert_non_null(strstr(mf, "\"speed_file\": {"));
    assert_non_null(strstr(mf, "\"background_file\": {"));
    char hex[65];
    assert_int_equal(reb_file_sha256(pulse_path, hex, NULL), REB_OK);
    assert_non_null(strstr(mf, hex));

    /* the same as arrays */
    reb_genjob_params a;
    reb_genjob_params_init(&a);
    assert_int_equal(reb_genjob_params_set_json(&a, "{\"duration_s\": 0.3, \"speed_profile\": \"file\","
                                                    " \"background_gain\": 0.5}"), REB_OK);
    reb_genjob_inputs in = reb_genjob_inputs_default();
    in.pulse = pulse;
    in.n_pulse = np;
    in.speed_t_s = t;
    in.speed_hz = hz;
    in.speed_n = 3;
    in.background = bg;
    in.n_background = nb;
    reb_genjob *ja = NULL;
    assert_int_equal(reb_genjob_create(&ja, &a, &in), REB_OK);
    assert_false(reb_genjob_pulse_synthetic(ja));
    run_out ra;
    run_job(ja, &ra);
    assert_int_equal(ra.n, rf.n);
    assert_memory_equal(ra.y, rf.y, ra.n * sizeof *ra.y);
    assert_memory_equal(ra.speed, rf.speed, ra.n * sizeof *ra.speed);
    char *ma = meta_text(ja);
    assert_non_null(strstr(ma, "\"source\": \"array\""));
    assert_non_null(strstr(ma, "\"synthetic\": false"));
    assert_non_null(strstr(ma, "\"pulse_array\": {"));
    assert_non_null(strstr(ma, "\"rows\": 3"));
    reb_sha256(pulse, np * sizeof *pulse, hex); /* little-endian host: the bytes as they are */
    assert_non_null(strstr(ma, hex));
    /* both a file and samples for one input, rows without the file kind, a file kind without rows */
    assert_int_equal(reb_genjob_params_set_str(&a.pulse_file, pulse_path), REB_OK);
    reb_genjob *jx = NULL;
    expect_error(reb_genjob_create(&jx, &a, &in), REB_EINVAL, "either pulse_file or pulse samples");
    assert_null(jx);
    assert_int_equal(reb_genjob_params_set_str(&a.pulse_file, NULL), REB_OK);
    a.cfg.speed.kind = REB_SPEED_SINE;
    expect_error(reb_genjob_create(&jx, &a, &in), REB_EINVAL, "speed rows need speed_profile file");
    a.cfg.speed.kind = REB_SPEED_TABLE;
    expect_error(reb_genjob_create(&jx, &a, NULL), REB_EINVAL, "speed_profile file needs speed_file");
    /* a bad row given as an array is found by the generator, naming the row */
    const double bad_hz[3] = {15.0, NAN, 16.0};
    in.speed_hz = bad_hz;
    expect_error(reb_genjob_create(&jx, &a, &in), REB_EINVAL, "row 1");

    /* reproduction: write meta.json, load it, run again: the same signal */
    char meta_path[512];
    snprintf(meta_path, sizeof meta_path, "%s/meta.json", dir);
    assert_int_equal(reb_file_write_atomic(meta_path, mf, strlen(mf)), REB_OK);
    reb_genjob_params r;
    reb_genjob_params_init(&r);
    assert_int_equal(reb_genjob_params_load_meta(&r, meta_path), REB_OK);
    assert_non_null(r.from_inputs);
    reb_genjob *jr = NULL;
    assert_int_equal(reb_genjob_create(&jr, &r, NULL), REB_OK);
    run_out rr;
    run_job(jr, &rr);
    assert_memory_equal(rr.y, rf.y, rr.n * sizeof *rr.y);
    char *mr = meta_text(jr);
    assert_string_equal(mr, mf);
    reb_genjob_destroy(jr);
    /* a changed pulse file is refused, naming it; forgotten (named again), it is used */
    pulse[10] += 1e-3;
    assert_int_equal(reb_signal_write(pulse_path, REB_OUT_CSV, "pulse", pulse, np, 25000.0), REB_OK);
    expect_error(reb_genjob_create(&jr, &r, NULL), REB_EINVAL, "has changed since meta.json was written");
    assert_non_null(strstr(reb_last_error(), "give pulse_file again"));
    assert_int_equal(reb_genjob_params_forget_input(&r, "pulse_file"), REB_OK);
    assert_int_equal(reb_genjob_create(&jr, &r, NULL), REB_OK);
    reb_genjob_destroy(jr);
    /* meta.json errors name the file */
    char bad_path[512];
    snprintf(bad_path, sizeof bad_path, "%s/nosuch.json", dir);
    expect_error(reb_genjob_params_load_meta(&r, bad_path), REB_EIO, "nosuch.json");
    const char *bad_meta = "{\"parameters\": {\"order\": \"x\"}}";
    assert_int_equal(reb_file_write_atomic(meta_path, bad_meta, strlen(bad_meta)), REB_OK);
    expect_error(reb_genjob_params_load_meta(&r, meta_path), REB_EINVAL, "meta.json: parameters.order: must be a number");

    free(mf);
    free(ma);
    free(mr);
    run_free(&rf);
    run_free(&ra);
    run_free(&rr);
    reb_genjob_destroy(jf);
    reb_genjob_destroy(ja);
    reb_genjob_params_free(&p);
    reb_genjob_params_free(&a);
    reb_genjob_params_free(&r);
    free(pulse);
    free(bg);
    test_rmtree(dir);
    free(dir);
}

/* A pulse file whose rate needs a key: the reader's hint names pulse_fs_hz, not a CLI option. */
static void test_reader_hint_names_key(void **state)
{
    (void)state;
    char *dir = test_mkdtemp("genjob_hint");
    char path[512];
    snprintf(path, sizeof path, "%s/p.f32", dir);
    float x[100];
    for (size_t i = 0; i < 100; i++) x[i] = (float)exp(-(double)i / 10.0);
    assert_int_equal(reb_file_write_atomic(path, x, sizeof x), REB_OK);
    reb_genjob_params p;
    reb_genjob_params_init(&p);
    assert_int_equal(reb_genjob_params_set_str(&p.pulse_file, path), REB_OK);
    reb_genjob *j = NULL;
    expect_error(reb_genjob_create(&j, &p, NULL), REB_EINVAL, "pulse: ");
    assert_non_null(strstr(reb_last_error(), "give it with pulse_fs_hz"));
    /* a built-in pulse given as samples at another rate is resampled and stays labelled SYNTHETIC */
    assert_int_equal(reb_genjob_params_set_str(&p.pulse_file, NULL), REB_OK);
    double *b;
    size_t nb;
    assert_int_equal(reb_pulse_builtin(50000.0, &b, &nb), REB_OK);
    reb_genjob_inputs in = reb_genjob_inputs_default();
    in.pulse = b;
    in.n_pulse = nb;
    in.pulse_fs_hz = 50000.0;
    in.pulse_synthetic = 1;
    p.cfg.duration_s = 0.1;
    assert_int_equal(reb_genjob_create(&j, &p, &in), REB_OK);
    size_t n = 0;
    reb_genjob_pulse(j, &n);
    assert_int_equal(n, nb / 2);
    assert_true(reb_genjob_pulse_synthetic(j));
    run_out r;
    run_job(j, &r);
    char *m = meta_text(j);
    assert_non_null(strstr(m, "\"source\": \"array\""));
    assert_non_null(strstr(m, "\"synthetic\": true"));
    assert_non_null(strstr(m, "\"label\": \"synthetic"));
    free(m);
    run_free(&r);
    reb_genjob_destroy(j);
    free(b);
    reb_genjob_params_free(&p);
    test_rmtree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_json_round_trip),
        cmocka_unit_test(test_params_json_errors),
        cmocka_unit_test(test_validate_and_bearing),
        cmocka_unit_test(test_reference_case_meta),
        cmocka_unit_test(test_inputs_files_arrays_and_reproduction),
        cmocka_unit_test(test_reader_hint_names_key),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
