/* rebsim program: shared option parsing and error printing.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "cli.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <signal.h>
#include <time.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rebsim/error.h"

void cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "rebsim%s%s: error: ", cmd ? " " : "", cmd ? cmd : "");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const cli_names *cli_names_current = NULL;

void cli_set_names(const cli_names *names) { cli_names_current = names; }

static int cli_ident_char(char c)
{
    return c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}

/* Length of the identifier at s: identifier characters, with a '.' only between two of them
 * ("envelope.hp_hz", but not the full stop of "set hold_ends."). */
static size_t cli_ident_len(const char *s)
{
    size_t w = 0;
    while (cli_ident_char(s[w]) || (s[w] == '.' && w > 0 && cli_ident_char(s[w + 1]))) w++;
    return w;
}

void cli_name_options(const char *msg, const cli_names *names, char *dst, size_t cap)
{
    if (!names) names = cli_names_current;
    const char *start = msg;
    size_t k = 0;
    /* whole identifiers are consumed at once, so a field never matches inside a longer one */
    while (*msg && k + 1 < cap) {
        size_t keep = 0;
        for (size_t i = 0; names && i < sizeof names->keep / sizeof names->keep[0]; i++) {
            const char *t = names->keep[i];
            if (t && t[0] && strncmp(msg, t, strlen(t)) == 0 && strlen(t) > keep) keep = strlen(t);
        }
        if (!keep && *msg == '\'') { /* a quoted name ('nosuch', 'rebsim bearing --list') stays as it is */
            const char *q = strchr(msg + 1, '\'');
            if (q) keep = (size_t)(q - msg) + 1;
        }
        const size_t w = keep ? 0 : cli_ident_len(msg);
        const char *rep = NULL;
        for (size_t i = 0; w && names && i < names->n_fields; i++) {
            const cli_field *f = &names->fields[i];
            if (strlen(f->field) != w || strncmp(msg, f->field, w) != 0) continue;
            /* a single word also where it opens the message as its key ("band: ...") */
            if (names->all_words || f->any_word || strpbrk(f->field, "_.") || (msg == start && msg[w] == ':'))
                rep = f->option;
        }
        const char *from = rep ? rep : msg;
        const size_t len = keep ? keep : w ? w : 1, out = rep ? strlen(rep) : len;
        for (size_t i = 0; i < out && k + 1 < cap; i++) dst[k++] = from[i];
        msg += len;
    }
    if (cap) dst[k < cap ? k : cap - 1] = '\0';
}

void cli_error_named(const char *cmd, const char *msg, const cli_names *names)
{
    char named[1024];
    cli_name_options(msg, names, named, sizeof named);
    cli_error(cmd, "%s", named);
}

int cli_lib_error(const char *cmd, const char *what, int code)
{
    if (code == REB_ECANCELED && cli_interrupt_check(cmd)) return REB_EXIT_FAIL;
    const char *detail = reb_last_error();
    char named[1024];
    cli_name_options(detail[0] ? detail : reb_strerror(code), NULL, named, sizeof named);
    cli_error(cmd, "%s: %s", what, named);
    return REB_EXIT_FAIL;
}

static volatile sig_atomic_t cli_signal_seen = 0;

