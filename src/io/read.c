/* Reading one channel of a signal: kind detection, raw float files, audio via libsndfile, the
 * common cut / finiteness / DC / resampling steps.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <sndfile.h>

#include "core/bigmem.h"
#include "core/error_internal.h"
#include "io/io_internal.h"

reb_read_options reb_read_options_default(void)
{
    reb_read_options o;
    memset(&o, 0, sizeof o);
    o.kind = REB_FILE_AUTO;
    o.variable = NULL;
    return o;
}

static const char *const reb__sndfile_exts[] = {"wav", "wave",  "flac", "aiff", "aif", "aifc", "au",  "snd",
                                                "caf", "w64",   "rf64", "ogg",  "oga", "opus", "mp3", "voc",
                                                "sf",  "ircam", "nist", "sph",  "paf", "svx",  "htk", "sd2",
                                                "wve", "xi",    "avr",  "mpc",  "pvf", NULL};

reb_file_kind reb_file_kind_from_path(const char *path)
{
    assert(path);
    const char *e = reb__path_ext(path);
    for (size_t i = 0; reb__sndfile_exts[i]; i++)
        if (reb__strcasecmp(e, reb__sndfile_exts[i]) == 0) return REB_FILE_SNDFILE;
    if (!reb__strcasecmp(e, "f32") || !reb__strcasecmp(e, "raw32")) return REB_FILE_F32;
    if (!reb__strcasecmp(e, "f64") || !reb__strcasecmp(e, "raw64")) return REB_FILE_F64;
    if (!reb__strcasecmp(e, "csv") || !reb__strcasecmp(e, "txt") || !reb__strcasecmp(e, "dat") ||
        !reb__strcasecmp(e, "tsv"))
        return REB_FILE_TEXT;
    if (!reb__strcasecmp(e, "mat")) return REB_FILE_MAT;
    if (!reb__strcasecmp(e, "npy")) return REB_FILE_NPY;
    return REB_FILE_AUTO;
}

int reb_file_kind_parse(const char *name, reb_file_kind *kind)
{
    static const struct {
        const char *name;
        reb_file_kind kind;
    } names[] = {{"auto", REB_FILE_AUTO},   {"sndfile", REB_FILE_SNDFILE}, {"audio", REB_FILE_SNDFILE},
                 {"wav", REB_FILE_SNDFILE}, {"f32", REB_FILE_F32},         {"f64", REB_FILE_F64},
                 {"text", REB_FILE_TEXT},   {"csv", REB_FILE_TEXT},        {"mat", REB_FILE_MAT},
                 {"npy", REB_FILE_NPY}};
    assert(name && kind);
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (reb__strcasecmp(name, names[i].name) == 0) {
            *kind = names[i].kind;
            return REB_OK;
        }
    return reb__error(REB_EINVAL, "unknown input file kind '%s' (auto, sndfile, f32, f64, text, mat, npy)",
                      name);
}

int reb__resolve_fs(const char *path, double file_fs, double opt_fs, double *fs)
{
    if (!isfinite(file_fs) || file_fs < 0)
        return reb__error(REB_EFORMAT, "%s: the file states a sampling rate of %g Hz", path, file_fs);
    if (file_fs > 0 && opt_fs > 0 && fabs(file_fs - opt_fs) > 1e-6 * file_fs)
        return reb__error(REB_EINVAL,
                          "%s: the file is sampled at %.10g Hz but %.10g Hz was given "
                          "(to change the rate, resample)",
                          path, file_fs, opt_fs);
    *fs = file_fs > 0 ? file_fs : opt_fs;
    if (!(*fs > 0))
        return reb__error(REB_EINVAL, "%s: the file does not state its sampling rate: give it with reb_read_options.fs_hz",
                          path);
    return REB_OK;
}

int reb__cut_range(const char *path, const reb_read_options *opt, double fs, size_t total, size_t *i0,
                   size_t *count)
{
    if (!(fs > 0) || !isfinite(fs)) /* callers resolve fs first; a NaN here would become a size_t */
        return reb__error(REB_EINVAL, "%s: sampling rate %g Hz is not finite and > 0", path, fs);
    double a = floor(opt->start_s * fs + 0.5);
    double len = floor(opt->length_s * fs + 0.5);
    double dur = (double)total / fs;
    if (a >= (double)total)
        return reb__error(REB_ERANGE, "%s: region starts at %.9g s, after the end of the data (%.9g s)", path,
                          opt->start_s, dur);
    *i0 = (size_t)a;
    if (opt->length_s == 0) {
        *count = total - *i0;
        return REB_OK;
    }
    if (len < 1)
        return reb__error(REB_EINVAL, "%s: region length %.9g s is shorter than one sample", path,
                          opt->length_s);
    if (len > (double)(total - *i0))
        return reb__error(REB_ERANGE, "%s: region %.9g s + %.9g s goes beyond the data (%.9g s)", path,
                          opt->start_s, opt->length_s, dur);
    *count = (size_t)len;
    return REB_OK;
}

