/*
 * tool_out.c - output files written under a temporary name and renamed into
 * place only when complete, and the terminal progress bar.
 *
 * The temporary file is created with mkstemp() beside the destination (so
 * the final rename() stays within one file system and is atomic) and gets
 * the permissions of the file it replaces, or those a plain fopen() would
 * have given when there is none (a private 0600 scan stays private). If the
 * tool fails, exits without committing, or is killed by a signal whose
 * default is to end the process (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGALRM,
 * SIGPIPE, SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGUSR1, SIGUSR2), the
 * temporary file is removed: a failed run never leaves a partial output.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "tool.h"

/* The temporary files in flight (at most TOOL_OUT_SLOTS: a tool may write two
 * candidates and keep one), for the exit and signal handlers. */
#define TOOL_OUT_SLOTS 2
static char pending_name[TOOL_OUT_SLOTS][4096];
static volatile sig_atomic_t pending[TOOL_OUT_SLOTS];
static int handlers_installed;

static void unlink_pending(void)
{
    int k;
    for (k = 0; k < TOOL_OUT_SLOTS; k++)
        if (pending[k]) {
            pending[k] = 0;
            unlink(pending_name[k]);
        }
}

static void remove_pending(void)
{
    unlink_pending();
}

static void on_signal(int sig)
{
    unlink_pending();
    signal(sig, SIG_DFL);
    raise(sig);
}

/* SIGBUS from a mapped input that shrank under the tool: one line, no
 * output left, exit 1 (only async-signal-safe calls). */
static char bus_msg[600];
static size_t bus_len;

static void on_bus(int sig)
{
    ssize_t w;
    (void)sig;
    unlink_pending();
    w = write(2, bus_msg, bus_len);
    (void)w;
    _exit(TOOL_EXIT_FAIL);
}

void tool_out_guard_map(const char *what)
{
    struct sigaction sa;
    int n = snprintf(bus_msg, sizeof bus_msg, "%s: %s: the file shrank while it was being read\n", tool_name(),
                     what);
    bus_len = n < 0 ? 0 : (size_t)n < sizeof bus_msg ? (size_t)n : sizeof bus_msg - 1;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_bus;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGBUS, &sa, NULL);
}

static void install_handlers(void)
{
    static const int sigs[] = {SIGINT,  SIGTERM, SIGHUP,    SIGQUIT, SIGALRM, SIGPIPE,
                               SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGUSR1, SIGUSR2};
    struct sigaction sa;
    size_t k;

    if (handlers_installed)
        return;
    handlers_installed = 1;
    atexit(remove_pending);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        struct sigaction old;
        /* Leave alone a signal the shell made us ignore (nohup, &). */
        if (sigaction(sigs[k], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        sigaction(sigs[k], &sa, NULL);
    }
}

int tool_out_open(tool_out *o, const char *path)
{
    struct stat st;
    const char *slash, *base;
    size_t dirlen, need;
    mode_t mask;
    int fd;

    o->f = NULL;
    o->path = path;
    o->tmp = NULL;
    o->slot = 0;

    /* An existing device or FIFO (/dev/null, /dev/stdout) is written in place. */
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (S_ISDIR(st.st_mode)) {
            tool_error(path, "is a directory");
            return -1;
        }
        o->f = fopen(path, "wb");
        if (o->f == NULL) {
            tool_error(path, "cannot open for writing: %s", strerror(errno));
            return -1;
        }
        return 0;
    }

    slash = strrchr(path, '/');
    base = slash ? slash + 1 : path;
    dirlen = (size_t)(base - path);
    if (*base == '\0') {
        tool_error(path, "is a directory");
        return -1;
    }
    need = dirlen + 1 + strlen(base) + 8;
    if (need > sizeof pending_name[0]) {
        tool_error(path, "file name too long");
        return -1;
    }
    for (o->slot = 0; o->slot < TOOL_OUT_SLOTS && pending[o->slot]; o->slot++)
        ;
    if (o->slot == TOOL_OUT_SLOTS) {
        tool_error(path, "more than %d outputs at once", TOOL_OUT_SLOTS);
        return -1;
    }
    o->tmp = (char *)malloc(need);
    if (o->tmp == NULL) {
        tool_error(path, "out of memory");
        return -1;
    }
    memcpy(o->tmp, path, dirlen);
    snprintf(o->tmp + dirlen, need - dirlen, ".%s.XXXXXX", base);

    install_handlers();
    fd = mkstemp(o->tmp);
    if (fd < 0) {
        tool_error(path, "cannot create a file in its directory: %s", strerror(errno));
        free(o->tmp);
        o->tmp = NULL;
        return -1;
    }
    memcpy(pending_name[o->slot], o->tmp, need);
    pending[o->slot] = 1;

    if (stat(path, &st) == 0) { /* replacing a file: keep its permissions */
        (void)fchmod(fd, st.st_mode & 0777); /* not set-user/group-ID bits */
    } else {
        mask = umask(0);
        umask(mask);
        (void)fchmod(fd, (mode_t)(0666 & ~mask));
    }

    o->f = fdopen(fd, "wb");
    if (o->f == NULL) {
        tool_error(path, "cannot open for writing: %s", strerror(errno));
        close(fd);
        tool_out_abort(o);
        return -1;
    }
    return 0;
}

