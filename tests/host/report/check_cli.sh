#!/bin/bash
# End-to-end test of `georef at`, `georef calibrate`, `georef evaluate` and report.html.
# Usage: check_cli.sh GEOREF WORKDIR [report]
#  - without "report": bad inputs (unknown image in image_points.csv, duplicate ground point,
#    missing column, too little control) give a one-line error, exit 1 and write nothing; a good
#    run writes its files.
#  - with "report": renders the calibrate report in Debian's chromium (headless) and checks the
#    page; exit 77 (ctest SKIP_RETURN_CODE) when chromium is not installed.
set -u
G=$1; W=$2; MODE=${3:-cli}
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$W"; mkdir -p "$W"
"$G" simulate --preset pavia --out "$W/sim" --nav-correlation-s 0.001 > /dev/null || fail simulate

if [ "$MODE" = report ]; then
  CHROME=$(command -v chromium || command -v chromium-browser || true)
  if [ -z "$CHROME" ]; then echo "SKIPPED: chromium is not installed (apt-get install chromium)"; exit 77; fi
  "$G" calibrate "$W/sim" --out "$W/cal" -q > "$W/cal.log" 2>&1 || { cat "$W/cal.log"; fail calibrate; }
  "$CHROME" --headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 \
      --dump-dom "file://$W/cal/report.html" > "$W/dom.html" 2> "$W/chrome.err" || fail "chromium exit $?"
  grep -q "<title>georef calibrate: two-step of $W/sim</title>" "$W/dom.html" || fail "title"
  # Browser errors: console messages, uncaught exceptions, failed loads.
  if grep -E "CONSOLE|Uncaught|net::ERR|Failed to load" "$W/chrome.err"; then fail "browser reported errors"; fi
  # The calibration table's numbers, as calibration.json has them.
  for key in boresight_opk_deg lever_arm_m; do
    dec=6; [ $key = lever_arm_m ] && dec=4
    vals=$(tr -d '\n ' < "$W/cal/calibration.json" | sed -E "s/.*\"$key\":\[([^]]*)\].*/\1/" | tr ',' ' ')
    for v in $vals; do
      f=$(printf "%.${dec}f" "$v")
      grep -q "<td>$f</td>" "$W/dom.html" || fail "calibration value $f ($key) not in the page"
    done
  done
  images=$(($(grep -vc '^#' "$W/sim/nav.csv") - 1))
  control=$(grep -c ',control,' "$W/sim/ground_points.csv")
  check=$(grep -c ',check,' "$W/sim/ground_points.csv")
  checkpoints=$(($(grep -vc '^#' "$W/cal/checkpoints.csv") - 1))
  count() { grep -o "$1" "$W/dom.html" | wc -l; }
  [ "$(count '<circle class="image"')" -eq "$images" ] || fail "image markers $(count '<circle class="image"') != $images"
  [ "$(count '<rect class="control"')" -eq "$control" ] || fail "control markers != $control"
  [ "$(count '<circle class="check"')" -eq "$check" ] || fail "check markers != $check"
  [ "$(count '<line class="residual"')" -eq "$checkpoints" ] || fail "residual vectors != $checkpoints"
  [ "$(count '<circle class="discrepancy"')" -eq $((6 * images)) ] || fail "discrepancy markers"
  grep -q "<svg" "$W/dom.html" || fail "no svg"
  if grep -E "<script|https?://[^\"]*\.(js|css)" "$W/cal/report.html"; then fail "report not self-contained"; fi
  echo "report OK: $images images, $control control, $check check points, $checkpoints residuals"
  exit 0
fi

# A good run.
"$G" at "$W/sim" --out "$W/at" -q > "$W/at.log" 2>&1 || { cat "$W/at.log"; fail "at"; }
for f in eo.csv checkpoints.csv summary.json; do [ -s "$W/at/$f" ] || fail "at: no $f"; done
grep -q "converged" "$W/at.log" || fail "at: no stop reason"
"$G" calibrate "$W/sim" --out "$W/cal" -q > /dev/null 2>&1 || fail calibrate
"$G" evaluate "$W/sim" --calibration "$W/cal/calibration.json" --out "$W/ev" > "$W/ev.log" 2>&1 || fail evaluate
grep -q "^all " "$W/ev.log" || fail "evaluate: no table"
for f in eo.csv checkpoints.csv summary.json report.html; do [ -s "$W/ev/$f" ] || fail "evaluate: no $f"; done

# The other methods: each writes its calibration.json with its method name and its sigmas.
for m in one-step one-step-corr two-step-corr; do
  "$G" calibrate "$W/sim" --method $m --out "$W/cal-$m" -q > "$W/cal-$m.log" 2>&1 || { cat "$W/cal-$m.log"; fail "calibrate $m"; }
  grep -q "\"method\": \"$m\"" "$W/cal-$m/calibration.json" || fail "$m: method not in calibration.json"
  grep -q "boresight_sigma_mgon" "$W/cal-$m/calibration.json" || fail "$m: no sigmas"
done
"$G" calibrate "$W/sim" --method one-step --sync-offset --lever-prior-m -0.187,-0.05,0.275 \
    --out "$W/cal-sync" -q > "$W/cal-sync.log" 2>&1 || { cat "$W/cal-sync.log"; fail "calibrate --sync-offset"; }
grep -q '"sync_offset"' "$W/cal-sync/calibration.json" || fail "no sync_offset in calibration.json"
# --no-eo-sigmas: the same calibration and sigmas (solves instead of the selected inversion; 1e-6
# relative covers the file's digits), eo.csv without sigmas.
"$G" calibrate "$W/sim" --method one-step --no-eo-sigmas --out "$W/cal-light" -q > "$W/cal-light.log" 2>&1 \
    || { cat "$W/cal-light.log"; fail "calibrate --no-eo-sigmas"; }
