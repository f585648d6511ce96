/* rebsim: file input and output.
 *
 * Reading: one channel of a signal from an audio file (anything libsndfile opens), a headerless
 * little-endian float32/float64 file, a text table (CSV or whitespace), a MATLAB .mat file or a
 * NumPy .npy file, with an optional cut, DC removal and sample-rate conversion (libsamplerate).
 * Text tables in general.
 * Writing: streaming array writers (32-bit float WAV, raw float32, CSV, MAT v5) that are atomic:
 * data go to a temporary file "<dir>/.<name>.tmp-<pid>-XXXXXX" in the destination folder, which is
 * fsync'ed and renamed on commit; without commit the temporary is removed, so a failure never
 * leaves a partial file (and a killed process's temporaries, named by its pid, are removed by the
 * next output set made in that folder). Output sets commit several files together (also files that
 * another library writes by name: reb_outset_add_file; result files of tables: results.h) and hold
 * the folder's lock, one writer at a time.
 * Text: reb_format_double, the shortest decimal that reads back to the same double.
 *
 * Conventions (see docs/io.md):
 * - Integer PCM audio is normalised to [-1, 1) (libsndfile's default for double reads: full-scale
 *   int16 32767 -> 32767/32768); float/double audio files are returned unscaled, as stored.
 * - Raw .f32/.f64 files are little-endian on every host.
 * - Samples are double in memory; float only in float32 files (WAV, F32).
 * - Every function returns REB_OK or a negative REB_E* code with reb_last_error() naming the file and
 *   the problem. Messages never carry a newline. The library never prints: matio's log output is
 *   redirected into the error message (this installs a matio log handler once per process).
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_IO_H
#define REBSIM_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "rebsim/error.h" /* REB_OK, REB_E*, reb_last_error() */

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------------------------------
 * Reading signals
 * --------------------------------------------------------------------------------------------- */

typedef enum {
    REB_FILE_AUTO = 0, /* by extension; an unknown extension is tried with libsndfile */
    REB_FILE_SNDFILE,  /* .wav .flac .aiff .aif .aifc .au .snd .caf .w64 .rf64 .ogg .oga .opus .mp3
                          .voc .sf .ircam .nist .sph .paf .svx .htk .sd2 .wve .xi .avr .mpc .pvf */
    REB_FILE_F32,      /* .f32 .raw32: headerless little-endian IEEE float32, one channel */
    REB_FILE_F64,      /* .f64 .raw64: headerless little-endian IEEE float64, one channel */
    REB_FILE_TEXT,     /* .csv .txt .dat .tsv: see reb_table_read */
    REB_FILE_MAT,      /* .mat: MATLAB v4/v5/v7.3 via libmatio */
    REB_FILE_NPY       /* .npy: NumPy array, 1-D or 2-D, real numbers (f4 f8 i1..i8 u1..u8) */
} reb_file_kind;

/* Options of reb_signal_read. Start from reb_read_options_default() and set what you need. */
typedef struct {
    reb_file_kind kind;    /* REB_FILE_AUTO (default): by the file name's extension */
    double fs_hz;          /* sampling rate in Hz, > 0; 0 (default) = take it from the file.
                              Required for F32/F64 and for text without a time column; optional
                              for .mat without an fs variable. For files that state their rate
                              (audio, text with a time column, .mat with fs) it must agree with the
                              file within 1e-6 relative, else REB_EINVAL (use resample_to_hz to
                              change the rate). */
    const char *variable;  /* .mat: name of the variable; text: name of the value column (header,
                              case-insensitive). NULL (default) = .mat: the only real numeric
                              non-scalar array (REB_EINVAL listing them if several); text: see
                              channel. Ignored for audio and raw files. */
    size_t channel;        /* audio: channel, 0-based; text: value column, 0-based among the value
                              columns (the time column, if any, not counted); .mat matrix r x c
                              with r, c > 1: column (samples along rows); .npy 2-D: index along
                              the shorter axis (a time row/column 0, if detected, not counted);
                              raw: must be 0. Default 0. */
    double start_s;        /* cut: start of the region in s, >= 0 (rounded to the nearest sample) */
    double length_s;       /* cut: length of the region in s, >= 0 (rounded to the nearest sample);
                              0 (default) = to the end. A region beyond the data -> REB_ERANGE. */
    int remove_dc;         /* nonzero: subtract the mean of the (cut) region. Default 0. */
    double resample_to_hz; /* 0 (default) = keep the rate; else convert to this rate in Hz with
                              reb_resample, after the cut and the DC removal. */
} reb_read_options;

