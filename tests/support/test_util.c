/* Shared helpers of the unit tests. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "support/test_util.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "rebsim/error.h"

const char *test_data_dir(void)
{
    static char buf[4096];
    const char *d = getenv("REB_DATA_DIR");
    struct stat st;
    if (!d || !*d) d = "../shared/data";
    if (stat(d, &st) != 0 || !S_ISDIR(st.st_mode)) return NULL;
    snprintf(buf, sizeof buf, "%s", d);
    return buf;
}

const char *test_data_path(char *buf, size_t len, const char *rel)
{
    const char *d = test_data_dir();
    struct stat st;
    if (!d) {
        printf("skipped: shared data folder absent (REB_DATA_DIR or ../shared/data)\n");
        return NULL;
    }
    snprintf(buf, len, "%s/%s", d, rel);
    if (stat(buf, &st) != 0) {
        printf("skipped: %s absent\n", buf);
        return NULL;
    }
    return buf;
}

char *test_mkdtemp(const char *tag)
{
    const char *base = getenv("REB_TMP");
    char tmpl[4096];
    if (!base || !*base) base = "/tmp";
    mkdir(base, 0777);
    snprintf(tmpl, sizeof tmpl, "%s/%s-XXXXXX", base, tag);
    char *d = mkdtemp(tmpl);
    return d ? strdup(d) : NULL;
}

void test_rmtree(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode)) test_rmtree(path);
        else unlink(path);
    }
    closedir(d);
    rmdir(dir);
}

uint64_t test_file_hash(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    uint64_t h = 1469598103934665603ULL;
    int c;
    while ((c = fgetc(f)) != EOF) {
        h ^= (uint64_t)(unsigned char)c;
        h *= 1099511628211ULL;
    }
    fclose(f);
    return h;
}

size_t test_dir_count(const char *dir)
{
    DIR *d = opendir(dir);
    size_t n = 0;
    if (!d) return 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) n++;
    closedir(d);
    return n;
}

double *test_calloc_d(size_t n)
{
    double *p = calloc(n, sizeof *p);
    assert_non_null(p);
    return p;
}

int test_cancel_poll(void *ctx)
{
    test_cancel *c = ctx;
    return ++c->polls == c->stop_at;
}

void test_cancel_expect(int rc, const test_cancel *c, int k)
{
    if (rc != REB_ECANCELED) fail_msg("stop at poll %d: code %d (%s), expected REB_ECANCELED", k, rc, reb_last_error());
    if (!strstr(reb_last_error(), "cancelled")) fail_msg("stop at poll %d: message '%s'", k, reb_last_error());
    assert_int_equal(c->polls, k);
}

reb_speed_config test_table_config(const double *t, const double *v, size_t n, reb_interp interp)
{
    reb_speed_config c = reb_speed_config_default();
    c.kind = REB_SPEED_TABLE;
    c.table_t_s = t;
    c.table_hz = v;
    c.table_n = n;
    c.interp = interp;
    return c;
}

void test_write_f64(const char *dir, const char *name, const double *x, size_t n)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(x, sizeof *x, n, f), n);
    assert_int_equal(fclose(f), 0);
}

int test_oracles_required(void)
{
    const char *r = getenv("REB_REQUIRE_ORACLES");
    return r && strcmp(r, "1") == 0;
}

int test_python(const char *script, const char *args)
{
    const char *src = getenv("REB_SRC");
    if (access("/usr/bin/python3", X_OK) != 0) {
        printf("%s: /usr/bin/python3 is absent\n", test_oracles_required() ? "FAILED" : "skipped");
        return test_oracles_required() ? 1 : 77;
    }
    if (!src || !*src) src = ".";
    size_t len = strlen(src) + strlen(script) + strlen(args) + 64;
    char *cmd = malloc(len);
    if (!cmd) return 1;
    snprintf(cmd, len, "/usr/bin/python3 '%s/tests/support/%s' %s", src, script, args);
    fflush(stdout);
    int st = system(cmd);
    free(cmd);
    if (st == -1 || !WIFEXITED(st)) return 1;
    return WEXITSTATUS(st);
}
