/* Small socket helpers shared by the UDP transports and the command port. */
#ifndef NET_UTIL_H
#define NET_UTIL_H

#include <netinet/in.h>
#include <stddef.h>
#include <stdint.h>

/* "[ADDR:]PORT" → address (default `default_addr`) and port. 0 or -1. */
int net_parse_endpoint(const char *text, const char *default_addr, struct sockaddr_in *out);
/* A non-blocking UDP socket bound to `where`; -1 with `err` set on failure. */
int net_udp_bind(const struct sockaddr_in *where, char *err, size_t err_size);
/* A non-blocking UDP socket for sending only. */
int net_udp_sender(char *err, size_t err_size);

#endif /* NET_UTIL_H */