reb_read_options reb_read_options_default(void);

/* A one-channel signal. x (n samples) is owned by the struct: free it with reb_signal_free. */
typedef struct {
    double *x;
    size_t n;
    double fs_hz;
} reb_signal;

/* The file kind that REB_FILE_AUTO chooses for path (by extension, case-insensitive); REB_FILE_AUTO
 * when the extension is unknown (reb_signal_read then tries libsndfile). */
reb_file_kind reb_file_kind_from_path(const char *path);

/* Parse a kind name for a command-line option: "auto", "sndfile" (also "audio", "wav"), "f32",
 * "f64", "text" (also "csv"), "mat", "npy" (case-insensitive).
 * Returns REB_OK, or REB_EINVAL (message lists the valid names). */
int reb_file_kind_parse(const char *name, reb_file_kind *kind);

/* Read one channel of the signal in path into out (out->x newly allocated, caller frees with
 * reb_signal_free; on failure out is {NULL, 0, 0}). opt NULL = defaults.
 * Processing order: select channel/column/variable -> cut -> check every sample of the region is
 * finite (the message gives its 0-based index in the file) -> remove DC -> resample.
 * Returns REB_OK;
 *   REB_EIO      file missing or unreadable (message: path and system error);
 *   REB_EFORMAT  malformed content: truncated raw file ("truncated": size not a multiple of the
 *                sample size) or .npy, non-numeric text cell (line and column), non-uniform or
 *                non-increasing time column (line), a NaN/Inf sample (its 0-based index), a complex
 *                or non-numeric .mat variable, an .npy dtype other than plain real numbers, a file
 *                of a known audio extension that libsndfile cannot decode, a header claiming more
 *                (or other) data than the file holds (.npy shape; .mat element sizes: the .mat
 *                structure is checked before libmatio reads it, see docs/io.md), a time step too
 *                small to give a finite sampling rate;
 *   REB_ENODATA  empty file or no data rows; missing .mat variable or text column (message lists the
 *                names available);
 *   REB_EINVAL   invalid option, missing sampling rate ("give it with reb_read_options.fs_hz"), rate disagreeing with
 *                the file, ambiguous .mat variable;
 *   REB_ERANGE   channel/column beyond the file's, cut region beyond the data;
 *   REB_EUNSUPPORTED  a file kind that cannot be opened;
 *   REB_EINTERNAL  libsamplerate failed (with resample_to_hz);
 *   REB_ENOMEM. */
int reb_signal_read(reb_signal *out, const char *path, const reb_read_options *opt);

/* As reb_signal_read, and *n_channels (may be NULL) = how many channels opt->channel chose from:
 * audio channels; text value columns (the time column not counted; 1 when opt->variable names the
 * column); .npy channels along the shorter axis (a time row or column not counted); columns of a
 * .mat matrix (1 for a vector); 1 for raw files. A caller whose user chose no channel refuses a file
 * with *n_channels > 1 (channel 0 would be taken silently: the force row of an impact test, the fan
 * end of a drive-end recording). Set on success only. Returns as reb_signal_read. */
int reb_signal_read_channels(reb_signal *out, const char *path, const reb_read_options *opt, size_t *n_channels);

/* A file read without a choice of channel must hold one channel: with several, channel 0 would be
 * taken silently. REB_OK when path holds one channel (as reb_signal_read_channels counts them), is
 * raw, or cannot be read with opt (the read says why); REB_EINVAL "PATH has N channels: choose one
 * with reb_read_options.channel (0-based: 0 = first)". opt NULL = defaults (its channel, region,
 * DC and resampling are ignored). Audio: opens the header only; text, .mat and .npy: parses the
 * file (a time row or column is recognised by its values), so a caller that reads the file anyway
 * should use reb_signal_read_channels instead. */
int reb_signal_check_mono(const char *path, const reb_read_options *opt);

