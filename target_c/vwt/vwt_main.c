/* sewt-vwt: command line, sockets, and the 3 kHz loop (free run) or the lockstep loop.
 *
 * Free run: sample n has the absolute deadline start + n/3000 s on CLOCK_MONOTONIC
 * (clock_nanosleep TIMER_ABSTIME); SCHED_FIFO and mlockall when permitted, a warning when
 * not. A sample up to one target step (1 ms) late is run at once and counted; further
 * behind, the missed samples are skipped and counted, never burst, so the tunnel's time
 * stays the wall-clock time. Every wake-up's lateness is measured (max_late_us, stalls).
 *
 * Lockstep: no clock. The control port's `prime` sends the DAQ frames of the wing at rest
 * (what the model sees before the first sample) and `tick K g0,g1,g2` runs the three samples
 * of target step K with these gusts (exact hex floats), after taking the newest PWM
 * datagram; the reply carries every output of the three samples in hex. */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include "cannelloni.h"
#include "net_util.h"
#include "rt_clock.h"
#include "rt_loop.h"
#include "vwt.h"

#define LATE_FRACTION_NS (RT_NS_PER_S / VWT_RATE_HZ / 5) /* 0.2 periods, as the Python vwt */
#define CATCH_UP_NS (RT_NS_PER_S / 1000) /* one 1 kHz target step */
#define LOCKSTEP_PWM_WAIT_MS (2000)
/* Phase lock: the target writes its PWM right after reading the DAQ at the start of its
 * step, so samples due 1/6, 1/2 and 5/6 ms after that datagram's arrival land three in
 * every target step, far from its edges, as the SIL's three samples per step. Each
 * datagram moves the schedule by at most PHASE_SLEW_NS: the target's wake-up jitter moves
 * the phase by a few µs, never by a sample. */
#define PERIOD_NS (RT_NS_PER_S / VWT_RATE_HZ)
#define PHASE_TARGET_NS (PERIOD_NS / 2)
#define PHASE_SLEW_NS (2000)

typedef struct {
    const char *can;
    int pwm_port;
    int control_port;
    vwt_gust_t gust;
    double duration_s; /* 0: until quit */
    double failsafe_ms;
    bool lockstep;
    bool realtime;
    bool phase_lock;
    int priority;
} options_t;

typedef struct {
    int can_fd;
    struct sockaddr_in can_dest;
    int pwm_fd;
    int ctl_fd;
    uint8_t seq;
    int64_t pwm_arrival_ns; /* the newest datagram's arrival, 0: none since last looked */
} sockets_t;

static vwt_t vwt; /* static: the whole tunnel lives in .bss */
static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void usage(FILE *out)
{
    fprintf(out,
        "usage: sewt-vwt [options]\n"
        "The virtual wind tunnel: the generated stand-in wing at %d Hz, DAQ CAN frames over\n"
        "UDP (cannelloni) to the target, flaps from the target's UDP PWM.\n"
        "  --can HOST:PORT        the target's CAN UDP port (default 127.0.0.1:20000)\n"
        "  --pwm-port PORT        UDP port the target sends PWM to (default 20010; 0: any)\n"
        "  --control-port PORT    UDP control port (default 20011; 0: any)\n"
        "  --gust-hz F            gust frequency (default 8.5 Hz)\n"
        "  --gust-amp M_S         gust amplitude (default 0.5 m/s)\n"
        "  --gust-on              start with the gust on\n"
        "  --duration S           stop after S seconds (free run)\n"
        "  --pwm-failsafe-ms MS   no PWM datagram for this long: flaps to neutral (default 20;\n"
        "                         0: never)\n"
        "  --lockstep             step on 'tick' commands instead of the clock\n"
        "  --priority P           SCHED_FIFO priority (default 70)\n"
        "  --no-rt                do not try mlockall / SCHED_FIFO\n"
        "  --no-phase-lock        do not align the samples to the target's PWM (free run)\n"
        "control port: gust on | gust off | gust hz X | gust amp X | bias h,h,h,h,h | status |\n"
        "  quit; lockstep: prime | tick K g0,g1,g2\n", VWT_RATE_HZ);
}

