/* rebsim dataset: labelled synthetic datasets at scale (threads, shards, MPI, HDF5, resumable).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef REB_HAVE_MPI
#include <dlfcn.h>
#include <mpi.h>
#endif

#include "cli.h"
#include "rebsim/dataset.h"
#include "rebsim/error.h"
#include "rebsim/io.h"

#define CMD "dataset"

#if defined(REB_HAVE_MPI) && defined(REB_MPI_SONAME) && defined(OMPI_MAJOR_VERSION)
/* Open MPI is loaded only when a launcher started the program (dlopen of its soname, found at
 * build time; RTLD_GLOBAL, as Open MPI's own plugins need its symbols): linked, its library and six
 * more (open-rte, open-pal, hwloc, libevent, udev) were loaded at every start of every command.
 * The few calls and constants used here go through this table. */
static struct {
    __typeof__(&MPI_Init) init;
    __typeof__(&MPI_Comm_rank) comm_rank;
    __typeof__(&MPI_Comm_size) comm_size;
    __typeof__(&MPI_Allreduce) allreduce;
    __typeof__(&MPI_Finalize) finalize;
    MPI_Comm world;
    MPI_Datatype int_type;
    MPI_Op op_min;
} mpi_api;

/* 0, or -1 with the error printed. */
static int mpi_load(void)
{
    void *h = dlopen(REB_MPI_SONAME, RTLD_NOW | RTLD_GLOBAL);
    if (!h) {
        cli_error(CMD, "cannot load MPI (%s): %s", REB_MPI_SONAME, dlerror());
        return -1;
    }
    const char *missing = NULL;
#define MPI_SYM(field, name) if (!missing && !(*(void **)&mpi_api.field = dlsym(h, name))) missing = name;
    MPI_SYM(init, "MPI_Init")
    MPI_SYM(comm_rank, "MPI_Comm_rank")
    MPI_SYM(comm_size, "MPI_Comm_size")
    MPI_SYM(allreduce, "MPI_Allreduce")
    MPI_SYM(finalize, "MPI_Finalize")
    MPI_SYM(world, "ompi_mpi_comm_world")
    MPI_SYM(int_type, "ompi_mpi_int")
    MPI_SYM(op_min, "ompi_mpi_op_min")
#undef MPI_SYM
    if (missing) {
        cli_error(CMD, "MPI (%s) has no %s", REB_MPI_SONAME, missing);
        return -1;
    }
    return 0;
}
#define MPI_Init mpi_api.init
#define MPI_Comm_rank mpi_api.comm_rank
#define MPI_Comm_size mpi_api.comm_size
#define MPI_Allreduce mpi_api.allreduce
#define MPI_Finalize mpi_api.finalize
#undef MPI_COMM_WORLD
#define MPI_COMM_WORLD mpi_api.world
#undef MPI_INT
#define MPI_INT mpi_api.int_type
#undef MPI_MIN
#define MPI_MIN mpi_api.op_min
#elif defined(REB_HAVE_MPI)
static int mpi_load(void) { return 0; }
#endif

enum { O_HELP = 1, O_OUTPUT, O_THREADS, O_SHARD, O_RESUME, O_QUIET, O_ONLY, O_VERIFY, O_CHECK, O_WAV };

static const cli_opt opts[] = {
    {"help", 0, O_HELP},     {"output", 1, O_OUTPUT}, {"threads", 1, O_THREADS}, {"shard", 1, O_SHARD},
    {"resume", 0, O_RESUME}, {"quiet", 0, O_QUIET},   {"only", 1, O_ONLY},       {"verify", 1, O_VERIFY},
    {"check", 0, O_CHECK},   {"wav", 0, O_WAV},       {NULL, 0, 0},
};