/* Free s->x and reset s to {NULL, 0, 0}. Accepts NULL and an already freed signal. */
void reb_signal_free(reb_signal *s);

/* Convert x (n samples at fs_in_hz) to the rate fs_out_hz with libsamplerate SRC_SINC_BEST_QUALITY
 * (bandwidth 97 % of the lower Nyquist frequency, worst-case SNR at least 97 dB as libsamplerate
 * documents it; it computes in single precision, so relative errors of about 1e-7 are expected).
 * The output is time-aligned with the input (sample k at time k / fs_out_hz) and has
 * ny = round(n * fs_out_hz / fs_in_hz) samples. *y is newly allocated (caller frees with free()).
 * fs_in_hz == fs_out_hz copies. Ratio fs_out/fs_in must lie in [1/256, 256]. Any finite values
 * (beyond the float range too): the input is scaled by a power of two into the float range and the
 * output scaled back, exactly.
 * Returns REB_OK, REB_EINVAL (rates not finite and > 0, ratio out of range, n == 0, a non-finite
 * sample), REB_ERANGE (the filter's overshoot on samples near DBL_MAX leaves the double range),
 * REB_ENOMEM, REB_EINTERNAL (libsamplerate failed; its message is given). */
int reb_resample(const double *x, size_t n, double fs_in_hz, double fs_out_hz, double **y, size_t *ny);

/* ------------------------------------------------------------------------------------------------
 * Text tables
 * --------------------------------------------------------------------------------------------- */

/* A numeric table: n_rows x n_cols doubles, row-major (data[r * n_cols + c]). names is NULL when
 * the file has no header line, else n_cols NUL-terminated strings. line[r] is the 1-based line of
 * the file that row r came from (comments, blank lines and the header counted), for messages that
 * point into the file. All owned by the struct. */
typedef struct {
    size_t n_rows, n_cols;
    double *data;
    char **names;
    size_t *line;
} reb_table;

/* Read a text table. Format:
 * - '#' starts a comment to the end of the line; blank lines are skipped; CRLF and a UTF-8 BOM are
 *   accepted.
 * - The delimiter is found on the first non-comment line: ';' if present, else ',', else TAB, else
 *   runs of blanks (whitespace table). Cells are trimmed of blanks; one trailing delimiter is allowed.
 *   With ';' a decimal comma ("1,25") is accepted.
 * - The first non-comment line is a header of column names when any of its cells is not a number
 *   (names may be double-quoted). Every other line must hold n_cols numbers (strtod syntax,
 *   "nan"/"inf" accepted here; reb_signal_read rejects them).
 * out is filled (caller frees with reb_table_free; on failure out is all zero).
 * Returns REB_OK, REB_EIO (cannot open/read), REB_EFORMAT (non-numeric cell: line and column; wrong
 * number of columns: line), REB_ENODATA (no data rows), REB_ENOMEM. */
int reb_table_read(reb_table *out, const char *path);

/* Free what t owns and zero it. Accepts NULL. */
void reb_table_free(reb_table *t);

/* Index of the column whose header name equals name (case-insensitive), or -1 (also when t has no
 * header). */
int reb_table_column(const reb_table *t, const char *name);

/* One column of a text table, by its header name (case-insensitive): as reb_table_read, but only
 * that column's cells are read as numbers (the others need not be numbers; every line must still
 * have the header's number of cells). A 4880-row impacts.csv of rebsim generate (6 columns of
 * 17-digit numbers): 1.9-2.3 ms instead of 4.3-7.0 ms for the whole table. *x (malloc'd, free())
 * gets the *n values.
 * Returns REB_OK, REB_ENODATA (no such column, no header line, or no data rows), and the other
 * codes of reb_table_read. */
int reb_table_read_column(const char *path, const char *name, double **x, size_t *n);

