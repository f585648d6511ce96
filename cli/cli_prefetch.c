/* rebsim program: a command's input files read ahead on two threads, handed over to its own reads
 * (cli.h, "the input files of a command read ahead"); the readers of t_s tables and signals that
 * take them.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "cli.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rebsim/error.h"

/* the prefetch the readers take from (one command runs at a time; only the main thread reads it) */
static cli_prefetch *cli_prefetch_current = NULL;

void cli_prefetch_init(cli_prefetch *p) { memset(p, 0, sizeof *p); }

static int is_audio(const char *path, const reb_read_options *o)
{
    const reb_file_kind k = o->kind == REB_FILE_AUTO ? reb_file_kind_from_path(path) : o->kind;
    return k == REB_FILE_SNDFILE;
}

/* A free item for path, or NULL: no path, a full queue, or no regular file (a pipe or a device
 * read twice would not give the same bytes to the command's own read after a failed read ahead). */
static cli_prefetch_item *queue(cli_prefetch *p, const char *path)
{
    struct stat st;
    if (!path || p->n == CLI_PREFETCH_MAX || stat(path, &st) != 0 || !S_ISREG(st.st_mode)) return NULL;
    cli_prefetch_item *it = &p->item[p->n++];
    memset(it, 0, sizeof *it);
    it->path = path;
    it->o = reb_read_options_default();
    it->fs_from_file = 1;
    return it;
}

void cli_prefetch_signal(cli_prefetch *p, const char *path, const reb_read_options *o)
{
    const reb_read_options d = reb_read_options_default();
    if (!o) o = &d;
    if (!path || !is_audio(path, o)) return;
    cli_prefetch_item *it = queue(p, path);
    if (!it) return;
    it->want_signal = 1;
    it->o = *o;
    it->fs_from_file = !(o->fs_hz > 0.0);
}

void cli_prefetch_times(cli_prefetch *p, const char *path, int signal_too)
{
    cli_prefetch_item *it = queue(p, path);
    if (!it) return;
    it->want_times = 1;
    it->want_signal = signal_too && is_audio(path, &it->o);
}

/* cli_read_times without the message: 1 (no t_s table), 0, -1 (out of memory). */
static int times_load(const char *path, double **t, size_t *m)
{
    /* only the t_s column is read as numbers (the other columns of impacts.csv are not needed) */
    int rc = reb_table_read_column(path, "t_s", t, m);
    return rc == REB_OK ? 0 : rc == REB_ENOMEM ? -1 : 1;
}

static void item_read(cli_prefetch_item *it)
{
    if (it->want_times) it->times_rc = times_load(it->path, &it->t, &it->m);
    if (it->want_signal && (!it->want_times || it->times_rc == 1)) {
        it->rc = reb_signal_read_channels(&it->sig, it->path, &it->o, &it->nch);
        it->have_signal = it->rc == REB_OK;
    }
    reb_clear_error(); /* the command's own read says what is wrong */
}

typedef struct {
    cli_prefetch *p;
    size_t next;
    pthread_mutex_t lock;
} worklist;

/* Take the queued items one after the other until none is left (on both threads). */
static void *work(void *arg)
{
    worklist *w = arg;
    for (;;) {
        pthread_mutex_lock(&w->lock);
        const size_t k = w->next < w->p->n ? w->next++ : w->p->n;
        pthread_mutex_unlock(&w->lock);
        if (k == w->p->n) return NULL;
        item_read(&w->p->item[k]);
    }
}

void cli_prefetch_run(cli_prefetch *p)
{
    worklist w;
    w.p = p;
    w.next = 0;
    pthread_t th;
    int started = 0;
    if (pthread_mutex_init(&w.lock, NULL) != 0) {
        for (size_t k = 0; k < p->n; k++) item_read(&p->item[k]);
        cli_prefetch_current = p;
        return;
    }
    if (p->n > 1) started = cli_thread_start(&th, work, &w); /* SIGINT/SIGTERM stay with the main thread */
    (void)work(&w);
    if (started) pthread_join(th, NULL);
    pthread_mutex_destroy(&w.lock);
    cli_prefetch_current = p;
}

void cli_prefetch_free(cli_prefetch *p)
{
    for (size_t k = 0; k < p->n; k++) {
        reb_signal_free(&p->item[k].sig);
        free(p->item[k].t);
    }
    memset(p, 0, sizeof *p);
    if (cli_prefetch_current == p) cli_prefetch_current = NULL;
}

static int same_str(const char *a, const char *b) { return a == b || (a && b && strcmp(a, b) == 0); }

/* The item read ahead from path for a read with o that gives the same result, or NULL: the same
 * options, except that one read at the file's rate stands for a read at rate o->fs_hz when the file's
 * rate agrees with it as the reader checks it (within 1e-6: reb_read_options.fs_hz), with no
 * resampling (the result's rate is then the file's). */
/* Every field of reb_read_options is compared below: a tripwire for a field added to it (the
 * mirror's size changes with any field that does not fit into padding). */
struct read_options_fields {
    reb_file_kind kind;
    double fs_hz;
    const char *variable;
    size_t channel;
    double start_s, length_s;
    int remove_dc;
    double resample_to_hz;
};
_Static_assert(sizeof(struct read_options_fields) == sizeof(reb_read_options),
               "reb_read_options changed: compare the new field in find_signal, then update this mirror");

static cli_prefetch_item *find_signal(const char *path, const reb_read_options *o)
{
    cli_prefetch *p = cli_prefetch_current;
    for (size_t k = 0; p && k < p->n; k++) {
        cli_prefetch_item *it = &p->item[k];
        const reb_read_options *q = &it->o;
        if (!it->have_signal || strcmp(it->path, path) != 0 || q->kind != o->kind || q->channel != o->channel ||
            !same_str(q->variable, o->variable) || q->start_s != o->start_s || q->length_s != o->length_s ||
            q->remove_dc != o->remove_dc || q->resample_to_hz != o->resample_to_hz)
            continue;
        const double file_fs = it->sig.fs_hz;
        if (q->fs_hz == o->fs_hz ||
            (it->fs_from_file && o->resample_to_hz == 0.0 && !(fabs(file_fs - o->fs_hz) > 1e-6 * file_fs)))
            return it;
    }
    return NULL;
}

int cli_signal_read(reb_signal *out, const char *path, const reb_read_options *o, size_t *n_channels)
{
    const reb_read_options d = reb_read_options_default();
    cli_prefetch_item *it = find_signal(path, o ? o : &d);
    if (!it) return reb_signal_read_channels(out, path, o, n_channels);
    *out = it->sig;
    memset(&it->sig, 0, sizeof it->sig);
    it->have_signal = 0;
    if (n_channels) *n_channels = it->nch;
    return REB_OK;
}

int cli_read_times(const char *cmd, const char *path, double **t, size_t *m)
{
    cli_prefetch *p = cli_prefetch_current;
    for (size_t k = 0; p && k < p->n; k++) {
        cli_prefetch_item *it = &p->item[k];
        if (it->want_times && it->times_rc >= 0 && strcmp(it->path, path) == 0) {
            const int r = it->times_rc;
            it->want_times = 0; /* handed over once */
            if (r == 0) {
                *t = it->t;
                *m = it->m;
                it->t = NULL;
            }
            return r;
        }
    }
    const int r = times_load(path, t, m);
    if (r < 0) cli_error(cmd, "out of memory");
    return r;
}