static void help(void)
{
    printf("usage: rebsim dataset SPEC.json -o OUT [--threads N] [--shard K/N] [--resume] [--wav] [--quiet]\n"
           "       mpirun -np P rebsim dataset SPEC.json -o OUT [...]\n"
           "       rebsim dataset SPEC.json --only I [-o EXAMPLE.h5|EXAMPLE.wav]\n"
           "       rebsim dataset SPEC.json --check\n"
           "       rebsim dataset --verify OUT\n\n"
           "Labelled synthetic bearing-fault datasets (docs/dataset.md). Example i is drawn from the seed\n"
           "splitmix64(seed ^ splitmix64(i)), so the data do not depend on threads, shards or ranks.\n"
           "OUT holds spec.json, data-CCCCCC.h5 chunk files (HDF5, written atomically), index.h5 joining\n"
           "them, and manifest.csv.\n"
           "A run-to-failure spec writes OUT/run.h5 and OUT/windows.csv instead, streamed by ONE process\n"
           "(rank 0 under mpirun; the other ranks only wait) in one go: it is NOT resumable and not split\n"
           "(no --resume, --shard, --only, --wav). A killed run leaves no run.h5 (at most a temporary\n"
           "OUT/.run.h5.tmp-PID-hdf5ds, removed by the next run) and must be started again.\n\n"
           "options:\n"
           "  -o, --output OUT   output folder (created; its parent must exist)\n"
           "  --threads N        generator threads (default: online CPUs, here %ld)\n"
           "  --shard K/N        make only shard K of N (1 <= K <= N; default 1/1); the shard that\n"
           "                     completes the set writes manifest.csv\n"
           "  --resume           continue a killed run: keep finished chunk files, redo the rest\n"
           "  --wav              also write OUT/wav/example-IIIIIIII.wav (float WAV) per example of the shard\n"
           "  --quiet            no progress output\n"
           "  --only I           regenerate example I alone: print its manifest row; with -o write it\n"
           "                     to a single-example .h5 (same layout) or a .wav file\n"
           "  --check            parse the spec, print the class counts, write nothing\n"
           "  --verify OUT       check every file: SHA-256 of each against OUT/SHA256SUMS, every example's\n"
           "                     checksum, labels and parameters against spec.json, every manifest line\n"
           "  -h, --help         this text\n\n"
           "MPI support in this build: %s (under mpirun each rank makes shard rank+1 of size;\n"
           "rank 0 writes the manifest).\n",
           sysconf(_SC_NPROCESSORS_ONLN),
#ifdef REB_HAVE_MPI
           "yes"
#else
           "no"
#endif
    );
}

static int parse_shard(const char *s, size_t *k, size_t *n)
{
    char *end;
    unsigned long a = strtoul(s, &end, 10);
    if (end == s || *end != '/') return -1;
    const char *b = end + 1;
    unsigned long c = strtoul(b, &end, 10);
    if (end == b || *end != '\0' || c < 1 || a < 1 || a > c || c > 1000000) return -1;
    *k = (size_t)(a - 1);
    *n = (size_t)c;
    return 0;
}

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

static int do_verify(const char *dir)
{
    reb_dataset_verify_report r;
    int rc = reb_dataset_verify(dir, &r);
    if (rc) return cli_lib_error(CMD, "verify", rc);
    int ok = r.found == r.expected && !r.bad_checksum && !r.manifest_bad && !r.missing_chunks && !r.files_bad &&
             !r.rows_bad;
    printf("verify %s: %zu/%zu examples, %zu bad checksum(s), %zu missing/unreadable chunk(s), "
           "%zu manifest problem(s), %zu row(s) unlike the spec, %zu file(s) failing SHA256SUMS: %s\n",
           dir, r.found, r.expected, r.bad_checksum, r.missing_chunks, r.manifest_bad, r.rows_bad, r.files_bad,
           ok ? "OK" : "FAILED");
    if (!ok) cli_error(CMD, "verify: %s", r.detail[0] ? r.detail : "incomplete dataset");
    return ok ? REB_EXIT_OK : REB_EXIT_FAIL;
}

/* x[n] as a 32-bit float WAV at path (reb_signal_write: temporary + rename, so the file appears
 * whole or not at all), then read back and checksummed: a WAV that does not hold exactly the
 * example's samples (checksum) at its rate is removed and reported. */
static int write_wav_verified(const char *path, const float *x, size_t n, double fs_hz, uint64_t checksum)
{
    double *y = malloc((n ? n : 1) * sizeof *y);
    float *back = malloc((n ? n : 1) * sizeof *back);
    int rc = y && back ? REB_OK : REB_ENOMEM, same = 0;
    for (size_t j = 0; !rc && j < n; j++) y[j] = x[j];
    if (!rc) rc = reb_signal_write(path, REB_OUT_WAV, "x", y, n, fs_hz);
    reb_signal s = {NULL, 0, 0};
    if (!rc) {
        reb_read_options o = reb_read_options_default();
        o.kind = REB_FILE_SNDFILE;
        rc = reb_signal_read(&s, path, &o);
    }
    if (!rc && s.n == n && fabs(s.fs_hz - round(fs_hz)) < 0.5) {
        for (size_t j = 0; j < n; j++) back[j] = (float)s.x[j];
        same = reb_dataset_checksum(back, n) == checksum;
    }
    reb_signal_free(&s);
    free(back);
    free(y);
    if (rc) {
        unlink(path);
        return cli_lib_error(CMD, path, rc);
    }
    if (!same) {
        unlink(path);
        cli_error(CMD, "%s: the WAV read back does not hold the example (checksum %016llx); removed", path,
                  (unsigned long long)checksum);
        return REB_EXIT_FAIL;
    }
    return REB_EXIT_OK;
}

