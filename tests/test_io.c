/* File input/output: round trips of every output format, every input kind, cut/DC/resampling
 * numbers, the real CWRU file, provoked errors, atomic output sets.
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
#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <matio.h>
#include <sndfile.h>
#include <zlib.h>

#include "rebsim/error.h"
#include "rebsim/io.h"
#include "support/test_util.h"

#define TWO_PI 6.283185307179586476925

/* ---------------------------------------------------------------- helpers */

typedef struct {
    char *dir;
    char path[4096];
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (!f) return -1;
    f->dir = test_mkdtemp("io");
    if (!f->dir) {
        free(f);
        return -1;
    }
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    test_rmtree(f->dir);
    free(f->dir);
    free(f);
    return 0;
}

/* f->path = dir/name */
static const char *at(fixture *f, const char *name)
{
    snprintf(f->path, sizeof f->path, "%s/%s", f->dir, name);
    return f->path;
}

static void put_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fputs(text, fp) >= 0, 1);
    assert_int_equal(fclose(fp), 0);
}

static void put_bytes(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

/* A test signal with entropy in every digit. */
static void make_signal(double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        x[i] = 2.385 * sin(0.3711 * (double)i) + 0.0137 * cos(1.93 * (double)i) - 0.4123 + 1e-9 * (double)i;
}

static void expect_error(int rc, int code, const char *needle)
{
    assert_int_equal(rc, code);
    assert_true(strlen(reb_last_error()) > 0);
    if (needle && !strstr(reb_last_error(), needle)) {
        print_error("message '%s' lacks '%s'\n", reb_last_error(), needle);
        fail();
    }
}

static reb_read_options opts_fs(double fs_hz)
{
    reb_read_options o = reb_read_options_default();
    o.fs_hz = fs_hz;
    return o;
}

/* ---------------------------------------------------------------- round trips of the writers */

static void test_roundtrip_csv_exact(void **state)
{
    fixture *f = *state;
    enum { N = 1500 };
    double x[N];
    make_signal(x, N);
    assert_int_equal(reb_signal_write(at(f, "a.csv"), REB_OUT_CSV, "accel_g", x, N, 12000), REB_OK);
    reb_signal s;
    reb_read_options o = opts_fs(12000);
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, N);
    assert_true(s.fs_hz == 12000);
    for (size_t i = 0; i < N; i++)
        assert_true(s.x[i] == x[i]); /* %.17g: exact for doubles */
    reb_signal_free(&s);
    assert_null(s.x);

    reb_table t;
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_int_equal(t.n_rows, N);
    assert_int_equal(t.n_cols, 1);
    assert_non_null(t.names);
    assert_string_equal(t.names[0], "accel_g");
    assert_int_equal(reb_table_column(&t, "ACCEL_G"), 0);
    assert_int_equal(reb_table_column(&t, "other"), -1);
    reb_table_free(&t);
}

/* One column by its header name: only its cells are numbers (text in the others is accepted), the
 * values those of reb_table_read, and what it refuses: no such column, no header, a bad cell of the
 * column itself (line and column named), a row with the wrong number of cells. */
static void test_table_read_column(void **state)
{
    fixture *f = *state;
    put_text(at(f, "imp.csv"), "# impacts\nindex,T_s,label\n0,0.5,first\n\n1,1.25e0,second # note\n2,2.0000000000000004,x\n");
    double *x = NULL;
    size_t n = 0;
    assert_int_equal(reb_table_read_column(f->path, "t_s", &x, &n), REB_OK);
    assert_int_equal(n, 3);
    assert_true(x[0] == 0.5 && x[1] == 1.25 && x[2] == 2.0000000000000004);
    free(x);
    reb_table t; /* the whole table is refused: a text column */
    assert_int_equal(reb_table_read(&t, f->path), REB_EFORMAT);
    assert_int_equal(reb_table_read_column(f->path, "index", &x, &n), REB_OK);
    assert_true(n == 3 && x[2] == 2.0);
    free(x);
    expect_error(reb_table_read_column(f->path, "time", &x, &n), REB_ENODATA, "no column 'time'");
    assert_null(x);
    put_text(at(f, "bad.csv"), "t_s,v\n0.1,1\nzero,2\n");
    expect_error(reb_table_read_column(f->path, "t_s", &x, &n), REB_EFORMAT, "line 3, column 1: 'zero' is not a number");
    put_text(at(f, "short.csv"), "a,t_s\n1,2\n3\n");
    expect_error(reb_table_read_column(f->path, "t_s", &x, &n), REB_EFORMAT, "line 3: 1 column, expected 2");
    put_text(at(f, "nohead.csv"), "1,2\n3,4\n");
    expect_error(reb_table_read_column(f->path, "t_s", &x, &n), REB_ENODATA, "no header line");
    /* the same values as the whole table's column */
    put_text(at(f, "num.csv"), "t_s,a\n0.1,7\n0.30000000000000004,8\n1e-300,9\n");
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_int_equal(reb_table_read_column(f->path, "T_S", &x, &n), REB_OK);
    assert_int_equal(n, t.n_rows);
    for (size_t i = 0; i < n; i++) assert_true(x[i] == t.data[i * t.n_cols]);
    free(x);
    reb_table_free(&t);
}

static void test_roundtrip_csv_channels(void **state)
{
    fixture *f = *state;
    enum { N = 300 };
    double x[2 * N];
    make_signal(x, 2 * N);
    reb_writer *w;
    assert_int_equal(reb_writer_create(&w, at(f, "two.csv"), REB_OUT_CSV, "ch", 8000, 2), REB_OK);
    assert_int_equal(reb_writer_write(w, x, 100), REB_OK); /* streamed in two pieces */
    assert_int_equal(reb_writer_write(w, x + 200, N - 100), REB_OK);
    assert_int_equal(reb_writer_frames(w), N);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    reb_table t;
    /* a name per channel is kept as given */
    assert_int_equal(reb_signal_write(at(f, "named.csv"), REB_OUT_CSV, "x", x, 1, 10), REB_OK);
    assert_int_equal(reb_writer_create(&w, at(f, "named.csv"), REB_OUT_CSV, "force N,resp g", 10, 2), REB_OK);
    assert_int_equal(reb_writer_write(w, x, 3), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_int_equal(t.n_rows, 3);
    assert_string_equal(t.names[1], "resp g");
    assert_true(t.data[5] == x[5]);
    reb_table_free(&t);

    assert_int_equal(reb_table_read(&t, at(f, "two.csv")), REB_OK);
    assert_int_equal(t.n_rows, N);
    assert_int_equal(t.n_cols, 2);
    assert_string_equal(t.names[0], "ch_0");
    assert_string_equal(t.names[1], "ch_1");
    for (size_t i = 0; i < 2 * N; i++)
        assert_true(t.data[i] == x[i]);
    reb_table_free(&t);
    /* channel 1 by name and by index */
    reb_signal s;
    reb_read_options o = opts_fs(8000);
    o.variable = "CH_1";
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.x[7] == x[2 * 7 + 1]);
    reb_signal_free(&s);
    o.variable = NULL;
    o.channel = 1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, N);
    assert_true(s.x[N - 1] == x[2 * N - 1]);
    reb_signal_free(&s);
}

static void test_roundtrip_mat_exact(void **state)
{
    fixture *f = *state;
    enum { N = 2049 };
    double x[N];
    make_signal(x, N);
    assert_int_equal(reb_signal_write(at(f, "a.mat"), REB_OUT_MAT, "X001_DE_time", x, N, 48000), REB_OK);
    reb_signal s;
    /* the only array, and fs from the scalar fs_hz written beside it */
    assert_int_equal(reb_signal_read(&s, f->path, NULL), REB_OK);
    assert_int_equal(s.n, N);
    assert_true(s.fs_hz == 48000);
    for (size_t i = 0; i < N; i++)
        assert_true(s.x[i] == x[i]);
    reb_signal_free(&s);
    /* same content, same bytes: no creation date in the file */
    uint64_t h = test_file_hash(f->path);
    assert_int_equal(reb_signal_write(at(f, "b.mat"), REB_OUT_MAT, "X001_DE_time", x, N, 48000), REB_OK);
    assert_true(h != 0 && h == test_file_hash(f->path));
}

static void test_roundtrip_mat_channels(void **state)
{
    fixture *f = *state;
    enum { N = 500 };
    double x[3 * N];
    make_signal(x, 3 * N);
    reb_writer *w;
    assert_int_equal(reb_writer_create(&w, at(f, "m.mat"), REB_OUT_MAT, "acc", 25600, 3), REB_OK);
    assert_int_equal(reb_writer_write(w, x, N), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    for (size_t c = 0; c < 3; c++) {
        reb_signal s;
        reb_read_options o = reb_read_options_default();
        o.variable = "acc";
        o.channel = c;
        assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
        assert_int_equal(s.n, N);
        for (size_t i = 0; i < N; i++)
            assert_true(s.x[i] == x[3 * i + c]);
        reb_signal_free(&s);
    }
}

/* One-channel MAT files stream to disk (level 5 written directly): blocks of any size, libmatio
 * reads the variable (class, dimensions, every value) and fs_hz; names of every padding length;
 * an empty signal; the format limits. */
static void test_mat_streaming(void **state)
{
    fixture *f = *state;
    enum { N = 5003 };
    static double x[N];
    make_signal(x, N);
    static const char *const names[] = {"a", "abcd", "abcde", "abcdefgh", "signal_9"};
    for (size_t k = 0; k < 5; k++) {
        reb_writer *w;
        assert_int_equal(reb_writer_create(&w, at(f, "s.mat"), REB_OUT_MAT, names[k], 25000, 1), REB_OK);
        for (size_t i = 0, b = 1; i < N; i += b, b = b * 3 % 1000 + 1)
            assert_int_equal(reb_writer_write(w, x + i, i + b <= N ? b : N - i), REB_OK);
        assert_int_equal(reb_writer_frames(w), N);
        assert_int_equal(reb_writer_commit(w), REB_OK);
        reb_writer_destroy(w);
        mat_t *m = Mat_Open(f->path, MAT_ACC_RDONLY);
        assert_non_null(m);
        assert_int_equal(Mat_GetVersion(m), MAT_FT_MAT5);
        matvar_t *v = Mat_VarRead(m, names[k]);
        assert_non_null(v);
        assert_int_equal(v->class_type, MAT_C_DOUBLE);
        assert_int_equal(v->rank, 2);
        assert_true(v->dims[0] == N && v->dims[1] == 1);
        for (size_t i = 0; i < N; i++)
            assert_true(((const double *)v->data)[i] == x[i]);
        Mat_VarFree(v);
        v = Mat_VarRead(m, "fs_hz");
        assert_non_null(v);
        assert_true(v->dims[0] == 1 && v->dims[1] == 1 && *(const double *)v->data == 25000.0);
        Mat_VarFree(v);
        Mat_Close(m);
    }
    /* no frames: a 0 x 1 variable */
    reb_writer *w;
    assert_int_equal(reb_writer_create(&w, at(f, "e.mat"), REB_OUT_MAT, "x", 1000, 1), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    mat_t *m = Mat_Open(f->path, MAT_ACC_RDONLY);
    assert_non_null(m);
    matvar_t *v = Mat_VarReadInfo(m, "x");
    assert_non_null(v);
    assert_true(v->dims[0] == 0 && v->dims[1] == 1);
    Mat_VarFree(v);
    Mat_Close(m);
    /* limits: MAT variables of at most 2^31 - 1 bytes (MATLAB), WAV data of at most 4 GiB */
    assert_true(reb_out_format_max_frames(REB_OUT_MAT, 1) == 268435441u);
    assert_true(reb_out_format_max_frames(REB_OUT_MAT, 3) == 268435441u / 3);
    assert_true(reb_out_format_max_frames(REB_OUT_WAV, 1) == (4294967295u - 64u) / 4u);
    assert_true(reb_out_format_max_frames(REB_OUT_F32, 2) == SIZE_MAX / 2);
}

/* A .mat file made with libmatio directly: other classes, an fs scalar, compression, bad variables. */
static void test_read_mat_variants(void **state)
{
    fixture *f = *state;
    mat_t *m = Mat_CreateVer(at(f, "v.mat"), NULL, MAT_FT_MAT5);
    assert_non_null(m);
    float acc[6] = {0.5f, -0.25f, 1.75f, 3.0f, -2.5f, 0.125f};
    int16_t raw[6] = {-32768, -1, 0, 1, 1234, 32767};
    double fs = 51200, re[2] = {1, 2}, im[2] = {3, 4};
    size_t d6[2] = {1, 6}, d1[2] = {1, 1}, d2[2] = {2, 1}, dc[2] = {1, 5};
    struct mat_complex_split_t z = {re, im};
    matvar_t *v[5] = {
        Mat_VarCreate("acc", MAT_C_SINGLE, MAT_T_SINGLE, 2, d6, acc, 0),
        Mat_VarCreate("raw", MAT_C_INT16, MAT_T_INT16, 2, d6, raw, 0),
        Mat_VarCreate("Fs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d1, &fs, 0),
        Mat_VarCreate("z", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d2, &z, MAT_F_COMPLEX),
        Mat_VarCreate("label", MAT_C_CHAR, MAT_T_UINT8, 2, dc, "hello", 0),
    };
    for (int i = 0; i < 5; i++) {
        assert_non_null(v[i]);
        assert_int_equal(Mat_VarWrite(m, v[i], MAT_COMPRESSION_ZLIB), 0);
        Mat_VarFree(v[i]);
    }
    Mat_Close(m);

    reb_signal s;
    reb_read_options o = reb_read_options_default();
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "acc, raw"); /* ambiguous */
    o.variable = "raw";
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.fs_hz == 51200); /* from the scalar Fs */
    assert_int_equal(s.n, 6);
    for (size_t i = 0; i < 6; i++)
        assert_true(s.x[i] == (double)raw[i]);
    reb_signal_free(&s);
    o.variable = "acc";
    o.start_s = 2.0 / 51200; /* cut in samples of the file's rate */
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 4);
    assert_true(s.x[0] == 1.75 && s.x[3] == 0.125);
    reb_signal_free(&s);
    o.start_s = 0;
    o.fs_hz = 48000;
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "51200");
    o.fs_hz = 0;
    o.variable = "z";
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "complex");
    o.variable = "label";
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "char");
    o.variable = "acc";
    o.channel = 1;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "column 1");
}

