/* Linux sysfs PWM. Order matters to the kernel: the period is set before the duty cycle
 * (a duty longer than the period is refused), and the output is enabled last, so the
 * first pulse the servo sees is already the neutral one. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pwm_hal.h"

/* snprintf's result: did the whole path fit? A cut path could name another file. */
static bool path_fits(int n, size_t size)
{
    return n >= 0 && (size_t)n < size;
}

/* dir + "/" + leaf; -ENAMETOOLONG rather than a silently cut path */
static int join_path(char *out, size_t size, const char *dir, const char *leaf)
{
    return path_fits(snprintf(out, size, "%s/%s", dir, leaf), size) ? 0 : -ENAMETOOLONG;
}

static int write_text_file(const char *path, const char *text)
{
    const int fd = open(path, O_WRONLY);
    if (fd < 0) {
        return -errno;
    }
    const size_t n = strlen(text);
    const ssize_t w = write(fd, text, n);
    const int saved = errno;
    close(fd);
    return w == (ssize_t)n ? 0 : -(w < 0 ? saved : EIO);
}

static int export_channel(const char *root, uint32_t chip, uint32_t channel, char *dir,
                          size_t dir_size)
{
    if (!path_fits(snprintf(dir, dir_size, "%s/pwmchip%u/pwm%u", root, (unsigned)chip,
                            (unsigned)channel), dir_size)) {
        return -ENAMETOOLONG;
    }
    struct stat st;
    if (stat(dir, &st) == 0 && S_ISDIR(st.st_mode)) {
        return 0;
    }
    char path[PWM_HAL_PATH_MAX];
    char text[16];
    if (!path_fits(snprintf(path, sizeof path, "%s/pwmchip%u/export", root, (unsigned)chip),
                   sizeof path)) {
        return -ENAMETOOLONG;
    }
    snprintf(text, sizeof text, "%u\n", (unsigned)channel);
    const int rc = write_text_file(path, text);
    if (rc != 0) {
        return rc;
    }
    return stat(dir, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -ENOENT;
}

static int write_duty(pwm_hal_t *h, uint32_t i, uint32_t duty_ns)
{
    char text[24];
    const int n = snprintf(text, sizeof text, "%u\n", (unsigned)duty_ns);
    ssize_t w;
    if (h->duty_seekable[i]) {
        /* a plain file (a test tree) keeps old bytes: rewrite from 0 and cut the rest */
        w = pwrite(h->duty_fd[i], text, (size_t)n, 0);
        if (w == n && ftruncate(h->duty_fd[i], (off_t)n) != 0) {
            /* sysfs attributes cannot be truncated, and need not be */
        }
    } else {
        w = write(h->duty_fd[i], text, (size_t)n);
    }
    if (w != n) {
        return -(w < 0 ? errno : EIO);
    }
    h->last_duty_ns[i] = duty_ns;
    return 0;
}

static int setup_channel(pwm_hal_t *h, uint32_t i, const char *dir, const pwm_hal_setup_t *s)
{
    char path[PWM_HAL_PATH_MAX];
    char text[24];
    if (join_path(path, sizeof path, dir, "period") != 0) {
        return -ENAMETOOLONG;
    }
    snprintf(text, sizeof text, "%u\n", (unsigned)s->period_ns);
    int rc = write_text_file(path, text);
    if (rc != 0) {
        return rc;
    }
    if (join_path(path, sizeof path, dir, "duty_cycle") != 0) {
        return -ENAMETOOLONG;
    }
    memcpy(h->duty_path[i], path, sizeof path);
    /* O_NONBLOCK: a FIFO without reader (a test tap) fails now instead of hanging */
    h->duty_fd[i] = open(path, O_WRONLY | O_NONBLOCK);
    if (h->duty_fd[i] < 0) {
        return -errno;
    }
    struct stat st;
    const bool known = fstat(h->duty_fd[i], &st) == 0;
    h->duty_seekable[i] = known && S_ISREG(st.st_mode);
    h->duty_fifo[i] = known && S_ISFIFO(st.st_mode);
    rc = write_duty(h, i, s->initial_duty_ns[i]);
    if (rc != 0) {
        return rc;
    }
    if (join_path(path, sizeof path, dir, "enable") != 0) {
        return -ENAMETOOLONG;
    }
    return write_text_file(path, "1\n");
}

int pwm_hal_sysfs_open(pwm_hal_t *h, const char *root, const pwm_hal_setup_t *setup, char *err,
                       size_t err_size)
{
    h->kind = PWM_HAL_SYSFS;
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        char dir[PWM_HAL_PATH_MAX];
        int rc = export_channel(root, setup->chip[i], setup->channel[i], dir, sizeof dir);
        if (rc == 0) {
            rc = setup_channel(h, i, dir, setup);
        }
        if (rc != 0) {
            /* the reason before the root: a long root is what the message may cut */
            snprintf(err, err_size, "PWM pwmchip%u/pwm%u: %s, under %s", (unsigned)setup->chip[i],
                     (unsigned)setup->channel[i], strerror(-rc), root);
            return -1;
        }
    }
    h->written_once = true;
    return 0;
}

int pwm_hal_sysfs_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS])
{
    int first_error = 0;
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        if (h->written_once && duty_ns[i] == h->last_duty_ns[i]) {
            continue; /* a sysfs write costs microseconds: only on change */
        }
        const int rc = write_duty(h, i, duty_ns[i]);
        if (rc != 0 && first_error == 0) {
            first_error = rc;
        }
    }
    return first_error;
}

/* The first unsigned number in `text` (sysfs answers "760000\n"); -1 if there is none. */
static long long parse_duty(const char *text)
{
    long long v = -1;
    for (const char *p = text; *p >= '0' && *p <= '9'; ++p) {
        v = (v < 0 ? 0 : v * 10) + (*p - '0');
    }
    return v;
}

static int read_back(const char *path, uint32_t expected_ns)
{
    char text[24];
    const int fd = open(path, O_RDONLY | O_NONBLOCK);
    if (fd < 0) {
        return -errno;
    }
    const ssize_t n = pread(fd, text, sizeof text - 1u, 0);
    const int saved = errno;
    close(fd);
    if (n < 0) {
        return -saved;
    }
    text[n] = '\0';
    return parse_duty(text) == (long long)expected_ns ? 0 : -EIO;
}

int pwm_hal_sysfs_refresh_channel(pwm_hal_t *h, uint32_t i)
{
    char text[24];
    const uint32_t duty_ns = h->last_duty_ns[i];
    const int n = snprintf(text, sizeof text, "%u\n", (unsigned)duty_ns);
    /* by its path, not the kept descriptor: an unlinked or replaced attribute still takes
     * writes through an old descriptor */
    const int fd = open(h->duty_path[i], O_WRONLY | O_NONBLOCK);
    if (fd < 0) {
        return -errno;
    }
    const ssize_t w = h->duty_seekable[i] ? pwrite(fd, text, (size_t)n, 0) : write(fd, text, (size_t)n);
    const int saved = errno;
    if (w == n && h->duty_seekable[i] && ftruncate(fd, (off_t)n) != 0) {
        /* sysfs attributes cannot be truncated, and need not be */
    }
    close(fd);
    if (w != n) {
        return -(w < 0 ? saved : EIO);
    }
    /* a FIFO tap would lose what its reader expects: written, not read back */
    return h->duty_fifo[i] ? 0 : read_back(h->duty_path[i], duty_ns);
}
