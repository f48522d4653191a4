#!/usr/bin/env python3
"""Whole-process cost of `georef decode` with its records printed, next to gpsd's gpsdecode.

NMEA and UBX: `gpsdecode -j` (Debian's gpsd-clients) against `georef decode -f jsonl`, the same
input in the same run. NovAtel and Applanix (which gpsd does not read): MB/s of `georef decode`
writing CSV, its default. Every capture of ../shared/fixtures is repeated to --size-mb (a pcap's
packet records and a pcapng's sections repeated, so the file stays a valid capture); runs are
interleaved (gpsdecode, georef, gpsdecode, georef, ...) so that a busy neighbour on a shared
machine slows both alike. Wall time from time.perf_counter, CPU time (user + system) from the
child's rusage (os.wait4). Outputs go to /dev/null: the cost measured is decoding and
formatting and the write() calls of each program, not a disk. `--counters-only` runs give the
decoding alone, so that the formatting's cost per record can be told apart; `--baseline` runs a
second georef (e.g. an older build) in the same interleaving for a before/after.

Usage: scripts/bench-decode.py [--georef PATH] [--baseline PATH] [--runs 5] [--size-mb 100]
"""

import argparse
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (fixture, georef --protocol); gpsdecode is given the NMEA and UBX ones.
GPSD_CASES = [
    ("nmea/gpsd_rst39.log", "nmea"),
    ("nmea/gpsd_skytraq-PX1172RH_DS.log", "nmea"),
    ("nmea/gpsd_nmea-fuzzy-cases.log", "nmea"),
    ("ublox/gpsd_ublox-neo-m8l.log", "ublox"),
    ("ublox/gpsd_ublox-neo-m8u-hnr.log", "ublox"),
    ("ublox/pyubx2_pygpsdata-SF-calibration.log", "ublox"),
]
CSV_CASES = [
    ("novatel/oem7_ins1.gps", "novatel"),
    ("novatel/oem7_ins2.gps", "novatel"),
    ("novatel/oem7_bestpos.gps", "novatel"),
    ("novatel/swri_corrimudata.pcapng", "novatel"),
    ("applanix/clearpath_basic_data_smoke.udp5600.bin", "applanix"),
    ("applanix/clearpath_basic_data_smoke.pcap", "applanix"),
]


