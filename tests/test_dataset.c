/* Dataset module: spec parsing and errors, deterministic parameter draws, generation, chunk files,
 * thread independence, verification.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

#include "dataset/h5_internal.h"
#include "rebsim/bearing.h"
#include "rebsim/dataset.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "support/test_util.h"

static reb_dataset_spec *parse_ok(const char *text)
{
    reb_dataset_spec *s = NULL;
    int rc = reb_dataset_spec_parse(&s, text, NULL);
    if (rc) print_error("unexpected spec error: %s\n", reb_last_error());
    assert_int_equal(rc, REB_OK);
    return s;
}

static void test_hashes(void **state)
{
    (void)state;
    /* splitmix64 of state 0: the first output of the reference generator. */
    assert_true(reb_splitmix64(0) == 0xe220a8397b1dcdafULL);
    assert_true(reb_dataset_checksum(NULL, 0) == 0xcbf29ce484222325ULL);
    /* 1.0f = bytes 00 00 80 3f (little endian); FNV-1a by hand. */
    uint64_t h = 0xcbf29ce484222325ULL;
    const unsigned char b[4] = {0x00, 0x00, 0x80, 0x3f};
    for (int k = 0; k < 4; k++) {
        h ^= b[k];
        h *= 0x100000001b3ULL;
    }
    float one = 1.0f;
    assert_true(reb_dataset_checksum(&one, 1) == h);
    assert_true(reb_dataset_example_seed(7, 3) == reb_splitmix64(7 ^ reb_splitmix64(3)));
}

static const char *spec3 =
    "{\"seed\": 2385, \"chunk_examples\": 4, \"bearing\": \"6205\","
    " \"params\": {\"duration_s\": 0.05, \"jitter\": {\"uniform\": [0.01, 0.03]}},"
    " \"classes\": ["
    "  {\"name\": \"ok\", \"fault\": \"healthy\", \"examples\": 3},"
    "  {\"fault\": \"outer\", \"examples\": 6, \"params\": {\"severity\": [0.5, 1.5, 2.5]}},"
    "  {\"fault\": \"inner\", \"examples\": 2, \"order\": 5.4152,"
    "   \"params\": {\"snr_db\": {\"normal\": {\"mean\": 10, \"std\": 3, \"min\": 5, \"max\": 12}}}}]}";

static void test_spec_structure(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(spec3);
    assert_int_equal(reb_dataset_spec_count(s), 11);
    assert_int_equal(reb_dataset_spec_n_classes(s), 3);
    assert_int_equal(reb_dataset_spec_chunk(s), 4);
    assert_int_equal(reb_dataset_spec_n_chunks(s), 3);
    assert_string_equal(reb_dataset_spec_class_name(s, 0), "ok");
    assert_string_equal(reb_dataset_spec_class_name(s, 1), "outer");
    assert_null(reb_dataset_spec_class_name(s, 3));
    assert_false(reb_dataset_spec_is_rtf(s));

    reb_ds_params p, q;
    /* Class boundaries and labels. */
    assert_int_equal(reb_dataset_example_params(s, 2, &p), REB_OK);
    assert_int_equal(p.fault, REB_DS_HEALTHY);
    assert_int_equal(reb_dataset_example_params(s, 3, &p), REB_OK);
    assert_int_equal(p.fault, REB_FAULT_OUTER);
    assert_int_equal(p.class_index, 1);
    /* Order from the catalogue. */
    const reb_bearing_entry *e;
    double bpfo;
    assert_int_equal(reb_bearing_lookup("6205", &e), REB_OK);
    assert_int_equal(reb_bearing_order(&e->geometry, REB_FAULT_OUTER, &bpfo), REB_OK);
    assert_true(p.order == bpfo);
    assert_int_equal(reb_dataset_example_params(s, 10, &p), REB_OK);
    assert_true(p.order == 5.4152);
    reb_dataset_spec_destroy(s);
    /* A geometry instead of a catalogue name: BPFI of 9 balls, d/D = 0.2, 0 deg = 4.5 * 1.2. */
    s = parse_ok("{\"bearing\": {\"elements\": 9, \"element_diameter\": 1, \"pitch_diameter\": 5},"
                 " \"classes\": [{\"fault\": \"inner\", \"examples\": 1}]}");
    assert_int_equal(reb_dataset_example_params(s, 0, &q), REB_OK);
    assert_true(fabs(q.order - 5.4) < 1e-12);
    reb_dataset_spec_destroy(s);
    s = parse_ok(spec3);
    assert_true(p.snr_db >= 5 && p.snr_db <= 12);
    assert_int_equal(p.n_samples, 1250); /* 0.05 s at the default 25 kHz */
    /* Grid: severity cycles through the list with the local example index. */
    const double sev[3] = {0.5, 1.5, 2.5};
    for (size_t j = 0; j < 6; j++) {
        assert_int_equal(reb_dataset_example_params(s, 3 + j, &p), REB_OK);
        assert_true(p.severity == sev[j % 3]);
        assert_true(p.seed == reb_dataset_example_seed(2385, 3 + j));
    }
    /* Deterministic: the same example twice gives the same draw; another example differs. */
    assert_int_equal(reb_dataset_example_params(s, 5, &p), REB_OK);
    assert_int_equal(reb_dataset_example_params(s, 5, &q), REB_OK);
    assert_memory_equal(&p, &q, sizeof p);
    assert_int_equal(reb_dataset_example_params(s, 6, &q), REB_OK);
    assert_true(p.jitter != q.jitter);
    assert_int_equal(reb_dataset_example_params(s, 11, &p), REB_ERANGE);
    assert_true(reb_last_error()[0] != '\0');
    reb_dataset_spec_destroy(s);
}

