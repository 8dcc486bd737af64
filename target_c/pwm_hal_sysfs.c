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

/* dir + "/" + leaf; -ENAMETOOLONG rather than a silently cut path */
static int join_path(char *out, size_t size, const char *dir, const char *leaf)
{
    const int n = snprintf(out, size, "%s/%s", dir, leaf);
    return n < 0 || (size_t)n >= size ? -ENAMETOOLONG : 0;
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
    snprintf(dir, dir_size, "%s/pwmchip%u/pwm%u", root, (unsigned)chip, (unsigned)channel);
    struct stat st;
    if (stat(dir, &st) == 0 && S_ISDIR(st.st_mode)) {
        return 0;
    }
    char path[PWM_HAL_PATH_MAX];
    char text[16];
    snprintf(path, sizeof path, "%s/pwmchip%u/export", root, (unsigned)chip);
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
    /* O_NONBLOCK: a FIFO without reader (a test tap) fails now instead of hanging */
    h->duty_fd[i] = open(path, O_WRONLY | O_NONBLOCK);
    if (h->duty_fd[i] < 0) {
        return -errno;
    }
    struct stat st;
    h->duty_seekable[i] = fstat(h->duty_fd[i], &st) == 0 && S_ISREG(st.st_mode);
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
            snprintf(err, err_size, "PWM %s/pwmchip%u/pwm%u: %s", root, (unsigned)setup->chip[i],
                     (unsigned)setup->channel[i], strerror(-rc));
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