static int do_only(const reb_dataset_spec *spec, size_t i, const char *out)
{
    reb_ds_generator *g;
    reb_ds_example ex;
    int rc = reb_ds_generator_create(&g, spec);
    if (rc) return cli_lib_error(CMD, "generator", rc);
    rc = reb_ds_generate(g, i, &ex);
    reb_ds_generator_destroy(g);
    if (rc) return cli_lib_error(CMD, "generate", rc);
    char row[4096];
    int k = reb_dataset_manifest_row(row, sizeof row, spec, &ex.p, out ? out : "-", 0, ex.n_impacts, ex.checksum);
    if (k < 0) rc = k;
    else printf("%s\n%s\n", reb_dataset_manifest_header(), row);
    if (!rc && out && ends_with(out, ".wav")) {
        int ex_code = write_wav_verified(out, ex.samples, ex.n_samples, ex.p.fs_hz, ex.checksum);
        reb_ds_example_free(&ex);
        return ex_code;
    } else if (!rc && out) {
        rc = reb_dataset_write_example(spec, &ex, out);
    }
    reb_ds_example_free(&ex);
    if (rc) return cli_lib_error(CMD, out ? out : "example", rc);
    return REB_EXIT_OK;
}

/* One float WAV per example of shard [c0, c1), read back from the finished chunk files after the
 * run: the samples are checked against the chunk table's checksum when read, each WAV appears
 * atomically and is checked again after writing (write_wav_verified). A run killed in this phase
 * is completed by --resume (the manifest, the mark of completion, is written after the WAVs). */
static int write_wavs(const reb_dataset_spec *spec, const char *dir, size_t k, size_t n, int resume)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/wav", dir);
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        cli_error(CMD, "--wav: cannot create '%s': %s", path, strerror(errno));
        return REB_EXIT_FAIL;
    }
    size_t c0, c1, M = reb_dataset_spec_chunk(spec), total = reb_dataset_spec_count(spec);
    reb_dataset_shard_range(spec, k, n, &c0, &c1);
    DIR *d = resume ? opendir(path) : NULL;
    for (struct dirent *e; d && (e = readdir(d)) != NULL;) {
        /* A kill while a WAV was written leaves ".example-IIIIIIII.wav.tmp-PID-XXXXXX" (the writer's
         * temporary): --resume removes those of this shard's examples. */
        unsigned long long i;
        int end = 0;
        if (sscanf(e->d_name, ".example-%llu.wav.tmp-%*u-%*6[A-Za-z0-9]%n", &i, &end) == 1 && end > 0 &&
            e->d_name[end] == '\0' && i >= c0 * M && i < c1 * M) {
            char stale[4096 + 300];
            snprintf(stale, sizeof stale, "%s/%s", path, e->d_name);
            unlink(stale);
        }
    }
    if (d) closedir(d);
    for (size_t i = c0 * M; i < c1 * M && i < total; i++) {
        float *x;
        size_t ns;
        if (cli_interrupted()) {
            cli_error(CMD, "--wav: interrupted by %s after example %zu (every WAV written is complete; continue "
                      "with --resume)", cli_signal_name(cli_interrupted()), i);
            return REB_EXIT_FAIL;
        }
        reb_ds_params p;
        uint64_t sum = 0;
        int rc = reb_dataset_read_example(spec, dir, i, &x, &ns, &p, &sum);
        if (rc) return cli_lib_error(CMD, "wav", rc);
        if (reb_dataset_checksum(x, ns) != sum) {
            free(x);
            cli_error(CMD, "--wav: example %zu in the chunk file does not match its checksum", i);
            return REB_EXIT_FAIL;
        }
        snprintf(path, sizeof path, "%s/wav/example-%08zu.wav", dir, i);
        int ex_code = write_wav_verified(path, x, ns, p.fs_hz, sum);
        free(x);
        if (ex_code != REB_EXIT_OK) return ex_code;
    }
    return REB_EXIT_OK;
}

