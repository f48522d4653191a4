#!/usr/bin/env python3
"""HIL driver (docs/hil.md): boots the arm64 guest, plays the flight into its UARTs, pulses the
camera line through QMP, stops georefd, collects its EO log and checks it. Called by run.sh.
Exit 0 passed, 1 failed."""
import argparse, bisect, json, math, os, re, socket, subprocess, sys, threading, time

ap = argparse.ArgumentParser()
ap.add_argument("--work", required=True)
ap.add_argument("--kernel", required=True)
ap.add_argument("--initrd", required=True)
ap.add_argument("--player", required=True)
ap.add_argument("--smp", default="1")
a = ap.parse_args()
W = a.work
mono = time.monotonic_ns  # CLOCK_MONOTONIC, the player's clock

# The schedule, in recording seconds after t0 (the player's mapping: host = S + t).
GAP_AT, GAP_FOR = 27.0, 9.5          # UART stall: no bytes for 9.5 s
GARBAGE_AT, GARBAGE_BYTES = 38.0, 5000
QUEUE = 64                            # core's kPendingEvents
normal = [4.0 + 2.0 * i for i in range(10)]                 # 4 .. 22 s
burst = [24.0 + 0.15 * i for i in range(12)]                # 12 pulses, 150 ms apart
# Inside the stall the events wait for navigation that does not come (max_wait_ms is 20 s in the
# guest's configuration): 72 pulses 125 ms apart fill the 64-event queue, and the oldest are
# resolved early, flagged queue-overflow, as on the host (QMP cannot pulse faster than ~110 ms,
# so a burst beyond capacity needs navigation that is late, not pulses that are fast).
stall = [26.5] + [27.2 + 0.125 * i for i in range(72)] + [37.0]
after = [39.0, 41.0, 43.0, 45.0]                            # after the garbage
schedule = sorted([(t, "normal") for t in normal] + [(t, "burst") for t in burst] +
                  [(t, "stall") for t in stall] + [(t, "garbage") for t in after])

failures = []
def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what)
    if not ok:
        failures.append(what)

for name in ("nav.in", "pps.in", "cam.fifo"):
    os.mkfifo(os.path.join(W, name))
for name in ("nav.out", "pps.out"):
    open(os.path.join(W, name), "w").close()
qmp_path = os.path.join(W, "qmp.sock")

# --- qemu --------------------------------------------------------------------------------------
qemu_cmd = ["qemu-system-aarch64", "-M", "virt", "-cpu", "cortex-a57", "-smp", a.smp, "-m", "512",
            "-nographic", "-no-reboot", "-nic", "none", "-kernel", a.kernel, "-initrd", a.initrd,
            "-append", "console=ttyAMA0 panic=-1 quiet rdinit=/init",
            "-qmp", "unix:%s,server=on,wait=off" % qmp_path,
            "-chardev", "pipe,id=nav,path=%s/nav" % W, "-device", "pci-serial,chardev=nav",
            "-chardev", "pipe,id=pps,path=%s/pps" % W, "-device", "pci-serial,chardev=pps"]
console = []          # (host mono ns, line)
events = {}
cond = threading.Condition()
t_qemu = mono()
qemu = subprocess.Popen(qemu_cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                        stderr=subprocess.STDOUT)

def read_console():
    with open(os.path.join(W, "console.log"), "wb") as log:
        for raw in qemu.stdout:
            log.write(raw); log.flush()
            line = raw.decode(errors="replace").rstrip("\r\n")
            with cond:
                console.append((mono(), line))
                for key in ("@@HIL ready", "@@HIL done", "@@HIL FAILED", "@@HIL boot"):
                    if line.startswith(key) and key not in events:
                        events[key] = mono()
                cond.notify_all()
threading.Thread(target=read_console, daemon=True).start()

def wait_event(key, timeout_s):
    end = time.monotonic() + timeout_s
    with cond:
        while key not in events and "@@HIL FAILED" not in events and qemu.poll() is None:
            left = end - time.monotonic()
            if left <= 0: break
            cond.wait(left)
        return events.get(key)

def finish(code):
    if qemu.poll() is None:
        qemu.kill()
    print("== HIL: %s" % ("PASSED" if code == 0 else "FAILED (%d checks)" % len(failures)))
    for f in failures:
        print("   failed: " + f)
    sys.exit(code)

if wait_event("@@HIL ready", 120) is None:
    print("".join(l + "\n" for _, l in console[-40:]))
    print("HIL: FAILED: the guest did not get georefd running")
    failures.append("guest boot / georefd start")
    finish(1)
boot_s = (events["@@HIL boot"] - t_qemu) / 1e9
ready_s = (events["@@HIL ready"] - t_qemu) / 1e9
print("== HIL: guest user space after %.2f s, georefd ready after %.2f s (host wall)" % (boot_s, ready_s))

