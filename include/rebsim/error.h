/* rebsim: error codes and the thread-local error message.
 *
 * Every function that can fail returns int: REB_OK (0) on success or a negative REB_E* code.
 * Where the error is found, a one-line detail message is stored for the calling thread
 * ("speed file row 12: speed is NaN"); reb_last_error() returns it until the next failure
 * on the same thread. The library never prints and never exits.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_ERROR_H
#define REBSIM_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

enum {
    REB_OK = 0,
    REB_EINVAL = -1,   /* a parameter is out of its valid range (NaN, negative, impossible) */
    REB_ENOMEM = -2,   /* an allocation failed or a size computation overflowed */
    REB_EIO = -3,      /* a file could not be opened, read, written or renamed */
    REB_EFORMAT = -4,  /* a file was read but its content is malformed or truncated */
    REB_ERANGE = -5,   /* a request lies outside the data available (times outside a speed file) */
    REB_ENODATA = -6,  /* the input holds nothing usable (empty file, no hit found, no markers) */
    REB_EUNSUPPORTED = -7, /* a valid request this build or file type cannot serve */
    REB_EINTERNAL = -8, /* a library that rebsim calls failed unexpectedly (FFTW plan, PLplot) */
    REB_ECANCELED = -9  /* the caller's cancel callback asked a long call to stop (reb_cancel_fn) */
};

/* Cancellation of long calls (dataset runs; the cancel field of reb_pipeline_config,
 * reb_tacholess_config and reb_map_config): a call that takes a reb_cancel_fn polls it between
 * units of work (a chunk, an example, a block, a stage) and, when it returns nonzero, stops, removes the
 * temporaries it made and returns REB_ECANCELED. The library installs no signal handler and keeps
 * no global state for this: a program sets a flag in its own SIGINT/SIGTERM handler and returns
 * that flag here, so that it unwinds normally. Called from the thread that made the call. */
typedef int (*reb_cancel_fn)(void *user);

/* Static description of an error code ("invalid parameter"); never NULL. */
const char *reb_strerror(int code);

/* Detail line of the last error on this thread; "" when none was recorded. Never NULL.
 * The text stays valid until the next rebsim call on the same thread that fails. */
const char *reb_last_error(void);

/* Forget the last error of this thread. */
void reb_clear_error(void);

#ifdef __cplusplus
}
#endif
#endif
