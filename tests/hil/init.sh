#!/bin/sh
# /init of the HIL guest (docs/hil.md): busybox user space, georefd on the 16550 UART ttyS0
# (libserialport) and the PL061 GPIO line 3 (libgpiod), the PPS relay on ttyS1. Everything the
# host needs comes back over the console (ttyAMA0) between "@@HIL ..." markers.
/bin/busybox --install -s /bin
export PATH=/bin:/usr/bin LD_LIBRARY_PATH=/lib/aarch64-linux-gnu
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t debugfs debugfs /sys/kernel/debug
mount -t tmpfs tmpfs /run
mkdir -p /var/lib/georef /run/georef
echo "@@HIL boot uptime $(cut -d' ' -f1 /proc/uptime)"
echo "@@HIL uname $(uname -m) $(uname -r)"
for t in /sys/class/tty/ttyS0 /sys/class/tty/ttyS1; do
  echo "@@HIL tty $t driver $(basename "$(readlink $t/device/driver)") $(cat $t/device/uevent 2>/dev/null | grep PCI_ID)"
done
echo "@@HIL gpiochip0 $(cat /sys/bus/gpio/devices/gpiochip0/of_node/compatible 2>/dev/null | tr '\0' ' ') label $(cat /sys/class/gpio/gpiochip*/label 2>/dev/null | tr '\n' ' ')"

echo "@@HIL uart $(/bin/pps-relay --baud-base /dev/ttyS0 921600 2>&1)"
/bin/pps-relay /dev/ttyS1 /run/georef/pps.fifo 2>/run/pps-relay.log &
relay=$!
/usr/bin/georefd --config /etc/georef/georefd.toml 2>/run/georefd.log &
pid=$!
i=0
while ! grep -q "georefd: started" /run/georefd.log 2>/dev/null; do
  i=$((i + 1))
  if [ $i -gt 200 ] || ! kill -0 $pid 2>/dev/null; then
    echo "@@HIL FAILED georefd did not start"; cat /run/georefd.log; poweroff -f
  fi
  usleep 50000
done
echo "@@HIL ready uptime $(cut -d' ' -f1 /proc/uptime)"
echo "@@HIL fds $(ls -l /proc/$pid/fd | awk '{print $NF}' | grep -E 'ttyS|gpio' | tr '\n' ' ')"
grep -A12 'gpiochip0' /sys/kernel/debug/gpio | grep -E 'gpiochip0|gpio-[0-9]+ \(' | sed 's/^/@@HIL debugfs /'

# The host says "stop" on the console when the flight is over.
while read -r cmd; do
  case "$cmd" in
    status) kill -USR1 $pid ;;
    stop) break ;;
  esac
done
kill -TERM $pid
wait $pid
echo "@@HIL georefd exit $?"
kill $relay 2>/dev/null
echo "@@HIL procstat $(head -1 /proc/stat)"
echo "@@HIL begin georefd.log"; cat /run/georefd.log; echo "@@HIL end georefd.log"
echo "@@HIL begin pps-relay.log"; cat /run/pps-relay.log; echo "@@HIL end pps-relay.log"
echo "@@HIL begin eo.csv"; cat /var/lib/georef/eo.csv; echo "@@HIL end eo.csv"
echo "@@HIL recordings $(ls -l /var/lib/georef | grep -c grec) $(du -k /var/lib/georef | tail -1)"
echo "@@HIL done"
poweroff -f