int reb__region(const char *path, const reb_read_options *opt, double file_fs, size_t total, double *fs_hz,
                size_t *i0, size_t *count, double **y)
{
    int rc = reb__resolve_fs(path, file_fs, opt->fs_hz, fs_hz);
    if (rc == REB_OK) rc = reb__cut_range(path, opt, *fs_hz, total, i0, count);
    if (rc == REB_OK && !(*y = reb__big_malloc_array(*count, sizeof **y))) rc = REB_ENOMEM;
    return rc;
}

void reb__cut_apply(double **x, size_t *n, size_t i0, size_t count)
{
    if (i0 == 0 && count == *n) return;
    memmove(*x, *x + i0, count * sizeof **x);
    double *s = realloc(*x, (count ? count : 1) * sizeof **x);
    if (s) *x = s; /* shrinking cannot really fail; keep the larger block if it does */
    *n = count;
}

/* Raw little-endian float32/float64: the cut is done by seeking, so only the region is read. */
static int reb__read_raw(const char *path, const reb_read_options *opt, size_t size, double **x, size_t *n,
                         double *fs_hz, reb__read_info *ri)
{
    char eb[128];
    unsigned char buf[8192];
    double *y = NULL;
    int rc;
    if (!(opt->fs_hz > 0))
        return reb__error(REB_EINVAL,
                          "%s: a raw float file does not state its sampling rate: give it with reb_read_options.fs_hz", path);
    if (opt->channel != 0)
        return reb__error(REB_ERANGE, "%s: channel %zu requested but a raw file holds one channel (0)", path,
                          opt->channel);
    FILE *f = fopen(path, "rb");
    if (!f) return reb__error(REB_EIO, "cannot open '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        rc = reb__error(REB_EIO, "'%s' is not a regular file", path);
        goto done;
    }
    size_t bytes = (size_t)st.st_size;
    if (bytes % size != 0) {
        rc = reb__error(REB_EFORMAT, "%s: truncated: %zu bytes is not a whole number of %zu-byte samples",
                        path, bytes, size);
        goto done;
    }
    size_t total = bytes / size, i0, cnt;
    if (total == 0) {
        rc = reb__error(REB_ENODATA, "%s: empty file", path);
        goto done;
    }
    rc = reb__region(path, opt, 0, total, fs_hz, &i0, &cnt, &y);
    if (rc) goto done;
    if (i0 > 0 && fseeko(f, (off_t)(i0 * size), SEEK_SET) != 0) {
        rc = reb__error(REB_EIO, "cannot seek in '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
        goto done;
    }
    for (size_t k = 0; k < cnt;) {
        size_t want = cnt - k < sizeof buf / size ? cnt - k : sizeof buf / size;
        size_t got = fread(buf, size, want, f);
        if (got != want) {
            rc = reb__error(REB_EIO, "cannot read '%s': %s", path,
                            ferror(f) ? reb__strerror(errno, eb, sizeof eb) : "file shrank while read");
            goto done;
        }
        for (size_t j = 0; j < got; j++)
            y[k + j] = size == 4 ? (double)reb__le_f32(buf + 4 * j) : reb__le_f64(buf + 8 * j);
        k += got;
    }
    *x = y;
    *n = cnt;
    ri->first = i0;
    ri->channels = 1;
    y = NULL;
done:
    free(y);
    fclose(f);
    return rc;
}

/* libsndfile opens a file whose data chunk is cut short and silently reads what is there; its header
 * log then holds "data : <declared> (should be <present>)" (WAV family; "SSND" in AIFF). A recording
 * that lost its tail is refused like a truncated raw file. */
static int reb__sndfile_truncated(SNDFILE *sf, char *detail, size_t len)
{
    char log[8192];
    log[0] = '\0';
    sf_command(sf, SFC_GET_LOG_INFO, log, (int)sizeof log);
    for (char *line = log; line && *line;) {
        char *next = strchr(line, '\n');
        if (next) *next++ = '\0';
        while (*line == ' ')
            line++;
        const char *sb = strstr(line, "(should be ");
        if (sb && (strncmp(line, "data", 4) == 0 || strncmp(line, "SSND", 4) == 0)) {
            const char *colon = strchr(line, ':');
            unsigned long long declared = colon ? strtoull(colon + 1, NULL, 10) : 0;
            unsigned long long present = strtoull(sb + 11, NULL, 10);
            /* 0xFFFFFFFF: a streamed file that never wrote its length, not a truncated one */
            if (declared > present && declared != 0xFFFFFFFFull) {
                snprintf(detail, len, "%s", line);
                return 1;
            }
        }
        line = next;
    }
    return 0;
}

/* 1 when the header's frame count of an open file can be trusted for the allocation: uncompressed
 * samples (integer PCM, A/u-law, float, double) in a container that derives the count from its data
 * chunk's size (after reb__sndfile_truncated has refused a chunk cut short), and a count the file's
 * size can hold. Then libsndfile decodes exactly that many frames, and the result is allocated at
 * once; otherwise the count is only a claim. */
static int reb__sndfile_exact(const char *path, const SF_INFO *info)
{
    size_t bytes; /* per sample in the file */
    switch (info->format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
    case SF_FORMAT_ULAW:
    case SF_FORMAT_ALAW:
        bytes = 1;
        break;
    case SF_FORMAT_PCM_16:
        bytes = 2;
        break;
    case SF_FORMAT_PCM_24:
        bytes = 3;
        break;
    case SF_FORMAT_PCM_32:
    case SF_FORMAT_FLOAT:
        bytes = 4;
        break;
    case SF_FORMAT_DOUBLE:
        bytes = 8;
        break;
    default:
        return 0; /* compressed (FLAC, Vorbis, Opus, MPEG, ADPCM, ...) */
    }
    switch (info->format & SF_FORMAT_TYPEMASK) {
    case SF_FORMAT_WAV:
    case SF_FORMAT_WAVEX:
    case SF_FORMAT_W64:
    case SF_FORMAT_RF64:
    case SF_FORMAT_AIFF:
    case SF_FORMAT_AU:
    case SF_FORMAT_CAF:
    case SF_FORMAT_RAW:
        break;
    default:
        return 0;
    }
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode) || info->frames <= 0 || info->channels <= 0) return 0;
    const unsigned long long width = bytes * (unsigned long long)info->channels;
    return (unsigned long long)info->frames <= (unsigned long long)st.st_size / width;
}