/* Read a shaft-speed file: a text table (as reb_table_read) of rows (time in s, speed). Time is
 * the first column; the speed is the first later column whose header names rpm or Hz (any case;
 * "rev/min", "rev/s" too), else the second column. unit "rpm" or "hz" (case-insensitive) says the
 * unit and wins over the header; NULL = from the header (an error when it names neither).
 * Every row is checked, the message naming the file's line: time finite and strictly increasing,
 * speed not NaN, not negative, finite ("speed.csv line 3: speed -10 rpm is negative").
 * *t_s and *shaft_hz (in Hz) get *n newly allocated values (caller frees both with free()).
 * Returns REB_OK, the codes of reb_table_read, REB_EFORMAT (fewer than two columns, a bad row),
 * REB_EINVAL (unit unknown or not rpm/hz), REB_ENOMEM. */
int reb_speed_file_read(const char *path, const char *unit, double **t_s, double **shaft_hz, size_t *n);

/* ------------------------------------------------------------------------------------------------
 * Formatting numbers for text files
 * --------------------------------------------------------------------------------------------- */

/* Write v into buf (at least REB_FORMAT_DOUBLE_MAX = 32 bytes) as the shortest decimal that reads
 * back (strtod, round to nearest) to exactly the same double, and among the shortest the one
 * nearest to v (ties: even last digit), i.e. the digits of Python's repr(v). Layout: fixed
 * ("0.001", "1500", "-2.5") or scientific with a signed exponent of at least two digits ("1e-07",
 * "1.2345e+100"), whichever is shorter (fixed on a tie); so never longer than the shortest "%.Pg"
 * (P = 1..17) that reads back to v. Zero is "0" or "-0"; non-finite values are "nan", "inf",
 * "-inf". Always '.' as the decimal point, whatever the locale. Returns the length (without the
 * terminating NUL, which is written). Cannot fail; thread-safe (read-only tables). */
#define REB_FORMAT_DOUBLE_MAX 32
size_t reb_format_double(double v, char *buf);

/* 1 when the NUL-terminated s is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates,
 * nothing above U+10FFFF), else 0 with *bad_at (may be NULL) = the byte offset of the first bad
 * sequence. File names may hold any bytes; JSON (meta.json) and the figures' text need UTF-8. */
int reb_utf8_valid(const char *s, size_t *bad_at);
/* Copy s into out[cap] (cap >= 1) with every byte of a malformed sequence replaced by '?', cut at
 * a whole character when out is too small; always NUL-terminated. Returns the length written. For
 * text that is only shown (figure labels), never for text that must name a file. */
size_t reb_utf8_sanitize(const char *s, char *out, size_t cap);

/* ------------------------------------------------------------------------------------------------
 * Writing: streaming array writers
 * --------------------------------------------------------------------------------------------- */

typedef enum {
    REB_OUT_WAV = 0, /* 32-bit float WAV (WAVE_FORMAT_IEEE_FLOAT via libsndfile, at most 4 GiB of
                        data); fs must be an integer number of Hz; name not stored */
    REB_OUT_F32,     /* headerless little-endian float32, frames interleaved; name not stored */
    REB_OUT_CSV,     /* text: a header line, then one line per frame, values printed by
                        reb_format_double (the shortest text that reads back to the same
                        double). Header = name when n_channels == 1 or when name already holds
                        n_channels comma-separated fields, else name_0,name_1,... */
    REB_OUT_MAT      /* MATLAB v5 file: the double matrix `name` (n_frames x n_channels: one column
                        per channel, a column vector when one channel) and the double scalar `fs_hz`.
                        One channel streams to disk in bounded memory (written directly in the
                        level-5 format, native byte order); several channels are buffered in
                        memory until commit and written by libmatio (column-major needs them all).
                        32-bit sizes: see reb_out_format_max_frames. */
} reb_out_format;

/* The most frames of n_channels (>= 1) a format can hold: WAV (4 GiB of float32 data) and MAT
 * (one variable of at most 2^31 - 1 bytes, as MATLAB reads level-5 files: about 268.4 million doubles,
 * 2.98 h at 25 kHz) have 32-bit size fields; f32 and csv are
 * unlimited (SIZE_MAX / n_channels). reb_writer_write refuses to go beyond with REB_ERANGE; a
 * program that knows its length can check before it starts. */
size_t reb_out_format_max_frames(reb_out_format f, size_t n_channels);