static int parse_double(const char *name, const char *text, double *out)
{
    char *end = NULL;
    *out = strtod(text, &end);
    if (end == text || *end != '\0') {
        fprintf(stderr, "sewt-vwt: %s %s: expected a number\n", name, text);
        return -1;
    }
    return 0;
}

static int parse_port(const char *name, const char *text, int *out)
{
    double v = 0.0;
    if (parse_double(name, text, &v) != 0 || v < 0.0 || v > 65535.0 || v != (int)v) {
        fprintf(stderr, "sewt-vwt: %s %s: expected a port 0..65535\n", name, text);
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int parse_value(options_t *o, const char *a, const char *v)
{
    if (strcmp(a, "--can") == 0) {
        o->can = v;
        return 0;
    }
    if (strcmp(a, "--pwm-port") == 0) {
        return parse_port(a, v, &o->pwm_port);
    }
    if (strcmp(a, "--control-port") == 0) {
        return parse_port(a, v, &o->control_port);
    }
    if (strcmp(a, "--gust-hz") == 0) {
        return parse_double(a, v, &o->gust.frequency_hz);
    }
    if (strcmp(a, "--gust-amp") == 0) {
        return parse_double(a, v, &o->gust.amplitude_m_s);
    }
    if (strcmp(a, "--duration") == 0) {
        return parse_double(a, v, &o->duration_s);
    }
    if (strcmp(a, "--pwm-failsafe-ms") == 0) {
        return parse_double(a, v, &o->failsafe_ms);
    }
    if (strcmp(a, "--priority") == 0) {
        double p = 0.0;
        const int rc = parse_double(a, v, &p);
        o->priority = (int)p;
        return rc;
    }
    fprintf(stderr, "sewt-vwt: unknown option %s (see --help)\n", a);
    return -1;
}

/* 0: run; 1: --help printed; 2: a bad option */
static int parse_options(int argc, char **argv, options_t *o)
{
    const options_t defaults = {"127.0.0.1:20000", 20010, 20011, {8.5, 0.5, false}, 0.0, 20.0,
                                false, true, true, 70};
    *o = defaults;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 1;
        } else if (strcmp(a, "--gust-on") == 0) {
            o->gust.on = true;
        } else if (strcmp(a, "--lockstep") == 0) {
            o->lockstep = true;
        } else if (strcmp(a, "--no-rt") == 0) {
            o->realtime = false;
        } else if (strcmp(a, "--no-phase-lock") == 0) {
            o->phase_lock = false;
        } else if (i + 1 >= argc || parse_value(o, a, argv[i + 1]) != 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "sewt-vwt: %s needs a value\n", a);
            }
            return 2;
        } else {
            ++i;
        }
    }
    if (o->gust.frequency_hz <= 0.0 || o->gust.amplitude_m_s < 0.0 || o->failsafe_ms < 0.0
        || o->duration_s < 0.0) {
        fprintf(stderr, "sewt-vwt: --gust-hz must be > 0; --gust-amp, --pwm-failsafe-ms and "
                        "--duration >= 0\n");
        return 2;
    }
    return 0;
}

static int bind_local(int port, const char *what, int *fd)
{
    char spec[32];
    char err[160];
    struct sockaddr_in where;
    snprintf(spec, sizeof spec, "127.0.0.1:%d", port);
    (void)net_parse_endpoint(spec, "127.0.0.1", &where);
    *fd = net_udp_bind(&where, err, sizeof err);
    if (*fd < 0) {
        fprintf(stderr, "sewt-vwt: %s port %d: %s\n", what, port, err);
        return -1;
    }
    return 0;
}

static int local_port(int fd)
{
    struct sockaddr_in a;
    socklen_t len = sizeof a;
    (void)getsockname(fd, (struct sockaddr *)&a, &len);
    return (int)ntohs(a.sin_port);
}

