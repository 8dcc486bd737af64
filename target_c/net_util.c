#include "net_util.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int net_parse_endpoint(const char *text, const char *default_addr, struct sockaddr_in *out)
{
    char addr[64];
    const char *colon = strrchr(text, ':');
    const char *port_text = colon ? colon + 1 : text;
    if (colon) {
        const size_t n = (size_t)(colon - text);
        if (n == 0u || n >= sizeof addr) {
            return -1;
        }
        memcpy(addr, text, n);
        addr[n] = '\0';
    } else {
        snprintf(addr, sizeof addr, "%s", default_addr);
    }
    char *end = NULL;
    const long port = strtol(port_text, &end, 10);
    if (end == port_text || *end != '\0' || port < 0 || port > 65535) {
        return -1;
    }
    memset(out, 0, sizeof *out);
    out->sin_family = AF_INET;
    out->sin_port = htons((uint16_t)port);
    return inet_pton(AF_INET, addr, &out->sin_addr) == 1 ? 0 : -1;
}

static int set_nonblocking(int fd)
{
    const int flags = fcntl(fd, F_GETFL, 0);
    return flags < 0 ? -1 : fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

int net_udp_bind(const struct sockaddr_in *where, char *err, size_t err_size)
{
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) {
        snprintf(err, err_size, "socket: %s", strerror(errno));
        return -1;
    }
    /* DAQ bursts of several frames per step must not overflow a small default buffer */
    const int rcvbuf = 1 << 20;
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    if (bind(fd, (const struct sockaddr *)where, sizeof *where) != 0 || set_nonblocking(fd) != 0) {
        snprintf(err, err_size, "bind %s:%u: %s", inet_ntoa(where->sin_addr),
                 (unsigned)ntohs(where->sin_port), strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

int net_udp_sender(char *err, size_t err_size)
{
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0 || set_nonblocking(fd) != 0) {
        snprintf(err, err_size, "socket: %s", strerror(errno));
        if (fd >= 0) {
            close(fd);
        }
        return -1;
    }
    return fd;
}