def repeated(data, name, size):
    """`data` repeated to at least `size` bytes, still a valid capture file."""
    if name.endswith(".pcap"):
        header, records = data[:24], data[24:]
        count = max(1, -(-(size - 24) // len(records)))
        return header + records * count
    # Raw streams and pcapng (a file of several sections is valid pcapng) repeat as they are.
    return data * max(1, -(-size // len(data)))


def run(command, stdin_path=None):
    """(wall s, CPU s) of one run of `command`, stdout to /dev/null; exits on failure."""
    with open(os.devnull, "wb") as null, open(stdin_path or os.devnull, "rb") as stdin:
        start = time.perf_counter()
        child = subprocess.Popen(command, stdin=stdin, stdout=null, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        sys.exit(f"bench-decode: {' '.join(command)}: exit {child.returncode}")
    return wall, usage.ru_utime + usage.ru_stime


def output_lines(command, stdin_path=None):
    """Lines and bytes the command writes (one run, also warming the page cache)."""
    lines = size = 0
    with open(stdin_path or os.devnull, "rb") as stdin:
        child = subprocess.Popen(command, stdin=stdin, stdout=subprocess.PIPE,
                                 stderr=subprocess.DEVNULL)
        while block := child.stdout.read(1 << 20):  # counted as it comes: outputs of 100s of MB
            lines += block.count(b"\n")
            size += len(block)
        if child.wait() != 0:
            sys.exit(f"bench-decode: {' '.join(command)}: exit {child.returncode}")
    return lines, size


def summary(values):
    return statistics.median(values), min(values), max(values)


def fmt_range(values, scale=1.0, digits=2):
    med, lo, hi = summary([v * scale for v in values])
    return f"{med:.{digits}f} [{lo:.{digits}f}-{hi:.{digits}f}]"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--georef", default=os.path.join(REPO, "build/release/tools/georef"))
    parser.add_argument("--baseline", help="a second georef run in the same interleaving")
    parser.add_argument("--gpsdecode", default=shutil.which("gpsdecode"))
    parser.add_argument("--fixtures", default=os.environ.get(
        "GEOREF_FIXTURES", os.path.join(os.path.dirname(REPO), "shared/fixtures")))
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--size-mb", type=float, default=100.0)
    parser.add_argument("--only", help="run only the fixtures whose name contains this")
    args = parser.parse_args()
    if not os.access(args.georef, os.X_OK):
        sys.exit(f"bench-decode: {args.georef}: not an executable (build it, or --georef)")
    if not args.gpsdecode:
        sys.exit("bench-decode: gpsdecode not found (apt-get install gpsd-clients)")
    size = int(args.size_mb * 1e6)
    programs = [("georef", args.georef)] + ([("baseline", args.baseline)] if args.baseline else [])
    print(f"georef: {args.georef}" + (f"\nbaseline: {args.baseline}" if args.baseline else ""))
    print(f"gpsdecode: {args.gpsdecode}; {args.runs} interleaved runs, inputs >= {args.size_mb:g} MB,"
          " stdout to /dev/null; times: median [min-max]\n")

    with tempfile.TemporaryDirectory(prefix="bench-decode-") as tmp:
        for fixture, protocol in GPSD_CASES + CSV_CASES:
            if args.only and args.only not in fixture:
                continue
            source = os.path.join(args.fixtures, fixture)
            if not os.path.isfile(source):
                print(f"{fixture}: missing, skipped")
                continue
            with open(source, "rb") as f:
                big = repeated(f.read(), fixture, size)
            path = os.path.join(tmp, os.path.basename(fixture))
            with open(path, "wb") as f:
                f.write(big)
            megabytes = len(big) / 1e6
            gpsd = (fixture, protocol) in GPSD_CASES
            fmt = "jsonl" if gpsd else "csv"
            commands = {name: [exe, "decode", path, "--protocol", protocol, "-f", fmt]
                        for name, exe in programs}
            commands["decode only"] = [args.georef, "decode", path, "--protocol", protocol,
                                       "--counters-only"]
            if gpsd:
                commands["gpsdecode"] = [args.gpsdecode, "-j"]
            stdin = {"gpsdecode": path}

            records, out_bytes = output_lines(commands["georef"])
            records -= 0 if gpsd else 1  # the CSV header
            print(f"== {fixture}: {megabytes:.1f} MB, --protocol {protocol}, georef -f {fmt}: "
                  f"{records} records, {out_bytes / 1e6:.1f} MB out")
            if gpsd:
                lines, gpsd_bytes = output_lines(commands["gpsdecode"], path)
                print(f"   gpsdecode -j: {lines} JSON lines, {gpsd_bytes / 1e6:.1f} MB out")
            order = (["gpsdecode"] if gpsd else []) + [name for name, _ in programs] + ["decode only"]
            times = {name: [] for name in order}
            for r in range(args.runs):
                for name in order:
                    times[name].append(run(commands[name], stdin.get(name)))
                row = f"   run {r + 1}: " + ", ".join(
                    f"{name} {times[name][-1][0]:.3f} s wall {times[name][-1][1]:.3f} s CPU"
                    for name in order)
                if gpsd:
                    g, o = times["gpsdecode"][-1], times["georef"][-1]
                    row += f"; ratio {g[0] / o[0]:.1f}x wall, {g[1] / o[1]:.1f}x CPU"
                print(row, flush=True)
            for name in order:
                walls = [w for w, _ in times[name]]
                cpus = [c for _, c in times[name]]
                line = (f"   {name:12} wall {fmt_range(walls, digits=3)} s, CPU "
                        f"{fmt_range(cpus, digits=3)} s, {megabytes / statistics.median(walls):.0f}"
                        f" MB/s wall, {megabytes / statistics.median(cpus):.0f} MB/s CPU")
                if name != "gpsdecode" and records > 0:
                    line += f", {statistics.median(cpus) / records * 1e9:.0f} ns CPU/record"
                print(line)
            if records > 0:
                decode_only = statistics.median(c for _, c in times["decode only"])
                for name, _ in programs:
                    cpu = statistics.median(c for _, c in times[name])
                    print(f"   {name}: formatting and writing {(cpu - decode_only) / records * 1e9:.0f}"
                          " ns CPU/record above --counters-only")
            if gpsd:
                for kind, i in (("wall", 0), ("CPU", 1)):
                    ratios = [g[i] / o[i] for g, o in zip(times["gpsdecode"], times["georef"])]
                    print(f"   gpsdecode / georef ({kind}): {fmt_range(ratios, digits=1)}x")
            os.remove(path)
            print()


if __name__ == "__main__":
    main()
