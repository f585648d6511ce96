/* Replay of fuzz inputs through the fuzz targets' own entry points, in the normal build (make test
 * runs it under Release and ASan + UBSan on tests/fuzz/<target>/: every crash or hang ever found,
 * minimised, so that each fixed bug stays fixed).
 *   fuzz_replay [--timeout S] TARGET FILE|DIR...   each file, or every file of each folder
 *   fuzz_replay [--timeout S] --all ROOT            ROOT/<target>/ for every target
 *   fuzz_replay --list                              the targets
 * An input that runs longer than S seconds (default 30) is a hang: the program says which and
 * exits 1. A crash or a sanitizer report ends the program with the input named just before.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "targets.h"

static const char *current = "";
static unsigned timeout_s = 30;

static void on_alarm(int sig)
{
    (void)sig;
    static const char a[] = "fuzz_replay: HANG: ";
    static const char b[] = " ran longer than the time limit\n";
    if (write(2, a, sizeof a - 1) < 0 || write(2, current, strlen(current)) < 0 || write(2, b, sizeof b - 1) < 0) {
    }
    _exit(1);
}

static int replay_file(const reb_fuzz_target *t, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "fuzz_replay: cannot open %s\n", path);
        return 1;
    }
    size_t cap = 1 << 16, n = 0;
    unsigned char *buf = malloc(cap);
    for (size_t k; buf && (k = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += k;
        if (n == cap) {
            unsigned char *nb = realloc(buf, cap *= 2);
            if (!nb) free(buf);
            buf = nb;
        }
    }
    fclose(f);
    if (!buf) {
        fprintf(stderr, "fuzz_replay: out of memory reading %s\n", path);
        return 1;
    }
    current = path;
    fprintf(stderr, "fuzz_replay: %s %s (%zu bytes)\n", t->name, path, n);
    alarm(timeout_s);
    t->run(buf, n);
    alarm(0);
    free(buf);
    return 0;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* A file, or every regular file of a folder in name order. *count = inputs run. */
static int replay_path(const reb_fuzz_target *t, const char *path, size_t *count)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        fprintf(stderr, "fuzz_replay: no such input %s\n", path);
        return 1;
    }
    if (!S_ISDIR(st.st_mode)) {
        (*count)++;
        return replay_file(t, path);
    }
    DIR *d = opendir(path);
    if (!d) return 1;
    char **names = NULL;
    size_t n = 0, cap = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.') continue;
        if (n == cap) {
            char **nn = realloc(names, (cap = cap ? 2 * cap : 64) * sizeof *nn);
            if (!nn) abort();
            names = nn;
        }
        size_t len = strlen(path) + strlen(e->d_name) + 2;
        if (!(names[n] = malloc(len))) abort();
        snprintf(names[n++], len, "%s/%s", path, e->d_name);
    }
    closedir(d);
    if (n) qsort(names, n, sizeof *names, cmp_names);
    int rc = 0;
    for (size_t i = 0; i < n; i++) {
        if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            (*count)++;
            rc |= replay_file(t, names[i]);
        }
        free(names[i]);
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    int i = 1, rc = 0;
    signal(SIGALRM, on_alarm);
    if (i + 1 < argc && strcmp(argv[i], "--timeout") == 0) {
        timeout_s = (unsigned)strtoul(argv[i + 1], NULL, 10);
        i += 2;
    }
    if (i < argc && strcmp(argv[i], "--list") == 0) {
        for (const reb_fuzz_target *t = reb_fuzz_targets; t->name; t++)
            printf("%s\t%s\t%s\n", t->name, t->text ? "text" : "binary", t->what);
        return 0;
    }
    size_t count = 0;
    if (i + 1 < argc && strcmp(argv[i], "--all") == 0) {
        for (const reb_fuzz_target *t = reb_fuzz_targets; t->name; t++) {
            char dir[4096];
            struct stat st;
            snprintf(dir, sizeof dir, "%s/%s", argv[i + 1], t->name);
            if (stat(dir, &st) == 0) rc |= replay_path(t, dir, &count);
        }
    } else if (i + 1 < argc) {
        const reb_fuzz_target *t = reb_fuzz_find(argv[i]);
        if (!t) {
            fprintf(stderr, "fuzz_replay: no target '%s' (see --list)\n", argv[i]);
            return 2;
        }
        for (int k = i + 1; k < argc; k++) rc |= replay_path(t, argv[k], &count);
    } else {
        fprintf(stderr, "usage: fuzz_replay [--timeout S] TARGET FILE|DIR... | --all ROOT | --list\n");
        return 2;
    }
    printf("fuzz_replay: %zu input(s), %s\n", count, rc ? "FAILED" : "all ran clean");
    return rc;
}