/* A failed run's line; a run stopped by SIGINT/SIGTERM says so. */
static int run_error(const char *what, int rc)
{
    if (rc != REB_ECANCELED) return cli_lib_error(CMD, what, rc);
    char named[1024];
    cli_name_options(reb_last_error(), NULL, named, sizeof named);
    cli_error(CMD, "interrupted by %s: %s", cli_signal_name(cli_interrupted()), named);
    return REB_EXIT_FAIL;
}

int cmd_dataset(int argc, char **argv)
{
    cli_parser ps;
    cli_parser_init(&ps, argc, argv);
    const char *out = NULL, *verify = NULL;
    size_t threads = cli_cores(), shard_k = 0, shard_n = 1, only = 0;
    int resume = 0, quiet = 0, have_only = 0, check = 0, wav = 0, have_shard = 0;
    int id;
    while ((id = cli_next_opt(&ps, CMD, opts)) > 0) {
        switch (id) {
        case O_HELP: help(); return REB_EXIT_OK;
        case O_OUTPUT: out = ps.value; break;
        case O_THREADS:
            if (cli_parse_threads(CMD, ps.value, &threads) != 0) return REB_EXIT_USAGE;
            break;
        case O_SHARD:
            if (parse_shard(ps.value, &shard_k, &shard_n) != 0) {
                cli_error(CMD, "--shard: '%s' must be K/N with 1 <= K <= N", ps.value);
                return REB_EXIT_USAGE;
            }
            have_shard = 1;
            break;
        case O_RESUME: resume = 1; break;
        case O_QUIET: quiet = 1; break;
        case O_ONLY:
            if (cli_parse_size(CMD, "only", ps.value, &only) != 0) return REB_EXIT_USAGE;
            have_only = 1;
            break;
        case O_VERIFY: verify = ps.value; break;
        case O_CHECK: check = 1; break;
        case O_WAV: wav = 1; break;
        default: break;
        }
    }
    if (id < 0) return REB_EXIT_USAGE;
    /* the run's messages name its configuration's fields (dataset.h); the spec's own messages name
     * the spec's keys, which the user wrote */
    static const cli_field fields[] = {{"resume", "--resume", 1}, {"threads", "--threads", 0}};
    const cli_names names = {fields, 2, 0, {out, verify, ps.n_positional ? ps.positional[0] : NULL, NULL}};
    cli_set_names(&names);
    if (verify) {
        if (ps.n_positional) {
            cli_error(CMD, "--verify takes the output folder only");
            return REB_EXIT_USAGE;
        }
        return do_verify(verify);
    }
    if (ps.n_positional != 1) {
        cli_error(CMD, "give one spec file (see 'rebsim dataset --help')");
        return REB_EXIT_USAGE;
    }
    reb_dataset_spec *spec;
    int rc = reb_dataset_spec_load(&spec, ps.positional[0]);
    if (rc) {
        cli_error(CMD, "%s", reb_last_error());
        return REB_EXIT_FAIL;
    }
    int exit_code = REB_EXIT_OK;
    if (check) {
        size_t nc = reb_dataset_spec_n_classes(spec);
        printf("%s: %s, %zu class(es), %zu example(s), %zu chunk file(s)\n", ps.positional[0],
               reb_dataset_spec_is_rtf(spec) ? "run to failure" : "dataset", nc, reb_dataset_spec_count(spec),
               reb_dataset_spec_n_chunks(spec));
        goto done;
    }
    if (reb_dataset_spec_is_rtf(spec) && (have_only || resume || wav || have_shard)) {
        cli_error(CMD, "a run-to-failure spec takes none of --only, --resume, --wav, --shard (it is streamed "
                       "in one go by one process: not resumable; start a killed run again)");
        exit_code = REB_EXIT_USAGE;
        goto done;
    }
    if (have_only) {
        exit_code = do_only(spec, only, out);
        goto done;
    }
    if (!out) {
        cli_error(CMD, "missing -o OUT");
        exit_code = REB_EXIT_USAGE;
        goto done;
    }

    if (wav) {
        /* A WAV stores an integer rate: refuse before anything is written. */
        reb_ds_params q;
        for (size_t i = 0; i < reb_dataset_spec_count(spec); i++)
            if (reb_dataset_example_params(spec, i, &q) == REB_OK && q.fs_hz != round(q.fs_hz)) {
                cli_error(CMD, "--wav: example %zu has fs_hz %.17g; a WAV needs an integer sampling rate", i,
                          q.fs_hz);
                exit_code = REB_EXIT_USAGE;
                goto done;
            }
    }

    int rank = 0, size = 1, mpi = 0;
#ifdef REB_HAVE_MPI
    /* Only under a launcher: a plain run never starts MPI (singleton init is slow and chatty). */
    if (getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_RANK")) {
        if (mpi_load() != 0) {
            exit_code = REB_EXIT_FAIL;
            goto done;
        }
        if (MPI_Init(NULL, NULL) != MPI_SUCCESS) {
            cli_error(CMD, "MPI_Init failed");
            exit_code = REB_EXIT_FAIL;
            goto done;
        }
        mpi = 1;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &size);
        if (have_shard && size > 1) {
            if (rank == 0) cli_error(CMD, "--shard cannot be combined with several MPI ranks");
            MPI_Finalize();
            exit_code = REB_EXIT_USAGE;
            goto done;
        }
        if (size > 1) {
            shard_k = (size_t)rank;
            shard_n = (size_t)size;
        }
    }