/* Parse "wav", "f32", "csv", "mat" (case-insensitive). Returns REB_OK or REB_EINVAL. */
int reb_out_format_parse(const char *name, reb_out_format *f);
/* The file name extension of a format, with the dot: ".wav", ".f32", ".csv", ".mat". */
const char *reb_out_format_ext(reb_out_format f);
/* The output format for a path's extension (.wav .f32 .csv .mat, case-insensitive).
 * Returns REB_OK or REB_EINVAL (unknown extension). */
int reb_out_format_from_path(const char *path, reb_out_format *f);

typedef struct reb_writer reb_writer;

/* Start writing path in format f. The folder of path must exist. name: CSV header or MAT variable
 * name; NULL means "x". MAT: a valid MATLAB name (letter then letters/digits/_, at most 63
 * characters, not "fs_hz"). CSV: must read back as one name per column: not empty, not a number, no
 * line break, tab, '#', ';' or '"', no blank when one channel, commas only as n_channels - 1
 * separators. WAV/F32: not stored. fs_hz > 0 and finite (WAV: an integer). n_channels >= 1 (WAV: <= 1024).
 * Nothing appears under path until reb_writer_commit succeeds.
 * Returns REB_OK, REB_EINVAL, REB_EIO (temporary cannot be created: message has folder and system
 * error), REB_ENOMEM, REB_EINTERNAL (libsndfile/matio failed). */
int reb_writer_create(reb_writer **out, const char *path, reb_out_format f, const char *name, double fs_hz,
                      size_t n_channels);

/* Append n_frames frames (x holds n_frames * n_channels values, interleaved). Values must be
 * finite (WAV/F32: within the float range) else REB_EINVAL naming the frame; the writer then stays
 * usable. Returns REB_OK, REB_EINVAL, REB_EIO (disk full...: the writer is then failed and commit
 * returns the error), REB_ERANGE (more frames than the format holds, see reb_out_format_max_frames:
 * the writer is then failed), REB_ENOMEM (buffer of a MAT file with several channels). */
int reb_writer_write(reb_writer *w, const double *x, size_t n_frames);

/* Frames written so far. */
size_t reb_writer_frames(const reb_writer *w);

/* Finish the file: flush, fsync, rename the temporary onto the final path (replacing an existing
 * file), fsync the folder. After this the writer is finished; reb_writer_destroy is still needed.
 * On failure the temporary is removed and nothing is left at path.
 * Returns REB_OK, REB_EIO, REB_EINTERNAL, REB_ENOMEM (.mat: the column-major copy), REB_EINVAL
 * (already committed, failed earlier, or the writer belongs to an output set: commit the set
 * instead). */
int reb_writer_commit(reb_writer *w);

/* Free the writer; if not committed, close and remove the temporary. Accepts NULL. */
void reb_writer_destroy(reb_writer *w);

/* Convenience: write the one-channel x (n samples, fs_hz) to path atomically in format f.
 * Returns the codes of reb_writer_create, reb_writer_write and reb_writer_commit. */
int reb_signal_write(const char *path, reb_out_format f, const char *name, const double *x, size_t n,
                     double fs_hz);

/* ------------------------------------------------------------------------------------------------
 * Output sets: several files committed together
 * --------------------------------------------------------------------------------------------- */

typedef struct reb_outset reb_outset;

/* Start a set of files in folder dir. dir is created if missing (only the last level: its parent
 * must exist); if this call created it and the set is destroyed uncommitted, the (empty) folder is
 * removed again. The set holds an exclusive advisory lock (flock) on dir until it is destroyed: a
 * second set on the same folder, in this or another process (another rebsim run), is refused with
 * REB_EIO "'dir' is in use by another rebsim run" instead of both writing and the last rename
 * winning. Under the lock, temporaries of processes that no longer exist (a run killed by SIGKILL)
 * are removed. Returns REB_OK, REB_EINVAL (dir empty), REB_EIO (cannot create dir, not a folder,
 * not writable, locked by another run: message with path and reason), REB_ENOMEM. */
int reb_outset_create(reb_outset **out, const char *dir);

/* The folder of the set (as given). */
const char *reb_outset_dir(const reb_outset *s);

/* Add an array file dir/filename; arguments as reb_writer_create. *w is owned by the set: write to
 * it with reb_writer_write, never commit or destroy it yourself.
 * filename: a plain name (no '/', not "." or ".."), unique in the set.
 * Returns as reb_writer_create, plus REB_EINVAL for a bad or duplicate filename. */
