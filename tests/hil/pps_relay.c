/* Guest-side PPS helper for the HIL test (docs/hil.md). QEMU's virt machine has no second
 * host-drivable GPIO line, so the host sends the receiver's PPS as one text line per pulse
 * ("edge 1 rise <host ns>\n", written by georef-play at the pulse's time) over a second 16550
 * UART. This helper reads that UART and stamps the first byte of each line with the guest's
 * CLOCK_MONOTONIC at the read (user-space stamp: UART + interrupt + wake-up latency, measured and
 * reported by the test), then writes "edge 1 rise <guest ns>\n" into georefd's PPS edge FIFO
 * ([pps] source = "edge-fifo"). The host's number is ignored: only the arrival time counts.
 * Usage: pps-relay /dev/ttyS1 /run/georef/pps.fifo
 *
 * Second use: `pps-relay --baud-base TTY N` sets the UART's base baud (TIOCSSERIAL, root). QEMU's
 * pci-serial declares a 1.8432 MHz 16550 (base baud 115200), so the kernel refuses 460800 and
 * keeps 9600 (georefd says so: "verify settings ... port reports baud 9600"). A flight computer's
 * SoC UART has a faster clock; base baud 921600 models that (QEMU does not pace reception). */
#include <linux/serial.h>
#include <sys/ioctl.h>
#include <stdlib.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

static int set_baud_base(const char* path, int base) {
  int fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK);
  struct serial_struct ss;
  if (fd < 0 || ioctl(fd, TIOCGSERIAL, &ss) != 0) {
    fprintf(stderr, "pps-relay: %s: TIOCGSERIAL: %s\n", path, strerror(errno));
    return 1;
  }
  int old = ss.baud_base;
  ss.baud_base = base;
  if (ioctl(fd, TIOCSSERIAL, &ss) != 0) {
    fprintf(stderr, "pps-relay: %s: TIOCSSERIAL: %s\n", path, strerror(errno));
    return 1;
  }
  printf("%s: base baud %d -> %d (uart type %d)\n", path, old, base, ss.type);
  close(fd);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && strcmp(argv[1], "--baud-base") == 0) return set_baud_base(argv[2], atoi(argv[3]));
  if (argc != 3) {
    fprintf(stderr, "usage: pps-relay TTY FIFO\n");
    return 2;
  }
  int tty = open(argv[1], O_RDONLY | O_NOCTTY);
  if (tty < 0) {
    fprintf(stderr, "pps-relay: %s: %s\n", argv[1], strerror(errno));
    return 1;
  }
  struct termios t;
  if (tcgetattr(tty, &t) == 0) {
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    cfsetispeed(&t, B115200);
    tcsetattr(tty, TCSANOW, &t);
  }
  tcflush(tty, TCIFLUSH);
  mkfifo(argv[2], 0660);
  int out = open(argv[2], O_RDWR); /* never blocks, holds the lines until georefd reads */
  if (out < 0) {
    fprintf(stderr, "pps-relay: %s: %s\n", argv[2], strerror(errno));
    return 1;
  }
  fprintf(stderr, "pps-relay: %s -> %s\n", argv[1], argv[2]);
  int at_line_start = 1;
  unsigned long pulses = 0;
  char buf[256];
  for (;;) {
    ssize_t n = read(tty, buf, sizeof buf);
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    for (ssize_t i = 0; i < n; ++i) {
      if (at_line_start && buf[i] == 'e') {
        char line[64];
        int len = snprintf(line, sizeof line, "edge 1 rise %lld\n",
                           (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec);
        if (write(out, line, (size_t)len) != len) fprintf(stderr, "pps-relay: write failed\n");
        ++pulses;
      }
      at_line_start = buf[i] == '\n';
    }
  }
  fprintf(stderr, "pps-relay: end after %lu pulses\n", pulses);
  return 0;
}