static int open_sockets(sockets_t *s, const options_t *o)
{
    char err[160];
    memset(s, 0, sizeof *s);
    s->can_fd = s->pwm_fd = s->ctl_fd = -1;
    if (net_parse_endpoint(o->can, "127.0.0.1", &s->can_dest) != 0) {
        fprintf(stderr, "sewt-vwt: --can %s: expected HOST:PORT\n", o->can);
        return -1;
    }
    s->can_fd = net_udp_sender(err, sizeof err);
    if (s->can_fd < 0) {
        fprintf(stderr, "sewt-vwt: CAN socket: %s\n", err);
        return -1;
    }
    if (bind_local(o->pwm_port, "PWM", &s->pwm_fd) != 0
        || bind_local(o->control_port, "control", &s->ctl_fd) != 0) {
        return -1;
    }
    const int on = 1;
    (void)setsockopt(s->pwm_fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on); /* else: now */
    return 0;
}

static void close_sockets(sockets_t *s)
{
    const int fds[3] = {s->can_fd, s->pwm_fd, s->ctl_fd};
    for (int i = 0; i < 3; ++i) {
        if (fds[i] >= 0) {
            close(fds[i]);
        }
    }
}

/* One cannelloni datagram with the frames of one sample (as the Python vwt batches them). */
static void send_frames(sockets_t *s, const can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES])
{
    uint8_t buf[CANNELLONI_HEADER_SIZE + SEWT_VWT_DAQ_N_MESSAGES * (5u + CAN_FRAME_MAX_DATA)];
    const size_t n = cannelloni_encode(frames, (uint16_t)SEWT_VWT_DAQ_N_MESSAGES, s->seq++, buf,
                                       sizeof buf);
    const ssize_t sent = sendto(s->can_fd, buf, n, 0, (const struct sockaddr *)&s->can_dest,
                                sizeof s->can_dest);
    if (sent == (ssize_t)n) {
        vwt.c.frames_sent += SEWT_VWT_DAQ_N_MESSAGES;
    } else if (errno != ECONNREFUSED) { /* a target not listening yet is no error */
        vwt.c.send_errors++;
    }
}

/* The kernel's receive time of a datagram (SO_TIMESTAMPNS, CLOCK_REALTIME) on
 * CLOCK_MONOTONIC: the loop drains the socket once per sample, so its own clock would only
 * place the arrival within a third of a millisecond. */
static int64_t arrival_ns(struct msghdr *msg, int64_t now_ns)
{
    for (struct cmsghdr *c = CMSG_FIRSTHDR(msg); c != NULL; c = CMSG_NXTHDR(msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            struct timespec at;
            struct timespec real;
            memcpy(&at, CMSG_DATA(c), sizeof at);
            (void)clock_gettime(CLOCK_REALTIME, &real);
            const int64_t real_ns = (int64_t)real.tv_sec * RT_NS_PER_S + real.tv_nsec;
            const int64_t at_ns = (int64_t)at.tv_sec * RT_NS_PER_S + at.tv_nsec;
            return now_ns - (real_ns - at_ns);
        }
    }
    return now_ns;
}

static void drain_pwm(sockets_t *s)
{
    uint8_t buf[64];
    union {
        char buf[CMSG_SPACE(sizeof(struct timespec)) + 64];
        struct cmsghdr align;
    } control;
    for (;;) {
        struct iovec iov = {buf, sizeof buf};
        struct msghdr msg;
        memset(&msg, 0, sizeof msg);
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control.buf;
        msg.msg_controllen = sizeof control.buf;
        const ssize_t n = recvmsg(s->pwm_fd, &msg, 0);
        if (n < 0) {
            break;
        }
        const int64_t at_ns = arrival_ns(&msg, rt_now_ns());
        if (vwt_feed_pwm(&vwt, buf, (size_t)n, at_ns)) {
            s->pwm_arrival_ns = at_ns;
        }
    }
}

static void reply_to(sockets_t *s, const char *text, const struct sockaddr_in *peer)
{
    (void)sendto(s->ctl_fd, text, strlen(text), 0, (const struct sockaddr *)peer, sizeof *peer);
}