int reb_outset_add_writer(reb_outset *s, reb_writer **w, const char *filename, reb_out_format f,
                          const char *name, double fs_hz, size_t n_channels);

/* Add a small text file (csv, json, md) with the given NUL-terminated content, written now to a
 * temporary (made durable at commit, with the set's other files). Returns REB_OK, REB_EINVAL (filename), REB_EIO, REB_ENOMEM. */
int reb_outset_add_text(reb_outset *s, const char *filename, const char *content);

/* Add a file of n bytes of any content (an image, a binary blob), copied now to a temporary:
 * data may be freed or reused on return; n = 0 gives an empty file (data may then be NULL).
 * Same naming rules and commit semantics as reb_outset_add_text.
 * Returns REB_OK, REB_EINVAL (bad or duplicate filename, set already committed), REB_EIO
 * (temporary cannot be created or written: message with path and system error), REB_ENOMEM. */
int reb_outset_add_bytes(reb_outset *s, const char *filename, const void *data, size_t n);

/* Add a text file written through a stdio stream (large text like impacts.csv). *fp is owned by the
 * set: fprintf to it, never fclose it; the set checks ferror/fflush/fsync at commit. On failure *fp
 * is NULL. Returns REB_OK, REB_EINVAL (bad or duplicate filename, set already committed), REB_EIO
 * (temporary cannot be created or opened), REB_ENOMEM. */
int reb_outset_add_text_stream(reb_outset *s, FILE **fp, const char *filename);

/* Add a file dir/filename that another library writes by its name (HDF5, libmatio): *tmp_path (owned
 * by the set, valid until reb_outset_destroy) names an empty temporary in dir; open it there,
 * write, close, then call reb_outset_file_done(s, filename). At commit it is fsync'ed and renamed
 * with the other files; a file still pending then fails the commit (REB_EINVAL, nothing published).
 * Same naming rules as reb_outset_add_text. Returns REB_OK, REB_EINVAL (bad or duplicate filename,
 * set already committed), REB_EIO (temporary cannot be created: folder and system error),
 * REB_ENOMEM. */
int reb_outset_add_file(reb_outset *s, const char *filename, const char **tmp_path);
/* Mark a file of reb_outset_add_file complete. REB_OK, or REB_EINVAL (no such file in the set). */
int reb_outset_file_done(reb_outset *s, const char *filename);

/* Finish every file of the set (an error in any of them -> all temporaries removed, nothing
 * renamed), then rename them all. If a rename fails midway, the files already renamed and the
 * remaining temporaries are removed, and the error returned. Call once; destroy is still needed.
 * Returns REB_OK, REB_EIO, REB_EINTERNAL, REB_ENOMEM (.mat: the column-major copy), REB_EINVAL
 * (already committed). */
int reb_outset_commit(reb_outset *s);

/* Free the set and its writers and streams; uncommitted: remove all temporaries (and the folder if
 * the set created it and it is empty). Accepts NULL. */
void reb_outset_destroy(reb_outset *s);

/* Write n bytes of data to path atomically (temporary in the same folder, fsync, rename).
 * Returns REB_OK, REB_EIO (message with path and system error), REB_EINVAL (path does not name a
 * file), REB_ENOMEM. */
int reb_file_write_atomic(const char *path, const void *data, size_t n);

/* ---------------------------------------------------------------- checksums */

/* SHA-256 (FIPS 180-4) of n bytes at data (NULL allowed when n == 0), as 64 lowercase hex digits
 * and a terminating NUL in hex[65] (caller's buffer). Cannot fail. */
void reb_sha256(const void *data, size_t n, char hex[65]);
/* SHA-256 of a whole file's bytes into hex[65]; *n_bytes (may be NULL) = its size. Used to record
 * input files in a run's metadata, so that a reproduction detects a changed input. Returns REB_OK
 * or REB_EIO (cannot open or read: path and system error in reb_last_error()). */
int reb_file_sha256(const char *path, char hex[65], uint64_t *n_bytes);

#ifdef __cplusplus
}
#endif
#endif