static void test_roundtrip_wav_float(void **state)
{
    fixture *f = *state;
    enum { N = 4000 };
    double x[N];
    make_signal(x, N);
    assert_int_equal(reb_signal_write(at(f, "a.wav"), REB_OUT_WAV, "sig", x, N, 25600), REB_OK);
    reb_signal s;
    assert_int_equal(reb_signal_read(&s, f->path, NULL), REB_OK);
    assert_int_equal(s.n, N);
    assert_true(s.fs_hz == 25600);
    /* float WAV: stored as float32, read back unscaled (values beyond +-1 kept) */
    for (size_t i = 0; i < N; i++)
        assert_true(s.x[i] == (double)(float)x[i]);
    reb_signal_free(&s);
    /* deterministic bytes (no PEAK chunk with a time stamp) */
    uint64_t h = test_file_hash(f->path);
    assert_int_equal(reb_signal_write(at(f, "b.wav"), REB_OUT_WAV, "sig", x, N, 25600), REB_OK);
    assert_true(h != 0 && h == test_file_hash(f->path));
}

static void test_roundtrip_f32(void **state)
{
    fixture *f = *state;
    enum { N = 5000 };
    double x[2 * N];
    make_signal(x, 2 * N);
    assert_int_equal(reb_signal_write(at(f, "a.f32"), REB_OUT_F32, NULL, x, N, 12000), REB_OK);
    struct stat st;
    assert_int_equal(stat(f->path, &st), 0);
    assert_int_equal((size_t)st.st_size, 4 * N); /* headerless */
    reb_signal s;
    reb_read_options o = opts_fs(12000);
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, N);
    for (size_t i = 0; i < N; i++)
        assert_true(s.x[i] == (double)(float)x[i]);
    reb_signal_free(&s);
    /* little-endian on disk: the first 4 bytes are the float's LE bytes */
    unsigned char b[4];
    FILE *fp = fopen(f->path, "rb");
    assert_non_null(fp);
    assert_int_equal(fread(b, 1, 4, fp), 4);
    fclose(fp);
    float v = (float)x[0];
    uint32_t u;
    memcpy(&u, &v, 4);
    assert_int_equal((uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24, u);
}

/* ---------------------------------------------------------------- input kinds */

/* Write frames of doubles (interleaved) with libsndfile in the given format. */
static void put_sndfile(const char *path, int format, int rate, int channels, const double *x, size_t frames)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    info.samplerate = rate;
    info.channels = channels;
    info.format = format;
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    assert_non_null(sf);
    assert_int_equal(sf_writef_double(sf, x, (sf_count_t)frames), frames);
    sf_close(sf);
}

static void test_read_flac_and_pcm_wav(void **state)
{
    fixture *f = *state;
    enum { N = 1000 };
    short pcm[2 * N];
    for (size_t i = 0; i < N; i++) {
        pcm[2 * i] = (short)((int)(i * 37u % 65536u) - 32768);
        pcm[2 * i + 1] = (short)(1000 - (int)i);
    }
    static const int formats[2] = {SF_FORMAT_FLAC | SF_FORMAT_PCM_16, SF_FORMAT_WAV | SF_FORMAT_PCM_16};
    static const char *const names[2] = {"a.flac", "a.wav"};
    for (int k = 0; k < 2; k++) {
        /* written as int16 (libsndfile scales doubles by 32767 on write but 1/32768 on read) */
        SF_INFO info;
        memset(&info, 0, sizeof info);
        info.samplerate = 44100;
        info.channels = 2;
        info.format = formats[k];
        SNDFILE *sf = sf_open(at(f, names[k]), SFM_WRITE, &info);
        assert_non_null(sf);
        assert_int_equal(sf_writef_short(sf, pcm, N), N);
        sf_close(sf);
        for (size_t c = 0; c < 2; c++) {
            reb_signal s;
            reb_read_options o = reb_read_options_default();
            o.channel = c;
            assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
            assert_int_equal(s.n, N);
            assert_true(s.fs_hz == 44100);
            /* integer PCM normalised by 2^15: exact in double */
            for (size_t i = 0; i < N; i++)
                assert_true(s.x[i] == (double)pcm[2 * i + c] / 32768.0);
            reb_signal_free(&s);
        }
        reb_signal s;
        reb_read_options o = reb_read_options_default();
        o.channel = 2;
        expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "channel 2");
        o.channel = 0;
        o.fs_hz = 48000;
        expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "44100");
        assert_null(s.x);
    }
}

/* Copy the first keep bytes of src to dst. */
static void put_head(const char *src, const char *dst, size_t keep)
{
    FILE *in = fopen(src, "rb");
    assert_non_null(in);
    char *b = malloc(keep);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, keep, in), keep);
    fclose(in);
    put_bytes(dst, b, keep);
    free(b);
}

static void test_read_truncated_audio(void **state)
{
    fixture *f = *state;
    enum { N = 20000 };
    static double x[N];
    make_signal(x, N);
    for (size_t i = 0; i < N; i++)
        x[i] *= 0.3; /* within +-1 for the PCM files */
    static const int formats[3] = {SF_FORMAT_WAV | SF_FORMAT_FLOAT, SF_FORMAT_AIFF | SF_FORMAT_PCM_16,
                                   SF_FORMAT_FLAC | SF_FORMAT_PCM_16};
    static const char *const names[3] = {"full.wav", "full.aiff", "full.flac"};
    static const char *const cut[3] = {"cut.wav", "cut.aiff", "cut.flac"};
    for (int k = 0; k < 3; k++) {
        put_sndfile(at(f, names[k]), formats[k], 8000, 1, x, N);
        struct stat st;
        assert_int_equal(stat(f->path, &st), 0);
        char full[4200];
        snprintf(full, sizeof full, "%s", f->path);
        reb_signal s;
        assert_int_equal(reb_signal_read(&s, full, NULL), REB_OK);
        assert_int_equal(s.n, N);
        reb_signal_free(&s);
        /* the file cut to 60 %: an error, never a silently shorter signal */
        put_head(full, at(f, cut[k]), (size_t)st.st_size * 6 / 10);
        expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "truncated");
        assert_null(s.x);
    }
}

/* The exact-length path of uncompressed audio (the whole record allocated at once, one channel
 * decoded straight into it in blocks of 2^20 frames) against the growing path of a compressed file
 * holding the same samples: a record longer than two blocks, whole and cut across a block edge, mono
 * float and PCM, a stereo PCM channel, a container per family (WAV, W64, AIFF, AU, CAF); each equal
 * sample for sample to what was written. */
static void test_read_audio_exact_paths(void **state)
{
    fixture *f = *state;
    const size_t N = ((size_t)1 << 21) + 4321;
    int16_t *pcm = malloc(2 * N * sizeof *pcm);
    float *fl = malloc(N * sizeof *fl);
    assert_non_null(pcm);
    assert_non_null(fl);
    for (size_t i = 0; i < N; i++) {
        pcm[2 * i] = (int16_t)((int)(i * 7919u % 65536u) - 32768);
        pcm[2 * i + 1] = (int16_t)(12345 - (int)(i % 24690u));
        fl[i] = (float)(2.385 * sin(0.3711 * (double)i) - 0.4123);
    }
    static const struct {
        const char *name;
        int format, channels;
    } files[] = {{"f.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 1},   {"p.w64", SF_FORMAT_W64 | SF_FORMAT_PCM_16, 1},
                 {"s.aiff", SF_FORMAT_AIFF | SF_FORMAT_PCM_16, 2}, {"s.au", SF_FORMAT_AU | SF_FORMAT_PCM_16, 2},
                 {"f.caf", SF_FORMAT_CAF | SF_FORMAT_FLOAT, 1},    {"s.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 2}};
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
        const int chans = files[k].channels, is_float = (files[k].format & SF_FORMAT_SUBMASK) == SF_FORMAT_FLOAT;
        SF_INFO info;
        memset(&info, 0, sizeof info);
        info.samplerate = 8000;
        info.channels = chans;
        info.format = files[k].format;
        SNDFILE *sf = sf_open(at(f, files[k].name), SFM_WRITE, &info);
        assert_non_null(sf);
        if (is_float) assert_int_equal(sf_writef_float(sf, fl, (sf_count_t)N), N);
        else if (chans == 2) assert_int_equal(sf_writef_short(sf, pcm, (sf_count_t)N), N);
        else { /* channel 0 alone */
            int16_t *mono = malloc(N * sizeof *mono);
            assert_non_null(mono);
            for (size_t i = 0; i < N; i++) mono[i] = pcm[2 * i];
            assert_int_equal(sf_writef_short(sf, mono, (sf_count_t)N), N);
            free(mono);
        }
        sf_close(sf);
        for (int cut = 0; cut < 2; cut++)
            for (size_t c = 0; c < (size_t)chans; c++) {
                reb_read_options o = reb_read_options_default();
                o.channel = c;
                size_t i0 = 0, n = N;
                if (cut) { /* frames 1048000 .. 1048000 + 1000 * 8 - 1: across the first block's end */
                    o.start_s = 131.0;
                    o.length_s = 1.0;
                    i0 = 1048000;
                    n = 8000;
                }
                reb_signal s;
                assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
                assert_int_equal(s.n, n);
                for (size_t i = 0; i < n; i++) {
                    const double want = is_float ? (double)fl[i0 + i] : (double)pcm[2 * (i0 + i) + c] / 32768.0;
                    if (s.x[i] != want) fail_msg("%s channel %zu cut %d: sample %zu is %.17g, written %.17g",
                                                 files[k].name, c, cut, i0 + i, s.x[i], want);
                }
                reb_signal_free(&s);
            }
    }
    free(pcm);
    free(fl);
}

static void test_read_f64(void **state)
{
    fixture *f = *state;
    enum { N = 257 };
    double x[N];
    unsigned char bytes[8 * N];
    make_signal(x, N);
    for (size_t i = 0; i < N; i++) {
        uint64_t u;
        memcpy(&u, &x[i], 8);
        for (int b = 0; b < 8; b++)
            bytes[8 * i + (size_t)b] = (unsigned char)(u >> (8 * b));
    }
    put_bytes(at(f, "a.f64"), bytes, sizeof bytes);
    reb_signal s;
    reb_read_options o = opts_fs(1000);
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, N);
    for (size_t i = 0; i < N; i++)
        assert_true(s.x[i] == x[i]);
    reb_signal_free(&s);
    /* the kind can be forced whatever the name */
    put_bytes(at(f, "a.bin"), bytes, sizeof bytes);
    o.kind = REB_FILE_F64;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.x[N - 1] == x[N - 1]);
    reb_signal_free(&s);
}

