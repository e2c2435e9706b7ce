/*
 * can-probe: proves the VM's SocketCAN stack works before the real test runs, so a failure can be
 * blamed on the VM (modules, vcan0) rather than on thbipc.
 *
 * Opens two raw CAN sockets on IFACE, sends one classic frame on the first and requires the second
 * to receive exactly that frame within 2 s (vcan echoes every frame to all local sockets).
 * Exit 0 on success, 1 on any failure (with the failing step on stderr).
 * Built statically on the host: cc -static -O2 -o can-probe can-probe.c
 */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

static int open_bound(const char *iface) {
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        fprintf(stderr, "can-probe: socket(PF_CAN): %s\n", strerror(errno));
        return -1;
    }
    unsigned int index = if_nametoindex(iface);
    if (index == 0) {
        fprintf(stderr, "can-probe: no interface %s: %s\n", iface, strerror(errno));
        close(fd);
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)index;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        fprintf(stderr, "can-probe: bind %s: %s\n", iface, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

int main(int argc, char **argv) {
    const char *iface = argc > 1 ? argv[1] : "vcan0";
    int tx = open_bound(iface);
    int rx = open_bound(iface);
    if (tx < 0 || rx < 0) return 1;

    struct can_frame sent;
    memset(&sent, 0, sizeof sent);
    sent.can_id = 0x7A5;
    sent.can_dlc = 4;
    memcpy(sent.data, "\xde\xad\xbe\xef", 4);
    if (write(tx, &sent, sizeof sent) != (ssize_t)sizeof sent) {
        fprintf(stderr, "can-probe: write: %s\n", strerror(errno));
        return 1;
    }

    struct pollfd pfd = {.fd = rx, .events = POLLIN};
    int ready = poll(&pfd, 1, 2000);
    if (ready <= 0) {
        fprintf(stderr, "can-probe: no frame received within 2 s (%s)\n", ready < 0 ? strerror(errno) : "timeout");
        return 1;
    }
    struct can_frame got;
    if (read(rx, &got, sizeof got) != (ssize_t)sizeof got) {
        fprintf(stderr, "can-probe: read: %s\n", strerror(errno));
        return 1;
    }
    if (got.can_id != sent.can_id || got.can_dlc != sent.can_dlc || memcmp(got.data, sent.data, 4) != 0) {
        fprintf(stderr, "can-probe: received %03X#%d bytes, expected 7A5#DEADBEEF\n", got.can_id, got.can_dlc);
        return 1;
    }
    printf("can-probe: %s loopback ok (7A5#DEADBEEF)\n", iface);
    return 0;
}