/* `tick K g0,g1,g2`: the three samples of target step K (lockstep only). */
static void lockstep_tick(sockets_t *s, const char *args, char *reply, size_t size)
{
    unsigned long long step = 0;
    char gusts[256];
    double g[SEWT_VWT_SAMPLES_PER_STEP];
    if (sscanf(args, "%llu %255s", &step, gusts) != 2) {
        snprintf(reply, size, "error: tick takes K g0,g1,g2");
        return;
    }
    const char *p = gusts;
    for (uint32_t j = 0u; j < SEWT_VWT_SAMPLES_PER_STEP; ++j) {
        char *end = NULL;
        g[j] = strtod(p, &end);
        if (end == p) {
            snprintf(reply, size, "error: tick needs %u gust values", SEWT_VWT_SAMPLES_PER_STEP);
            return;
        }
        p = *end == ',' ? end + 1 : end;
    }
    drain_pwm(s); /* the target's datagram of step K was sent before its tick reply */
    size_t at = (size_t)snprintf(reply, size, "step=%llu pulse_ns=%.0f,%.0f,%.0f,%.0f out=",
                                 step, vwt.pulse_ns[0], vwt.pulse_ns[1], vwt.pulse_ns[2],
                                 vwt.pulse_ns[3]);
    for (uint32_t j = 0u; j < SEWT_VWT_SAMPLES_PER_STEP; ++j) {
        can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES];
        vwt.wing_samples = (uint64_t)step * SEWT_VWT_SAMPLES_PER_STEP + j;
        vwt_sample(&vwt, g[j], frames);
        send_frames(s, frames);
        for (uint32_t i = 0u; i < SEWT_WING_N_OUT && at < size; ++i) {
            const int w = snprintf(reply + at, size - at, "%s%a", (i || j) ? "," : "", vwt.out[i]);
            at += w > 0 ? (size_t)w : 0u;
        }
    }
    if (at < size) {
        snprintf(reply + at, size - at, " frames=%llu", (unsigned long long)vwt.c.frames_sent);
    }
}

static void handle_control(sockets_t *s, bool lockstep)
{
    char text[512];
    static char reply[4096];
    for (;;) {
        struct sockaddr_in peer;
        socklen_t len = sizeof peer;
        const ssize_t n = recvfrom(s->ctl_fd, text, sizeof text - 1u, 0,
                                   (struct sockaddr *)&peer, &len);
        if (n < 0) {
            return;
        }
        size_t len_text = (size_t)n;
        text[len_text] = '\0';
        while (len_text > 0u && (text[len_text - 1u] == '\n' || text[len_text - 1u] == ' ')) {
            text[--len_text] = '\0';
        }
        if (vwt_command(&vwt, text, reply, sizeof reply)) {
            /* answered */
        } else if (lockstep && strncmp(text, "tick ", 5) == 0) {
            lockstep_tick(s, text + 5, reply, sizeof reply);
        } else if (lockstep && strcmp(text, "prime") == 0) {
            can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES];
            vwt_rest_frames(frames);
            for (uint32_t j = 0u; j < SEWT_VWT_SAMPLES_PER_STEP; ++j) {
                send_frames(s, frames);
            }
            vwt_status(&vwt, reply, sizeof reply);
        } else {
            snprintf(reply, sizeof reply, "error: unknown command '%s'", text);
        }
        reply_to(s, reply, &peer);
    }
}

static int64_t deadline_ns(int64_t start_ns, int64_t n)
{
    /* whole nanoseconds from the sample index: no drift from a rounded period */
    return start_ns + n * RT_NS_PER_S / VWT_RATE_HZ;
}

/* The schedule's correction for the newest PWM arrival: the next deadline's distance from
 * arrival + PHASE_TARGET_NS, wrapped to a sample period, slewed by at most PHASE_SLEW_NS. */