#else
    /* Built without MPI but started by mpirun: shard by Open MPI's environment (no barrier, so the
     * rank that completes the set writes the manifest, as with --shard). */
    const char *ws = getenv("OMPI_COMM_WORLD_SIZE"), *wr = getenv("OMPI_COMM_WORLD_RANK");
    if (ws && wr && !have_shard && atoi(ws) > 1 && atoi(wr) >= 0 && atoi(wr) < atoi(ws)) {
        rank = atoi(wr);
        size = atoi(ws);
        shard_k = (size_t)rank;
        shard_n = (size_t)size;
    }
#endif
    cli_progress pg;
    cli_progress_init(&pg, CMD, quiet, "examples");
    char prefix[32] = "";
    if (size > 1) {
        snprintf(prefix, sizeof prefix, "rank %d: ", rank);
        pg.prefix = prefix;
        if (rank != 0 && pg.tty) pg.quiet = 1; /* one bar on a terminal */
    }
    const char *ka = getenv("REB_DATASET_TEST_KILL_AFTER");
    if (ka) pg.kill_after = (size_t)strtoul(ka, NULL, 10);

    if (reb_dataset_spec_is_rtf(spec)) {
        pg.what = "samples";
        rc = rank == 0 ? reb_dataset_rtf_run(spec, out, cli_progress_cb, &pg, cli_cancel, NULL) : REB_OK;
        if (rc) exit_code = run_error("run to failure", rc);
        else if (!quiet && rank == 0) printf("wrote %s/run.h5 and %s/windows.csv\n", out, out);
    } else {
        reb_dataset_run_config cfg = reb_dataset_run_config_default(out);
        cfg.threads = threads;
        cfg.shard_index = shard_k;
        cfg.shard_count = shard_n;
        cfg.resume = resume;
        cfg.progress = cli_progress_cb;
        cfg.progress_user = &pg;
        cfg.cancel = cli_cancel; /* SIGINT/SIGTERM: stop after the chunk being written */
        cfg.cancel_user = NULL;
        size_t before = 0;
        rc = reb_dataset_run(spec, &cfg, &before);
        if (rc) exit_code = run_error("run", rc);
        if (!rc && wav) exit_code = write_wavs(spec, out, shard_k, shard_n, resume);
        int all_ok = exit_code == REB_EXIT_OK;
#ifdef REB_HAVE_MPI
        if (mpi) {
            int mine = all_ok, every = 0;
            MPI_Allreduce(&mine, &every, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
            all_ok = every;
        }
#endif
        int complete = 0;
        if (all_ok && (rank == 0 || !mpi)) {
            rc = reb_dataset_write_manifest(spec, out, &complete);
            if (rc) exit_code = cli_lib_error(CMD, "manifest", rc);
        }
        if (exit_code == REB_EXIT_OK && !quiet) {
            size_t c0, c1, M = reb_dataset_spec_chunk(spec), n = reb_dataset_spec_count(spec);
            reb_dataset_shard_range(spec, shard_k, shard_n, &c0, &c1);
            size_t mine = (c1 * M < n ? c1 * M : n) - (c0 * M < n ? c0 * M : n);
            printf("%sshard %zu/%zu: %zu example(s) (%zu already present) in %s; manifest: %s\n", prefix,
                   shard_k + 1, shard_n, mine, before, out,
                   mpi && rank != 0 ? "written by rank 0" : complete ? "complete" : "waiting for other shards");
        }
    }
#ifdef REB_HAVE_MPI
    if (mpi) MPI_Finalize();
#endif
    (void)mpi;
done:
    reb_dataset_spec_destroy(spec);
    return exit_code;
}