# --- QMP ---------------------------------------------------------------------------------------
qmp = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
qmp.connect(qmp_path)
qf = qmp.makefile("rwb", buffering=0)
def qmp_cmd(cmd):
    qf.write((json.dumps({"execute": cmd}) + "\n").encode())
    while True:
        r = json.loads(qf.readline())
        if "return" in r or "error" in r:
            return r
json.loads(qf.readline())  # greeting
qmp_cmd("qmp_capabilities")

# --- the player --------------------------------------------------------------------------------
cam_lines = []
cam_fd = os.open(os.path.join(W, "cam.fifo"), os.O_RDWR)
def read_cam():
    buf = b""
    while True:
        chunk = os.read(cam_fd, 65536)
        if not chunk: return
        buf += chunk
        *lines, buf = buf.split(b"\n")
        cam_lines.extend(lines)
threading.Thread(target=read_cam, daemon=True).start()
player_cmd = [a.player, os.path.join(W, "sim/flight.grec"), "--fifo", os.path.join(W, "nav.in"),
              "--line-fifo", "0=" + os.path.join(W, "cam.fifo"),
              "--line-fifo", "1=" + os.path.join(W, "pps.in"),
              "--start-delay-ms", "500", "--drain-ms", "500", "--report", os.path.join(W, "play.json"),
              "--gap-at", str(GAP_AT), "--gap-for", str(GAP_FOR),
              "--garbage-at", str(GARBAGE_AT), "--garbage-bytes", str(GARBAGE_BYTES)]
player_log = open(os.path.join(W, "play.log"), "w")
player = subprocess.Popen(player_cmd, stdout=subprocess.PIPE, stderr=player_log, text=True)
player_out = []
m = None
for start_line in player.stdout:
    player_out.append(start_line)
    m = re.search(r"start_mono_ns=(\d+) t0_ns=(-?\d+) speed=", start_line)
    if m: break
if not m:
    print("HIL: FAILED: georef-play did not start: " + start_line); failures.append("player"); finish(1)
S = int(m.group(1))
threading.Thread(target=lambda: player_out.extend(player.stdout), daemon=True).start()

pulses = []  # (t, kind, host ns before the command, host ns after the reply)
for t, kind in schedule:
    target = S + int(round(t * 1e9))
    while True:
        now = mono()
        if now >= target: break
        time.sleep(min(0.05, (target - now) / 1e9))
    before = mono()
    r = qmp_cmd("system_powerdown")
    after_ns = mono()
    if "error" in r:
        failures.append("QMP system_powerdown: %s" % r)
    pulses.append((t, kind, before, after_ns))
player.wait()
player_log.close()
time.sleep(1.0)
qemu.stdin.write(b"stop\n"); qemu.stdin.flush()
if wait_event("@@HIL done", 90) is None:
    failures.append("the guest did not finish (no '@@HIL done')")
try:
    qemu.wait(timeout=20)
except subprocess.TimeoutExpired:
    qemu.kill()
time.sleep(0.2)

# --- what came back ----------------------------------------------------------------------------
sections, cur, info = {}, None, []
for _, line in console:
    if line.startswith("@@HIL begin "):
        cur = line[len("@@HIL begin "):]; sections[cur] = []; continue
    if line.startswith("@@HIL end "):
        cur = None; continue
    if cur is not None:
        sections[cur].append(line)
    elif line.startswith("@@HIL"):
        info.append(line)
for name, lines in sections.items():
    with open(os.path.join(W, "guest-" + name), "w") as f:
        f.write("\n".join(lines) + "\n")
print("== HIL: guest said")
for line in info:
    print("   " + line)
glog = "\n".join(sections.get("georefd.log", []))
print("== HIL: georefd's log (guest)")
for line in sections.get("georefd.log", []):
    print("   " + line[:400])

def read_csv(lines):
    lines = [l for l in lines if l and not l.startswith("#")]
    if not lines: return []
    names = lines[0].split(",")
    return [dict(zip(names, l.split(",") + [""] * (len(names) - len(l.split(","))))) for l in lines[1:]]
eo = read_csv(sections.get("eo.csv", []))
with open(os.path.join(W, "sim/truth.csv")) as f:
    truth = read_csv(f.read().splitlines())
report = json.load(open(os.path.join(W, "play.json")))

print("== HIL: checks")
# 1. The devices: libserialport on the 16550, libgpiod on the PL061.
fds = next((l for l in info if l.startswith("@@HIL fds")), "")
check("/dev/ttyS0" in fds, "georefd holds /dev/ttyS0 open (%s)" % fds[10:])
check("gpio" in fds, "georefd holds a GPIO line request (anon_inode:gpio-event)")
dbg = [l for l in info if l.startswith("@@HIL debugfs")]
check(any(re.search(r"gpio-\d+ \(.*\|(\S+).*\) in .*(hi|lo)", l) and "IRQ" in l for l in dbg) or
      any("gpio-3 " in l and "in" in l for l in dbg), "line 3 of the PL061 is requested (debugfs: %s)" % "; ".join(dbg))