#define REB__F32_BLOCK ((size_t)1 << 16)

int reb__read_sndfile(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                      reb__read_info *ri)
{
    SF_INFO info;
    double *buf = NULL, *y = NULL;
    float *fbuf = NULL;
    int rc;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf)
        return reb__error(REB_EFORMAT, "%s: not an audio file libsndfile can read: %s", path,
                          sf_strerror(NULL));
    /* Integer PCM: libsndfile's default normalisation to [-1, 1) (divide by 2^(bits-1)).
     * Float/double files are returned as stored (normalisation does not scale them). */
    sf_command(sf, SFC_SET_NORM_DOUBLE, NULL, SF_TRUE);
    char detail[160];
    if (reb__sndfile_truncated(sf, detail, sizeof detail)) {
        rc = reb__error(REB_EFORMAT, "%s: truncated: the header announces more data than the file holds (%s)",
                        path, detail);
        goto done;
    }
    size_t nch = (size_t)info.channels;
    if (opt->channel >= nch) {
        rc = reb__error(REB_ERANGE, "%s: channel %zu requested but the file has %zu channel%s (0-based)",
                        path, opt->channel, nch, nch == 1 ? "" : "s");
        goto done;
    }
    if (info.frames <= 0) {
        rc = reb__error(REB_ENODATA, "%s: the audio file holds no samples", path);
        goto done;
    }
    size_t total = (size_t)info.frames, i0, cnt;
    rc = reb__resolve_fs(path, (double)info.samplerate, opt->fs_hz, fs_hz);
    if (rc == REB_OK) rc = reb__cut_range(path, opt, *fs_hz, total, &i0, &cnt);
    if (rc) goto done;
    /* The header's frame count is a claim (a FLAC or Ogg stream of a few bytes may announce 2^36
     * frames): the buffer grows with the frames actually decoded, at most twice what they need.
     * Uncompressed samples in a container whose count is the data chunk's size, and that the file's
     * size can hold, are allocated exactly at once (huge pages, no growth) and, for one channel,
     * decoded straight into it. */
    const int exact = reb__sndfile_exact(path, &info);
    const int in_place = exact && nch == 1;
    const size_t chunk = in_place ? (size_t)1 << 20 : 4096;
    size_t cap = exact ? cnt : cnt < 65536 ? cnt : 65536;
    if (!(y = exact ? reb__big_malloc_array(cap, sizeof *y) : reb__malloc_array(cap, sizeof *y))) {
        rc = REB_ENOMEM;
        goto done;
    }
    if (!in_place && !(buf = reb__malloc_array(chunk, nch * sizeof *buf))) {
        rc = REB_ENOMEM;
        goto done;
    }
    if (i0 > 0 && sf_seek(sf, (sf_count_t)i0, SEEK_SET) < 0) {
        rc = reb__error(REB_EIO, "%s: cannot seek to frame %zu: %s", path, i0, sf_strerror(sf));
        goto done;
    }
    /* One channel of float32 samples (WAV/AIFF/CAF/W64 IEEE float, what rebsim generate writes):
     * read as floats and widened here (exact, the same values as libsndfile's float -> double
     * path), in blocks of REB__F32_BLOCK through a small buffer; libsndfile converts to double
     * through 8 KiB reads and a scalar loop: 3.3 ms against 1.5 ms for a 6 MB file. */
    const int f32 = in_place && (info.format & SF_FORMAT_SUBMASK) == SF_FORMAT_FLOAT;
    if (f32 && !(fbuf = reb__malloc_array(REB__F32_BLOCK, sizeof *fbuf))) {
        rc = REB_ENOMEM;
        goto done;
    }
    for (size_t k = 0; k < cnt;) {
        size_t want = cnt - k < chunk ? cnt - k : chunk;
        if (f32 && want > REB__F32_BLOCK) want = REB__F32_BLOCK;
        sf_count_t got = f32 ? sf_readf_float(sf, fbuf, (sf_count_t)want)
                             : sf_readf_double(sf, in_place ? y + k : buf, (sf_count_t)want);
        for (sf_count_t j = 0; f32 && j < got; j++) y[k + (size_t)j] = (double)fbuf[j];
        if (got <= 0 && opt->length_s == 0 && k > 0 && (info.format & SF_FORMAT_TYPEMASK) == SF_FORMAT_MPEG) {
            /* MP3 may announce an estimated length: to the end means what is there */
            cnt = k;
            break;
        }
        if (got <= 0) {
            rc = reb__error(REB_EFORMAT, "%s: truncated: only %zu of %zu frames could be read (%s)", path,
                            i0 + k, total, sf_error(sf) ? sf_strerror(sf) : "the data end there");
            goto done;
        }
        if (k + (size_t)got > cap) { /* never when exact: cap = cnt */
            size_t nc = cap > cnt / 2 ? cnt : 2 * cap;
            double *ny = reb__realloc_array(y, nc, sizeof *y);
            if (!ny) {
                rc = REB_ENOMEM;
                goto done;
            }
            y = ny;
            cap = nc;
        }
        if (!in_place)
            for (size_t j = 0; j < (size_t)got; j++)
                y[k + j] = buf[j * nch + opt->channel];
        k += (size_t)got;
    }
    *x = y;
    *n = cnt;
    ri->first = i0;
    ri->channels = nch;
    y = NULL;