static void test_read_text_variants(void **state)
{
    fixture *f = *state;
    reb_signal s;
    reb_read_options o = opts_fs(2000);

    /* one column, fs given; comments and blank lines; CRLF */
    put_text(at(f, "one.txt"), "# recorded 2026\r\n0.25\r\n\r\n-1.5e-3 # inline comment\r\n3.125\r\n");
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 3);
    assert_true(s.x[0] == 0.25 && s.x[1] == -1.5e-3 && s.x[2] == 3.125);
    assert_true(s.fs_hz == 2000);
    reb_signal_free(&s);

    /* two columns time,value without header: fs from the time step */
    char buf[8192];
    size_t used = 0;
    for (int i = 0; i < 100; i++)
        used += (size_t)snprintf(buf + used, sizeof buf - used, "%.17g,%.17g\n", (double)i / 8000.0,
                                 sin(0.1 * i));
    put_text(at(f, "tv.csv"), buf);
    reb_read_options d = reb_read_options_default();
    assert_int_equal(reb_signal_read(&s, f->path, &d), REB_OK);
    assert_int_equal(s.n, 100);
    assert_true(fabs(s.fs_hz - 8000) < 1e-9 * 8000);
    assert_true(s.x[37] == sin(0.1 * 37));
    reb_signal_free(&s);

    /* whitespace columns with a header: time column named "t_s", value chosen by name */
    put_text(at(f, "ws.dat"), "t_s   force_N  resp_g\n0 1.5 -2\n0.001\t2.5  -3\n0.002 3.5 -4\n");
    d.variable = "resp_g";
    assert_int_equal(reb_signal_read(&s, f->path, &d), REB_OK);
    assert_int_equal(s.n, 3);
    assert_true(fabs(s.fs_hz - 1000) < 1e-9);
    assert_true(s.x[0] == -2 && s.x[2] == -4);
    reb_signal_free(&s);
    d.variable = NULL;
    d.channel = 0; /* the first value column: force */
    assert_int_equal(reb_signal_read(&s, f->path, &d), REB_OK);
    assert_true(s.x[1] == 2.5);
    reb_signal_free(&s);
    d.variable = "nope";
    expect_error(reb_signal_read(&s, f->path, &d), REB_ENODATA, "force_N");

    /* semicolons with decimal commas, quoted header, BOM, trailing delimiter */
    put_text(at(f, "semi.csv"), "\xEF\xBB\xBF\"a\";\"b\";\n1,25;-0,5;\n2,75;7;\n");
    reb_table t;
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_int_equal(t.n_rows, 2);
    assert_int_equal(t.n_cols, 2);
    assert_string_equal(t.names[0], "a");
    assert_string_equal(t.names[1], "b");
    assert_true(t.data[0] == 1.25 && t.data[1] == -0.5 && t.data[2] == 2.75 && t.data[3] == 7);
    reb_table_free(&t);
    /* header "a;b": not time-like, so both are value columns and fs is needed */
    o = opts_fs(100);
    o.channel = 1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.x[0] == -0.5 && s.x[1] == 7);
    reb_signal_free(&s);

    /* tabs */
    put_text(at(f, "tab.tsv"), "time\tx\n0\t1\n0.5\t2\n1\t3\n");
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_int_equal(t.n_cols, 2);
    assert_int_equal(reb_table_column(&t, "X"), 1);
    reb_table_free(&t);
    d = reb_read_options_default();
    assert_int_equal(reb_signal_read(&s, f->path, &d), REB_OK);
    assert_true(s.fs_hz == 2);
    reb_signal_free(&s);
}

/* Write an .npy v1.0 file: header dict text, then the data bytes. */
static void put_npy(const char *path, const char *dict, const void *data, size_t n)
{
    char head[128];
    size_t len = strlen(dict);
    size_t total = 10 + len + 1;
    size_t pad = (64 - total % 64) % 64;
    assert_true(len + pad + 1 < sizeof head);
    memcpy(head, dict, len);
    memset(head + len, ' ', pad);
    head[len + pad] = '\n';
    size_t hl = len + pad + 1;
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    unsigned char pre[10] = {
        0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, (unsigned char)(hl & 255), (unsigned char)(hl >> 8)};
    assert_int_equal(fwrite(pre, 1, 10, fp), 10);
    assert_int_equal(fwrite(head, 1, hl, fp), hl);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

static void test_read_npy(void **state)
{
    fixture *f = *state;
    reb_signal s;
    reb_read_options o = opts_fs(100);
    /* 1-D little-endian float32 */
    const float v[5] = {0.5f, -1.25f, 3.0f, 1e-3f, -7.5f};
    put_npy(at(f, "a.npy"), "{'descr': '<f4', 'fortran_order': False, 'shape': (5,), }", v, sizeof v);
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 5);
    for (size_t i = 0; i < 5; i++)
        assert_true(s.x[i] == (double)v[i]);
    reb_signal_free(&s);
    /* big-endian int16, shape (2, 3), Fortran order: rows are the channels */
    /* column-major storage of [[1, -2, 300], [4, 5, -32768]] */
    const unsigned char be[12] = {0, 1, 0, 4, 0xFF, 0xFE, 0, 5, 0x01, 0x2C, 0x80, 0x00};
    put_npy(at(f, "b.npy"), "{'descr': '>i2', 'fortran_order': True, 'shape': (2, 3), }", be, sizeof be);
    o.channel = 1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 3);
    assert_true(s.x[0] == 4 && s.x[1] == 5 && s.x[2] == -32768);
    reb_signal_free(&s);
    /* (N, 2) float64 without a time channel: columns are channels, fs needed */
    double st[8] = {1, 10, 2, 20, 4, 40, 8, 80};
    put_npy(at(f, "c.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 2), }", st, sizeof st);
    o.channel = 1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.n == 4 && s.x[3] == 80 && s.fs_hz == 100);
    reb_signal_free(&s);
    o.channel = 2;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "channel 2");
    /* with a time row: fs from it, value rows counted after it */
    double tv[6] = {0, 0.25, 0.5, 7, 8, 9};
    put_npy(at(f, "d.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }", tv, sizeof tv);
    reb_read_options d = reb_read_options_default();
    assert_int_equal(reb_signal_read(&s, f->path, &d), REB_OK);
    assert_true(s.n == 3 && s.fs_hz == 4 && s.x[0] == 7 && s.x[2] == 9);
    reb_signal_free(&s);
    /* errors */
    put_npy(at(f, "e.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", st, 24);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");
    put_npy(at(f, "g.npy"), "{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", st, 16);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "dtype");
    put_npy(at(f, "h.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, 2), }", st, 32);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "2 dimensions");
    put_text(at(f, "i.npy"), "not numpy");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "NumPy");
}

static void test_impact_npy_equals_f32(void **state)
{
    (void)state;
    char np[4096], fp[4096], rp[4096];
    if (!test_data_path(np, sizeof np, "impact-pyfrf/measurements_1.npy") ||
        !test_data_path(fp, sizeof fp, "impact-pyfrf/impact1_force.f32") ||
        !test_data_path(rp, sizeof rp, "impact-pyfrf/impact1_resp.f32")) {
        skip();
        return;
    }
    /* rows: time, force, response; the time row gives fs = 25600 Hz */
    for (size_t c = 0; c < 2; c++) {
        reb_signal a, b;
        reb_read_options o = reb_read_options_default();
        o.channel = c;
        assert_int_equal(reb_signal_read(&a, np, &o), REB_OK);
        assert_int_equal(a.n, 25600);
        assert_true(fabs(a.fs_hz - 25600) < 1e-6 * 25600);
        o.channel = 0;
        o.fs_hz = 25600;
        assert_int_equal(reb_signal_read(&b, c ? rp : fp, &o), REB_OK);
        assert_int_equal(b.n, 25600);
        for (size_t i = 0; i < a.n; i++)
            assert_true((double)(float)a.x[i] == b.x[i]);
        reb_signal_free(&a);
        reb_signal_free(&b);
    }
}

/* ---------------------------------------------------------------- cut, DC, resampling */

static void test_cut_and_dc(void **state)
{
    fixture *f = *state;
    enum { N = 1000 };
    double x[N];
    for (size_t i = 0; i < N; i++)
        x[i] = 3.5 + 0.001 * (double)i;
    assert_int_equal(reb_signal_write(at(f, "ramp.csv"), REB_OUT_CSV, "v", x, N, 1000), REB_OK);
    reb_signal s;
    reb_read_options o = opts_fs(1000);
    o.start_s = 0.25;
    o.length_s = 0.5;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 500);
    assert_true(s.x[0] == x[250] && s.x[499] == x[749]);
    reb_signal_free(&s);
    /* DC of the region only: mean of 3.75 ... 4.249 = 3.9995 */
    o.remove_dc = 1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(fabs(s.x[0] - (-0.2495)) < 1e-12);
    assert_true(fabs(s.x[499] - 0.2495) < 1e-12);
    double sum = 0;
    for (size_t i = 0; i < s.n; i++)
        sum += s.x[i];
    assert_true(fabs(sum) < 1e-10);
    reb_signal_free(&s);
    /* to the end */
    o.remove_dc = 0;
    o.length_s = 0;
    o.start_s = 0.9;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 100);
    reb_signal_free(&s);
    /* the same cut of a raw file is done by seeking */
    assert_int_equal(reb_signal_write(at(f, "ramp.f32"), REB_OUT_F32, NULL, x, N, 1000), REB_OK);
    o.start_s = 0.25;
    o.length_s = 0.5;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 500);
    assert_true(s.x[0] == (double)(float)x[250]);
    reb_signal_free(&s);
    /* beyond the data */
    o.start_s = 0.75;
    o.length_s = 0.5;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "beyond");
    o.start_s = 1.0;
    o.length_s = 0;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "after the end");
    o.start_s = -1;
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "start");
}

/* Least-squares amplitude and phase of the f_hz component of y (fs_hz) over [i0, i1), and the rms
 * of what the fit leaves. */
