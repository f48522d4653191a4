#!/usr/bin/env python3
"""Mutation testing: does the suite notice a one-line fault?

Each entry of tests/mutation/mutations.toml names a file, an exact text that occurs once in it, its
replacement (the fault), the test programs to build and a ctest regular expression. For each, the
script builds the committed tree (HEAD, extracted into a scratch folder: the working tree is
never touched), applies the fault, rebuilds the named targets and runs the tests: a failure is
"caught", a pass "survived" (unless the entry says why it is equivalent), a build error
"stillborn" (the fault does not compile: not counted). docs/mutation-testing.md describes the list and the last results.

Usage:
  scripts/mutate.py                       # every mutation, report and score
  scripts/mutate.py --only ID [--only ID] # some of them
  scripts/mutate.py --check               # only that every `find` occurs exactly once (fast)
  scripts/mutate.py --min-score 90        # exit 1 below this share caught (of the non-equivalent)
"""

import argparse
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIST = ROOT / "tests" / "mutation" / "mutations.toml"


def load(path):
    with open(path, "rb") as f:
        data = tomllib.load(f)
    mutations = data.get("mutation", [])
    sets = data.get("sets", {})
    seen = set()
    for i, m in enumerate(mutations):
        if "set" in m:  # the targets and tests of a named set, unless the entry gives its own
            if m["set"] not in sets:
                sys.exit(f"{path}: mutation {m.get('id', i + 1)}: no set '{m['set']}'")
            for key, value in sets[m["set"]].items():
                m.setdefault(key, value)
        for key in ("id", "file", "find", "replace", "targets", "tests"):
            if key not in m:
                sys.exit(f"{path}: mutation {i + 1}: missing key '{key}'")
        if m["id"] in seen:
            sys.exit(f"{path}: mutation {m['id']}: id used twice")
        seen.add(m["id"])
        if m["find"] == m["replace"]:
            sys.exit(f"{path}: mutation {m['id']}: replace equals find")
    return mutations


def check(mutations, root):
    bad = 0
    for m in mutations:
        path = root / m["file"]
        if not path.is_file():
            print(f"{LIST}: {m['id']}: {m['file']}: no such file")
            bad += 1
            continue
        n = path.read_text().count(m["find"])
        if n != 1:
            print(f"{LIST}: {m['id']}: {m['file']}: 'find' occurs {n} times, expected once")
            bad += 1
    return bad


def export_head(into):
    """The committed tree (HEAD), extracted afresh into `into`: what is tested is what landed,
    not whatever the working tree holds at the moment."""
    if into.exists():
        shutil.rmtree(into)
    into.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "HEAD"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)


def sync_tree(source, scratch):
    """Copies `source` to `scratch`, rewriting only files that differ (so that the scratch
    build stays incremental) and removing files that are gone."""
    wanted = set()
    for src in source.rglob("*"):
        if not src.is_file():
            continue
        rel = src.relative_to(source)
        wanted.add(rel)
        dst = scratch / rel
        if dst.is_file() and dst.stat().st_size == src.stat().st_size and \
                dst.read_bytes() == src.read_bytes():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    for dst in list(scratch.rglob("*")):
        if dst.is_file() and dst.relative_to(scratch) not in wanted:
            dst.unlink()


def run(cmd, log, cwd, timeout_s):
    with open(log, "ab") as f:
        f.write(("\n$ " + " ".join(cmd) + "\n").encode())
        f.flush()
        try:
            return subprocess.run(cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT,
                                  timeout=timeout_s).returncode
        except subprocess.TimeoutExpired:
            f.write(b"\n(timed out)\n")
            return 124


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--list", type=Path, default=LIST)
    ap.add_argument("--only", action="append", default=[])
    ap.add_argument("--check", action="store_true", help="only check that the list applies")
    ap.add_argument("--scratch", type=Path, default=ROOT / "build" / "mutation")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--min-score", type=float, default=None)
    args = ap.parse_args()

    mutations = load(args.list)
    if args.only:
        unknown = set(args.only) - {m["id"] for m in mutations}
        if unknown:
            sys.exit(f"{args.list}: no mutation {', '.join(sorted(unknown))}")
        mutations = [m for m in mutations if m["id"] in args.only]
    if check(mutations, ROOT):
        return 1
    if args.check:
        print(f"{len(mutations)} mutations apply (each 'find' occurs once)")
        return 0

    src = args.scratch / "src"
    build = args.scratch / "build"
    log = args.scratch / "mutate.log"
    src.mkdir(parents=True, exist_ok=True)
    log.write_text("")
    export_head(args.scratch / "head")
    sync_tree(args.scratch / "head", src)
    mutations_root = args.scratch / "head"
    if check(mutations, mutations_root):  # the list against HEAD too
        return 1
    env_note = "CCACHE_DIR" in os.environ
    print(f"scratch tree {src} (log {log}){'' if env_note else '; no CCACHE_DIR set'}")
    configure = ["cmake", "--preset", "debug", "-B", str(build)]
    if run(configure, log, src, 600) != 0:
        sys.exit(f"configure failed: see {log}")
    all_targets = sorted({t for m in mutations for t in m["targets"]})
    print(f"building the unmutated targets ({len(all_targets)})", flush=True)
    if run(["cmake", "--build", str(build), "-j", str(args.jobs), "--target", *all_targets],
           log, src, 3600) != 0:
        sys.exit(f"the unmutated build failed: see {log}")

    results = []
    for m in mutations:
        path = src / m["file"]
        original = path.read_text()
        t0 = time.monotonic()
        try:
            path.write_text(original.replace(m["find"], m["replace"], 1))
            built = run(["cmake", "--build", str(build), "-j", str(args.jobs), "--target",
                         *m["targets"]], log, src, 1800)
            if built != 0:
                outcome = "stillborn"
            else:
                tested = run(["ctest", "--test-dir", str(build), "-R", m["tests"], "-j",
                              str(args.jobs), "--timeout", str(m.get("timeout_s", 300)),
                              "--no-tests=error"], log, src, 3600)
                outcome = "caught" if tested != 0 else (
                    "equivalent" if m.get("equivalent") else "survived")
        finally:
            path.write_text(original)
            # The restored file must rebuild to the unmutated objects before the next mutation.
            os.utime(path, None)
        seconds = time.monotonic() - t0
        results.append((m, outcome, seconds))
        print(f"{outcome:10s} {seconds:6.1f} s  {m['id']}  ({m['file']})", flush=True)

    counted = [r for r in results if r[1] in ("caught", "survived")]
    caught = sum(1 for r in counted if r[1] == "caught")
    print()
    print(f"{len(results)} mutations: {caught} caught, "
          f"{sum(1 for r in results if r[1] == 'survived')} survived, "
          f"{sum(1 for r in results if r[1] == 'equivalent')} equivalent, "
          f"{sum(1 for r in results if r[1] == 'stillborn')} stillborn")
    score = 100.0 * caught / len(counted) if counted else 100.0
    print(f"score: {score:.1f} % caught of {len(counted)} (equivalent and stillborn not counted)")
    for m, outcome, _ in results:
        if outcome == "survived":
            print(f"  survived: {m['id']}: {m.get('why', '')}")
        if outcome == "equivalent":
            print(f"  equivalent: {m['id']}: {m['equivalent']}")
    if args.min_score is not None and score < args.min_score:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