/* Distributions: uniform mean, truncated normal within its range and symmetric mean, choice set. */
static void test_distributions(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(
        "{\"seed\": 11, \"params\": {\"order\": 3.5848,"
        " \"jitter\": {\"uniform\": [0.01, 0.03]},"
        " \"shaft_hz\": {\"normal\": {\"mean\": 20, \"std\": 2, \"min\": 17, \"max\": 23}},"
        " \"fm_amp_hz\": {\"choice\": [1.25, 2.5, 5.5]}},"
        " \"classes\": [{\"fault\": \"ball\", \"examples\": 2000}]}");
    const size_t n = 2000;
    double sj = 0, ss = 0;
    size_t seen[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        reb_ds_params p;
        assert_int_equal(reb_dataset_example_params(s, i, &p), REB_OK);
        assert_true(p.jitter >= 0.01 && p.jitter <= 0.03);
        assert_true(p.shaft_hz >= 17 && p.shaft_hz <= 23);
        sj += p.jitter;
        ss += p.shaft_hz;
        if (p.fm_amp_hz == 1.25) seen[0]++;
        else if (p.fm_amp_hz == 2.5) seen[1]++;
        else if (p.fm_amp_hz == 5.5) seen[2]++;
        else fail_msg("choice gave %g", p.fm_amp_hz);
    }
    /* 5 standard errors: uniform std (b-a)/sqrt(12); truncated normal std < 2. */
    assert_true(fabs(sj / (double)n - 0.02) < 5 * (0.02 / sqrt(12.0)) / sqrt((double)n));
    assert_true(fabs(ss / (double)n - 20) < 5 * 2 / sqrt((double)n));
    for (int k = 0; k < 3; k++) /* binomial n/3 +- 5 sigma */
        assert_true(fabs((double)seen[k] - (double)n / 3) < 5 * sqrt((double)n * (1.0 / 3) * (2.0 / 3)));
    reb_dataset_spec_destroy(s);
}

typedef struct {
    const char *json;
    int code;
    const char *msg; /* expected substring of reb_last_error() */
} bad_case;

#define CLS "\"classes\": [{\"fault\": \"outer\", \"order\": 3.5, \"examples\": 2}]"