static void fit_tone(const double *y, size_t i0, size_t i1, double fs_hz, double f_hz, double *amp,
                     double *phase, double *resid_rms)
{
    double a = 0, b = 0;
    for (size_t k = i0; k < i1; k++) {
        double w = TWO_PI * f_hz * (double)k / fs_hz;
        a += y[k] * sin(w);
        b += y[k] * cos(w);
    }
    a *= 2.0 / (double)(i1 - i0);
    b *= 2.0 / (double)(i1 - i0);
    double r = 0;
    for (size_t k = i0; k < i1; k++) {
        double w = TWO_PI * f_hz * (double)k / fs_hz;
        double e = y[k] - a * sin(w) - b * cos(w);
        r += e * e;
    }
    *amp = sqrt(a * a + b * b);
    *phase = atan2(b, a);
    *resid_rms = sqrt(r / (double)(i1 - i0));
}

static void test_resample_sine(void **state)
{
    fixture *f = *state;
    enum { N = 25600 }; /* 1 s */
    static double x[N];
    const double amp0 = 0.7313;
    for (size_t i = 0; i < N; i++)
        x[i] = amp0 * sin(TWO_PI * 1000.0 * (double)i / 25600.0);
    double *y;
    size_t ny;
    assert_int_equal(reb_resample(x, N, 25600, 25000, &y, &ny), REB_OK);
    assert_int_equal(ny, 25000);
    /* 1 s at 25 kHz: 1000 Hz is an exact bin, so a fit over whole periods away from the edges
     * (the sinc filter's transients) is unbiased. */
    double amp, ph, res;
    fit_tone(y, 1000, 24000, 25000, 1000, &amp, &ph, &res);
    assert_true(fabs(amp / amp0 - 1) < 1e-3);
    /* time-aligned: no phase shift; frequency exact: a drift of even 1e-4 Hz over 1 s would leave a
     * residual ~ amp * 2 pi 1e-4 / 2 = 2e-4 amp. Float32 arithmetic inside libsamplerate bounds the
     * residual to about 1e-7 amp; 1e-5 leaves room for the filter's ripple. */
    assert_true(fabs(ph) < 1e-4);
    assert_true(res < 1e-5 * amp0);
    free(y);

    /* the same through reb_signal_read */
    assert_int_equal(reb_signal_write(at(f, "sine.f32"), REB_OUT_F32, NULL, x, N, 25600), REB_OK);
    reb_signal s;
    reb_read_options o = opts_fs(25600);
    o.resample_to_hz = 25000;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_true(s.fs_hz == 25000);
    assert_int_equal(s.n, 25000);
    fit_tone(s.x, 1000, 24000, 25000, 1000, &amp, &ph, &res);
    assert_true(fabs(amp / amp0 - 1) < 1e-3);
    assert_true(res < 1e-5 * amp0);
    reb_signal_free(&s);

    /* same rate copies; invalid ratios */
    assert_int_equal(reb_resample(x, 10, 1000, 1000, &y, &ny), REB_OK);
    assert_int_equal(ny, 10);
    assert_true(y[3] == x[3]);
    free(y);
    expect_error(reb_resample(x, N, 1000, 1e6, &y, &ny), REB_EINVAL, "ratio");
    expect_error(reb_resample(x, N, -1, 1000, &y, &ny), REB_EINVAL, "rates");
    expect_error(reb_resample(x, 0, 1000, 2000, &y, &ny), REB_EINVAL, "no samples");
    assert_null(y);
}

/* ---------------------------------------------------------------- real data */

static void test_cwru_mat_equals_f32(void **state)
{
    (void)state;
    char mp[4096], fp[4096];
    if (!test_data_path(mp, sizeof mp, "cwru/130.mat") || !test_data_path(fp, sizeof fp, "cwru/130_DE.f32")) {
        skip();
        return;
    }
    reb_signal a, b;
    reb_read_options o = opts_fs(12000); /* CWRU files do not store the rate */
    o.variable = "X130_DE_time";
    assert_int_equal(reb_signal_read(&a, mp, &o), REB_OK);
    o.variable = NULL;
    assert_int_equal(reb_signal_read(&b, fp, &o), REB_OK);
    assert_int_equal(a.n, 121991);
    assert_int_equal(b.n, 121991);
    for (size_t i = 0; i < a.n; i++)
        assert_true((double)(float)a.x[i] == b.x[i]);
    reb_signal_free(&a);
    reb_signal_free(&b);
    /* the file has several arrays and no rate */
    expect_error(reb_signal_read(&a, mp, NULL), REB_EINVAL, "X130_FE_time");
    o.variable = "X130_DE_time";
    o.fs_hz = 0;
    expect_error(reb_signal_read(&a, mp, &o), REB_EINVAL, "reb_read_options.fs_hz");
    o.variable = "X999_DE_time";
    o.fs_hz = 12000;
    expect_error(reb_signal_read(&a, mp, &o), REB_ENODATA, "X130RPM");
}

/* ---------------------------------------------------------------- provoked errors */

static void test_read_errors(void **state)
{
    fixture *f = *state;
    reb_signal s;
    reb_read_options o = opts_fs(1000);

    expect_error(reb_signal_read(&s, at(f, "missing.wav"), &o), REB_EIO, "No such file");
    expect_error(reb_signal_read(&s, f->dir, &o), REB_EIO, "folder");

    put_text(at(f, "empty.csv"), "");
    expect_error(reb_signal_read(&s, f->path, &o), REB_ENODATA, "no data rows");
    put_text(at(f, "hdr.csv"), "# only a comment\nx\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_ENODATA, "header");
    put_text(at(f, "empty.f32"), "");
    expect_error(reb_signal_read(&s, f->path, &o), REB_ENODATA, "empty");

    put_bytes(at(f, "trunc.f32"), "\0\0\x80?\0\0", 6);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");
    reb_read_options nofs = reb_read_options_default();
    put_bytes(at(f, "ok.f32"), "\0\0\x80?", 4);
    expect_error(reb_signal_read(&s, f->path, &nofs), REB_EINVAL, "reb_read_options.fs_hz");
    o.channel = 1;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "one channel");
    o.channel = 0;

    put_text(at(f, "garbage.csv"), "t,x\n0,1\n0.001,banana\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "line 3, column 2");
    reb_table t;
    expect_error(reb_table_read(&t, f->path), REB_EFORMAT, "banana");
    assert_null(t.data);
    put_text(at(f, "ragged.csv"), "1,2\n3\n");
    expect_error(reb_table_read(&t, f->path), REB_EFORMAT, "line 2");
    /* binary bytes: a NUL in line 1 (an audio file without a newline byte: refused without reading it
     * all) or further down, named by its line */
    put_bytes(at(f, "nul1.csv"), "t_s\0\1\2\n0.5\n", 11);
    expect_error(reb_table_read(&t, f->path), REB_EFORMAT, "line 1: holds a NUL byte");
    put_bytes(at(f, "nul2.csv"), "t_s\n0.5\0\n0.7\n", 13);
    expect_error(reb_table_read(&t, f->path), REB_EFORMAT, "line 2: holds a NUL byte");
    put_bytes(at(f, "nul3.csv"), "t_s\n\0", 5);
    expect_error(reb_table_read(&t, f->path), REB_EFORMAT, "line 2: holds a NUL byte");

    put_text(at(f, "nan.csv"), "1\n2\nnan\n4\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "sample 2 is NaN");
    put_text(at(f, "inf.txt"), "1\n-inf\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "infinite");
    /* the region before the NaN is usable */
    o.length_s = 0.002;
    assert_int_equal(reb_signal_read(&s, at(f, "nan.csv"), &o), REB_OK);
    assert_int_equal(s.n, 2);
    reb_signal_free(&s);
    o.length_s = 0;

    put_text(at(f, "nonuni.csv"), "0,1\n0.001,2\n0.0025,3\n0.003,4\n"); /* 2nd step 1.5 ms */
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "line 3");
    put_text(at(f, "back.csv"), "0,1\n0.001,2\n0.0005,3\n");
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "line 3");
    put_text(at(f, "one.csv"), "0.5\n");
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EINVAL, "reb_read_options.fs_hz");
    put_text(at(f, "cols.csv"), "t,a\n0,1\n1,2\n");
    o.channel = 1;
    expect_error(reb_signal_read(&s, f->path, &o), REB_ERANGE, "value column 1");
    o.channel = 0;
    o.variable = "t";
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "time column");
    o.variable = NULL;

    double x[4] = {1, 2, 3, 4};
    assert_int_equal(reb_signal_write(at(f, "v.mat"), REB_OUT_MAT, "accel", x, 4, 1000), REB_OK);
    o.variable = "X130_DE_time";
    expect_error(reb_signal_read(&s, f->path, &o), REB_ENODATA, "accel");
    o.variable = NULL;
    put_text(at(f, "fake.mat"), "not a mat file at all, just text\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "fake.mat");
    put_text(at(f, "fake.wav"), "RIFF? no\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "fake.wav");
    put_text(at(f, "what.xyz"), "1\n2\n");
    expect_error(reb_signal_read(&s, f->path, &o), REB_EUNSUPPORTED, ".xyz");

    o.fs_hz = NAN;
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "sampling rate");
    o = opts_fs(1000);
    o.resample_to_hz = -5;
    expect_error(reb_signal_read(&s, f->path, &o), REB_EINVAL, "resampling");
    assert_null(s.x);
    assert_int_equal(s.n, 0);
}

