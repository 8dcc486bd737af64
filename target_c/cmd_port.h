/* The operator's command port: one text command per UDP datagram, until the host link of
 * issue 5 replaces it. Minimal on purpose; the parser is pure and separate from the socket.
 *
 *   arm | disarm | ack                 requests, evaluated by the supervisor next step
 *   reset                              model states to their initial values (DISARMED only)
 *   stick <rad/s> | ctrl <0|1> | gla <0|1>   operator inputs (C99 strtod: hex floats, nan, inf)
 *   tick [frames]                      lockstep: run one step once `frames` CAN frames are in
 *   status                             reply with one key=value line
 *   inject slow <us> [steps]           test hook (--allow-inject): a slow step
 *   inject state <index> <value>       test hook (--allow-inject), DISARMED only: model
 *                                      state [index] := value (C99 strtod: nan, hex)
 *   quit                               leave: flaps to neutral, statistics, exit 0        */
#ifndef CMD_PORT_H
#define CMD_PORT_H

#include <netinet/in.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum {
    CMD_NONE = 0,
    CMD_ARM,
    CMD_DISARM,
    CMD_ACK,
    CMD_STICK,
    CMD_CTRL,
    CMD_GLA,
    CMD_TICK,
    CMD_STATUS,
    CMD_INJECT_SLOW,
    CMD_INJECT_STATE,
    CMD_QUIT,
    CMD_RESET,
    CMD_BAD
} cmd_kind_t;

typedef struct {
    cmd_kind_t kind;
    double value; /* stick / ctrl / gla value, slow-step length in us */
    uint64_t count; /* tick: CAN frames expected; inject slow: steps; state: index */
} cmd_t;

typedef struct {
    int fd;
    struct sockaddr_in peer; /* sender of the last command: replies go there */
    bool have_peer;
    uint64_t received;
    uint64_t bad;
} cmd_port_t;

/* Parse one command line. Returns the kind (CMD_BAD for anything unknown). */
cmd_kind_t cmd_parse(const char *text, size_t size, cmd_t *cmd);
int cmd_port_open(cmd_port_t *p, const char *endpoint, char *err, size_t err_size);
/* Next command, waiting up to `timeout_ms` (0: do not wait). False if none. */
bool cmd_port_next(cmd_port_t *p, cmd_t *cmd, int timeout_ms);
void cmd_port_reply(cmd_port_t *p, const char *text);
void cmd_port_close(cmd_port_t *p);

#endif /* CMD_PORT_H */