static void test_bad_specs(void **state)
{
    (void)state;
    const bad_case cases[] = {
        {"{\"seed\": 1, \"colour\": 3, " CLS "}", REB_EINVAL, "spec: colour: unknown key"},
        {"{\"classes\": [{\"fault\": \"outer\", \"order\": 3.5, \"examples\": 2},"
         " {\"fault\": \"inner\", \"order\": 5, \"examples\": 1}, {\"fault\": \"ball\", \"order\": 2, \"examples\": -3}]}",
         REB_EINVAL, "spec: classes[2].examples: must be > 0"},
        {"{\"classes\": [{\"fault\": \"outer\", \"order\": 3.5, \"examples\": 0}]}", REB_EINVAL,
         "spec: classes[0].examples: must be > 0"},
        {"{\"params\": {\"jitter\": []}, " CLS "}", REB_EINVAL, "spec: params.jitter: empty list"},
        {"{\"params\": {\"jitter\": {\"grid\": []}}, " CLS "}", REB_EINVAL, "spec: params.jitter.grid: empty list"},
        {"{\"params\": {\"jitter\": {\"normal\": {\"mean\": 0.01, \"std\": 0.001, \"min\": 0.5, \"max\": 0.9}}}, " CLS "}",
         REB_EINVAL, "spec: params.jitter.normal: [min, max] holds no probability"},
        {"{\"params\": {\"jitter\": {\"normal\": {\"mean\": 0.01, \"std\": 0, \"min\": 0, \"max\": 0.9}}}, " CLS "}",
         REB_EINVAL, "spec: params.jitter.normal.std: must be > 0"},
        {"{\"params\": {\"jitter\": {\"uniform\": [0.03, 0.01]}}, " CLS "}", REB_EINVAL,
         "spec: params.jitter.uniform: max must be > min"},
        {"{\"params\": {\"jitter\": 1.5}, " CLS "}", REB_EINVAL, "spec: params.jitter: 1.5 is outside [0, 1)"},
        {"{\"params\": {\"speed\": \"warp\"}, " CLS "}", REB_EINVAL, "spec: params.speed: unknown value 'warp'"},
        {"{\"params\": {\"speed\": {\"uniform\": [1, 2]}}, " CLS "}", REB_EINVAL, "spec: params.speed: only a value"},
        {"{\"params\": {\"jiter\": 0.1}, " CLS "}", REB_EINVAL, "spec: params.jiter: unknown key"},
        {"{\"classes\": [{\"fault\": \"outer\", \"order\": 3.5, \"examples\": 2, \"colour\": 1}]}", REB_EINVAL,
         "spec: classes[0].colour: unknown key"},
        {"{\"classes\": [{\"fault\": \"rust\", \"examples\": 2}]}", REB_EINVAL, "spec: classes[0].fault: unknown fault"},
        {"{\"classes\": [{\"fault\": \"inner\", \"examples\": 2}]}", REB_EINVAL, "spec: classes[0].order: needed"},
        {"{\"classes\": [{\"fault\": \"inner\", \"bearing\": \"nosuch\", \"examples\": 2}]}", REB_EINVAL,
         "spec: classes[0].bearing: unknown bearing"},
        {"{\"classes\": []}", REB_EINVAL, "spec: classes: empty list"},
        {"{\"seed\": -4, " CLS "}", REB_EINVAL, "spec: seed: must be an integer >= 0"},
        {"{\"params\": {\"pulse\": 1}, " CLS "}", REB_EINVAL, "spec: classes[0].params.pulse: index 1"},
        {"{\"pulses\": [], " CLS "}", REB_EINVAL, "spec: pulses: empty list"},
        {"{\"chunk_examples\": 0, " CLS "}", REB_EINVAL, "spec: chunk_examples: must be > 0"},
        {"{\"seed\": 1}", REB_EINVAL, "spec: classes: give exactly one of"},
        {"{\"run_to_failure\": {\"duration_s\": 10, \"fault\": \"outer\", \"order\": 3, \"law\": \"exponential\","
         " \"severity_start\": 0}}",
         REB_EINVAL, "spec: run_to_failure.severity_start: must be > 0 for the exponential law"},
        {"{\"run_to_failure\": {\"duration_s\": 10, \"fault\": \"outer\", \"order\": 3, \"law\": \"step\"}}",
         REB_EINVAL, "spec: run_to_failure.steps"},
        {"{\"seed\": 1, ", REB_EFORMAT, "spec: line"},
        {"{\"background\": {\"builtin\": \"synthetic\"}, " CLS "}", REB_EINVAL, "spec: background.builtin: unknown key"},
        {"{\"background\": \"x.wav\", " CLS "}", REB_EINVAL, "spec: background: must be {\"file\": path}"},
        {"{\"bearing\": {\"elements\": 0, \"element_diameter\": 1, \"pitch_diameter\": 5},"
         " \"classes\": [{\"fault\": \"outer\", \"examples\": 1}]}",
         REB_EINVAL, "spec: bearing.elements: must be an integer >= 1"},
        {"{\"bearing\": {\"elements\": 9, \"element_diameter\": 6, \"pitch_diameter\": 5},"
         " \"classes\": [{\"fault\": \"outer\", \"examples\": 1}]}",
         REB_EINVAL, "spec: bearing: invalid geometry"},
        {"{\"bearing\": \"6205\", \"classes\": [{\"fault\": \"outer\", \"examples\": 1, \"bearing\": 5}]}",
         REB_EINVAL, "spec: classes[0].bearing: must be a catalogue name"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        reb_dataset_spec *s = (reb_dataset_spec *)0x1;
        reb_clear_error();
        int rc = reb_dataset_spec_parse(&s, cases[k].json, NULL);
        if (rc != cases[k].code || !strstr(reb_last_error(), cases[k].msg))
            fail_msg("case %zu: code %d message '%s', want %d '%s'", k, rc, reb_last_error(), cases[k].code,
                     cases[k].msg);
        assert_null(s);
        assert_null(strchr(reb_last_error(), '\n'));
    }
}

static void test_rtf_severity(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok("{\"run_to_failure\": {\"duration_s\": 100, \"fault\": \"outer\", \"order\": 3.58,"
                                   " \"law\": \"exponential\", \"onset_s\": 20, \"severity_start\": 0.1,"
                                   " \"severity_end\": 1.6}}");
    assert_true(reb_dataset_spec_is_rtf(s));
    assert_int_equal(reb_dataset_spec_count(s), 0);
    assert_true(reb_dataset_rtf_severity(s, 10) == 0.0);
    assert_true(fabs(reb_dataset_rtf_severity(s, 20) - 0.1) < 1e-15);
    assert_true(fabs(reb_dataset_rtf_severity(s, 60) - 0.4) < 1e-12); /* halfway: 0.1 * 16^0.5 */
    assert_true(fabs(reb_dataset_rtf_severity(s, 100) - 1.6) < 1e-12);
    reb_dataset_spec_destroy(s);
    s = parse_ok("{\"run_to_failure\": {\"duration_s\": 10, \"fault\": \"inner\", \"order\": 5.4, \"law\": \"step\","
                 " \"severity_start\": 0.2, \"steps\": [[4, 0.7], [8, 1.9]]}}");
    assert_true(reb_dataset_rtf_severity(s, 3.999) == 0.2);
    assert_true(reb_dataset_rtf_severity(s, 4) == 0.7);
    assert_true(reb_dataset_rtf_severity(s, 9) == 1.9);
    reb_dataset_spec_destroy(s);
}

/* ----- generation (needs the generator and the built-in pulse) ----- */

static const char *spec_gen =
    "{\"seed\": 99, \"chunk_examples\": 3, \"bearing\": \"6205\","
    " \"params\": {\"duration_s\": 0.2, \"speed\": \"constant\", \"shaft_hz\": 29.95, \"jitter\": 0},"
    " \"classes\": ["
    "  {\"fault\": \"outer\", \"examples\": 2, \"params\": {\"severity\": [1, 2.5]}},"
    "  {\"fault\": \"healthy\", \"examples\": 2, \"params\": {\"snr_db\": 10}},"
    "  {\"fault\": \"inner\", \"examples\": 3, \"params\": {\"snr_db\": {\"uniform\": [0, 20]}}},"
    "  {\"name\": \"ref\", \"fault\": \"outer\", \"order\": 4.88, \"examples\": 1}]}";

static void test_generate_physics(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(spec_gen);
    reb_ds_generator *g;
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    reb_ds_example a, b, h;
    assert_int_equal(reb_ds_generate(g, 0, &a), REB_OK);
    assert_int_equal(reb_ds_generate(g, 1, &b), REB_OK);
    assert_int_equal(a.n_samples, 5000);
    assert_true(a.checksum == reb_dataset_checksum(a.samples, a.n_samples));
    /* Severity is a gain: jitter 0, constant speed, no noise -> example 1 = 2.5 x example 0,
     * to the float rounding of each (half an ulp each side). */
    double peak = 0;
    for (size_t k = 0; k < a.n_samples; k++) {
        double d = fabs((double)b.samples[k] - 2.5 * (double)a.samples[k]);
        assert_true(d <= 2.5 * fabs((double)a.samples[k]) * 2.4e-7 + 1e-30);
        if (fabs(a.samples[k]) > peak) peak = fabs(a.samples[k]);
    }
    assert_true(peak > 0);
    /* Ground truth: BPFO impacts at a constant 29.95 Hz over 0.2 s, start phase 0. */
    double expect = a.p.order * 29.95 * 0.2;
    assert_true(fabs((double)a.n_impacts - expect) <= 1.0);
    assert_true(fabs(a.impacts[1].t_s - a.impacts[0].t_s - 1.0 / (a.p.order * 29.95)) < 1e-9);
    assert_true(fabs(b.impacts[0].amplitude - 2.5 * a.impacts[0].amplitude) < 1e-12 * fabs(b.impacts[0].amplitude));
    /* Healthy: no impacts, noise only at 10 dB below the severity-1 clean power of the same
     * parameters (the paper BPFO 4.88 as reference order); power estimate of 5000 Gaussian
     * samples has relative std sqrt(2/5000) = 2 %: allow 5 sigma. */
    assert_int_equal(reb_ds_generate(g, 2, &h), REB_OK);
    assert_int_equal(h.n_impacts, 0);
    assert_int_equal(h.p.fault, REB_DS_HEALTHY);
    double ph = 0;
    for (size_t k = 0; k < h.n_samples; k++) ph += (double)h.samples[k] * h.samples[k];
    ph /= (double)h.n_samples;
    reb_ds_example r;
    assert_int_equal(reb_ds_generate(g, 7, &r), REB_OK);
    double pr = 0;
    for (size_t k = 0; k < r.n_samples; k++) pr += (double)r.samples[k] * r.samples[k];
    pr /= (double)r.n_samples;
    reb_ds_example_free(&r);
    assert_true(fabs(ph / (pr / 10.0) - 1.0) < 5 * sqrt(2.0 / (double)h.n_samples));
    /* Regenerating alone gives the same bytes. */
    reb_ds_example h2;
    reb_ds_generator *g2;
    assert_int_equal(reb_ds_generator_create(&g2, s), REB_OK);
    assert_int_equal(reb_ds_generate(g2, 2, &h2), REB_OK);
    assert_true(h2.checksum == h.checksum);
    assert_memory_equal(h2.samples, h.samples, h.n_samples * sizeof(float));
    reb_ds_example_free(&h2);
    reb_ds_generator_destroy(g2);
    reb_ds_example_free(&a);
    reb_ds_example_free(&b);
    reb_ds_example_free(&h);
    assert_int_equal(reb_ds_generate(g, 8, &a), REB_ERANGE);
    reb_ds_generator_destroy(g);
    reb_dataset_spec_destroy(s);
}

static void run_into(const reb_dataset_spec *s, const char *dir, size_t threads, size_t k, size_t n)
{
    reb_dataset_run_config c = reb_dataset_run_config_default(dir);
    c.threads = threads;
    c.shard_index = k;
    c.shard_count = n;
    int rc = reb_dataset_run(s, &c, NULL);
    if (rc) print_error("run: %s\n", reb_last_error());
    assert_int_equal(rc, REB_OK);
}

/* Cancellation (issue 14: SIGINT/SIGTERM): the cancel callback stops a run between chunks with
 * REB_ECANCELED, the finished chunk files stay (a resume completes the set), no temporary is left;
 * a run to failure stops at a block and removes its temporary. */
static int cancel_after(void *user)
{
    int *calls = user;
    return ++*calls > 3;
}

static void test_run_cancel(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(spec_gen);
    char *d = test_mkdtemp("dscancel");
    reb_dataset_run_config c = reb_dataset_run_config_default(d);
    int calls = 0;
    c.cancel = cancel_after;
    c.cancel_user = &calls;
    reb_clear_error();
    assert_int_equal(reb_dataset_run(s, &c, NULL), REB_ECANCELED);
    assert_non_null(strstr(reb_last_error(), "continue with resume"));
    assert_true(test_dir_count(d) < 1 + reb_dataset_spec_n_chunks(s)); /* spec.json and some chunks */
    DIR *dir = opendir(d);
    for (struct dirent *e; dir && (e = readdir(dir));)
        if (strstr(e->d_name, ".tmp-")) fail_msg("temporary %s left by a cancelled run", e->d_name);
    if (dir) closedir(dir);
    c.cancel = NULL;
    c.resume = 1;
    assert_int_equal(reb_dataset_run(s, &c, NULL), REB_OK);
    int complete = 0;
    assert_int_equal(reb_dataset_write_manifest(s, d, &complete), REB_OK);
    assert_int_equal(complete, 1);
    reb_dataset_verify_report r;
    assert_int_equal(reb_dataset_verify(d, &r), REB_OK);
    assert_int_equal(r.found, r.expected);
    assert_int_equal(r.bad_checksum + r.manifest_bad + r.missing_chunks, 0);
    test_rmtree(d);
    free(d);
    reb_dataset_spec_destroy(s);
    s = parse_ok("{\"seed\": 3, \"run_to_failure\": {\"duration_s\": 1.5, \"window_s\": 0.5, \"block_s\": 0.1,"
                 " \"law\": \"linear\", \"severity_start\": 0.25, \"fault\": \"outer\", \"order\": 3.5848}}");
    d = test_mkdtemp("dsrtfcancel");
    calls = 0;
    assert_int_equal(reb_dataset_rtf_run(s, d, NULL, NULL, cancel_after, &calls), REB_ECANCELED);
    assert_int_equal(test_dir_count(d), 0);
    test_rmtree(d);
    free(d);
    reb_dataset_spec_destroy(s);
}

/* A chunk whose table claims 10^10 samples for an example (a crafted or corrupted file): verify
 * reports that example and --wav's reader refuses it, before a 40 GB buffer is sized by the
 * claim. */
static void test_verify_lying_table(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(spec_gen);
    char *d = test_mkdtemp("dslie");
    run_into(s, d, 1, 0, 1);
    int complete = 0;
    assert_int_equal(reb_dataset_write_manifest(s, d, &complete), REB_OK);
    char path[4200];
    snprintf(path, sizeof path, "%s/data-000000.h5", d);
    reb__ds_row *rows;
    size_t m;
    uint64_t first;
    assert_int_equal(reb__ds_read_table(path, &rows, &m, &first), REB_OK);
    rows[1].n_samples = 10000000000ull;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT), dt = H5Dopen2(f, "examples", H5P_DEFAULT), rt = reb__ds_row_type();
    assert_true(f >= 0 && dt >= 0);
    assert_true(H5Dwrite(dt, rt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) >= 0);
    H5Tclose(rt);
    H5Dclose(dt);
    H5Fclose(f);
    free(rows);
    reb_dataset_verify_report r;
    assert_int_equal(reb_dataset_verify(d, &r), REB_OK);
    assert_true(r.bad_checksum >= 1 && r.files_bad >= 1);
    if (!strstr(r.detail, "claims 10000000000 samples")) fail_msg("detail: %s", r.detail);
    float *x = NULL;
    size_t n = 0;
    reb_clear_error();
    assert_int_equal(reb_dataset_read_example(s, d, 1, &x, &n, NULL, NULL), REB_EFORMAT);
    assert_non_null(strstr(reb_last_error(), "more than the file can hold"));
    assert_null(x);
    test_rmtree(d);
    free(d);
    reb_dataset_spec_destroy(s);
}