done:
    free(y);
    free(buf);
    free(fbuf);
    sf_close(sf);
    return rc;
}

static int reb__check_options(const reb_read_options *o)
{
    if (!(o->fs_hz >= 0) || !isfinite(o->fs_hz))
        return reb__error(REB_EINVAL, "sampling rate %g Hz: must be > 0 (or 0 = from the file)", o->fs_hz);
    if (!(o->start_s >= 0) || !isfinite(o->start_s))
        return reb__error(REB_EINVAL, "region start %g s: must be >= 0", o->start_s);
    if (!(o->length_s >= 0) || !isfinite(o->length_s))
        return reb__error(REB_EINVAL, "region length %g s: must be >= 0 (0 = to the end)", o->length_s);
    if (!(o->resample_to_hz >= 0) || !isfinite(o->resample_to_hz))
        return reb__error(REB_EINVAL, "resampling rate %g Hz: must be > 0 (or 0 = keep)", o->resample_to_hz);
    if ((unsigned)o->kind > (unsigned)REB_FILE_NPY)
        return reb__error(REB_EINVAL, "unknown input file kind %d", (int)o->kind);
    return REB_OK;
}

int reb_signal_read(reb_signal *out, const char *path, const reb_read_options *opt_in)
{
    return reb_signal_read_channels(out, path, opt_in, NULL);
}

