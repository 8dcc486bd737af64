/* PWM output HAL: Linux sysfs (`pwmchipN/pwmM/{period,duty_cycle,enable}`, ns) or UDP
 * (the virtual wind tunnel). Sysfs duty cycles are written when they change, and each
 * channel is also re-opened by its path, re-written and read back at a fixed rate
 * (pwm_hal_refresh): a channel that dies while its duty is constant is seen within that
 * time, not at the next change. */
#ifndef PWM_HAL_H
#define PWM_HAL_H

#include <netinet/in.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define PWM_HAL_N_CHANNELS (4u)
#define PWM_HAL_PATH_MAX (512u)
/* UDP datagram: magic u32 'SPW1' | step u32 | period_ns u32 | duty_ns u32 x 4, big-endian */
#define PWM_HAL_UDP_MAGIC (0x53505731u)
#define PWM_HAL_UDP_SIZE (28u)

typedef enum { PWM_HAL_NONE = 0, PWM_HAL_SYSFS, PWM_HAL_UDP } pwm_hal_kind_t;

typedef struct {
    pwm_hal_kind_t kind;
    uint32_t period_ns;
    int duty_fd[PWM_HAL_N_CHANNELS]; /* sysfs: kept open, rewritten in place */
    bool duty_seekable[PWM_HAL_N_CHANNELS];
    bool duty_fifo[PWM_HAL_N_CHANNELS]; /* a test tap: written, never read back */
    char duty_path[PWM_HAL_N_CHANNELS][PWM_HAL_PATH_MAX];
    uint32_t refresh_next; /* the channel the next refresh checks */
    uint64_t refreshes;
    uint64_t refresh_errors;
    uint32_t last_duty_ns[PWM_HAL_N_CHANNELS];
    bool written_once;
    int udp_fd;
    struct sockaddr_in udp_dest;
    uint32_t step;
    uint64_t writes;
    uint64_t write_errors;
    int last_errno;
} pwm_hal_t;

typedef struct {
    uint32_t chip[PWM_HAL_N_CHANNELS];
    uint32_t channel[PWM_HAL_N_CHANNELS];
    uint32_t period_ns;
    uint32_t initial_duty_ns[PWM_HAL_N_CHANNELS]; /* neutral */
} pwm_hal_setup_t;

/* "sysfs[:ROOT]" (default /sys/class/pwm) or "udp:HOST:PORT". 0, or -1 with `err`. */
int pwm_hal_open(pwm_hal_t *h, const char *spec, const pwm_hal_setup_t *setup, char *err,
                 size_t err_size);
/* 0, or -errno of the first channel that failed (the rest are still attempted). */
int pwm_hal_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS]);
/* Write every channel, changed or not (neutral on a fault, the watchdog). */
int pwm_hal_rewrite(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS]);
/* Sysfs: re-open the next channel by its path, write its duty, read it back. 0, or -errno
 * (the channel is dead: removed, unwritable, or reading back another value). UDP: 0, it
 * sends every step anyway. */
int pwm_hal_refresh(pwm_hal_t *h);
/* Sysfs: refresh every channel now (readiness at arming). */
int pwm_hal_check_all(pwm_hal_t *h);
void pwm_hal_close(pwm_hal_t *h);

int pwm_hal_sysfs_open(pwm_hal_t *h, const char *root, const pwm_hal_setup_t *setup, char *err,
                       size_t err_size);
int pwm_hal_sysfs_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS]);
int pwm_hal_sysfs_refresh_channel(pwm_hal_t *h, uint32_t i);
int pwm_hal_udp_open(pwm_hal_t *h, const char *endpoint, char *err, size_t err_size);
int pwm_hal_udp_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS]);

#endif /* PWM_HAL_H */
