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