python3 - "$W/cal-one-step/calibration.json" "$W/cal-light/calibration.json" <<'PY' || fail "--no-eo-sigmas: calibration differs"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
for k in ("boresight_opk_deg", "boresight_sigma_mgon", "lever_arm_m", "lever_arm_sigma_m"):
    for x, y in zip(a[k], b[k]):
        assert abs(x - y) <= 1e-6 * max(1.0, abs(x)), (k, x, y)
PY
"$G" calibrate "$W/sim" --method two-step --no-eo-sigmas -q --out "$W/x" 2> /dev/null
[ $? -eq 2 ] && [ ! -e "$W/x" ] || fail "--no-eo-sigmas with two-step: not a usage error"
"$G" calibrate "$W/sim" --method two-step --sync-offset -q --out "$W/x" 2> "$W/usage2.err"
[ $? -eq 2 ] && [ "$(wc -l < "$W/usage2.err")" -eq 1 ] && [ ! -e "$W/x" ] || fail "--sync-offset with two-step: not a usage error"
"$G" calibrate "$W/sim" --method bogus -q --out "$W/x" 2> /dev/null; [ $? -eq 2 ] || fail "bad --method: exit"

# Data snooping on a block with 1 % blunders: the result files plus rejected.csv and
# untestable.csv, one progress line per test round, a summary line; a bad critical value is usage.
"$G" simulate --preset pavia --out "$W/blunders" --nav-correlation-s 0.001 --blunders 0.01 \
    > /dev/null || fail "simulate --blunders"
# (--no-screening: the robust first pass would take most of them out before the snooping.)
"$G" at "$W/blunders" --snoop --no-screening --out "$W/snoop" > "$W/snoop.log" 2>&1 || { cat "$W/snoop.log"; fail "at --snoop"; }
for f in eo.csv checkpoints.csv summary.json rejected.csv untestable.csv; do
  [ -s "$W/snoop/$f" ] || fail "at --snoop: no $f"
done
head -1 "$W/snoop/rejected.csv" | grep -q '^iteration,kind,image,point,component,w,redundancy,' \
    || fail "at --snoop: rejected.csv header"
rejected=$(($(grep -c '' "$W/snoop/rejected.csv") - 1))
[ "$rejected" -ge 40 ] || fail "at --snoop: $rejected rejections for ~47 blunders"
grep -q '^georef at: snooping  1: ' "$W/snoop.log" || fail "at --snoop: no progress lines"
# By default the robust first pass finds them first (gross_errors.csv), the snooping the rest.
"$G" at "$W/blunders" --snoop -q --out "$W/screened" > "$W/screened.log" 2>&1 || { cat "$W/screened.log"; fail "at --snoop (screened)"; }
gross=$(grep -c '^robust-residual,' "$W/screened/gross_errors.csv")
snooped=$(($(grep -c '' "$W/screened/rejected.csv") - 1))
[ $((gross + snooped)) -ge 40 ] || fail "at: $gross gross errors + $snooped rejections for ~47 blunders"
[ "$gross" -ge 30 ] || fail "at: the robust first pass found only $gross of ~47 blunders"
grep -q '^data snooping: ' "$W/snoop.log" || fail "at --snoop: no summary line"
"$G" at "$W/blunders" --snoop-critical 0 -q > /dev/null 2> "$W/snoop-usage.err"
[ $? -eq 2 ] || fail "--snoop-critical 0: exit"
[ "$(wc -l < "$W/snoop-usage.err")" -eq 1 ] || fail "--snoop-critical 0: not one line"
"$G" at "$W/blunders" --snoop-inseparable 0 -q > /dev/null 2> "$W/snoop-usage2.err"
[ $? -eq 2 ] && [ "$(wc -l < "$W/snoop-usage2.err")" -eq 1 ] || fail "--snoop-inseparable 0: not a usage error"
echo "snoop: $rejected rejections; $(cat "$W/snoop-usage.err")"

# Bad inputs: one line on stderr, exit 1, nothing written.
bad() {  # name, expected message part, sed script, file
  local name=$1 expect=$2 script=$3 file=$4
  rm -rf "$W/$name"; cp -r "$W/sim" "$W/$name"
  sed -i -E "$script" "$W/$name/$file"
  "$G" at "$W/$name" --out "$W/$name-out" -q > "$W/$name.out" 2> "$W/$name.err"
  local rc=$?
  [ $rc -eq 1 ] || fail "$name: exit $rc"
  [ "$(wc -l < "$W/$name.err")" -eq 1 ] || { cat "$W/$name.err"; fail "$name: not one line"; }
  grep -q -- "$expect" "$W/$name.err" || { cat "$W/$name.err"; fail "$name: message"; }
  [ ! -e "$W/$name-out" ] || fail "$name: wrote output"
  echo "$name: $(cat "$W/$name.err")"
}
bad unknown_image "image '999' is not in nav.csv" '2s/^[^,]*,/999,/' image_points.csv
bad duplicate_point "appears twice" '3s/^[^,]*,/A0001,/' ground_points.csv
bad missing_column "missing required column 'x_mm'" '1s/x_mm/x_px/' image_points.csv
bad little_control "too little control\|TooLittleControl\|control" 's/,control,/,check,/g' ground_points.csv
"$G" at "$W/sim" --strips 1,x -q 2> "$W/usage.err"; [ $? -eq 2 ] || fail "usage exit"
echo "cli OK"