static void test_run_threads_verify(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok(spec_gen);
    char *d1 = test_mkdtemp("ds1"), *d3 = test_mkdtemp("ds3"), *ds = test_mkdtemp("dss");
    run_into(s, d1, 1, 0, 1);
    run_into(s, d3, 3, 0, 1);
    run_into(s, ds, 2, 1, 2);
    int complete = -1;
    assert_int_equal(reb_dataset_write_manifest(s, ds, &complete), REB_OK);
    assert_int_equal(complete, 0);
    run_into(s, ds, 1, 0, 2);
    for (const char *d = d1; d; d = d == d1 ? d3 : d == d3 ? ds : NULL) {
        assert_int_equal(reb_dataset_write_manifest(s, d, &complete), REB_OK);
        assert_int_equal(complete, 1);
    }
    /* Chunk files and manifests are byte-identical whatever the threads or shards. */
    char p1[512], p2[512];
    const char *names[] = {"data-000000.h5", "data-000001.h5", "data-000002.h5", "manifest.csv", "spec.json"};
    for (size_t k = 0; k < 5; k++) {
        snprintf(p1, sizeof p1, "%s/%s", d1, names[k]);
        uint64_t h1 = test_file_hash(p1);
        assert_true(h1 != 0);
        snprintf(p2, sizeof p2, "%s/%s", d3, names[k]);
        assert_true(test_file_hash(p2) == h1);
        snprintf(p2, sizeof p2, "%s/%s", ds, names[k]);
        assert_true(test_file_hash(p2) == h1);
    }
    /* Stored examples equal a fresh regeneration. */
    reb_ds_generator *g;
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    for (size_t i = 0; i < reb_dataset_spec_count(s); i++) {
        reb_ds_example ex;
        float *x;
        size_t n;
        uint64_t sum;
        reb_ds_params p;
        assert_int_equal(reb_ds_generate(g, i, &ex), REB_OK);
        assert_int_equal(reb_dataset_read_example(s, d1, i, &x, &n, &p, &sum), REB_OK);
        assert_int_equal(n, ex.n_samples);
        assert_true(sum == ex.checksum);
        assert_memory_equal(x, ex.samples, n * sizeof(float));
        assert_true(p.severity == ex.p.severity && p.seed == ex.p.seed);
        free(x);
        reb_ds_example_free(&ex);
    }
    reb_ds_generator_destroy(g);

    reb_dataset_verify_report r;
    assert_int_equal(reb_dataset_verify(d1, &r), REB_OK);
    assert_int_equal(r.expected, 8);
    assert_int_equal(r.found, 8);
    assert_int_equal(r.bad_checksum + r.manifest_bad + r.missing_chunks, 0);
    /* Running again without resume refuses; with resume there is nothing left to do. */
    reb_dataset_run_config c = reb_dataset_run_config_default(d1);
    assert_int_equal(reb_dataset_run(s, &c, NULL), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "run again with resume"));
    c.resume = 1;
    size_t before = 0;
    assert_int_equal(reb_dataset_run(s, &c, &before), REB_OK);
    assert_int_equal(before, 8);
    /* A missing chunk is reported. */
    snprintf(p1, sizeof p1, "%s/data-000001.h5", d1);
    assert_int_equal(unlink(p1), 0);
    assert_int_equal(reb_dataset_verify(d1, &r), REB_OK);
    assert_int_equal(r.missing_chunks, 1);
    assert_int_equal(r.found, 5);
    /* A different spec in the same folder is refused. */
    reb_dataset_spec *other = parse_ok("{\"seed\": 5, " CLS "}");
    c.resume = 1;
    assert_int_equal(reb_dataset_run(other, &c, NULL), REB_EINVAL);
    assert_non_null(strstr(reb_last_error(), "different spec"));
    reb_dataset_spec_destroy(other);
    /* Bad configurations. */
    c.threads = 0;
    assert_int_equal(reb_dataset_run(s, &c, NULL), REB_EINVAL);
    c.threads = 1;
    c.shard_index = 2;
    c.shard_count = 2;
    assert_int_equal(reb_dataset_run(s, &c, NULL), REB_EINVAL);
    assert_true(reb_last_error()[0] != '\0');
    assert_int_equal(reb_dataset_verify("/nonexistent-dir", &r), REB_EIO);

    test_rmtree(d1);
    test_rmtree(d3);
    test_rmtree(ds);
    free(d1);
    free(d3);
    free(ds);
    reb_dataset_spec_destroy(s);
}

