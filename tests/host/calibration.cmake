# Tests of georef_host_calibration (AT glue, two-step, evaluation, report) and of the `georef at`,
# `georef calibrate` and `georef evaluate` commands.
file(GLOB GEOREF_HOST_CALIBRATION_TESTS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/test_calibration_*.cpp)
foreach(source IN LISTS GEOREF_HOST_CALIBRATION_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_host_calibration GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host TIMEOUT 300)
endforeach()
# The experiment test reads the bundled plan (data/plans/).
if(TARGET test_calibration_experiment)
  target_compile_definitions(test_calibration_experiment
                             PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The commands end to end: good runs, bad inputs (one-line errors, nothing written).
add_test(NAME calibration.cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/check_cli.sh
         $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-cli)
set_tests_properties(calibration.cli PROPERTIES LABELS host TIMEOUT 300)
# The vertical datum mix-up of issue 15 end to end: pavia with every ground height 47.3 m too
# low (orthometric heights given as ellipsoidal, EGM N = 47.3 m) stops `georef calibrate` before
# the adjustment (exit 1, one line, no output folder); with the height bound raised the lever-arm
# bound stops it after the adjustment; --no-plausibility goes on with a warning (lever z ~47.5 m).
# No semicolons in the script: add_test would split the argument there.
add_test(NAME calibration.plausibility_cli
         COMMAND bash -c [=[
set -u
G=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" && mkdir -p "$W" || fail mkdir
"$G" simulate --preset pavia --out "$W/sim" > /dev/null || fail simulate
awk -F, -v OFS=, '
NR == 1 {
  i = 1
  while (i <= NF) {
    if ($i == "h_m") c = i
    i++
  }
  print
  next
}
{
  $c = sprintf("%.5f", $c - 47.3)
  print
}' "$W/sim/ground_points.csv" > "$W/shifted.csv" || fail awk
mv "$W/shifted.csv" "$W/sim/ground_points.csv"
"$G" calibrate "$W/sim" -q > "$W/height.out" 2> "$W/height.err"
rc=$?
cat "$W/height.err"
[ $rc -eq 1 ] || fail "height check: exit $rc, expected 1"
[ "$(wc -l < "$W/height.err")" -eq 1 ] || fail "height check: not one line on stderr"
grep -Eq '^georef calibrate: the control points are 4[78]\.[0-9] m below the navigation-derived intersections \(median of 3[0-9]\): vertical datum mismatch\?' "$W/height.err" || fail "height check: message"
[ ! -e "$W/sim/calibration" ] || fail "height check: an output folder was written"
[ -z "$(ls -A "$W/sim" | grep -v -x -E 'camera.json|nav.csv|image_points.csv|ground_points.csv|project.json|truth.json')" ] || fail "height check: something was written"
"$G" calibrate "$W/sim" -q --max-height-offset-m 100 > "$W/lever.out" 2> "$W/lever.err"
rc=$?
cat "$W/lever.err"
[ $rc -eq 1 ] || fail "lever bound: exit $rc, expected 1"
[ "$(wc -l < "$W/lever.err")" -eq 1 ] || fail "lever bound: not one line on stderr"
grep -Eq '^georef calibrate: lever arm \(-?[0-9]+\.[0-9]+, -?[0-9]+\.[0-9]+, 47\.[0-9]+\) m exceeds the plausibility bound of 5 m: vertical datum mismatch or wrong heights\?' "$W/lever.err" || fail "lever bound: message"
[ ! -e "$W/sim/calibration" ] || fail "lever bound: an output folder was written"
"$G" calibrate "$W/sim" -q --no-plausibility > "$W/skip.out" 2> "$W/skip.err" || fail "--no-plausibility: exit $?"
grep -q 'warning: --no-plausibility' "$W/skip.err" || fail "--no-plausibility: no warning"
[ -f "$W/sim/calibration/calibration.json" ] || fail "--no-plausibility: nothing written"
"$G" calibrate --help | grep -q -- '--max-lever-arm-m' || fail "--help: --max-lever-arm-m"
"$G" calibrate --help | grep -q -- '--max-height-offset-m' || fail "--help: --max-height-offset-m"
"$G" calibrate --help | grep -q -- '--no-plausibility' || fail "--help: --no-plausibility"
echo ok
]=] plausibility_cli $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-plausibility)
set_tests_properties(calibration.plausibility_cli PROPERTIES LABELS host TIMEOUT 300)
# The 512 mm image coordinate of issue 17 (a typing error on a 230 mm format): named with its
# file:line when the project is read, before any adjustment, and left out.
add_test(NAME calibration.outside_format_cli
         COMMAND bash -c [=[
set -u
G=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" && mkdir -p "$W" || fail mkdir
"$G" simulate --preset pavia --out "$W/sim" > /dev/null || fail simulate
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "x_mm") c = i } NR == 2 { $c = "512.0" } { print }' "$W/sim/image_points.csv" > "$W/ip.csv" || fail awk
mv "$W/ip.csv" "$W/sim/image_points.csv"
# Named on stderr with file:line, left out, and the run goes on: the calibration is written, and
# gross_errors.csv lists the point.
for cmd in calibrate at; do
  "$G" $cmd "$W/sim" -q > "$W/$cmd.out" 2> "$W/$cmd.err"
  rc=$?
  cat "$W/$cmd.err"
  [ $rc -eq 0 ] || fail "$cmd: exit $rc, expected 0"
  grep -Eq "image_points.csv:2: point '[^']+' in image '[^']+' at \(512\.000, -?[0-9.]+\) mm lies outside the 230\.0 x 230\.0 mm format of camera.json: left out" "$W/$cmd.err" || fail "$cmd: message"
done
[ -e "$W/sim/calibration/calibration.json" ] || fail "no calibration written"
grep -q "^outside-format,.*,512.0000," "$W/sim/calibration/gross_errors.csv" || fail "gross_errors.csv"
grep -q "^outside-format,.*,512.0000," "$W/sim/at/gross_errors.csv" || fail "at/gross_errors.csv"
echo ok
]=] outside_format_cli $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-outside-format)
set_tests_properties(calibration.outside_format_cli PROPERTIES LABELS host TIMEOUT 300)
# --start (issue 17): the seed's one-step with a single control point has no two-step to start
# from (the AT is rank deficient); it runs from the nominal mount or from a calibration.json, and
# the two from the same mount agree; the two-step has no start to give.
add_test(NAME calibration.start_cli
         COMMAND bash -c [=[
set -u
G=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" && mkdir -p "$W" || fail mkdir
"$G" simulate --preset pavia --out "$W/sim" > /dev/null || fail simulate
c=$(awk -F, 'NR > 1 && $3 == "control" { print $1; exit }' "$W/sim/ground_points.csv")
"$G" calibrate "$W/sim" --method one-step --control "$c" -q --out "$W/none" > /dev/null 2> "$W/none.err"
[ $? -eq 1 ] || fail "one control point, two-step start: exit"
grep -q -- "--start nominal" "$W/none.err" || fail "the failure does not name --start"
"$G" calibrate "$W/sim" --method one-step --control "$c" --start nominal -q --out "$W/nominal" > "$W/nominal.out" 2>&1 || { cat "$W/nominal.out"; fail "--start nominal"; }
"$G" calibrate "$W/sim" --method one-step --control "$c" --start "$W/nominal/calibration.json" -q --out "$W/file" > "$W/file.out" 2>&1 || { cat "$W/file.out"; fail "--start FILE"; }
# From its own result the adjustment stays there: the same boresight within 1e-6 deg (1 ugon;
# its sigmas are 0.7-0.9 mgon) and lever arm within 1e-5 m.
values() { awk '/"boresight_opk_deg"|"lever_arm_m"/ { n = 3; next } n > 0 { gsub(/[ ,]/, ""); print; n-- }' "$1"; }
paste <(values "$W/nominal/calibration.json") <(values "$W/file/calibration.json") | awk '
  { d = $1 - $2; if (d < 0) d = -d; if (d > (NR <= 3 ? 1e-6 : 1e-5)) bad = 1; n++ }
  END { exit (n == 6 && !bad) ? 0 : 1 }' || fail "the start from its own result moved"
"$G" calibrate "$W/sim" --method two-step --start nominal -q --out "$W/x" 2> "$W/two.err"
[ $? -eq 2 ] && [ "$(wc -l < "$W/two.err")" -eq 1 ] && [ ! -e "$W/x" ] || fail "--start with two-step: not a usage error"
"$G" calibrate "$W/sim" --method one-step --start "$W/nowhere.json" -q --out "$W/x" 2> "$W/bad.err"
[ $? -eq 2 ] && grep -q -- "--start: .*nowhere.json" "$W/bad.err" || fail "--start missing file"
echo ok
]=] start_cli $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-start)
set_tests_properties(calibration.start_cli PROPERTIES LABELS host TIMEOUT 300)
# georef montecarlo (issue 17): the table on a simulated block; bad options are usage errors.
add_test(NAME calibration.montecarlo_cli
         COMMAND bash -c [=[
set -u
G=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" && mkdir -p "$W" || fail mkdir
"$G" simulate --preset pavia --out "$W/sim" --nav-correlation-s 0.001 > /dev/null || fail simulate
"$G" montecarlo "$W/sim" --runs 8 -q > "$W/mc.out" 2>&1 || { cat "$W/mc.out"; fail "montecarlo"; }
cat "$W/mc.out"
grep -q "^parameter  *truth  *RMS error  *mean sigma  *ratio  *beyond 3 sigma" "$W/mc.out" || fail "no table"
[ "$(grep -c '^boresight_\|^lever_' "$W/mc.out")" -eq 6 ] || fail "not six parameters"
grep -q "8 runs (0 failed)" "$W/mc.out" || fail "runs"
"$G" montecarlo "$W/sim" --method at -q 2> "$W/bad.err"; [ $? -eq 2 ] || fail "--method at: exit"
"$G" montecarlo "$W/sim" --method one-step --correlation-s 100 -q 2> "$W/bad.err"; [ $? -eq 2 ] || fail "--correlation-s with one-step: exit"
"$G" montecarlo "$W/sim" --noise-model estimate --correlation-s 100 -q 2> "$W/bad.err"; [ $? -eq 2 ] || fail "--noise-model estimate with --correlation-s: exit"
# The estimated model against the truth's (3 runs: the table, not its precision, which the unit
# tests measure).
"$G" montecarlo "$W/sim" --method two-step-corr --noise-model estimate --runs 3 -q > "$W/est.out" 2>&1 || { cat "$W/est.out"; fail "montecarlo --noise-model estimate"; }
cat "$W/est.out"
grep -q "^navigation model estimated in 3 runs" "$W/est.out" || fail "no recovery table"
[ "$(grep -c '^east \|^north \|^up \|^roll \|^pitch \|^heading ' "$W/est.out")" -eq 6 ] || fail "not six components"
grep -q "^T position .*truth 0 s" "$W/est.out" || fail "no position T line"
echo ok
]=] montecarlo_cli $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-montecarlo)
set_tests_properties(calibration.montecarlo_cli PROPERTIES LABELS host TIMEOUT 300)
# Options a method cannot use are refused (exit 2, one line), never silently ignored (issue 17).
add_test(NAME calibration.refused_options_cli
         COMMAND bash -c [=[
set -u
G=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" && mkdir -p "$W" || fail mkdir
"$G" simulate --preset pavia --out "$W/sim" > /dev/null || fail simulate
check() {
  "$G" calibrate "$W/sim" -q "$@" > "$W/out" 2> "$W/err"
  rc=$?
  cat "$W/err"
  [ $rc -eq 2 ] || fail "$*: exit $rc, expected 2"
  [ "$(wc -l < "$W/err")" -eq 1 ] || fail "$*: not one line on stderr"
  [ ! -e "$W/sim/calibration" ] || fail "$*: an output folder was written"
}
check --method one-step --correlation-s 100
grep -q -- '--correlation-s: --method one-step models the navigation errors as white' "$W/err" || fail message
check --method one-step --attitude-correlation-s 300
check --method two-step-corr --correlation-s -5
check --noise-model estimate --correlation-s 100
grep -q -- '--noise-model estimate fits the sigmas and correlation times' "$W/err" || fail message
check --noise-model estimate --nav-position-sigma-m 0.1,0.1,0.1
check --noise-model guess
"$G" calibrate "$W/sim" -q --method two-step-corr --correlation-s 300 > /dev/null || fail "two-step-corr with --correlation-s: exit $?"
# The two-step uses the model too: a correlation time widens its sigmas (cross-image terms), and
# the model's sigmas reach it.
"$G" calibrate "$W/sim" -q -o "$W/white" > /dev/null 2>&1 || fail "two-step: exit $?"
"$G" calibrate "$W/sim" -q -o "$W/corr" --correlation-s 300 > /dev/null 2>&1 || fail "two-step --correlation-s: exit $?"
sw=$(grep -A1 '"boresight_sigma_mgon"' "$W/white/calibration.json" | tail -1 | tr -d ' ,')
sc=$(grep -A1 '"boresight_sigma_mgon"' "$W/corr/calibration.json" | tail -1 | tr -d ' ,')
awk -v w="$sw" -v c="$sc" 'BEGIN { exit !(c > 1.5 * w) }' || fail "two-step omega sigma with T = 300 s ($sc) not wider than white ($sw)"
grep -q '"correlation_time_s": 300' "$W/corr/calibration.json" || fail "model not recorded"
# project.json's navigation: the flight's model, taken unless an option says otherwise; a bad
# value is one line naming the file and the key.
cp -r "$W/sim" "$W/nav" && rm -rf "$W/nav/calibration"
sed -i '0,/{/s//{"navigation": {"position_correlation_s": 300, "attitude_correlation_s": 300},/' "$W/nav/project.json"
"$G" calibrate "$W/nav" -q -o "$W/navcal" > /dev/null 2>&1 || fail "project.json navigation: exit $?"
cmp <(grep -v '"project"\|created' "$W/navcal/calibration.json") <(grep -v '"project"\|created' "$W/corr/calibration.json") || fail "project.json's T differs from --correlation-s"
"$G" calibrate "$W/nav" -q --method one-step -o "$W/navone" > /dev/null 2> "$W/err" || fail "one-step with project.json T: exit $?"
grep -q "project.json's navigation errors are correlated in time" "$W/err" || fail "no one-step warning"
sed -i 's/"position_correlation_s": 300/"position_correlation_s": -3/' "$W/nav/project.json"
"$G" calibrate "$W/nav" -q -o "$W/navbad" > /dev/null 2> "$W/err"; rc=$?
cat "$W/err"
[ $rc -eq 1 ] || fail "bad project.json navigation: exit $rc"
[ "$(wc -l < "$W/err")" -eq 1 ] || fail "bad project.json navigation: not one line"
grep -q "project.json: 'navigation.position_correlation_s': expected a number >= 0" "$W/err" || fail message
echo ok
]=] refused_options_cli $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-refused-options)
set_tests_properties(calibration.refused_options_cli PROPERTIES LABELS host TIMEOUT 300)
# report.html in a real browser (Debian's chromium, headless); SKIPPED (77) without chromium.
add_test(NAME calibration.report_chromium COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/check_cli.sh
         $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-report report)