int reb_signal_read_channels(reb_signal *out, const char *path, const reb_read_options *opt_in, size_t *n_channels)
{
    char eb[128];
    assert(out && path);
    memset(out, 0, sizeof *out);
    reb_read_options opt = opt_in ? *opt_in : reb_read_options_default();
    int rc = reb__check_options(&opt);
    if (rc) return rc;

    /* a missing or unreadable file is an I/O error whatever its kind */
    FILE *probe = fopen(path, "rb");
    if (!probe) return reb__error(REB_EIO, "cannot open '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    struct stat st;
    int is_dir = fstat(fileno(probe), &st) == 0 && S_ISDIR(st.st_mode);
    fclose(probe);
    if (is_dir) return reb__error(REB_EIO, "cannot read '%s': it is a folder", path);

    reb_file_kind kind = opt.kind == REB_FILE_AUTO ? reb_file_kind_from_path(path) : opt.kind;
    double *x = NULL, fs = 0;
    size_t n = 0;
    reb__read_info ri = {0, 1};
    switch (kind) {
    case REB_FILE_F32:
        rc = reb__read_raw(path, &opt, 4, &x, &n, &fs, &ri);
        break;
    case REB_FILE_F64:
        rc = reb__read_raw(path, &opt, 8, &x, &n, &fs, &ri);
        break;
    case REB_FILE_TEXT:
        rc = reb__read_text(path, &opt, &x, &n, &fs, &ri);
        break;
    case REB_FILE_MAT:
        rc = reb__read_mat(path, &opt, &x, &n, &fs, &ri);
        break;
    case REB_FILE_NPY:
        rc = reb__read_npy(path, &opt, &x, &n, &fs, &ri);
        break;
    case REB_FILE_SNDFILE:
        rc = reb__read_sndfile(path, &opt, &x, &n, &fs, &ri);
        break;
    case REB_FILE_AUTO:
    default:
        rc = reb__read_sndfile(path, &opt, &x, &n, &fs, &ri);
        if (rc == REB_EFORMAT)
            rc =
                reb__error(REB_EUNSUPPORTED,
                           "%s: %s%s%s and not audio libsndfile recognises "
                           "(known: .wav .flac ... .f32 .f64 .csv .txt .dat .tsv .mat .npy; or set the kind)",
                           path, *reb__path_ext(path) ? "unknown file type '." : "no file name extension",
                           reb__path_ext(path), *reb__path_ext(path) ? "'" : "");
        break;
    }
    if (rc) return rc;

    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) {
            rc = reb__error(REB_EFORMAT, "%s: sample %zu is %s", path, ri.first + i,
                            isnan(x[i]) ? "NaN" : "infinite");
            free(x);
            return rc;
        }
    if (opt.remove_dc) {
        /* two-pass mean: the first pass can be off by rounding for long signals with large offset;
         * summed at a power-of-two scale so that values near DBL_MAX cannot overflow the sum */
        double peak = 0;
        for (size_t i = 0; i < n; i++)
            peak = fmax(peak, fabs(x[i]));
        int e2 = 0;
        if (peak > 0) (void)frexp(peak, &e2); /* ldexp by e2: a factor 2^e2 itself overflows at 1e308 */
        double m = 0, c = 0;
        for (size_t i = 0; i < n; i++)
            m += ldexp(x[i], -e2);
        m /= (double)n;
        for (size_t i = 0; i < n; i++)
            c += ldexp(x[i], -e2) - m;
        m = ldexp(m + c / (double)n, e2);
        for (size_t i = 0; i < n; i++) {
            x[i] -= m;
            if (!isfinite(x[i])) {
                rc = reb__error(REB_EFORMAT, "%s: removing the mean %g makes sample %zu overflow", path, m,
                                ri.first + i);
                free(x);
                return rc;
            }
        }
    }
    if (opt.resample_to_hz > 0 && opt.resample_to_hz != fs) {
        double *y;
        size_t ny;
        rc = reb_resample(x, n, fs, opt.resample_to_hz, &y, &ny);
        free(x);
        if (rc) return reb__error_context(rc, "%s: ", path);
        x = y;
        n = ny;
        fs = opt.resample_to_hz;
    }
    out->x = x;
    out->n = n;
    out->fs_hz = fs;
    if (n_channels) *n_channels = ri.channels;
    return REB_OK;
}