/* Variable lengths (duration drawn) go to /signals_flat; a file pulse is read and resampled; both
 * round-trip and verify. */
static void test_flat_and_file_pulse(void **state)
{
    (void)state;
    char *d = test_mkdtemp("dsflat");
    char pulse[512], spec_path[512];
    snprintf(pulse, sizeof pulse, "%s/pulse.wav", d);
    /* A decaying 1.85 kHz tone at 20 kHz as the user's pulse file. */
    double x[4000];
    for (size_t k = 0; k < 4000; k++)
        x[k] = exp(-(double)k / 400.0) * sin(2 * 3.14159265358979 * 1850.0 * (double)k / 20000.0);
    assert_int_equal(reb_signal_write(pulse, REB_OUT_WAV, "x", x, 4000, 20000), REB_OK);
    snprintf(spec_path, sizeof spec_path, "%s/spec.json", d);
    FILE *f = fopen(spec_path, "w");
    assert_non_null(f);
    fprintf(f, "{\"seed\": 5, \"chunk_examples\": 2, \"pulses\": [\"synthetic\", {\"file\": \"pulse.wav\"}],"
               " \"params\": {\"duration_s\": {\"uniform\": [0.02, 0.06]}, \"pulse\": [0, 1], \"snr_db\": 6},"
               " \"classes\": [{\"fault\": \"cage\", \"order\": 0.398, \"examples\": 4},"
               "  {\"fault\": \"healthy\", \"examples\": 1}]}");
    fclose(f);
    reb_dataset_spec *s = NULL;
    assert_int_equal(reb_dataset_spec_load(&s, spec_path), REB_OK);
    char out[600];
    snprintf(out, sizeof out, "%s/out", d);
    run_into(s, out, 2, 0, 1);
    int complete = 0;
    assert_int_equal(reb_dataset_write_manifest(s, out, &complete), REB_OK);
    assert_int_equal(complete, 1);
    reb_ds_generator *g;
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    size_t lens[5];
    for (size_t i = 0; i < 5; i++) {
        reb_ds_example ex;
        float *y;
        size_t n;
        assert_int_equal(reb_ds_generate(g, i, &ex), REB_OK);
        assert_int_equal(ex.p.pulse_index, i < 4 ? i % 2 : 0);
        assert_int_equal(reb_dataset_read_example(s, out, i, &y, &n, NULL, NULL), REB_OK);
        assert_int_equal(n, ex.n_samples);
        assert_int_equal(n, (size_t)round(ex.p.duration_s * 25000));
        assert_memory_equal(y, ex.samples, n * sizeof(float));
        lens[i] = n;
        free(y);
        reb_ds_example_free(&ex);
    }
    assert_true(lens[0] != lens[1]);
    reb_ds_generator_destroy(g);
    reb_dataset_verify_report r;
    assert_int_equal(reb_dataset_verify(out, &r), REB_OK);
    assert_int_equal(r.found, 5);
    assert_int_equal(r.bad_checksum + r.manifest_bad + r.missing_chunks, 0);
    reb_dataset_spec_destroy(s);
    /* A missing pulse file is reported with its index when generating. */
    assert_int_equal(reb_dataset_spec_parse(&s, "{\"pulses\": [{\"file\": \"/nonexistent/p.wav\"}], " CLS "}", NULL),
                     REB_OK);
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    reb_ds_example ex;
    assert_int_not_equal(reb_ds_generate(g, 0, &ex), REB_OK);
    assert_non_null(strstr(reb_last_error(), "pulses[0]"));
    reb_ds_generator_destroy(g);
    reb_dataset_spec_destroy(s);
    test_rmtree(d);
    free(d);
}