set_tests_properties(calibration.report_chromium PROPERTIES LABELS host TIMEOUT 300
                     SKIP_RETURN_CODE 77)

# two-step-corr alone on 144 / 10,000 / 100,000 synthetic images (prints figures; not a test).
if(GEOREF_BUILD_BENCHMARKS)
  add_executable(bench_two_step_corr ${CMAKE_CURRENT_SOURCE_DIR}/bench_two_step_corr.cpp)
  target_link_libraries(bench_two_step_corr PRIVATE georef_host_calibration)
  target_include_directories(bench_two_step_corr PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(bench_two_step_corr)
endif()

# The one-step calibration against Ceres Solver on the simulator's presets (pavia, block2000,
# block10000; prints figures, docs/performance.md). Needs Ceres, like bench_bundle.
if(GEOREF_BUILD_BENCHMARKS)
  find_package(Ceres QUIET)
endif()
if(GEOREF_BUILD_BENCHMARKS AND Ceres_FOUND)
  add_executable(bench_one_step ${CMAKE_CURRENT_SOURCE_DIR}/bench_one_step.cpp)
  target_link_libraries(bench_one_step PRIVATE georef_host_calibration Ceres::ceres)
  target_include_directories(bench_one_step PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(bench_one_step)
  # pavia, georef and Ceres must start from the same problem and agree: keeps it from rotting.
  add_test(NAME bench.one_step_smoke COMMAND bench_one_step --smoke)
  set_tests_properties(bench.one_step_smoke PROPERTIES LABELS bench TIMEOUT 300)
elseif(GEOREF_BUILD_BENCHMARKS)
  message(STATUS "host: Ceres not found (libceres-dev), bench_one_step not built")
endif()

# `georef experiment` end to end: outputs, the row equal to `georef calibrate`, bad plans.
add_test(NAME calibration.experiment_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/check_experiment.sh $<TARGET_FILE:georef>
                 ${CMAKE_CURRENT_BINARY_DIR}/calibration-experiment)
set_tests_properties(calibration.experiment_cli PROPERTIES LABELS host TIMEOUT 300)
