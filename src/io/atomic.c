/* Atomic file creation (temporary + fsync + rename) and small path/byte helpers of the io module.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

const char *reb__strerror(int errnum, char *buf, size_t len)
{
    /* XSI strerror_r (we build with _POSIX_C_SOURCE, not _GNU_SOURCE) */
    if (strerror_r(errnum, buf, len) != 0) snprintf(buf, len, "error %d", errnum);
    return buf;
}

static locale_t reb__c_locale = (locale_t)0;
static pthread_once_t reb__c_locale_once = PTHREAD_ONCE_INIT;

static void reb__c_locale_make(void)
{
    reb__c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
}

locale_t reb__c_locale_begin(void)
{
    pthread_once(&reb__c_locale_once, reb__c_locale_make);
    return reb__c_locale ? uselocale(reb__c_locale) : (locale_t)0;
}

void reb__c_locale_end(locale_t old)
{
    if (old) uselocale(old);
}

int reb__strcasecmp(const char *a, const char *b)
{
    for (;; a++, b++) {
        int ca = (unsigned char)*a, cb = (unsigned char)*b;
        if (ca >= 'A' && ca <= 'Z') ca += 'a' - 'A';
        if (cb >= 'A' && cb <= 'Z') cb += 'a' - 'A';
        if (ca != cb || ca == 0) return ca - cb;
    }
}

const char *reb__path_ext(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    /* a leading dot (".hidden") is not an extension */
    return (dot && dot != base) ? dot + 1 : "";
}

char *reb__strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = reb__malloc_array(n, 1);
    if (d) memcpy(d, s, n);
    return d;
}

int reb__tmp_create(const char *path, char **tmp_path, int *fd)
{
    char eb[128];
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t dir_len = slash ? (size_t)(slash - path) : 1;
    const char *dir = slash ? path : ".";
    *tmp_path = NULL;
    *fd = -1;
    if (*base == '\0' || strcmp(base, ".") == 0 || strcmp(base, "..") == 0)
        return reb__error(REB_EINVAL, "output path '%s' does not name a file", path);
    if (slash == path) dir_len = 1; /* a file in "/" */
    /* the owner's pid in the name: a later run tells a dead owner's leftovers (reb__tmp_sweep) */
    size_t len = dir_len + 2 + strlen(base) + sizeof ".tmp--XXXXXX" + 24;
    char *t = reb__malloc_array(len, 1);
    if (!t) return REB_ENOMEM;
    snprintf(t, len, "%.*s/.%s.tmp-%ld-XXXXXX", (int)dir_len, dir, base, (long)getpid());
    if (slash == path) memmove(t + 1, t + 2, strlen(t + 2) + 1); /* "//.x" -> "/.x" */
    int f = mkstemp(t);
    if (f < 0) {
        int e = errno;
        free(t);
        return reb__error(REB_EIO, "cannot create a file in folder '%.*s' (for '%s'): %s", (int)dir_len, dir,
                          path, reb__strerror(e, eb, sizeof eb));
    }
    /* mkstemp makes 0600; results are ordinary data files */
    (void)fchmod(f, 0644);
    *tmp_path = t;
    *fd = f;
    return REB_OK;
}