static void test_rtf_run(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok("{\"seed\": 3, \"run_to_failure\": {\"duration_s\": 1.5, \"window_s\": 0.5,"
                                   " \"block_s\": 0.3, \"law\": \"step\", \"severity_start\": 0.25,"
                                   " \"steps\": [[1.0, 1.0]], \"fault\": \"outer\", \"order\": 3.5848,"
                                   " \"params\": {\"speed\": \"constant\", \"shaft_hz\": 29.95, \"jitter\": 0}}}");
    char *d = test_mkdtemp("dsrtf");
    assert_int_equal(reb_dataset_rtf_run(s, d, NULL, NULL, NULL, NULL), REB_OK);
    char path[512];
    snprintf(path, sizeof path, "%s/windows.csv", d);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[512];
    assert_non_null(fgets(line, sizeof line, f));
    double rms[3];
    for (int w = 0; w < 3; w++) {
        unsigned idx;
        double t0, t1, sev, rul, n_imp;
        assert_non_null(fgets(line, sizeof line, f));
        assert_int_equal(sscanf(line, "%u,%lf,%lf,%lf,%lf,%lf,%lf", &idx, &t0, &t1, &sev, &rul, &rms[w], &n_imp), 7);
        assert_true(sev == (w < 2 ? 0.25 : 1.0));
        assert_true(fabs(rul - (1.5 - t1)) < 1e-12);
        /* 3.5848 x 29.95 Hz x 0.5 s = 53.7 impacts per window */
        assert_true(fabs(n_imp - 53.7) <= 1.0);
    }
    fclose(f);
    /* No noise, periodic impacts: the rms scales with the severity (4x), to within the pulse
     * content that spills across window edges (a few %). */
    assert_true(fabs(rms[2] / rms[1] - 4.0) < 0.2);
    assert_int_equal(reb_dataset_rtf_run(s, "/nonexistent/dir/x", NULL, NULL, NULL, NULL), REB_EIO);
    reb_dataset_spec_destroy(s);
    s = parse_ok(spec_gen);
    assert_int_equal(reb_dataset_rtf_run(s, d, NULL, NULL, NULL, NULL), REB_EINVAL);
    reb_dataset_spec_destroy(s);
    test_rmtree(d);
    free(d);
}

