#!/bin/bash
# End-to-end test of `georef experiment` (docs/experiment.md) on the simulated pavia block with a
# two-step-only plan: the outputs (table.md, table.csv, report.html, plan.toml, each run's
# calibration.json), the whole-block row equal to `georef calibrate`'s calibration.json, and the
# errors (bad plan and bad selection: one line, exit 2, nothing written; a method that fails:
# exit 1, the table still written).
# Usage: check_experiment.sh GEOREF WORKDIR
set -u
G=$1; W=$2
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$W"; mkdir -p "$W"
"$G" simulate --preset pavia --out "$W/sim" --nav-correlation-s 0.001 > /dev/null || fail simulate

cat > "$W/plan.toml" <<'PLAN'
title = "two-step on pavia"
methods = ["two-step"]

[[run]]
name = "whole block, 35 GCP"

[[run]]
name = "2 strips, 4 GCP"
strips = [3, 4]
control = 4
PLAN
"$G" experiment "$W/sim" --plan "$W/plan.toml" --out "$W/exp" > "$W/exp.log" 2>&1 \
  || { cat "$W/exp.log"; fail "experiment"; }
for f in table.md table.csv report.html plan.toml \
         runs/01-whole-block-35-gcp/two-step/calibration.json \
         runs/02-2-strips-4-gcp/two-step/calibration.json \
         runs/02-2-strips-4-gcp/two-step/checkpoints.csv \
         runs/02-2-strips-4-gcp/two-step/summary.json; do
  [ -s "$W/exp/$f" ] || fail "no $f"
done
cmp -s "$W/plan.toml" "$W/exp/plan.toml" || fail "plan.toml is not the plan"
grep -q "^run 1/2 'whole block, 35 GCP': 144 images, 35 control points" "$W/exp.log" || fail "progress"
grep -q "^| whole block, 35 GCP | two-step | 144 | 35 |" "$W/exp/table.md" || fail "table.md row 1"
grep -q "^| 2 strips, 4 GCP | two-step | 24 | 4 |" "$W/exp/table.md" || fail "table.md row 2"
[ "$(grep -c '' "$W/exp/table.csv")" -eq 3 ] || fail "table.csv: not a header and 2 rows"
[ "$(grep -o '<tr class="row">' "$W/exp/report.html" | wc -l)" -eq 2 ] || fail "report.html rows"
[ "$(grep -o '<svg id="block-' "$W/exp/report.html" | wc -l)" -eq 2 ] || fail "report.html plots"
if grep -E "<script|https?://[^\"]*\.(js|css)" "$W/exp/report.html"; then fail "report not self-contained"; fi

# The whole-block row is `georef calibrate`'s two-step: the same calibration.json.
"$G" calibrate "$W/sim" --out "$W/cal" -q > /dev/null 2>&1 || fail calibrate
cmp "$W/cal/calibration.json" "$W/exp/runs/01-whole-block-35-gcp/two-step/calibration.json" \
  || fail "experiment and calibrate calibration.json differ"
lever_cal=$(tr -d '\n ' < "$W/cal/calibration.json" | sed -E 's/.*"lever_arm_m":\[([^]]*)\].*/\1/')
csv_lever=$(sed -n 2p "$W/exp/table.csv" | python3 -c 'import csv,sys; r=next(csv.reader(sys.stdin)); print(",".join(r[21:24]))')
python3 -c "import sys; a=[float(x) for x in '$lever_cal'.split(',')]; b=[float(x) for x in '$csv_lever'.split(',')]; sys.exit(0 if a==b else 1)" \
  || fail "table.csv lever arm $csv_lever != calibrate's $lever_cal"

# --quiet: no progress lines, the table still printed.
"$G" experiment "$W/sim" --plan "$W/plan.toml" --out "$W/exp" --force -q > "$W/quiet.log" 2>&1 || fail "quiet run"
if grep -q "^run 1/2" "$W/quiet.log"; then fail "--quiet printed progress"; fi
grep -q "^| whole block, 35 GCP | two-step" "$W/quiet.log" || fail "--quiet: no table"
# An existing non-empty --out without --force: exit 1, one line.
"$G" experiment "$W/sim" --plan "$W/plan.toml" --out "$W/exp" -q > /dev/null 2> "$W/exists.err"
[ $? -eq 1 ] || fail "existing out: exit"
[ "$(wc -l < "$W/exists.err")" -eq 1 ] || fail "existing out: not one line"

# Bad plans and selections: one line with FILE:LINE:COLUMN, exit 2, nothing written.
bad() {  # name, expected message part, plan text
  local name=$1 expect=$2
  printf '%s\n' "$3" > "$W/$name.toml"
  "$G" experiment "$W/sim" --plan "$W/$name.toml" --out "$W/$name-out" -q > "$W/$name.out" 2> "$W/$name.err"
  local rc=$?
  [ $rc -eq 2 ] || { cat "$W/$name.err"; fail "$name: exit $rc"; }
  [ "$(wc -l < "$W/$name.err")" -eq 1 ] || { cat "$W/$name.err"; fail "$name: not one line"; }
  grep -qF -- "$expect" "$W/$name.err" || { cat "$W/$name.err"; fail "$name: message"; }
  [ ! -e "$W/$name-out" ] || fail "$name: wrote output"
  echo "$name: $(cat "$W/$name.err")"
}
bad syntax "$W/syntax.toml:2:" $'[[run]]\nname = "x'
bad unknown_method "$W/unknown_method.toml:3:12: run 'x': methods: unknown method 'three-step'; expected one of at, two-step" \
  $'[[run]]\nname = "x"\nmethods = ["three-step"]'
bad unknown_strip "$W/unknown_strip.toml:3:10: run 'x': strips: strip 12 is not in nav.csv" \
  $'[[run]]\nname = "x"\nstrips = [3, 12]\nmethods = ["two-step"]'
bad unknown_point "$W/unknown_point.toml:3:11: run 'x': control: point 'Z1' is not in ground_points.csv" \
  $'[[run]]\nname = "x"\ncontrol = ["A0001", "Z1"]\nmethods = ["two-step"]'
"$G" experiment "$W/sim" -q 2> "$W/noplan.err"; [ $? -eq 2 ] || fail "no --plan: exit"
"$G" experiment "$W/sim" --plan "$W/none.toml" -q 2> "$W/none.err"; [ $? -eq 2 ] || fail "missing plan: exit"
grep -qF "$W/none.toml: cannot open for reading" "$W/none.err" || fail "missing plan: message"

# A method that fails (one strip with one control point: the AT has no datum): exit 1, one line
# naming the count, the table written with the failure.
printf '[[run]]\nname = "1 strip, 1 GCP"\nstrips = [5]\ncontrol = 1\nmethods = ["two-step"]\n' > "$W/fails.toml"
"$G" experiment "$W/sim" --plan "$W/fails.toml" --out "$W/fails" -q > /dev/null 2> "$W/fails.err"
[ $? -eq 1 ] || fail "failing method: exit"
[ "$(wc -l < "$W/fails.err")" -eq 1 ] || fail "failing method: not one line"
grep -q "1 of 1 method runs failed" "$W/fails.err" || fail "failing method: message"
grep -q "^| 1 strip, 1 GCP | two-step |  |  | failed |" "$W/fails/table.md" || fail "failing method: table"
echo "experiment cli OK"