static void cli_on_signal(int sig)
{
    if (cli_signal_seen) { /* asked twice: stop now */
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    cli_signal_seen = sig;
}

int cli_thread_start(pthread_t *th, void *(*fn)(void *), void *arg)
{
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    const int started = pthread_create(th, NULL, fn, arg) == 0;
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return started;
}

void cli_interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = cli_on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART; /* system calls go on; the command checks the flag between blocks */
    const int sigs[2] = {SIGINT, SIGTERM};
    for (int k = 0; k < 2; k++) {
        /* a signal the parent set to be ignored (a background job of a shell script, nohup) stays so */
        struct sigaction old;
        if (sigaction(sigs[k], NULL, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        sigaction(sigs[k], &sa, NULL);
    }
}

int cli_interrupted(void) { return (int)cli_signal_seen; }

int cli_cancel(void *unused)
{
    (void)unused;
    return cli_signal_seen != 0;
}

int cli_interrupt_check(const char *cmd)
{
    static int said = 0;
    int sig = (int)cli_signal_seen;
    if (!sig) return 0;
    if (!said)
        cli_error(cmd, "interrupted by %s: nothing written (the temporaries are removed)", cli_signal_name(sig));
    said = 1;
    return 1;
}

int cli_commit(const char *cmd, reb_outset *set)
{
    if (cli_interrupt_check(cmd)) return -1;
    int rc = reb_outset_commit(set);
    if (rc != REB_OK) return cli_lib_error(cmd, "output", rc), -1;
    return 0;
}

const char *cli_signal_name(int sig)
{
    return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
}

void cli_interrupt_finish(void)
{
    int sig = (int)cli_signal_seen;
    if (!sig) return;
    fflush(NULL);
    signal(sig, SIG_DFL);
    raise(sig);
}

int cli_read_signal(const char *cmd, const char *what, const char *path, const reb_read_options *o, int channel_given,
                    reb_signal *out)
{
    size_t nch = 1;
    int rc = cli_signal_read(out, path, o, &nch);
    if (rc != REB_OK) return cli_lib_error(cmd, what, rc), -1;
    if (!channel_given && nch > 1) {
        reb_signal_free(out);
        cli_error(cmd, "%s: %s holds %zu channels: choose one with --channel N (0-based: 0 = first)", what, path, nch);
        return -1;
    }
    return 0;
}

size_t cli_pulse_warnings(const reb_pulse_selection *s, double fs_hz, char text[][400])
{
    size_t k = 0;
    const reb_hit *h = &s->hits[s->chosen];
    if (s->warnings & REB_PULSE_WARN_LOW_RANGE)
        snprintf(text[k++], 400,
                 "the chosen hit %zu uses %.1f %% of the range (%s): a weak hit, or no hit at all (a wrong channel, "
                 "the sensor's tail?); the paper's hit covers over 90 %%",
                 s->chosen + 1, 100.0 * h->fraction, s->full_scale > 0.0 ? "the ADC's full scale" : "the largest |x| of the recording");
    if (s->warnings & REB_PULSE_WARN_NOT_DECAYED)
        snprintf(text[k++], 400,
                 "the chosen hit %zu has not decayed (60 dB below its maximum, or to twice the noise floor) by %s at "
                 "%.4f s: the pulse is cut there (%.4f s long) and its spectrum holds the truncation",
                 s->chosen + 1, s->chosen + 1 < s->n_hits ? "the next hit" : "the end of the recording",
                 (double)h->end / fs_hz, (double)s->n_pulse / fs_hz);
    return k;
}

static void copy_str(char *dst, size_t cap, const char *src) { snprintf(dst, cap, "%s", src ? src : ""); }

int cli_folder_load(const char *cmd, const char *dir, cli_folder *f)
{
    memset(f, 0, sizeof *f);
    f->order = NAN;
    char meta_path[4200];
    snprintf(meta_path, sizeof meta_path, "%s/meta.json", dir);
    json_error_t jerr;
    json_t *meta = json_load_file(meta_path, 0, &jerr);
    if (!meta) {
        cli_error(cmd, "%s: not a generate folder (meta.json: %s)", dir, jerr.text);
        return -1;
    }
    const char *keys[4] = {"signal", "marker", "speed", "impacts"};
    const char *defaults[4] = {"signal.wav", "marker.wav", "speed.wav", "impacts.csv"};
    char *dst[4] = {f->signal, f->marker, f->speed, f->impacts};
    json_t *files = json_object_get(meta, "files");
    for (int i = 0; i < 4; i++) {
        const char *name = json_string_value(json_object_get(files, keys[i]));
        snprintf(dst[i], sizeof f->signal, "%s/%s", dir, name ? name : defaults[i]);
    }
    json_t *par = json_object_get(meta, "parameters");
    json_t *ord = json_object_get(par, "order");
    if (json_is_number(ord)) f->order = json_number_value(ord);
    copy_str(f->fault, sizeof f->fault, json_string_value(json_object_get(par, "fault")));
    copy_str(f->bearing, sizeof f->bearing, json_string_value(json_object_get(par, "bearing")));
    const char *gk[4] = {"elements", "element_diameter", "pitch_diameter", "contact_angle_deg"};
    for (int i = 0; i < 4; i++) f->geometry[i] = json_number_value(json_object_get(par, gk[i]));
    const char *src = json_string_value(json_object_get(json_object_get(meta, "pulse"), "source"));
    f->builtin_pulse = src && strcmp(src, "builtin") == 0;
    /* generate --pulse FILE: the file, as the generator read it (cut, DC, rate), checked by SHA-256 */
    if (src && strcmp(src, "file") == 0) {
        json_t *in = json_object_get(json_object_get(meta, "inputs"), "pulse_file");
        copy_str(f->pulse_path, sizeof f->pulse_path, json_string_value(json_object_get(in, "path")));
        copy_str(f->pulse_sha, sizeof f->pulse_sha, json_string_value(json_object_get(in, "sha256")));
        copy_str(f->pulse_variable, sizeof f->pulse_variable, json_string_value(json_object_get(par, "pulse_variable")));
        f->pulse_fs = json_number_value(json_object_get(par, "pulse_fs_hz"));
        f->pulse_start = json_number_value(json_object_get(par, "pulse_start_s"));
        f->pulse_length = json_number_value(json_object_get(par, "pulse_length_s"));
        f->pulse_dc = (int)json_integer_value(json_object_get(par, "pulse_remove_dc"));
        f->file_pulse = f->pulse_path[0] != '\0';
    }
    json_decref(meta);
    return 0;
}

const char *cli_fault_line_name(const char *kind, const char *other)
{
    static const char *const kinds[] = {"outer", "inner", "ball", "ball2", "cage"};
    static const char *const names[] = {"BPFO", "BPFI", "BSF", "2xBSF", "FTF"};
    for (size_t i = 0; kind && i < sizeof kinds / sizeof *kinds; i++)
        if (strcmp(kind, kinds[i]) == 0) return names[i];
    return other;
}

int cli_parse_double(const char *cmd, const char *opt, const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        cli_error(cmd, "--%s: '%s' is not a finite number", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

int cli_parse_u64(const char *cmd, const char *opt, const char *s, uint64_t *out)
{
    char *end = NULL;
    errno = 0;
    if (s[0] == '-') {
        cli_error(cmd, "--%s: '%s' must be a non-negative integer", opt, s);
        return -1;
    }
    unsigned long long v = strtoull(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE) {
        cli_error(cmd, "--%s: '%s' is not a non-negative integer", opt, s);
        return -1;
    }
    *out = (uint64_t)v;
    return 0;
}

int cli_parse_size(const char *cmd, const char *opt, const char *s, size_t *out)
{
    uint64_t v;
    if (cli_parse_u64(cmd, opt, s, &v) != 0) return -1;
    *out = (size_t)v;
    return 0;
}

int cli_parse_criterion(const char *cmd, const char *s, reb_kurtogram_criterion *out)
{
    if (strcmp(s, "kurtosis") == 0) *out = REB_KURTOGRAM_KURTOSIS;
    else if (strcmp(s, "envelope") == 0) *out = REB_KURTOGRAM_ENVELOPE_SPECTRUM;
    else {
        cli_error(cmd, "--criterion: '%s' is neither kurtosis (Antoni's) nor envelope (the envelope spectrum's)", s);
        return -1;
    }
    return 0;
}

int cli_parse_limits(const char *cmd, const char *s, double *lo, double *hi)
{
    double *v = NULL;
    size_t n = 0;
    if (cli_parse_list(cmd, "limits", s, &v, &n) != 0) return -1;
    int ok = n == 2 && v[0] >= 0.0 && (v[1] == 0.0 || v[1] > v[0]);
    if (ok) {
        *lo = v[0];
        *hi = v[1];
    }
    free(v);
    if (!ok) {
        cli_error(cmd, "--limits: '%s' must be LO,HI in Hz with 0 <= LO < HI (HI 0: the Nyquist frequency)", s);
        return -1;
    }
    return 0;
}

int cli_parse_threads(const char *cmd, const char *s, size_t *out)
{
    if (cli_parse_size(cmd, "threads", s, out) != 0) return -1;
    if (*out < 1 || *out > 4096) {
        cli_error(cmd, "--threads: must be 1..4096");
        return -1;
    }
    return 0;
}

size_t cli_cores(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (size_t)n;
}

int cli_parse_list(const char *cmd, const char *opt, const char *s, double **out, size_t *n)
{
    size_t cap = 1;
    for (const char *p = s; *p; p++) cap += (*p == ',');
    double *v = malloc(cap * sizeof *v);
    char *copy = strdup(s);
    if (!v || !copy) {
        free(v);
        free(copy);
        cli_error(cmd, "out of memory");
        return -1;
    }
    size_t k = 0;
    char *save = NULL;
    for (char *tok = strtok_r(copy, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (cli_parse_double(cmd, opt, tok, &v[k]) != 0) {
            free(v);
            free(copy);
            return -1;
        }
        k++;
    }
    free(copy);
    if (k == 0) {
        free(v);
        cli_error(cmd, "--%s: empty list", opt);
        return -1;
    }
    *out = v;
    *n = k;
    return 0;
}

void cli_parser_init(cli_parser *p, int argc, char **argv)
{
    memset(p, 0, sizeof *p);
    p->argc = argc;
    p->argv = argv;
    p->i = 1;
}

/* Edit distance (insert, delete, substitute, swap of neighbours) of a[la] and b, capped at 9: for
 * "did you mean" on a mistyped option name. */
static size_t edit_distance(const char *a, size_t la, const char *b)
{
    enum { MAXL = 48 };
    size_t lb = strlen(b);
    if (la >= MAXL || lb >= MAXL) return 9;
    size_t d[MAXL][MAXL];
    for (size_t i = 0; i <= la; i++) d[i][0] = i;
    for (size_t j = 0; j <= lb; j++) d[0][j] = j;
    for (size_t i = 1; i <= la; i++)
        for (size_t j = 1; j <= lb; j++) {
            size_t c = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            if (d[i - 1][j] + 1 < c) c = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < c) c = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && d[i - 2][j - 2] + 1 < c)
                c = d[i - 2][j - 2] + 1;
            d[i][j] = c;
        }
    return d[la][lb] < 9 ? d[la][lb] : 9;
}

int cli_next_opt(cli_parser *p, const char *cmd, const cli_opt *opts)
{
    while (p->i < p->argc) {
        const char *a = p->argv[p->i++];
        if (strcmp(a, "-o") == 0) a = "--output";
        else if (strcmp(a, "-h") == 0) a = "--help";
        if (strncmp(a, "--", 2) != 0 || a[2] == '\0') {
            if (p->n_positional >= (int)(sizeof p->positional / sizeof p->positional[0])) {
                cli_error(cmd, "too many arguments ('%s')", a);
                return -1;
            }
            p->positional[p->n_positional++] = a;
            continue;
        }
        const char *name = a + 2;
        const char *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        for (const cli_opt *o = opts; o->name; o++) {
            if (strlen(o->name) != len || strncmp(o->name, name, len) != 0) continue;
            if (o->has_arg) {
                if (eq) p->value = eq + 1;
                else if (p->i < p->argc) p->value = p->argv[p->i++];
                else {
                    cli_error(cmd, "%s%s needs a value", strcmp(p->argv[p->i - 1], "-o") == 0 ? "-o/" : "",
                              a);
                    return -1;
                }
            } else {
                if (eq) {
                    cli_error(cmd, "--%s takes no value", o->name);
                    return -1;
                }
                p->value = NULL;
            }
            return o->id;
        }
        const cli_opt *best = NULL;
        size_t best_d = len > 5 ? 2 : 1; /* at most this many edits, so the guess is likely right */
        for (const cli_opt *o = opts; o->name; o++) {
            size_t d = edit_distance(name, len, o->name);
            if (d <= best_d && (!best || d < best_d)) best = o, best_d = d;
        }
        if (best)
            cli_error(cmd, "unknown option '%.*s': did you mean '--%s'? (see 'rebsim %s --help')", (int)(len + 2), a,
                      best->name, cmd);
        else
            cli_error(cmd, "unknown option '%.*s' (see 'rebsim %s --help')", (int)(len + 2), a, cmd);
        return -1;
    }
    return 0;
}

/* ---- progress of long runs (cli.h) ---- */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void fmt_eta(char *buf, size_t len, double s)
{
    if (!isfinite(s) || s < 0) {
        snprintf(buf, len, "--:--:--");
        return;
    }
    unsigned long t = (unsigned long)(s + 0.5);
    snprintf(buf, len, "%02lu:%02lu:%02lu", t / 3600, (t / 60) % 60, t % 60);
}

void cli_progress_init(cli_progress *p, const char *cmd, int quiet, const char *what)
{
    memset(p, 0, sizeof *p);
    p->cmd = cmd;
    p->quiet = quiet;
    p->tty = isatty(2);
    p->t0 = now_s();
    p->what = what;
    p->prefix = "";
}

void cli_progress_cb(void *user, size_t done, size_t total)
{
    cli_progress *p = user;
    if (p->kill_after && done >= p->kill_after) raise(SIGKILL);
    if (p->quiet) return;
    double t = now_s(), el = t - p->t0;
    int final = done >= total;
    if (!final && t - p->last < (p->tty ? 0.2 : 2.0)) return;
    p->last = t;
    double rate = el > 0 ? (double)done / el : 0;
    char eta[32];
    fmt_eta(eta, sizeof eta, rate > 0 ? (double)(total - done) / rate : NAN);
    double frac = total ? (double)done / (double)total : 1.0;
    if (p->tty) {
        char bar[31];
        size_t fill = (size_t)(frac * 30.0);
        for (size_t k = 0; k < 30; k++) bar[k] = k < fill ? '#' : '.';
        bar[30] = '\0';
        fprintf(stderr, "\r%s[%s] %zu/%zu %s  %.1f/s  ETA %s ", p->prefix, bar, done, total, p->what, rate, eta);
        if (final) fputc('\n', stderr);
    } else {
        fprintf(stderr, "rebsim %s: %s%zu/%zu %s (%.1f %%), %.1f/s, ETA %s\n", p->cmd, p->prefix, done, total, p->what,
                100.0 * frac, rate, eta);
    }
    fflush(stderr);
}