static void test_write_errors(void **state)
{
    fixture *f = *state;
    reb_writer *w = NULL;
    double x[3] = {1, NAN, 3};
    /* a folder under a regular file, and one that cannot exist */
    put_text(at(f, "plain"), "x\n");
    char p[4200];
    snprintf(p, sizeof p, "%s/plain/out.wav", f->dir);
    expect_error(reb_writer_create(&w, p, REB_OUT_WAV, "x", 1000, 1), REB_EIO, "Not a directory");
    assert_non_null(strstr(reb_last_error(), f->dir));
    assert_null(w);
    expect_error(reb_writer_create(&w, "/proc/rebsim-no/out.csv", REB_OUT_CSV, "x", 1000, 1), REB_EIO,
                 "/proc/rebsim-no");
    expect_error(reb_file_write_atomic(p, "abc", 3), REB_EIO, "Not a directory");
    reb_outset *s = NULL;
    snprintf(p, sizeof p, "%s/plain/sub", f->dir);
    expect_error(reb_outset_create(&s, p), REB_EIO, "Not a directory");
    assert_null(s);
    expect_error(reb_outset_create(&s, "/proc/rebsim-no"), REB_EIO, "/proc/rebsim-no");
    expect_error(reb_outset_create(&s, at(f, "plain")), REB_EIO, "not a folder");
    assert_int_equal(test_dir_count(f->dir), 1); /* nothing left behind */

    expect_error(reb_writer_create(&w, at(f, "a.wav"), REB_OUT_WAV, "x", 1000.5, 1), REB_EINVAL, "integer");
    expect_error(reb_writer_create(&w, at(f, "a.wav"), REB_OUT_WAV, "x", 0, 1), REB_EINVAL, "> 0");
    expect_error(reb_writer_create(&w, at(f, "a.wav"), REB_OUT_WAV, "x", 1000, 0), REB_EINVAL, "channels");
    expect_error(reb_writer_create(&w, at(f, "a.mat"), REB_OUT_MAT, "2bad", 1000, 1), REB_EINVAL, "2bad");
    expect_error(reb_writer_create(&w, at(f, "a.mat"), REB_OUT_MAT, "fs_hz", 1000, 1), REB_EINVAL, "fs_hz");
    expect_error(reb_writer_create(&w, at(f, "a.csv"), REB_OUT_CSV, "a\nb", 1000, 1), REB_EINVAL,
                 "CSV column name");
    /* CSV names that would not read back as one name per column */
    static const char *const bad_csv[] = {"", "1.5", "nan", "a b", "a#b", "a;b", "a,b"};
    for (size_t i = 0; i < sizeof bad_csv / sizeof bad_csv[0]; i++)
        expect_error(reb_writer_create(&w, at(f, "a.csv"), REB_OUT_CSV, bad_csv[i], 1000, 1), REB_EINVAL,
                     "CSV column name");
    expect_error(reb_writer_create(&w, at(f, "a.csv"), REB_OUT_CSV, "a,b", 1000, 3), REB_EINVAL, "a,b");
    assert_int_equal(test_dir_count(f->dir), 1);

    /* a NaN is refused, the writer stays usable; without commit nothing appears */
    assert_int_equal(reb_writer_create(&w, at(f, "a.f32"), REB_OUT_F32, NULL, 1000, 1), REB_OK);
    assert_int_equal(test_dir_count(f->dir), 2); /* the hidden temporary */
    expect_error(reb_writer_write(w, x, 3), REB_EINVAL, "frame 1");
    double big = 1e300;
    expect_error(reb_writer_write(w, &big, 1), REB_EINVAL, "float32 range");
    assert_int_equal(reb_writer_write(w, x, 1), REB_OK);
    reb_writer_destroy(w);
    assert_int_equal(test_dir_count(f->dir), 1);

    /* commit twice */
    assert_int_equal(reb_writer_create(&w, at(f, "b.csv"), REB_OUT_CSV, "v", 1000, 1), REB_OK);
    assert_int_equal(reb_writer_write(w, x, 1), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    expect_error(reb_writer_commit(w), REB_EINVAL, "already");
    expect_error(reb_writer_write(w, x, 1), REB_EINVAL, "after commit");
    reb_writer_destroy(w);
    assert_int_equal(test_dir_count(f->dir), 2);

    reb_out_format of;
    expect_error(reb_out_format_parse("ogg", &of), REB_EINVAL, "ogg");
    expect_error(reb_out_format_from_path("x.flac", &of), REB_EINVAL, "x.flac");
    reb_file_kind k;
    expect_error(reb_file_kind_parse("xls", &k), REB_EINVAL, "xls");
}

static void test_names_and_kinds(void **state)
{
    (void)state;
    reb_out_format of;
    assert_int_equal(reb_out_format_parse("MAT", &of), REB_OK);
    assert_int_equal(of, REB_OUT_MAT);
    assert_string_equal(reb_out_format_ext(REB_OUT_WAV), ".wav");
    assert_string_equal(reb_out_format_ext(REB_OUT_F32), ".f32");
    assert_string_equal(reb_out_format_ext(REB_OUT_CSV), ".csv");
    assert_string_equal(reb_out_format_ext(REB_OUT_MAT), ".mat");
    assert_int_equal(reb_out_format_from_path("dir.x/out.CSV", &of), REB_OK);
    assert_int_equal(of, REB_OUT_CSV);
    assert_int_equal(reb_file_kind_from_path("a/b.FLAC"), REB_FILE_SNDFILE);
    assert_int_equal(reb_file_kind_from_path("a.raw32"), REB_FILE_F32);
    assert_int_equal(reb_file_kind_from_path("a.f64"), REB_FILE_F64);
    assert_int_equal(reb_file_kind_from_path("a.tsv"), REB_FILE_TEXT);
    assert_int_equal(reb_file_kind_from_path("x.mat"), REB_FILE_MAT);
    assert_int_equal(reb_file_kind_from_path("m.NPY"), REB_FILE_NPY);
    assert_int_equal(reb_file_kind_from_path("x.d/noext"), REB_FILE_AUTO);
    assert_int_equal(reb_file_kind_from_path(".hidden"), REB_FILE_AUTO);
    reb_file_kind k;
    assert_int_equal(reb_file_kind_parse("CSV", &k), REB_OK);
    assert_int_equal(k, REB_FILE_TEXT);
}

/* ---------------------------------------------------------------- atomic output */

static void test_outset_abort_and_commit(void **state)
{
    fixture *f = *state;
    double x[64];
    make_signal(x, 64);
    for (int commit = 0; commit < 2; commit++) {
        reb_outset *s;
        reb_writer *w;
        FILE *fp;
        assert_int_equal(reb_outset_create(&s, f->dir), REB_OK);
        assert_string_equal(reb_outset_dir(s), f->dir);
        assert_int_equal(reb_outset_add_writer(s, &w, "signal.wav", REB_OUT_WAV, "x", 12000, 1), REB_OK);
        assert_int_equal(reb_writer_write(w, x, 64), REB_OK);
        expect_error(reb_writer_commit(w), REB_EINVAL, "output set");
        assert_int_equal(reb_outset_add_text(s, "meta.json", "{\"fs_hz\": 12000}\n"), REB_OK);
        assert_int_equal(reb_outset_add_text_stream(s, &fp, "impacts.csv"), REB_OK);
        for (int i = 0; i < 1000; i++)
            fprintf(fp, "%d,%.6f\n", i, (double)i / 7.0);
        expect_error(reb_outset_add_text(s, "meta.json", "again"), REB_EINVAL, "twice");
        expect_error(reb_outset_add_text(s, "a/b.txt", "x"), REB_EINVAL, "plain");
        assert_int_equal(test_dir_count(f->dir), 3); /* temporaries only */
        if (commit) assert_int_equal(reb_outset_commit(s), REB_OK);
        reb_outset_destroy(s);
        assert_int_equal(test_dir_count(f->dir), commit ? 3 : 0);
    }
    reb_signal sg;
    assert_int_equal(reb_signal_read(&sg, at(f, "signal.wav"), NULL), REB_OK);
    assert_int_equal(sg.n, 64);
    assert_true(sg.x[63] == (double)(float)x[63]);
    reb_signal_free(&sg);
    reb_table t;
    assert_int_equal(reb_table_read(&t, at(f, "impacts.csv")), REB_OK);
    assert_int_equal(t.n_rows, 1000);
    assert_true(t.data[2 * 999] == 999 && fabs(t.data[2 * 999 + 1] - 999.0 / 7.0) < 5e-7);
    reb_table_free(&t);
    FILE *fp = fopen(at(f, "meta.json"), "r");
    assert_non_null(fp);
    char line[64] = "";
    assert_non_null(fgets(line, sizeof line, fp));
    fclose(fp);
    assert_string_equal(line, "{\"fs_hz\": 12000}\n");
}

static void test_outset_failed_rename_leaves_nothing(void **state)
{
    fixture *f = *state;
    reb_outset *s;
    reb_writer *w;
    double x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    assert_int_equal(reb_outset_create(&s, f->dir), REB_OK);
    assert_int_equal(reb_outset_add_writer(s, &w, "a.csv", REB_OUT_CSV, "a", 100, 1), REB_OK);
    assert_int_equal(reb_writer_write(w, x, 8), REB_OK);
    assert_int_equal(reb_outset_add_writer(s, &w, "b.mat", REB_OUT_MAT, "b", 100, 1), REB_OK);
    assert_int_equal(reb_writer_write(w, x, 8), REB_OK);
    /* a folder where b.mat should go: its rename fails after a.csv was renamed */
    char blk[4200];
    snprintf(blk, sizeof blk, "%s/b.mat", f->dir);
    assert_int_equal(mkdir(blk, 0777), 0);
    snprintf(blk, sizeof blk, "%s/b.mat/keep", f->dir);
    put_text(blk, "x");
    expect_error(reb_outset_commit(s), REB_EIO, "b.mat");
    expect_error(reb_outset_commit(s), REB_EINVAL, "already");
    reb_outset_destroy(s);
    assert_int_equal(test_dir_count(f->dir), 1); /* only the blocking folder: a.csv removed again */

    /* a set that creates its folder removes it again when aborted */
    char sub[4200];
    snprintf(sub, sizeof sub, "%s/new", f->dir);
    assert_int_equal(reb_outset_create(&s, sub), REB_OK);
    assert_int_equal(reb_outset_add_text(s, "r.md", "# report\n"), REB_OK);
    reb_outset_destroy(s);
    assert_int_equal(test_dir_count(f->dir), 1);
    /* and keeps it with its files on commit */
    assert_int_equal(reb_outset_create(&s, sub), REB_OK);
    assert_int_equal(reb_outset_add_text(s, "r.md", "# report\n"), REB_OK);
    assert_int_equal(reb_outset_commit(s), REB_OK);
    reb_outset_destroy(s);
    assert_int_equal(test_dir_count(sub), 1);
}

/* Binary content with NUL bytes goes through unchanged; an empty file is allowed; an aborted set
 * leaves nothing; names are checked as for text; a committed set takes no more files. */
static void test_outset_add_bytes(void **state)
{
    fixture *f = *state;
    unsigned char data[1031];
    for (size_t i = 0; i < sizeof data; i++) data[i] = (unsigned char)((i * 151u + 7u) % 256u);
    data[0] = 0x89; /* a PNG-like start: high bit set, then NULs inside */
    data[5] = 0;
    for (int commit = 0; commit < 2; commit++) {
        reb_outset *s;
        assert_int_equal(reb_outset_create(&s, f->dir), REB_OK);
        assert_int_equal(reb_outset_add_bytes(s, "fig.png", data, sizeof data), REB_OK);
        assert_int_equal(reb_outset_add_bytes(s, "empty.bin", NULL, 0), REB_OK);
        expect_error(reb_outset_add_bytes(s, "fig.png", data, 4), REB_EINVAL, "twice");
        expect_error(reb_outset_add_bytes(s, "..", data, 4), REB_EINVAL, "plain");
        expect_error(reb_outset_add_bytes(s, "d/fig.svg", data, 4), REB_EINVAL, "plain");
        assert_int_equal(test_dir_count(f->dir), 2); /* temporaries only */
        if (commit) {
            assert_int_equal(reb_outset_commit(s), REB_OK);
            expect_error(reb_outset_add_bytes(s, "late.png", data, 4), REB_EINVAL, "committed");
        }
        reb_outset_destroy(s);
        assert_int_equal(test_dir_count(f->dir), commit ? 2 : 0);
    }
    FILE *fp = fopen(at(f, "fig.png"), "rb");
    assert_non_null(fp);
    unsigned char back[sizeof data + 16];
    size_t got = fread(back, 1, sizeof back, fp);
    fclose(fp);
    assert_int_equal(got, sizeof data);
    assert_memory_equal(back, data, sizeof data);
    struct stat st;
    assert_int_equal(stat(at(f, "empty.bin"), &st), 0);
    assert_int_equal((size_t)st.st_size, 0);
}

static void test_file_write_atomic(void **state)
{
    fixture *f = *state;
    assert_int_equal(reb_file_write_atomic(at(f, "x.txt"), "first version\n", 14), REB_OK);
    uint64_t h1 = test_file_hash(f->path);
    assert_int_equal(reb_file_write_atomic(f->path, "second\n", 7), REB_OK); /* replaces */
    assert_true(test_file_hash(f->path) != h1);
    struct stat st;
    assert_int_equal(stat(f->path, &st), 0);
    assert_int_equal((size_t)st.st_size, 7);
    assert_int_equal(test_dir_count(f->dir), 1);
}

/* SHA-256 against the FIPS 180-2 / NIST example vectors (one block, two blocks, a million 'a'
 * crossing every buffer boundary), and the file variant against the in-memory one. */
static void test_sha256(void **state)
{
    fixture *f = *state;
    char hex[65];
    reb_sha256(NULL, 0, hex);
    assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    reb_sha256("abc", 3, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"; /* 56 bytes: padding spills */
    reb_sha256(two, strlen(two), hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    size_t n = 1000000;
    char *a = malloc(n);
    assert_non_null(a);
    memset(a, 'a', n);
    reb_sha256(a, n, hex);
    assert_string_equal(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    put_bytes(at(f, "a.bin"), a, n);
    char fhex[65];
    uint64_t nb = 0;
    assert_int_equal(reb_file_sha256(at(f, "a.bin"), fhex, &nb), REB_OK);
    assert_string_equal(fhex, hex);
    assert_true(nb == n);
    a[123456] = 'b'; /* one changed byte changes the digest */
    put_bytes(at(f, "a.bin"), a, n);
    assert_int_equal(reb_file_sha256(at(f, "a.bin"), fhex, NULL), REB_OK);
    assert_string_not_equal(fhex, hex);
    free(a);
    put_bytes(at(f, "empty.bin"), "", 0);
    assert_int_equal(reb_file_sha256(at(f, "empty.bin"), fhex, &nb), REB_OK);
    assert_true(nb == 0);
    assert_string_equal(fhex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    reb_clear_error();
    expect_error(reb_file_sha256(at(f, "nosuch.bin"), fhex, &nb), REB_EIO, "nosuch.bin");
}

/* A time column as programs print it: %.9f at 48 kHz passes with the exact rate; a missing sample
 * (start, middle, end) or a rate change is an error naming the line. */
static void test_text_time_column_printed(void **state)
{
    fixture *f = *state;
    enum { N = 2000 };
    const double fs = 48000.0;
    for (int k = 0; k < 5; k++) {
        /* k = 0: uniform; 1..3: sample 1, N/2, N-2 missing; 4: the rate changes by 1 % halfway */
        size_t skip = k == 1 ? 1 : k == 2 ? N / 2 : k == 3 ? N - 2 : N + 1;
        FILE *fp = fopen(at(f, "t.csv"), "w");
        assert_non_null(fp);
        fprintf(fp, "time [s],accel\n");
        double t = 0.0;
        for (size_t i = 0; i < N; i++) {
            if (i != skip) fprintf(fp, "%.9f,%.6f\n", t, sin(0.01 * (double)i));
            t += (k == 4 && i >= N / 2 ? 1.01 : 1.0) / fs;
        }
        assert_int_equal(fclose(fp), 0);
        reb_signal sig;
        reb_clear_error();
        int rc = reb_signal_read(&sig, f->path, NULL);
        if (k == 0) {
            assert_int_equal(rc, REB_OK);
            assert_int_equal(sig.n, N);
            /* end-to-end rate: two times each within 0.5e-9 s of the truth over (N - 1) / fs */
            assert_near(sig.fs_hz, fs, fs * 1e-9 / ((double)(N - 1) / fs));
            reb_signal_free(&sig);
        } else {
            expect_error(rc, REB_EFORMAT, "steps off the uniform grid");
            assert_non_null(strstr(reb_last_error(), " line "));
        }
    }
}

/* Speed files: unit from the header or the caller, every row checked with its own line. */
static void test_speed_file(void **state)
{
    fixture *f = *state;
    double *t, *hz;
    size_t n;
    put_text(at(f, "s.csv"), "# run-up\ntime_s,temperature,speed_rpm\n0,20,600\n0.5,21,1200\n1.25,22,1800\n");
    assert_int_equal(reb_speed_file_read(f->path, NULL, &t, &hz, &n), REB_OK);
    assert_int_equal(n, 3);
    assert_true(t[2] == 1.25 && hz[0] == 10.0 && hz[2] == 30.0); /* column 2 by its header, rpm / 60 */
    free(t);
    free(hz);
    assert_int_equal(reb_speed_file_read(f->path, "hz", &t, &hz, &n), REB_OK);
    assert_true(hz[1] == 1200.0); /* the caller's unit wins */
    free(t);
    free(hz);
    expect_error(reb_speed_file_read(f->path, "rad/s", &t, &hz, &n), REB_EINVAL, "rad/s");
    put_text(at(f, "neg.csv"), "t,rpm\n0,10\n\n0.2,-10\n");
    expect_error(reb_speed_file_read(f->path, NULL, &t, &hz, &n), REB_EFORMAT, "neg.csv line 4: speed -10 rpm is negative");
    put_text(at(f, "back.csv"), "t,hz\n0,10\n0.2,11\n0.2,12\n");
    expect_error(reb_speed_file_read(f->path, NULL, &t, &hz, &n), REB_EFORMAT, "line 4: time 0.2 s is not after");
    put_text(at(f, "nounit.csv"), "t,v\n0,1\n1,2\n");
    expect_error(reb_speed_file_read(f->path, NULL, &t, &hz, &n), REB_EINVAL, "unit unknown");
    put_text(at(f, "one.csv"), "0\n1\n");
    expect_error(reb_speed_file_read(f->path, "hz", &t, &hz, &n), REB_EFORMAT, "two columns");
    assert_null(t);
}

/* Several channels read without a choice are refused; mono audio and other kinds pass. */
static void test_check_mono(void **state)
{
    fixture *f = *state;
    reb_writer *w;
    const double frames[6] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
    assert_int_equal(reb_writer_create(&w, at(f, "st.wav"), REB_OUT_WAV, NULL, 8000.0, 2), REB_OK);
    assert_int_equal(reb_writer_write(w, frames, 3), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    expect_error(reb_signal_check_mono(f->path, NULL), REB_EINVAL, "st.wav has 2 channels: choose one");
    reb_read_options o = reb_read_options_default();
    o.kind = REB_FILE_F32; /* read as raw bytes it is one channel */
    assert_int_equal(reb_signal_check_mono(f->path, &o), REB_OK);
    assert_int_equal(reb_signal_write(at(f, "mono.wav"), REB_OUT_WAV, NULL, frames, 6, 8000.0), REB_OK);
    assert_int_equal(reb_signal_check_mono(f->path, NULL), REB_OK);
    /* text: two value columns are two channels unless one is named; a time column is not one */
    put_text(at(f, "two.csv"), "a,b\n1,2\n3,4\n");
    o = opts_fs(100);
    expect_error(reb_signal_check_mono(f->path, &o), REB_EINVAL, "two.csv has 2 channels: choose one with "
                 "reb_read_options.channel");
    o.variable = "b";
    assert_int_equal(reb_signal_check_mono(f->path, &o), REB_OK);
    put_text(at(f, "tv.csv"), "t,x\n0,2\n0.01,4\n0.02,3\n");
    assert_int_equal(reb_signal_check_mono(f->path, NULL), REB_OK);
    assert_int_equal(reb_signal_check_mono(at(f, "nosuch.wav"), NULL), REB_OK); /* the read says why */
}

/* reb_signal_read_channels counts the channels the read chose from, in every kind of file: an
 * impact test's .npy rows (time, force, response) are two channels, the time row not counted. */
static void test_read_channels(void **state)
{
    fixture *f = *state;
    reb_signal s;
    size_t nch = 0;
    const double tfr[9] = {0, 0.5, 1, 7, 8, 9, -1, -2, -3}; /* rows: time (fs 2 Hz), force, response */
    put_npy(at(f, "tfr.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }", tfr, sizeof tfr);
    reb_read_options o = reb_read_options_default();
    assert_int_equal(reb_signal_read_channels(&s, f->path, &o, &nch), REB_OK);
    assert_true(nch == 2 && s.fs_hz == 2 && s.x[0] == 7);
    reb_signal_free(&s);
    expect_error(reb_signal_check_mono(f->path, NULL), REB_EINVAL, "tfr.npy has 2 channels");
    const double one[3] = {1, 2, 3};
    put_npy(at(f, "one.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", one, sizeof one);
    o = opts_fs(100);
    assert_int_equal(reb_signal_read_channels(&s, f->path, &o, &nch), REB_OK);
    assert_int_equal(nch, 1);
    reb_signal_free(&s);
    put_text(at(f, "three.csv"), "t_s,a,b,c\n0,1,2,3\n0.5,4,5,6\n");
    assert_int_equal(reb_signal_read_channels(&s, f->path, NULL, &nch), REB_OK);
    assert_int_equal(nch, 3);
    reb_signal_free(&s);
    o = reb_read_options_default();
    o.variable = "c";
    assert_int_equal(reb_signal_read_channels(&s, f->path, &o, &nch), REB_OK);
    assert_true(nch == 1 && s.x[1] == 6);
    reb_signal_free(&s);
    const double frames[6] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
    assert_int_equal(reb_signal_write(at(f, "tri.wav"), REB_OUT_WAV, NULL, frames, 2, 8000.0), REB_OK);
    reb_writer *w;
    assert_int_equal(reb_writer_create(&w, f->path, REB_OUT_WAV, NULL, 8000.0, 3), REB_OK);
    assert_int_equal(reb_writer_write(w, frames, 2), REB_OK);
    assert_int_equal(reb_writer_commit(w), REB_OK);
    reb_writer_destroy(w);
    assert_int_equal(reb_signal_read_channels(&s, f->path, NULL, &nch), REB_OK);
    assert_int_equal(nch, 3);
    reb_signal_free(&s);
    double mat[6] = {1, 2, 3, 4, 5, 6}; /* 3 x 2: two columns */
    assert_int_equal(reb_signal_write(at(f, "m.mat"), REB_OUT_MAT, "x", mat, 6, 100.0), REB_OK);
    assert_int_equal(reb_signal_read_channels(&s, f->path, NULL, &nch), REB_OK);
    assert_int_equal(nch, 1); /* a vector */
    reb_signal_free(&s);
    o = opts_fs(100);
    o.kind = REB_FILE_F32;
    assert_int_equal(reb_signal_read_channels(&s, f->path, &o, &nch), REB_OK);
    assert_int_equal(nch, 1); /* raw: one channel whatever the bytes */
    reb_signal_free(&s);
}

/* ---------------------------------------------------------------- hostile input (issue 14) */

/* A time column stepping by a subnormal 1e-310 s passed the uniform-time test: fs = 1/dt = inf,
 * start 0 * inf = NaN, then (size_t)NaN in the cut. It must be refused as a time step too small to
 * give a sampling rate, in a text table and in an .npy time row alike. */
static void test_read_subnormal_time_step(void **state)
{
    fixture *f = *state;
    reb_signal s;
    put_text(at(f, "tiny.csv"), "t,x\n0,1\n1e-310,2\n2e-310,3\n3e-310,4\n");
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "time step");
    assert_null(strstr(reb_last_error(), "allocation"));
    /* time row then a value row, 4 samples */
    const double tv[8] = {0, 1e-310, 2e-310, 3e-310, 1, 2, 3, 4};
    put_npy(at(f, "tiny.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 4), }", tv, sizeof tv);
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "time step");
    /* a step that is a normal number but lost in the magnitude of the times: 1e9 + k * 1e-8 */
    put_text(at(f, "lost.csv"), "t,x\n1e9,1\n1.00000000000000001e9,2\n1.00000000000000002e9,3\n");
    assert_int_not_equal(reb_signal_read(&s, f->path, NULL), REB_OK);
    /* the smallest honest steps still read: 1 ns (1 GHz) */
    put_text(at(f, "ns.csv"), "t,x\n0,1\n1e-9,2\n2e-9,3\n3e-9,4\n");
    assert_int_equal(reb_signal_read(&s, f->path, NULL), REB_OK);
    assert_near(s.fs_hz, 1e9, 1e-3);
    reb_signal_free(&s);
}

/* A 1 KB .npy whose header claims (8589934592,) doubles was allocated (64 GiB) before the data
 * were compared with the file: it is "truncated", found from the file size before any allocation. */
static void test_read_npy_claimed_size(void **state)
{
    fixture *f = *state;
    reb_signal s;
    reb_read_options o = opts_fs(100);
    unsigned char zeros[800] = {0};
    put_npy(at(f, "big.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (8589934592,), }", zeros,
            sizeof zeros);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");
    assert_null(strstr(reb_last_error(), "memory"));
    put_npy(at(f, "big2.npy"), "{'descr': '<i2', 'fortran_order': True, 'shape': (3, 4000000000), }", zeros,
            sizeof zeros);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");
    /* a product of dimensions that overflows is malformed, not an allocation failure */
    put_npy(at(f, "ovf.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296), }",
            zeros, sizeof zeros);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, NULL);
    /* trailing bytes after the data are malformed too (a size mismatch either way) */
    const double v[4] = {1, 2, 3, 4};
    unsigned char more[40];
    memcpy(more, v, 32);
    memset(more + 32, 0, 8);
    put_npy(at(f, "long.npy"), "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", more, sizeof more);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "bytes");
}

/* Found by fuzzing (raw, npy, mat targets): libsamplerate computes in float, so samples beyond
 * FLT_MAX came back from resample_to_hz as inf/NaN; and DC removal summed values near DBL_MAX
 * into an infinite mean. Resampling is exact for any finite range now, DC removal refuses what
 * it cannot represent. */
static void test_read_huge_values(void **state)
{
    fixture *f = *state;
    enum { N = 400 };
    unsigned char b[8 * N];
    double ref[N];
    for (size_t i = 0; i < N; i++) {
        ref[i] = 3.7e300 * sin(0.05 * (double)i);
        memcpy(b + 8 * i, &ref[i], 8); /* little-endian host, as the io module assumes */
    }
    put_bytes(at(f, "huge.f64"), b, sizeof b);
    reb_signal s, t;
    reb_read_options o = opts_fs(1000);
    o.resample_to_hz = 2000;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 2 * N);
    /* the same signal scaled into the float range resamples to the same shape, scaled back */
    double small[N];
    for (size_t i = 0; i < N; i++) small[i] = ref[i] / 3.7e300;
    double *y;
    size_t ny;
    assert_int_equal(reb_resample(small, N, 1000, 2000, &y, &ny), REB_OK);
    assert_int_equal(ny, s.n);
    for (size_t i = 0; i < s.n; i++) {
        if (!isfinite(s.x[i])) fail_msg("resampled sample %zu is %g", i, s.x[i]);
        assert_near(s.x[i] / 3.7e300, y[i], 1e-6);
    }
    free(y);
    reb_signal_free(&s);
    /* DC removal: a mean of values near +-DBL_MAX without overflow, and a refusal where the
     * difference itself does not fit */
    const double big[4] = {1.5e308, 1.4e308, 1.6e308, 1.5e308};
    put_bytes(at(f, "dc.f64"), big, sizeof big);
    o = opts_fs(1000);
    o.remove_dc = 1;
    assert_int_equal(reb_signal_read(&t, f->path, &o), REB_OK);
    assert_near(t.x[1] / 1e307, -1.0, 1e-9);
    reb_signal_free(&t);
    const double wide[3] = {1.7e308, -1.7e308, 1.7e308};
    put_bytes(at(f, "wide.f64"), wide, sizeof wide);
    expect_error(reb_signal_read(&t, f->path, &o), REB_EFORMAT, "overflow");
}

/* Found by the text fuzz target: a line '" "' was a table row of zero columns, and a whole-line
 * trim took the outer quotes of '"t","x"' so that its header read t" and "x (the time column
 * not recognised). Quotes belong to the cells. */
static void test_text_quoted_cells(void **state)
{
    fixture *f = *state;
    reb_table t;
    put_text(at(f, "q.csv"), "\"t\",\"x\"\n0,1\n0.5,2\n");
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_string_equal(t.names[0], "t");
    assert_string_equal(t.names[1], "x");
    reb_table_free(&t);
    reb_signal s;
    assert_int_equal(reb_signal_read(&s, f->path, NULL), REB_OK); /* time column: fs from it */
    assert_true(s.fs_hz == 2.0 && s.n == 2);
    reb_signal_free(&s);
    put_text(at(f, "blank.csv"), "\" \"\n");
    expect_error(reb_table_read(&t, f->path), REB_ENODATA, NULL);
    put_text(at(f, "blank2.csv"), "\"\"\n3\n4\n");
    assert_int_equal(reb_table_read(&t, f->path), REB_OK);
    assert_true(t.n_cols == 1 && t.n_rows == 2 && t.data[1] == 4);
    reb_table_free(&t);
}

/* UTF-8 validity (RFC 3629) and the '?' replacement used for figure text. */
static void test_utf8(void **state)
{
    (void)state;
    size_t at = 99;
    assert_true(reb_utf8_valid("plain.wav", &at));
    assert_true(reb_utf8_valid("\xc3\xa9t\xc3\xa9 \xe2\x9c\x93 \xf0\x9f\x94\xa7", NULL)); /* é, ✓, a 4-byte one */
    const struct {
        const char *s;
        size_t at;
    } bad[] = {{"a\xff", 1},          {"\xc0\x80", 0},          {"ab\xed\xa0\x80", 2}, /* overlong NUL, surrogate */
               {"\xf5\x80\x80\x80", 0}, {"x\xe2\x9c", 1},          {"\x80", 0}};          /* > U+10FFFF, cut, lone */
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_false(reb_utf8_valid(bad[i].s, &at));
        assert_int_equal(at, bad[i].at);
    }
    char out[32];
    assert_int_equal(reb_utf8_sanitize("pulse\xff\xfe\xc3\xa9.wav", out, sizeof out), 13);
    assert_string_equal(out, "pulse??\xc3\xa9.wav");
    assert_int_equal(reb_utf8_sanitize("\xc3\xa9\xc3\xa9", out, 4), 2); /* cut at a whole character */
    assert_string_equal(out, "\xc3\xa9");
}

/* A full disk mid-write (issue 14 item 9: the message read "System error : No space left on
 * device.", libsndfile's text passed through): a file size limit gives the same failure of
 * write(2) (EFBIG) without a small file system. In a child process, so the limit stays there. The
 * message names the file and the system's reason, once, without libsndfile's wording; every
 * format alike; nothing is left in the folder. */
static void test_write_fails_cleanly(void **state)
{
    fixture *f = *state;
    static const reb_out_format fmts[] = {REB_OUT_WAV, REB_OUT_F32, REB_OUT_CSV, REB_OUT_MAT};
    for (size_t k = 0; k < 4; k++) {
        int pipefd[2];
        assert_int_equal(pipe(pipefd), 0);
        pid_t c = fork();
        assert_true(c >= 0);
        if (c == 0) {
            close(pipefd[0]);
            signal(SIGXFSZ, SIG_IGN);
            struct rlimit rl = {65536, 65536};
            setrlimit(RLIMIT_FSIZE, &rl);
            enum { N = 200000 };
            double *x = calloc(N, sizeof *x);
            char path[4200];
            snprintf(path, sizeof path, "%s/full%s", f->dir, reb_out_format_ext(fmts[k]));
            int rc = x ? reb_signal_write(path, fmts[k], "x", x, N, 25000) : REB_ENOMEM;
            char msg[600];
            int len = snprintf(msg, sizeof msg, "%d|%s", rc, reb_last_error());
            if (write(pipefd[1], msg, (size_t)len) != len) _exit(3);
            _exit(0);
        }
        close(pipefd[1]);
        char msg[600] = "";
        ssize_t got = read(pipefd[0], msg, sizeof msg - 1);
        close(pipefd[0]);
        int st;
        assert_int_equal(waitpid(c, &st, 0), c);
        assert_true(got > 0);
        msg[got] = '\0';
        print_message("%s: %s\n", reb_out_format_ext(fmts[k]), msg);
        assert_int_equal(atoi(msg), REB_EIO);
        assert_non_null(strstr(msg, "File too large"));
        assert_null(strstr(msg, "System error"));
        assert_true(msg[strlen(msg) - 1] != '.');
        assert_int_equal(test_dir_count(f->dir), 0);
    }
}

/* A pid that no process has: a child that has exited and been reaped. */
static long dead_pid(void)
{
    pid_t c = fork();
    assert_true(c >= 0);
    if (c == 0) _exit(0);
    int st;
    assert_int_equal(waitpid(c, &st, 0), c);
    return (long)c;
}

/* One writer per folder: a second output set on a folder is refused while the first exists (two
 * generate runs into one folder: the last rename used to win silently); temporaries of dead
 * processes are removed when the next set is made there, those of live ones and other files are
 * left alone. */
static void test_outset_lock_and_sweep(void **state)
{
    fixture *f = *state;
    reb_outset *a, *b;
    assert_int_equal(reb_outset_create(&a, f->dir), REB_OK);
    expect_error(reb_outset_create(&b, f->dir), REB_EIO, "in use by another rebsim run");
    reb_outset_destroy(a);
    assert_int_equal(reb_outset_create(&b, f->dir), REB_OK); /* free again */
    reb_outset_destroy(b);
    char name[160];
    const long dead = dead_pid();
    snprintf(name, sizeof name, ".signal.wav.tmp-%ld-Ab12xY", dead);
    put_text(at(f, name), "left by a killed run");
    snprintf(name, sizeof name, ".data-000003.h5.tmp-%ld-hdf5ds", dead);
    put_text(at(f, name), "left by a killed dataset run");
    snprintf(name, sizeof name, ".marker.wav.tmp-%ld-Zz99zz", (long)getppid());
    put_text(at(f, name), "a live process's");
    put_text(at(f, ".notes.tmp-12"), "not a rebsim temporary (no 6-character suffix): kept");
    put_text(at(f, "keep.csv"), "1\n");
    assert_int_equal(test_dir_count(f->dir), 5);
    assert_int_equal(reb_outset_create(&a, f->dir), REB_OK);
    reb_outset_destroy(a);
    /* the two dead owners' files went; the live owner's, the look-alike and keep.csv stay */
    struct stat st;
    snprintf(name, sizeof name, "%s/.signal.wav.tmp-%ld-Ab12xY", f->dir, dead);
    assert_int_not_equal(stat(name, &st), 0);
    snprintf(name, sizeof name, "%s/.data-000003.h5.tmp-%ld-hdf5ds", f->dir, dead);
    assert_int_not_equal(stat(name, &st), 0);
    snprintf(name, sizeof name, "%s/.marker.wav.tmp-%ld-Zz99zz", f->dir, (long)getppid());
    assert_int_equal(stat(name, &st), 0);
    assert_int_equal(stat(at(f, "keep.csv"), &st), 0);
    assert_int_equal(stat(at(f, ".notes.tmp-12"), &st), 0);
    /* the names a writer makes carry its pid */
    reb_writer *w;
    assert_int_equal(reb_outset_create(&a, f->dir), REB_OK);
    assert_int_equal(reb_outset_add_writer(a, &w, "x.f32", REB_OUT_F32, "x", 1000, 1), REB_OK);
    snprintf(name, sizeof name, ".x.f32.tmp-%ld-", (long)getpid());
    DIR *d = opendir(f->dir);
    int found = 0;
    for (struct dirent *e; d && (e = readdir(d));) found |= strncmp(e->d_name, name, strlen(name)) == 0;
    if (d) closedir(d);
    assert_true(found);
    reb_outset_destroy(a);
}

/* An audio header's frame count is a claim too: a 1.3 KB FLAC announcing 2^36 - 1 frames had
 * 512 GiB allocated for them ("out of memory allocating 549755813880 bytes") before anything was
 * decoded. The buffer grows with what is decoded; the file is "truncated". */
static void test_read_audio_claimed_frames(void **state)
{
    fixture *f = *state;
    double x[1000];
    make_signal(x, 1000);
    for (size_t i = 0; i < 1000; i++) x[i] *= 0.1;
    put_sndfile(at(f, "small.flac"), SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 8000, 1, x, 1000);
    FILE *fp = fopen(f->path, "rb");
    assert_non_null(fp);
    unsigned char b[8192];
    size_t n = fread(b, 1, sizeof b, fp);
    fclose(fp);
    assert_true(n > 26 && memcmp(b, "fLaC", 4) == 0);
    b[21] = (unsigned char)((b[21] & 0xF0u) | 0x0Fu); /* STREAMINFO total samples: 36 bits of ones */
    memset(b + 22, 0xFF, 4);
    put_bytes(at(f, "huge.flac"), b, n);
    reb_signal s;
    expect_error(reb_signal_read(&s, f->path, NULL), REB_EFORMAT, "truncated: only 1000 of 68719476735 frames");
    assert_null(strstr(reb_last_error(), "memory"));
    /* a region inside what the file holds still reads */
    reb_read_options o = reb_read_options_default();
    o.length_s = 0.1;
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 800);
    reb_signal_free(&s);
}

/* A small MAT v5 file builder for crafted (lying) files: little-endian, elements appended to buf. */
typedef struct {
    unsigned char b[8192];
    size_t n;
} matbuf;

static void mb_u32(matbuf *m, uint32_t v)
{
    assert_true(m->n + 4 <= sizeof m->b);
    for (int k = 0; k < 4; k++) m->b[m->n++] = (unsigned char)(v >> (8 * k));
}

static void mb_bytes(matbuf *m, const void *p, size_t n)
{
    assert_true(m->n + n <= sizeof m->b);
    memcpy(m->b + m->n, p, n);
    m->n += n;
    while (m->n % 8) m->b[m->n++] = 0;
}

static void mb_header(matbuf *m)
{
    memset(m->b, ' ', 116);
    memset(m->b + 116, 0, 8);
    m->b[124] = 0x00, m->b[125] = 0x01, m->b[126] = 'I', m->b[127] = 'M';
    m->n = 128;
}

/* The parts of an array element after its tag: flags (class), dims, name; no data. */
static void mb_array_head(matbuf *m, uint32_t cls, uint32_t rows, uint32_t cols, const char *name)
{
    mb_u32(m, 6), mb_u32(m, 8), mb_u32(m, cls), mb_u32(m, 0);
    mb_u32(m, 5), mb_u32(m, 8), mb_u32(m, rows), mb_u32(m, cols);
    mb_u32(m, 1), mb_u32(m, (uint32_t)strlen(name));
    mb_bytes(m, name, strlen(name));
}

static void put_mat(const char *path, const matbuf *m)
{
    put_bytes(path, m->b, m->n);
}

/* .mat files that lie about their sizes: libmatio allocated gigabytes for some and read others
 * "OK" with zeros in place of the missing samples. Each is refused with one line, quickly. */
static void test_read_mat_hostile(void **state)
{
    fixture *f = *state;
    reb_signal s;
    reb_read_options o = opts_fs(25000);
    /* truncated: a 100-sample one-channel MAT from the project's writer, cut to 532 bytes */
    double x[100];
    make_signal(x, 100);
    assert_int_equal(reb_signal_write(at(f, "full.mat"), REB_OUT_MAT, "signal", x, 100, 25000), REB_OK);
    FILE *fp = fopen(f->path, "rb");
    assert_non_null(fp);
    unsigned char full[2048];
    size_t nfull = fread(full, 1, sizeof full, fp);
    fclose(fp);
    assert_true(nfull > 900);
    put_bytes(at(f, "half.mat"), full, 532);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");
    /* one byte short is as truncated as half */
    put_bytes(at(f, "short.mat"), full, nfull - 1);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "MAT");
    /* the intact file still reads, every sample */
    assert_int_equal(reb_signal_read(&s, at(f, "full.mat"), &o), REB_OK);
    assert_int_equal(s.n, 100);
    for (size_t i = 0; i < 100; i++) assert_true(s.x[i] == x[i]);
    reb_signal_free(&s);

    /* 1 KB claiming 134 M doubles: dims and byte counts agree with each other, not with the file */
    matbuf m;
    mb_header(&m);
    const uint32_t big = 134217728u;
    mb_u32(&m, 14), mb_u32(&m, 16 + 16 + 16 + 8 + 8u * big);
    mb_array_head(&m, 6, big, 1, "sig");
    mb_u32(&m, 9), mb_u32(&m, 8u * big);
    double some[100] = {0};
    mb_bytes(&m, some, sizeof some);
    put_mat(at(f, "liar.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "truncated");

    /* the same claim inside a compressed element: more than zlib can make of its bytes */
    matbuf inner;
    inner.n = 0;
    mb_u32(&inner, 14), mb_u32(&inner, 16 + 16 + 16 + 8 + 8u * big);
    mb_array_head(&inner, 6, big, 1, "sig");
    mb_u32(&inner, 9), mb_u32(&inner, 8u * big);
    mb_bytes(&inner, some, sizeof some);
    unsigned char z[4096];
    uLongf zl = sizeof z;
    assert_int_equal(compress2(z, &zl, inner.b, (uLong)inner.n, 6), Z_OK);
    mb_header(&m);
    mb_u32(&m, 15), mb_u32(&m, (uint32_t)zl);
    memcpy(m.b + m.n, z, zl);
    m.n += zl;
    put_mat(at(f, "zliar.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "compressed");

    /* a cell array of 65536 x 65536 cells in a few hundred bytes (libmatio allocated 32 GiB of
     * pointers for it while listing the variables), and a struct of 2^31 x 2 fields */
    mb_header(&m);
    mb_u32(&m, 14), mb_u32(&m, 48 + 8);
    mb_array_head(&m, 1, 65536, 65536, "c");
    mb_u32(&m, 14), mb_u32(&m, 0);
    put_mat(at(f, "cells.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "cells");
    mb_header(&m);
    mb_u32(&m, 14), mb_u32(&m, 48 + 8 + 16 + 8);
    mb_array_head(&m, 2, 2147483647u, 1, "st");
    mb_u32(&m, (4u << 16) | 5u), mb_u32(&m, 4); /* field name length 4, small element */
    mb_u32(&m, 1), mb_u32(&m, 8);
    mb_bytes(&m, "ab\0\0cd\0\0", 8);
    mb_u32(&m, 14), mb_u32(&m, 0);
    put_mat(at(f, "struct.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "fields");

    /* cells nested 100 deep (recursion in libmatio) */
    mb_header(&m);
    const size_t depth = 100;
    /* level d >= 1 holds 40 bytes of head (an empty name) and its child: 48 (depth - 1 - d) + 40 */
    mb_u32(&m, 14), mb_u32(&m, (uint32_t)(56 + 48 * (depth - 2) + 40));
    for (size_t d = 0; d < depth; d++) {
        mb_array_head(&m, 1, 1, 1, d ? "" : "deep");
        if (d + 1 < depth) mb_u32(&m, 14), mb_u32(&m, (uint32_t)(48 * (depth - 2 - d) + 40));
    }
    put_mat(at(f, "deep.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "nested");

    /* a data part shorter than the dimensions say (libmatio filled the rest with zeros) */
    mb_header(&m);
    mb_u32(&m, 14), mb_u32(&m, 48 + 8 + 80);
    mb_array_head(&m, 6, 100, 1, "sig");
    mb_u32(&m, 9), mb_u32(&m, 80);
    mb_bytes(&m, some, 80);
    put_mat(at(f, "few.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "dimensions need");

    /* a well-formed function handle (holding one double) next to the signal: libmatio 1.5 read its
     * content as cells that Mat_VarFree never frees (a leak on every read, found by the mat fuzz
     * target; the ASan build saw it), and the file was read "OK" */
    const double four[4] = {1, 2, 3, 4}, one = 1.5;
    mb_header(&m);
    mb_u32(&m, 14), mb_u32(&m, 48 + 64);
    mb_array_head(&m, 16, 1, 1, "fh");
    mb_u32(&m, 14), mb_u32(&m, 56);
    mb_array_head(&m, 6, 1, 1, "");
    mb_u32(&m, 9), mb_u32(&m, 8);
    mb_bytes(&m, &one, 8);
    mb_u32(&m, 14), mb_u32(&m, 48 + 8 + 32);
    mb_array_head(&m, 6, 4, 1, "signal");
    mb_u32(&m, 9), mb_u32(&m, 32);
    mb_bytes(&m, four, 32);
    put_mat(at(f, "handle.mat"), &m);
    expect_error(reb_signal_read(&s, f->path, &o), REB_EFORMAT, "function handle");
    /* the same file without the handle reads, every sample */
    memmove(m.b + 128, m.b + 128 + 8 + 48 + 64, m.n - (128 + 8 + 48 + 64));
    m.n -= 8 + 48 + 64;
    put_mat(at(f, "nohandle.mat"), &m);
    assert_int_equal(reb_signal_read(&s, f->path, &o), REB_OK);
    assert_int_equal(s.n, 4);
    for (size_t i = 0; i < 4; i++) assert_true(s.x[i] == four[i]);
    reb_signal_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_roundtrip_csv_exact, setup, teardown),
        cmocka_unit_test_setup_teardown(test_table_read_column, setup, teardown),
        cmocka_unit_test_setup_teardown(test_roundtrip_csv_channels, setup, teardown),
        cmocka_unit_test_setup_teardown(test_roundtrip_mat_exact, setup, teardown),
        cmocka_unit_test_setup_teardown(test_roundtrip_mat_channels, setup, teardown),
        cmocka_unit_test_setup_teardown(test_mat_streaming, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_mat_variants, setup, teardown),
        cmocka_unit_test_setup_teardown(test_roundtrip_wav_float, setup, teardown),
        cmocka_unit_test_setup_teardown(test_roundtrip_f32, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_flac_and_pcm_wav, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_truncated_audio, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_audio_exact_paths, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_f64, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_text_variants, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_npy, setup, teardown),
        cmocka_unit_test(test_impact_npy_equals_f32),
        cmocka_unit_test_setup_teardown(test_cut_and_dc, setup, teardown),
        cmocka_unit_test_setup_teardown(test_resample_sine, setup, teardown),
        cmocka_unit_test(test_cwru_mat_equals_f32),
        cmocka_unit_test_setup_teardown(test_read_errors, setup, teardown),
        cmocka_unit_test_setup_teardown(test_write_errors, setup, teardown),
        cmocka_unit_test(test_names_and_kinds),
        cmocka_unit_test_setup_teardown(test_outset_abort_and_commit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_outset_failed_rename_leaves_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_outset_add_bytes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_file_write_atomic, setup, teardown),
        cmocka_unit_test_setup_teardown(test_sha256, setup, teardown),
        cmocka_unit_test_setup_teardown(test_text_time_column_printed, setup, teardown),
        cmocka_unit_test_setup_teardown(test_speed_file, setup, teardown),
        cmocka_unit_test_setup_teardown(test_check_mono, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_channels, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_subnormal_time_step, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_npy_claimed_size, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_mat_hostile, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_huge_values, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_audio_claimed_frames, setup, teardown),
        cmocka_unit_test_setup_teardown(test_outset_lock_and_sweep, setup, teardown),
        cmocka_unit_test_setup_teardown(test_text_quoted_cells, setup, teardown),
        cmocka_unit_test(test_utf8),
        cmocka_unit_test_setup_teardown(test_write_fails_cleanly, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