static int64_t phase_correction_ns(int64_t next_deadline_ns, int64_t arrival_ns)
{
    int64_t err = (next_deadline_ns - arrival_ns - PHASE_TARGET_NS) % PERIOD_NS;
    err = err > PERIOD_NS / 2 ? err - PERIOD_NS : (err < -PERIOD_NS / 2 ? err + PERIOD_NS : err);
    vwt.c.phase_error_ns = err;
    return err > PHASE_SLEW_NS ? PHASE_SLEW_NS : (err < -PHASE_SLEW_NS ? -PHASE_SLEW_NS : err);
}

static void run_free(sockets_t *s, const options_t *o)
{
    int64_t start_ns = rt_now_ns();
    const int64_t end_ns = start_ns + (int64_t)(o->duration_s * 1e9);
    int64_t n = 0;
    while (vwt.running && !stop_requested && (o->duration_s <= 0.0 || deadline_ns(start_ns, n) < end_ns)) {
        const int64_t now_ns = rt_now_ns();
        const int64_t late_ns = now_ns - deadline_ns(start_ns, n);
        vwt.c.max_late_ns = late_ns > vwt.c.max_late_ns ? late_ns : vwt.c.max_late_ns;
        if (late_ns > CATCH_UP_NS) {
            const int64_t missed = late_ns * VWT_RATE_HZ / RT_NS_PER_S;
            vwt.c.skipped += (uint64_t)missed;
            vwt.c.stalls++;
            vwt.c.stalls_5ms += late_ns > 5 * CATCH_UP_NS ? 1u : 0u;
            n += missed;
        } else if (late_ns > LATE_FRACTION_NS) {
            vwt.c.late++;
        }
        drain_pwm(s);
        vwt_check_silence(&vwt, rt_now_ns());
        handle_control(s, false);
        can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES];
        vwt_sample(&vwt, vwt_gust_now(&vwt), frames);
        send_frames(s, frames);
        ++n;
        if (o->phase_lock && s->pwm_arrival_ns != 0) {
            start_ns -= phase_correction_ns(deadline_ns(start_ns, n), s->pwm_arrival_ns);
            s->pwm_arrival_ns = 0;
        }
        rt_sleep_until_ns(deadline_ns(start_ns, n));
    }
}

static void run_lockstep(sockets_t *s)
{
    struct pollfd p = {s->ctl_fd, POLLIN, 0};
    while (vwt.running && !stop_requested) {
        if (poll(&p, 1, 100) > 0) {
            handle_control(s, true);
        }
    }
}

int main(int argc, char **argv)
{
    options_t opt;
    const int rc = parse_options(argc, argv, &opt);
    if (rc != 0) {
        return rc == 1 ? 0 : 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    sockets_t s;
    if (vwt_initialize(&vwt, &opt.gust, opt.lockstep ? 0.0 : opt.failsafe_ms) != 0) {
        fprintf(stderr, "sewt-vwt: the generated wing was built for another real type\n");
        return 1;
    }
    if (open_sockets(&s, &opt) != 0) {
        close_sockets(&s);
        return 1;
    }
    char note[160] = "not requested";
    bool rt_ok = false;
    if (opt.realtime && !opt.lockstep) {
        rt_ok = rt_make_realtime(opt.priority, note, sizeof note);
        if (!rt_ok) {
            fprintf(stderr, "sewt-vwt: warning: not real-time: %s\n", note);
        }
    }
    printf("vwt ready: DAQ to %s at %d Hz, PWM on 127.0.0.1:%d, control on 127.0.0.1:%d "
           "(engine c, %s, realtime %s)\n", opt.can, VWT_RATE_HZ, local_port(s.pwm_fd),
           local_port(s.ctl_fd), opt.lockstep ? "lockstep" : "free run", rt_ok ? "yes" : "no");
    fflush(stdout);
    if (opt.lockstep) {
        run_lockstep(&s);
    } else {
        run_free(&s, &opt);
    }
    char status[1024];
    vwt_status(&vwt, status, sizeof status);
    printf("vwt stopped: %s\n", status);
    fflush(stdout);
    close_sockets(&s);
    sewt_wing_terminate(&vwt.wing);
    return vwt.c.samples > 0u || opt.lockstep ? 0 : 1;
}