check(re.search(r"receiver /dev/ttyS0", glog) is not None and "retrying" not in glog,
      "georefd started on /dev/ttyS0 without an open error (kind = serial: libserialport)")
started = next((l for l in sections.get("georefd.log", []) if "started" in l), "")
exit_line = next((l for l in info if l.startswith("@@HIL georefd exit")), "")
check(exit_line.endswith(" 0"), "georefd exited 0 on SIGTERM (%s)" % exit_line)

# 2. One EO record per QMP pulse.
check(len(eo) == len(pulses), "one EO record per QMP pulse: %d records for %d pulses" % (len(eo), len(pulses)))
sources = {r.get("source") for r in eo}
check(sources <= {"edge"}, "every EO record comes from a GPIO edge (source %s)" % sorted(sources))

# 3. Time: host CLOCK_MONOTONIC -> GPS from the played camera lines (edge k at host time h_k is
#    truth row k's pulse time): a straight line fit over the flight.
hs, gs = [], []
by_number = {int(r["number"]): r for r in truth}
for k, line in enumerate(cam_lines, start=1):
    parts = line.split()
    if len(parts) == 4 and k in by_number:
        hs.append(int(parts[3])); gs.append(float(by_number[k]["pulse_time_s"]))
n = len(hs)
h0 = hs[0]
mh = sum((h - h0) / 1e9 for h in hs) / n; mg = sum(gs) / n
sxx = sum(((h - h0) / 1e9 - mh) ** 2 for h in hs)
sxy = sum(((h - h0) / 1e9 - mh) * (g - mg) for h, g in zip(hs, gs))
slope = sxy / sxx
def host_to_gps(h):
    return mg + slope * ((h - h0) / 1e9 - mh)
resid = max(abs(host_to_gps(h) - g) for h, g in zip(hs, gs))
print("   host->GPS from %d played edges: slope %.9f, worst residual %.1f us" % (n, slope, resid * 1e6))

# Truth interpolation at a GPS time (mid-exposure).
tt = [float(r["mid_time_s"]) for r in truth]
def truth_at(t):
    i = bisect.bisect_left(tt, t)
    if i <= 0 or i >= len(tt): return None
    f = (t - tt[i - 1]) / (tt[i] - tt[i - 1])
    r0, r1 = truth[i - 1], truth[i]
    out = {}
    for k in ("lat_deg", "lon_deg", "h_m", "roll_deg", "pitch_deg", "heading_deg"):
        a0, a1 = float(r0[k]), float(r1[k])
        if k == "heading_deg":
            d = (a1 - a0 + 180.0) % 360.0 - 180.0
            out[k] = a0 + f * d
        else:
            out[k] = a0 + f * (a1 - a0)
    return out