int reb__dir_lock(const char *dir, int exclusive, int *fd)
{
    char eb[128];
    *fd = -1;
    int d = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (d < 0) return reb__error(REB_EIO, "cannot open output folder '%s': %s", dir, reb__strerror(errno, eb, sizeof eb));
    if (flock(d, (exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
        int e = errno;
        if (e == EWOULDBLOCK) {
            close(d);
            return reb__error(REB_EIO,
                              "'%s' is in use by another rebsim run (it holds the folder's lock): wait for it to "
                              "finish or choose another folder",
                              dir);
        }
        /* a file system without flock (some network mounts): run unlocked rather than not at all */
        if (e != ENOLCK && e != EINVAL && e != ENOTSUP && e != EOPNOTSUPP) {
            close(d);
            return reb__error(REB_EIO, "cannot lock output folder '%s': %s", dir, reb__strerror(e, eb, sizeof eb));
        }
    }
    *fd = d;
    return REB_OK;
}

void reb__dir_unlock(int fd)
{
    if (fd >= 0) close(fd); /* closing the descriptor releases the flock */
}

int reb__tmp_owner_dead(const char *name)
{
    /* ".<name>.tmp-<pid>-XXXXXX": reb__tmp_create (mkstemp) and the dataset's HDF5 files alike */
    if (name[0] != '.') return 0;
    const char *at = NULL;
    for (const char *p = strstr(name, ".tmp-"); p; p = strstr(p + 1, ".tmp-")) at = p;
    if (!at) return 0;
    const char *q = at + 5;
    long pid = 0;
    size_t digits = 0;
    for (; *q >= '0' && *q <= '9' && digits < 10; q++, digits++) pid = pid * 10 + (*q - '0');
    if (digits == 0 || pid <= 0) return 0;
    if (*q++ != '-') return 0;
    size_t k = 0;
    for (; (*q >= 'A' && *q <= 'Z') || (*q >= 'a' && *q <= 'z') || (*q >= '0' && *q <= '9'); q++) k++;
    if (k != 6 || *q != '\0') return 0;
    if ((pid_t)pid == getpid()) return 0;
    return kill((pid_t)pid, 0) != 0 && errno == ESRCH;
}

size_t reb__tmp_sweep(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    size_t removed = 0;
    char path[4096];
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (!reb__tmp_owner_dead(e->d_name)) continue;
        int k = snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        if (k > 0 && (size_t)k < sizeof path && unlink(path) == 0) removed++;
    }
    closedir(d);
    return removed;
}

int reb__fsync_close(int fd, const char *path)
{
    char eb[128];
    int rc = REB_OK;
    if (fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
        rc = reb__error(REB_EIO, "cannot sync '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    if (close(fd) != 0 && rc == REB_OK)
        rc = reb__error(REB_EIO, "cannot close '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    return rc;
}

int reb__fsync_path(const char *path)
{
    char eb[128];
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return reb__error(REB_EIO, "cannot reopen '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    return reb__fsync_close(fd, path);
}

int reb__publish(const char *tmp, const char *final_path)
{
    char eb[128];
    if (rename(tmp, final_path) != 0)
        return reb__error(REB_EIO, "cannot rename '%s' to '%s': %s", tmp, final_path,
                          reb__strerror(errno, eb, sizeof eb));
    /* make the rename itself durable; best effort (some file systems refuse fsync on folders) */
    const char *slash = strrchr(final_path, '/');
    char dir[4096];
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == final_path)
        snprintf(dir, sizeof dir, "/");
    else
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - final_path), final_path);
    int fd = open(dir, O_RDONLY);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    return REB_OK;
}

int reb__write_all(int fd, const void *data, size_t n, const char *path)
{
    char eb[128];
    const unsigned char *p = data;
    while (n > 0) {
        ssize_t k = write(fd, p, n);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0)
            return reb__error(REB_EIO, "cannot write '%s': %s", path,
                              reb__strerror(k < 0 ? errno : ENOSPC, eb, sizeof eb));
        p += k;
        n -= (size_t)k;
    }
    return REB_OK;
}

int reb_file_write_atomic(const char *path, const void *data, size_t n)
{
    char *tmp;
    int fd;
    assert(path && (data || n == 0));
    int rc = reb__tmp_create(path, &tmp, &fd);
    if (rc) return rc;
    rc = reb__write_all(fd, data, n, path);
    if (rc) {
        close(fd);
        goto fail;
    }
    rc = reb__fsync_close(fd, path);
    if (rc) goto fail;
    rc = reb__publish(tmp, path);
    if (rc) goto fail;
    free(tmp);
    return REB_OK;
fail:
    unlink(tmp);
    free(tmp);
    return rc;
}

int reb__file_write_new(const char *path, const void *data, size_t n, int *created)
{
    char eb[128];
    char *tmp;
    int fd;
    *created = 0;
    int rc = reb__tmp_create(path, &tmp, &fd);
    if (rc) return rc;
    rc = reb__write_all(fd, data, n, path);
    if (rc) close(fd);
    else rc = reb__fsync_close(fd, path);
    if (rc == REB_OK) {
        /* link(2) never replaces: of two runs creating path at once, exactly one succeeds */
        if (link(tmp, path) == 0)
            *created = 1;
        else if (errno == EEXIST)
            *created = 0;
        else if (errno == EPERM || errno == ENOTSUP || errno == EOPNOTSUPP || errno == EXDEV) {
            /* no hard links on this file system: an exclusive create is the next best */
            int e = access(path, F_OK) == 0;
            if (!e && (rc = reb__publish(tmp, path)) == REB_OK) *created = 1;
        } else
            rc = reb__error(REB_EIO, "cannot create '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    }
    unlink(tmp);
    free(tmp);
    if (rc == REB_OK && *created) {
        char dir[4096];
        const char *slash = strrchr(path, '/');
        snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) : 1, slash ? path : ".");
        int dfd = open(slash == path ? "/" : dir, O_RDONLY);
        if (dfd >= 0) {
            (void)fsync(dfd);
            close(dfd);
        }
    }
    return rc;
}

/* IEEE formats are assumed (as everywhere in rebsim); only the byte order is host-dependent. */
static int reb__host_is_le(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* Copy size bytes from little-endian order to host order (or back: the swap is its own inverse). */
static void reb__le_copy(void *dst, const void *src, size_t size)
{
    const unsigned char *a = src;
    unsigned char *b = dst;
    if (reb__host_is_le())
        memcpy(b, a, size);
    else
        for (size_t i = 0; i < size; i++)
            b[i] = a[size - 1 - i];
}

float reb__le_f32(const unsigned char *p)
{
    float v;
    reb__le_copy(&v, p, sizeof v);
    return v;
}

double reb__le_f64(const unsigned char *p)
{
    double v;
    reb__le_copy(&v, p, sizeof v);
    return v;
}

void reb__put_le_f32(unsigned char *p, float v)
{
    reb__le_copy(p, &v, sizeof v);
}
