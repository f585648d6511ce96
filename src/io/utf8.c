/* UTF-8 validity of text that goes into JSON metadata or figures (file names may hold any bytes).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <stdint.h>

#include "io/io_internal.h"

/* Length of the well-formed UTF-8 sequence at p (RFC 3629: no overlongs, no surrogates, at most
 * U+10FFFF), or 0 when it is not one. */
static size_t reb__utf8_seq(const unsigned char *p)
{
    const unsigned char c = p[0];
    if (c < 0x80) return 1;
    size_t n;
    uint32_t cp, min;
    if (c >= 0xC2 && c <= 0xDF) n = 2, cp = c & 0x1Fu, min = 0x80;
    else if (c >= 0xE0 && c <= 0xEF) n = 3, cp = c & 0x0Fu, min = 0x800;
    else if (c >= 0xF0 && c <= 0xF4) n = 4, cp = c & 0x07u, min = 0x10000;
    else return 0;
    for (size_t k = 1; k < n; k++) {
        if ((p[k] & 0xC0u) != 0x80u) return 0; /* also stops at the NUL */
        cp = cp << 6 | (p[k] & 0x3Fu);
    }
    if (cp < min || cp > 0x10FFFFu || (cp >= 0xD800u && cp <= 0xDFFFu)) return 0;
    return n;
}

int reb_utf8_valid(const char *s, size_t *bad_at)
{
    assert(s);
    const unsigned char *p = (const unsigned char *)s;
    for (size_t i = 0; p[i];) {
        size_t n = reb__utf8_seq(p + i);
        if (n == 0) {
            if (bad_at) *bad_at = i;
            return 0;
        }
        i += n;
    }
    return 1;
}

size_t reb_utf8_sanitize(const char *s, char *out, size_t cap)
{
    assert(s && out && cap > 0);
    const unsigned char *p = (const unsigned char *)s;
    size_t o = 0;
    for (size_t i = 0; p[i];) {
        size_t n = reb__utf8_seq(p + i);
        if (n == 0) n = 1; /* that byte becomes '?' */
        if (o + n >= cap) break;
        if (reb__utf8_seq(p + i) == 0) out[o++] = '?';
        else
            for (size_t k = 0; k < n; k++) out[o++] = (char)p[i + k];
        i += n;
    }
    out[o] = '\0';
    return o;
}