int tool_out_commit(tool_out *o)
{
    int err = 0;

    if (o->f == NULL)
        return -1;
    if (fflush(o->f) != 0 || ferror(o->f))
        err = errno ? errno : EIO;
    if (err == 0 && o->tmp != NULL && fsync(fileno(o->f)) != 0 && errno != EINVAL)
        err = errno;
    if (fclose(o->f) != 0 && err == 0)
        err = errno ? errno : EIO;
    o->f = NULL;
    if (err == 0 && o->tmp != NULL && rename(o->tmp, o->path) != 0)
        err = errno;
    if (err != 0) {
        tool_error(o->path, "write failed: %s", strerror(err));
        tool_out_abort(o);
        return -1;
    }
    if (o->tmp != NULL) {
        pending[o->slot] = 0;
        free(o->tmp);
        o->tmp = NULL;
    }
    return 0;
}

void tool_out_abort(tool_out *o)
{
    if (o->f != NULL) {
        fclose(o->f);
        o->f = NULL;
    }
    if (o->tmp != NULL) {
        pending[o->slot] = 0;
        unlink(o->tmp);
        free(o->tmp);
        o->tmp = NULL;
    }
}

/* ---- progress bar ----------------------------------------------------------- */

#define BAR_WIDTH 40

void tool_progress_init(tool_progress *p, int quiet, const char *label)
{
    p->enabled = !quiet && isatty(fileno(stderr));
    p->shown = -1;
    p->label = label;
    p->base = 0.0;
    p->span = 1.0;
}

int tool_progress_cb(void *ctx, double fraction)
{
    tool_progress *p = (tool_progress *)ctx;
    char bar[BAR_WIDTH + 1];
    double f;
    int permille, fill, k;

    if (p == NULL || !p->enabled)
        return 0;
    f = p->base + p->span * fraction;
    if (!(f >= 0.0))
        f = 0.0;
    if (f > 1.0)
        f = 1.0;
    permille = (int)(f * 1000.0);
    if (permille / 10 == p->shown / 10 && p->shown >= 0)
        return 0;
    p->shown = permille;
    fill = permille * BAR_WIDTH / 1000;
    for (k = 0; k < BAR_WIDTH; k++)
        bar[k] = k < fill ? '#' : '.';
    bar[BAR_WIDTH] = '\0';
    fprintf(stderr, "\r%s [%s] %3d%%", p->label, bar, permille / 10);
    fflush(stderr);
    return 0;
}

void tool_progress_end(tool_progress *p)
{
    if (p->enabled && p->shown >= 0) {
        fprintf(stderr, "\r%*s\r", (int)strlen(p->label) + BAR_WIDTH + 8, "");
        fflush(stderr);
    }
    p->shown = -1;
}