/* Rows longer than one HDF5 chunk (262144 samples): pre-compressed chunks, the last one padded. */
static void test_long_rows(void **state)
{
    (void)state;
    reb_dataset_spec *s = parse_ok("{\"seed\": 4, \"params\": {\"fs_hz\": 2000, \"duration_s\": 140, \"snr_db\": 3,"
                                   " \"shaft_hz\": 10, \"amp_mode\": \"none\"},"
                                   " \"classes\": [{\"fault\": \"outer\", \"order\": 3.1, \"examples\": 2}]}");
    char *d = test_mkdtemp("dslong");
    run_into(s, d, 2, 0, 1);
    reb_ds_generator *g;
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    for (size_t i = 0; i < 2; i++) {
        reb_ds_example ex;
        float *x;
        size_t n;
        assert_int_equal(reb_ds_generate(g, i, &ex), REB_OK);
        assert_int_equal(reb_dataset_read_example(s, d, i, &x, &n, NULL, NULL), REB_OK);
        assert_int_equal(n, 280000);
        assert_memory_equal(x, ex.samples, n * sizeof(float));
        free(x);
        reb_ds_example_free(&ex);
    }
    reb_ds_generator_destroy(g);
    test_rmtree(d);
    free(d);
    reb_dataset_spec_destroy(s);
}

