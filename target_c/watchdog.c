#include "watchdog.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "rt_clock.h"
#include "rt_loop.h"

/* Shared between the loop and the watchdog: a page mapped before the fork. Not in the
 * target struct (XCP-readable memory holds no pointers). */
typedef struct {
    uint64_t heartbeat;
    uint32_t trips;
    uint32_t last_silence_us;
} watchdog_shared_t;

static watchdog_shared_t *shared;
static pid_t child = -1;

#define WATCHDOG_TICK_NS (1000000LL) /* the watchdog looks every millisecond */

static void report(const char *what, int64_t silence_ns)
{
    char line[128];
    const int n = snprintf(line, sizeof line, "sewt-watchdog: %s, heartbeat silent %lld us, "
                           "outputs neutral\n", what, (long long)(silence_ns / 1000));
    if (n > 0) {
        (void)write(STDOUT_FILENO, line, (size_t)n < sizeof line ? (size_t)n : sizeof line - 1u);
    }
}

static void drive_neutral(pwm_hal_t *pwm, const uint32_t *neutral_ns, int64_t silence_ns,
                          const char *what)
{
    pwm->step = WATCHDOG_UDP_STEP; /* every trip's datagram, not only the first (the HAL
                                    * counts it up): a receiver must not take it for a step */
    (void)pwm_hal_rewrite(pwm, neutral_ns);
    const int64_t us = silence_ns / 1000;
    __atomic_store_n(&shared->last_silence_us, (uint32_t)(us < 0xffffffffLL ? us : 0xffffffffLL),
                     __ATOMIC_RELEASE);
    __atomic_add_fetch(&shared->trips, 1u, __ATOMIC_ACQ_REL);
    report(what, silence_ns);
}

/* The watchdog's whole life: look every millisecond, act on silence, leave with the target. */
static void watch(pwm_hal_t *pwm, const uint32_t *neutral_ns, int64_t timeout_ns, pid_t parent)
{
    uint64_t seen = __atomic_load_n(&shared->heartbeat, __ATOMIC_ACQUIRE);
    int64_t changed_ns = rt_now_ns();
    int64_t next_ns = changed_ns + WATCHDOG_TICK_NS;
    bool neutral_held = false;
    for (;;) {
        rt_sleep_until_ns(next_ns);
        const int64_t now_ns = rt_now_ns();
        if (now_ns - next_ns > timeout_ns / 2) {
            /* the watchdog itself did not run (the whole machine stalled): it saw nothing, so
             * it judges the loop only from now on */
            changed_ns = now_ns;
        }
        next_ns = now_ns + WATCHDOG_TICK_NS;
        const uint64_t beat = __atomic_load_n(&shared->heartbeat, __ATOMIC_ACQUIRE);
        const bool target_gone = getppid() != parent;
        if (beat != seen && !target_gone) {
            seen = beat;
            changed_ns = now_ns;
            neutral_held = false;
        } else if (!neutral_held && (target_gone || now_ns - changed_ns > timeout_ns)) {
            drive_neutral(pwm, neutral_ns, now_ns - changed_ns,
                          target_gone ? "target gone" : "loop silent");
            neutral_held = true;
        }
        if (target_gone) {
            _exit(0);
        }
    }
}

int watchdog_start(const pwm_hal_t *pwm, const uint32_t neutral_ns[PWM_HAL_N_CHANNELS],
                   const watchdog_config_t *cfg, char *err, size_t err_size)
{
    void *page = mmap(NULL, sizeof *shared, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
                      -1, 0);
    if (page == MAP_FAILED) {
        snprintf(err, err_size, "watchdog: mmap: %s", strerror(errno));
        return -1;
    }
    shared = (watchdog_shared_t *)page;
    memset(shared, 0, sizeof *shared);
    const pid_t parent = getpid();
    fflush(stdout);
    child = fork();
    if (child < 0) {
        snprintf(err, err_size, "watchdog: fork: %s", strerror(errno));
        return -1;
    }
    if (child == 0) {
        static pwm_hal_t own; /* the child's copy of the open outputs */
        static uint32_t neutral[PWM_HAL_N_CHANNELS];
        own = *pwm;
        own.step = WATCHDOG_UDP_STEP; /* its UDP datagrams are told from the loop's */
        memcpy(neutral, neutral_ns, sizeof neutral);
        signal(SIGINT, SIG_IGN); /* a Ctrl-C is the target's to handle: it writes neutral */
        signal(SIGPIPE, SIG_IGN);
        if (cfg->realtime) {
            char note[160];
            (void)rt_make_realtime(cfg->priority < 99 ? cfg->priority + 1 : 99, note,
                                   sizeof note);
        }
        watch(&own, neutral, (int64_t)cfg->timeout_ms * 1000000LL, parent);
    }
    return 0;
}

void watchdog_kick(void)
{
    if (shared != NULL) {
        __atomic_add_fetch(&shared->heartbeat, 1u, __ATOMIC_RELEASE);
    }
}

uint32_t watchdog_trips(void)
{
    return shared != NULL ? __atomic_load_n(&shared->trips, __ATOMIC_ACQUIRE) : 0u;
}

uint32_t watchdog_last_silence_us(void)
{
    return shared != NULL ? __atomic_load_n(&shared->last_silence_us, __ATOMIC_ACQUIRE) : 0u;
}

void watchdog_stop(void)
{
    if (child > 0) {
        (void)kill(child, SIGKILL);
        (void)waitpid(child, NULL, 0);
    }
    child = -1;
}
