/* Error codes, the thread-local message, checked allocation.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "core/error_internal.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REB__MSG_LEN 512

static _Thread_local char reb__msg[REB__MSG_LEN];

const char *reb_strerror(int code)
{
    switch (code) {
    case REB_OK: return "success";
    case REB_EINVAL: return "invalid parameter";
    case REB_ENOMEM: return "out of memory";
    case REB_EIO: return "input/output error";
    case REB_EFORMAT: return "malformed input";
    case REB_ERANGE: return "out of range";
    case REB_ENODATA: return "no usable data";
    case REB_EUNSUPPORTED: return "unsupported";
    case REB_EINTERNAL: return "internal library failure";
    case REB_ECANCELED: return "cancelled";
    default: return "unknown error";
    }
}

const char *reb_last_error(void) { return reb__msg; }

void reb_clear_error(void) { reb__msg[0] = '\0'; }

int reb__error(int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(reb__msg, sizeof reb__msg, fmt, ap);
    va_end(ap);
    /* one line only: a message never carries a newline */
    for (char *p = reb__msg; *p; p++)
        if (*p == '\n' || *p == '\r') *p = ' ';
    return code;
}

int reb__error_context(int code, const char *fmt, ...)
{
    char prefix[REB__MSG_LEN], old[REB__MSG_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, reb__msg, sizeof old);
    /* the joined line is cut at the buffer size; a long message loses its tail, not its head */
    size_t lp = strnlen(prefix, sizeof prefix - 1);
    const char *tail = old[0] ? old : reb_strerror(code);
    memcpy(reb__msg, prefix, lp);
    size_t lt = strnlen(tail, sizeof reb__msg - 1 - lp);
    memcpy(reb__msg + lp, tail, lt);
    reb__msg[lp + lt] = '\0';
    return code;
}

void *reb__malloc_array(size_t n, size_t size)
{
    if (size != 0 && n > SIZE_MAX / size) {
        reb__error(REB_ENOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    size_t bytes = n * size;
    void *p = malloc(bytes ? bytes : 1);
    if (!p) reb__error(REB_ENOMEM, "out of memory allocating %zu bytes", n * size);
    return p;
}

void *reb__calloc_array(size_t n, size_t size)
{
    if (size != 0 && n > SIZE_MAX / size) {
        reb__error(REB_ENOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (!p) reb__error(REB_ENOMEM, "out of memory allocating %zu bytes", n * size);
    return p;
}

void *reb__realloc_array(void *p, size_t n, size_t size)
{
    if (size != 0 && n > SIZE_MAX / size) {
        reb__error(REB_ENOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    size_t bytes = n * size;
    void *q = realloc(p, bytes ? bytes : 1);
    if (!q) reb__error(REB_ENOMEM, "out of memory allocating %zu bytes", n * size);
    return q;
}
