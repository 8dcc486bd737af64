#include "pwm_hal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

int pwm_hal_open(pwm_hal_t *h, const char *spec, const pwm_hal_setup_t *setup, char *err,
                 size_t err_size)
{
    const pwm_hal_t zero = {0};
    *h = zero;
    h->udp_fd = -1;
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        h->duty_fd[i] = -1;
    }
    h->period_ns = setup->period_ns;
    int rc;
    if (strcmp(spec, "sysfs") == 0) {
        rc = pwm_hal_sysfs_open(h, "/sys/class/pwm", setup, err, err_size);
    } else if (strncmp(spec, "sysfs:", 6) == 0) {
        rc = pwm_hal_sysfs_open(h, spec + 6, setup, err, err_size);
    } else if (strncmp(spec, "udp:", 4) == 0) {
        rc = pwm_hal_udp_open(h, spec + 4, err, err_size);
    } else {
        snprintf(err, err_size, "--pwm %s: expected sysfs[:ROOT] or udp:HOST:PORT", spec);
        return -1;
    }
    if (rc != 0) {
        return rc;
    }
    /* the servos see neutral before anything else */
    if (pwm_hal_write(h, setup->initial_duty_ns) != 0) {
        snprintf(err, err_size, "--pwm %s: writing neutral failed: %s", spec,
                 strerror(h->last_errno));
        return -1;
    }
    return 0;
}

int pwm_hal_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS])
{
    int rc = 0;
    switch (h->kind) {
    case PWM_HAL_SYSFS:
        rc = pwm_hal_sysfs_write(h, duty_ns);
        break;
    case PWM_HAL_UDP:
        rc = pwm_hal_udp_write(h, duty_ns);
        break;
    case PWM_HAL_NONE:
    default:
        rc = -ENODEV;
        break;
    }
    h->writes++;
    if (rc != 0) {
        h->write_errors++;
        h->last_errno = -rc;
    }
    return rc;
}

int pwm_hal_rewrite(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS])
{
    h->written_once = false; /* sysfs writes only changes otherwise */
    const int rc = pwm_hal_write(h, duty_ns);
    h->written_once = true;
    return rc;
}

static int count_refresh(pwm_hal_t *h, int rc)
{
    h->refreshes++;
    if (rc != 0) {
        h->refresh_errors++;
        h->last_errno = -rc;
    }
    return rc;
}

int pwm_hal_refresh(pwm_hal_t *h)
{
    if (h->kind != PWM_HAL_SYSFS) {
        return 0;
    }
    const uint32_t i = h->refresh_next;
    h->refresh_next = (i + 1u) % PWM_HAL_N_CHANNELS;
    return count_refresh(h, pwm_hal_sysfs_refresh_channel(h, i));
}

int pwm_hal_check_all(pwm_hal_t *h)
{
    int first_error = 0;
    for (uint32_t i = 0u; h->kind == PWM_HAL_SYSFS && i < PWM_HAL_N_CHANNELS; ++i) {
        const int rc = count_refresh(h, pwm_hal_sysfs_refresh_channel(h, i));
        first_error = first_error != 0 ? first_error : rc;
    }
    return first_error;
}

void pwm_hal_close(pwm_hal_t *h)
{
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        if (h->duty_fd[i] >= 0) {
            close(h->duty_fd[i]);
        }
        h->duty_fd[i] = -1;
    }
    if (h->udp_fd >= 0) {
        close(h->udp_fd);
    }
    h->udp_fd = -1;
    h->kind = PWM_HAL_NONE;
}
