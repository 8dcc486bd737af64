#include "cmd_port.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "net_util.h"

static bool parse_double(const char *text, double *out)
{
    char *end = NULL;
    *out = strtod(text, &end);
    while (end && (*end == ' ' || *end == '\n' || *end == '\r' || *end == '\t')) {
        end++;
    }
    return end != text && end != NULL && *end == '\0';
}

static bool parse_count(const char *text, uint64_t *out)
{
    char *end = NULL;
    const unsigned long long v = strtoull(text, &end, 10);
    while (end && (*end == ' ' || *end == '\n' || *end == '\r')) {
        end++;
    }
    *out = (uint64_t)v;
    return end != text && end != NULL && *end == '\0';
}

static cmd_kind_t parse_inject(char *args, cmd_t *cmd)
{
    char *what = strtok(args, " ");
    char *us = strtok(NULL, " ");
    char *steps = strtok(NULL, " ");
    cmd->count = 1u;
    if (what != NULL && strcmp(what, "state") == 0) { /* inject state <index> <value> */
        if (us == NULL || steps == NULL || !parse_count(us, &cmd->count)
            || !parse_double(steps, &cmd->value) || strtok(NULL, " ") != NULL) {
            return CMD_BAD;
        }
        return CMD_INJECT_STATE;
    }
    if (what == NULL || strcmp(what, "slow") != 0 || us == NULL || !parse_double(us, &cmd->value)
        || !(cmd->value >= 0.0) || (steps != NULL && !parse_count(steps, &cmd->count))) {
        return CMD_BAD;
    }
    return CMD_INJECT_SLOW;
}

cmd_kind_t cmd_parse(const char *text, size_t size, cmd_t *cmd)
{
    char line[128];
    cmd->kind = CMD_BAD;
    cmd->value = 0.0;
    cmd->count = 0u;
    if (size == 0u || size >= sizeof line) {
        return CMD_BAD;
    }
    memcpy(line, text, size);
    line[size] = '\0';
    line[strcspn(line, "\r\n")] = '\0';
    char *args = strchr(line, ' ');
    if (args != NULL) {
        *args++ = '\0';
    }
    static const struct {
        const char *word;
        cmd_kind_t kind;
    } bare[] = {{"arm", CMD_ARM}, {"disarm", CMD_DISARM}, {"ack", CMD_ACK},
                {"status", CMD_STATUS}, {"quit", CMD_QUIT},
                {"reset", CMD_RESET}};
    for (size_t i = 0u; i < sizeof bare / sizeof bare[0]; ++i) {
        if (strcmp(line, bare[i].word) == 0 && args == NULL) {
            return cmd->kind = bare[i].kind;
        }
    }
    if (strcmp(line, "tick") == 0) {
        cmd->count = 0u;
        return cmd->kind = (args == NULL || parse_count(args, &cmd->count)) ? CMD_TICK : CMD_BAD;
    }
    if (args == NULL) {
        return CMD_BAD;
    }
    if (strcmp(line, "inject") == 0) {
        return cmd->kind = parse_inject(args, cmd);
    }
    const cmd_kind_t valued = strcmp(line, "stick") == 0 ? CMD_STICK
                              : strcmp(line, "ctrl") == 0 ? CMD_CTRL
                              : strcmp(line, "gla") == 0  ? CMD_GLA
                                                          : CMD_BAD;
    if (valued != CMD_BAD && parse_double(args, &cmd->value)) {
        return cmd->kind = valued;
    }
    return CMD_BAD;
}

int cmd_port_open(cmd_port_t *p, const char *endpoint, char *err, size_t err_size)
{
    const cmd_port_t zero = {0};
    *p = zero;
    struct sockaddr_in where;
    if (net_parse_endpoint(endpoint, "127.0.0.1", &where) != 0) {
        snprintf(err, err_size, "--cmd %s: expected [ADDR:]PORT", endpoint);
        p->fd = -1;
        return -1;
    }
    p->fd = net_udp_bind(&where, err, err_size);
    return p->fd < 0 ? -1 : 0;
}

bool cmd_port_next(cmd_port_t *p, cmd_t *cmd, int timeout_ms)
{
    if (timeout_ms > 0) {
        struct pollfd pf = {.fd = p->fd, .events = POLLIN, .revents = 0};
        if (poll(&pf, 1, timeout_ms) <= 0) {
            return false;
        }
    }
    char buf[256];
    struct sockaddr_in from;
    socklen_t from_len = sizeof from;
    const ssize_t n = recvfrom(p->fd, buf, sizeof buf, 0, (struct sockaddr *)&from, &from_len);
    if (n < 0) {
        return false;
    }
    p->peer = from;
    p->have_peer = true;
    p->received++;
    if (cmd_parse(buf, (size_t)n, cmd) == CMD_BAD) {
        p->bad++;
    }
    return true;
}

void cmd_port_reply(cmd_port_t *p, const char *text)
{
    if (p->have_peer) {
        (void)sendto(p->fd, text, strlen(text), 0, (const struct sockaddr *)&p->peer,
                     sizeof p->peer);
    }
}

void cmd_port_close(cmd_port_t *p)
{
    if (p->fd >= 0) {
        close(p->fd);
    }
    p->fd = -1;
}