R = 6378137.0
worst_pos = worst_att = 0.0
offsets = []
posed = 0
compared = 0
rows = []
for i, (t, kind, before, after_ns) in enumerate(pulses):
    if i >= len(eo): break
    r = eo[i]
    expect = host_to_gps((before + after_ns) // 2)
    off = float(r["pulse_time_s"]) - expect if r.get("pulse_time_s") else float("nan")
    offsets.append(off)
    flags = r.get("flags", "")
    rows.append((t, kind, off, flags, r.get("clock_status", "")))
    if not r.get("lat_deg"):
        continue
    posed += 1
    tr = truth_at(float(r["time_s"]))
    if tr is None:
        continue
    dn = math.radians(float(r["lat_deg"]) - tr["lat_deg"]) * R
    de = math.radians(float(r["lon_deg"]) - tr["lon_deg"]) * R * math.cos(math.radians(tr["lat_deg"]))
    dh = float(r["h_m"]) - tr["h_m"]
    pos = math.sqrt(dn * dn + de * de + dh * dh)
    att = max(abs(float(r["roll_deg"]) - tr["roll_deg"]), abs(float(r["pitch_deg"]) - tr["pitch_deg"]),
              abs((float(r["heading_deg"]) - tr["heading_deg"] + 180) % 360 - 180)) * 400.0 / 360.0 * 1000.0
    if "gap" in flags or "no-pose" in flags:
        continue
    worst_pos = max(worst_pos, pos); worst_att = max(worst_att, att); compared += 1

print("   pulse  t(s)   kind     EO-time - QMP-time   clock     flags")
for t, kind, off, flags, clk in rows:
    print("   %6.2f        %-8s %+9.3f ms          %-9s %s" % (t, kind, off * 1e3, clk, flags))
good = [o for o in offsets if not math.isnan(o)]
if good:
    mean = sum(good) / len(good)
    print("   event time (guest EO) minus QMP send time (host, mapped): min %+.3f mean %+.3f max %+.3f ms"
          % (min(good) * 1e3, mean * 1e3, max(good) * 1e3))
    check(max(abs(o) for o in good) < 0.050, "every EO event time within 50 ms of its QMP pulse")
in_stall = sum(1 for t, kind, _, _ in pulses if kind == "stall" and GAP_AT < t < GAP_AT + GAP_FOR)
check(compared >= len(pulses) - in_stall - 3, "EO records compared with the truth: %d (%d in the stall)" % (compared, in_stall))
check(posed >= len(pulses) - in_stall - 3, "EO records with a pose: %d of %d" % (posed, len(pulses)))
check(worst_pos < 0.10, "EO position = truth interpolated at the EO's own time (%d records): worst %.6f m (< 0.10 m)" % (compared, worst_pos))
check(worst_att < 5.0, "EO attitude = truth interpolated at the EO's own time: worst %.4f mgon (< 5 mgon)" % worst_att)

# 4. Faults, as on the host.
def status_number(key):
    ms = re.findall(r"(\d+) " + re.escape(key), glog)
    return int(ms[-1]) if ms else -1
for t, kind, off, flags, clk in rows:
    if kind == "stall" and GAP_AT < t < GAP_AT + GAP_FOR:
        check("gap" in flags or "no-pose" in flags, "pulse at %.1f s inside the UART stall is flagged (%s)" % (t, flags))
    elif t > 17.0 and kind in ("normal", "burst", "garbage") or (kind == "stall" and t > GAP_AT + GAP_FOR):
        # As on the host no gap, no-pose, forced or queue flag; the clock flags are reported but
        # allowed: the PPS is stamped in user space after an emulated UART (ms of jitter under TCG),
        # so the clock model locks late or drops to coarse/holdover (docs/hil.md).
        other = [f for f in flags.split("|") if f and f not in ("clock-coarse", "clock-holdover")]
        check(not other, "pulse at %.2f s (%s): no fault flags (flags: %s, clock %s)" % (t, kind, flags or "none", clk))
check(status_number("bytes skipped") >= GARBAGE_BYTES, "the garbage was skipped: %d bytes skipped (>= %d)"
      % (status_number("bytes skipped"), GARBAGE_BYTES))
check(report["injected"]["garbage"]["bytes"] == GARBAGE_BYTES, "the player injected %d garbage bytes" % GARBAGE_BYTES)
port = re.findall(r"; port (\w+), (\d+) bytes", glog)
delivered = report["bytes_written"]
check(port and int(port[-1][1]) == delivered,
      "every byte written reached the decoders through the UART: guest %s, host %d" % (port[-1][1] if port else "?", delivered))
check(status_number("PPS") > 30, "PPS pulses through the relay: %d" % status_number("PPS"))
ce = re.findall(r"camera edges (\d+)", glog)
check(ce and int(ce[-1]) == len(pulses), "camera edges counted by georefd: %s" % (ce[-1] if ce else "?"))
inside = sum(1 for t, kind in schedule if kind == "stall" and GAP_AT < t < GAP_AT + GAP_FOR)
overflowed = sum(1 for row in rows if "queue-overflow" in row[3])
check(overflowed >= inside - QUEUE,
      "queue beyond capacity: %d pulses waited in the stall, %d resolved early flagged queue-overflow (>= %d)"
      % (inside, overflowed, inside - QUEUE))
drops = re.findall(r"drops: queue (\d+),", glog)
check(drops and int(drops[-1]) == overflowed,
      "georefd's queue drop counter equals the flagged records: %s" % (drops[-1] if drops else "?"))

# 5. CPU.
ups = re.findall(r"up ([\d.]+) s;.*?cpu ([\d.]+) s \(([\d.]+) % of a core", glog)
if ups:
    up, cpu, pct = (float(x) for x in ups[-1])
    print("== HIL: guest CPU: %.3f s in %.1f s up = %.2f ms of guest CPU per second of flight (%.3f %% of a core)"
          % (cpu, up, 1000 * cpu / up, pct))
check(bool(ups), "the status line reports the CPU time")
summary = {"boot_s": boot_s, "ready_s": ready_s, "pulses": len(pulses), "eo": len(eo), "posed": posed,
           "worst_position_m": worst_pos, "worst_attitude_mgon": worst_att,
           "event_offset_ms": [min(good) * 1e3, sum(good) / len(good) * 1e3, max(good) * 1e3] if good else None,
           "cpu": ups[-1] if ups else None, "failures": failures}
json.dump(summary, open(os.path.join(W, "summary.json"), "w"), indent=1)
finish(0 if not failures else 1)