int reb_signal_check_mono(const char *path, const reb_read_options *opt_in)
{
    assert(path);
    const reb_read_options opt = opt_in ? *opt_in : reb_read_options_default();
    const reb_file_kind kind = opt.kind == REB_FILE_AUTO ? reb_file_kind_from_path(path) : opt.kind;
    size_t nch = 1;
    if (kind == REB_FILE_SNDFILE || kind == REB_FILE_AUTO) {
        SF_INFO info;
        memset(&info, 0, sizeof info);
        SNDFILE *sf = sf_open(path, SFM_READ, &info);
        if (!sf) return REB_OK; /* not audio: reb_signal_read says what it is */
        sf_close(sf);
        nch = info.channels > 0 ? (size_t)info.channels : 1;
    } else if (kind != REB_FILE_F32 && kind != REB_FILE_F64) {
        /* text, .mat, .npy: the channels are known once the file is parsed (a time row or column
         * is told apart by its values) */
        reb_signal s;
        reb_read_options o = opt;
        o.channel = 0;
        o.start_s = o.length_s = 0.0;
        o.remove_dc = 0;
        o.resample_to_hz = 0.0;
        int rc = reb_signal_read_channels(&s, path, &o, &nch);
        reb_signal_free(&s);
        if (rc != REB_OK) {
            reb_clear_error();
            return REB_OK; /* the read itself says what is wrong */
        }
    }
    if (nch <= 1) return REB_OK;
    return reb__error(REB_EINVAL, "%s has %zu channels: choose one with reb_read_options.channel (0-based: 0 = first)",
                      path, nch);
}

void reb_signal_free(reb_signal *s)
{
    if (!s) return;
    free(s->x);
    s->x = NULL;
    s->n = 0;
    s->fs_hz = 0;
}