/* Background: a real healthy-machine recording (CWRU 97, drive end, 48 kHz, PROVENANCE.md in the
 * shared data) added under a healthy class: with no noise each sample is exactly
 * float(gain * recording[(offset + k) mod n]). */
static void test_background_real(void **state)
{
    (void)state;
    char path[1024];
    if (!test_data_path(path, sizeof path, "cwru/97_DE.f32")) {
        skip();
        return;
    }
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    size_t nb = (size_t)ftell(f) / 4;
    fseek(f, 0, SEEK_SET);
    unsigned char *raw = malloc(nb * 4);
    assert_non_null(raw);
    assert_int_equal(fread(raw, 4, nb, f), nb);
    fclose(f);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"seed\": 31, \"background\": {\"file\": \"%s\", \"fs_hz\": 48000},"
             " \"params\": {\"fs_hz\": 48000, \"duration_s\": 0.05, \"background_gain\": 0.5},"
             " \"classes\": [{\"fault\": \"healthy\", \"examples\": 2},"
             "  {\"fault\": \"outer\", \"bearing\": \"6205\", \"examples\": 1, \"params\": {\"background_gain\": 0}}]}",
             path);
    reb_dataset_spec *s = parse_ok(json);
    reb_ds_generator *g;
    assert_int_equal(reb_ds_generator_create(&g, s), REB_OK);
    size_t offsets[2];
    for (size_t i = 0; i < 2; i++) {
        reb_ds_example ex;
        assert_int_equal(reb_ds_generate(g, i, &ex), REB_OK);
        assert_int_equal(ex.n_samples, 2400);
        assert_true(ex.p.background_gain == 0.5);
        offsets[i] = ex.p.background_offset;
        assert_true(offsets[i] < nb);
        for (size_t k = 0; k < ex.n_samples; k++) {
            const unsigned char *b = raw + 4 * ((offsets[i] + k) % nb);
            uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
            float r;
            memcpy(&r, &u, 4);
            if (ex.samples[k] != (float)(0.5 * (double)r))
                fail_msg("example %zu sample %zu: %g, want %g", i, k, (double)ex.samples[k], 0.5 * (double)r);
        }
        reb_ds_example_free(&ex);
    }
    assert_true(offsets[0] != offsets[1]);
    /* Gain 0 keeps the fault signal alone. */
    reb_ds_example ex;
    assert_int_equal(reb_ds_generate(g, 2, &ex), REB_OK);
    assert_true(ex.p.background_gain == 0 && ex.p.background_offset == 0);
    reb_ds_example_free(&ex);
    reb_ds_generator_destroy(g);
    reb_dataset_spec_destroy(s);
    free(raw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hashes),          cmocka_unit_test(test_spec_structure),
        cmocka_unit_test(test_distributions),   cmocka_unit_test(test_bad_specs),
        cmocka_unit_test(test_rtf_severity),    cmocka_unit_test(test_generate_physics),
        cmocka_unit_test(test_run_threads_verify), cmocka_unit_test(test_flat_and_file_pulse),
        cmocka_unit_test(test_run_cancel),
        cmocka_unit_test(test_verify_lying_table),
        cmocka_unit_test(test_rtf_run),         cmocka_unit_test(test_long_rows),
        cmocka_unit_test(test_background_real),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
