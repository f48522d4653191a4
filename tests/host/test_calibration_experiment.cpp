// The experiment (experiment.hpp, methods.hpp): the plan's parser and its one-line
// FILE:LINE:COLUMN errors, the spread choice of control points on a hand-made layout, and a
// two-step plan on a small simulated block whose rows must equal run_at + two_step + evaluate
// called directly.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "georef/core/units.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/evaluate.hpp"
#include "georef/host/calibration/experiment.hpp"
#include "georef/host/calibration/methods.hpp"
#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/simulate.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace core = georef::core;
namespace gb = georef::host::bundle;
using hc::testing::project_from_simulation;

namespace {

std::string plan_error(const std::string& text) {
  try {
    (void)hc::parse_plan(text, "plan.toml");
  } catch (const hc::PlanError& e) {
    return e.what();
  }
  return "(no error)";
}

// A small block: 4 east-west strips (the first line flown twice) and 4 cross strips of 8 images
// (64 images), 12 AGCP control of 50 + 12 NGCP.
hp::Simulation small_block() {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = 7;
  c.design.ew_lines = 3;
  c.design.ew_images = 8;
  c.design.cross_images = 8;
  c.design.field_w_m = 4000.0;
  c.design.field_h_m = 2400.0;
  c.design.tie_points = 200;
  c.design.agcp = 50;
  c.design.ngcp = 12;
  c.design.control = 12;
  return hp::simulate(c);
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        field += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.push_back(field);
      field.clear();
    } else {
      field += ch;
    }
  }
  out.push_back(field);
  return out;
}

}  // namespace

TEST(CalibrationExperiment, ParsesAGoodPlan) {
  const std::string text = R"(# a comment
title = "test plan"
nominal_boresight_deg = [180, 0.5, 180]
methods = ["two-step"]
nav_position_sigma_m = [0.05, 0.05, 0.08]
nav_correlation_s = 300

[[run]]
name = "whole"

[[run]]
name = "subset"
strips = [1, 3]
control = 5
methods = ["two-step", "one-step"]
nav_attitude_sigma_mgon = [4, 4, 5]
nav_row_sigmas = false
start = "whole"

[[run]]
name = "listed"
strips = []
control = ["A1", "A2"]
start = "nominal"
nav_correlation_s = 60.5
)";
  const hc::Plan p = hc::parse_plan(text, "plan.toml");
  EXPECT_EQ(p.title, "test plan");
  EXPECT_EQ(p.text, text);
  EXPECT_NEAR(p.nominal_mount.boresight.phi_rad, 0.5 * core::kPi / 180.0, 1e-15);
  ASSERT_EQ(p.runs.size(), 3u);

  const hc::PlanRun& a = p.runs[0];
  EXPECT_EQ(a.name, "whole");
  EXPECT_EQ(a.where, "plan.toml:8:1");
  EXPECT_TRUE(a.strips.empty());
  EXPECT_EQ(a.control, hc::ControlChoice::file);
  EXPECT_EQ(a.methods, std::vector<std::string>{"two-step"});
  EXPECT_EQ(a.start, "two-step");
  EXPECT_DOUBLE_EQ(a.navigation.sigma[0], 0.05);
  EXPECT_DOUBLE_EQ(a.navigation.sigma[2], 0.08);
  EXPECT_NEAR(a.navigation.sigma[3], 8e-3 * core::kPi / 200.0, 1e-18);  // the default, 8 mgon
  EXPECT_TRUE(a.navigation.row_sigmas);
  EXPECT_DOUBLE_EQ(a.correlation_time_s, 300.0);

  const hc::PlanRun& b = p.runs[1];
  EXPECT_EQ(b.strips, (std::vector<int>{1, 3}));
  EXPECT_EQ(b.strips_where, "plan.toml:13:10");
  EXPECT_EQ(b.control, hc::ControlChoice::count);
  EXPECT_EQ(b.control_count, 5u);
  EXPECT_EQ(b.methods, (std::vector<std::string>{"two-step", "one-step"}));
  EXPECT_EQ(b.start, "whole");
  EXPECT_DOUBLE_EQ(b.navigation.sigma[1], 0.05);                        // inherited
  EXPECT_NEAR(b.navigation.sigma[3], 4e-3 * core::kPi / 200.0, 1e-18);  // 4 mgon in rad
  EXPECT_NEAR(b.navigation.sigma[5], 5e-3 * core::kPi / 200.0, 1e-18);
  EXPECT_FALSE(b.navigation.row_sigmas);

  const hc::PlanRun& c = p.runs[2];
  EXPECT_TRUE(c.strips.empty());
  EXPECT_EQ(c.control, hc::ControlChoice::list);
  EXPECT_EQ(c.control_ids, (std::vector<std::string>{"A1", "A2"}));
  EXPECT_EQ(c.start, "nominal");
  EXPECT_DOUBLE_EQ(c.correlation_time_s, 60.5);

  // The bundled plan parses, and its strips are the seed's configurations on pavia.
  const hc::Plan seed = hc::read_plan(GEOREF_SOURCE_DIR "/data/plans/pavia-seed.toml");
  ASSERT_GE(seed.runs.size(), 7u);
  EXPECT_TRUE(seed.runs[0].strips.empty());
  EXPECT_EQ(seed.runs[0].control, hc::ControlChoice::file);
}

// project.json's navigation is the plan's default; a key of the plan (top level or run) wins.
TEST(CalibrationExperiment, ProjectNavigationIsThePlansDefault) {
  hp::NavigationSettings nav;
  nav.position_sigma_m = std::array<double, 3>{0.02, 0.03, 0.04};
  nav.attitude_sigma_mgon = std::array<double, 3>{5.0, 6.0, 7.0};
  nav.row_sigmas = false;
  nav.position_correlation_s = 100.0;
  nav.attitude_correlation_s = 300.0;
  nav.max_gap_s = 30.0;
  const std::string text = R"(methods = ["two-step", "two-step-corr"]
nav_attitude_sigma_mgon = [9, 9, 9]

[[run]]
name = "project"

[[run]]
name = "own"
nav_position_sigma_m = [0.5, 0.5, 0.5]
nav_correlation_s = 50
)";
  const hc::Plan p = hc::parse_plan(text, "plan.toml", &nav);
  ASSERT_EQ(p.runs.size(), 2u);
  const hc::PlanRun& a = p.runs[0];
  EXPECT_DOUBLE_EQ(a.navigation.sigma[0], 0.02);                        // project.json's
  EXPECT_DOUBLE_EQ(a.navigation.sigma[2], 0.04);
  EXPECT_NEAR(a.navigation.sigma[3], 9e-3 * core::kPi / 200.0, 1e-18);  // the plan's, 9 mgon
  EXPECT_FALSE(a.navigation.row_sigmas);
  EXPECT_DOUBLE_EQ(a.navigation.max_gap_s, 30.0);
  // The two-step's model takes project.json's T per group, and so do the -corr methods.
  EXPECT_DOUBLE_EQ(a.navigation.group_correlation_time_s(0), 100.0);
  EXPECT_DOUBLE_EQ(a.navigation.group_correlation_time_s(3), 300.0);
  EXPECT_DOUBLE_EQ(a.correlation_time_s, 100.0);
  ASSERT_TRUE(a.attitude_correlation_time_s.has_value());
  EXPECT_DOUBLE_EQ(*a.attitude_correlation_time_s, 300.0);

  const hc::PlanRun& b = p.runs[1];
  EXPECT_DOUBLE_EQ(b.navigation.sigma[0], 0.5);
  EXPECT_DOUBLE_EQ(b.correlation_time_s, 50.0);  // the run's one T, for both groups
  EXPECT_FALSE(b.attitude_correlation_time_s.has_value());

  // Without project.json's navigation: the defaults as before (600 s for the -corr methods).
  const hc::Plan q = hc::parse_plan(text, "plan.toml");
  EXPECT_DOUBLE_EQ(q.runs[0].navigation.sigma[0], 0.06);
  EXPECT_DOUBLE_EQ(q.runs[0].correlation_time_s, 600.0);
  EXPECT_DOUBLE_EQ(q.runs[0].navigation.correlation_time_s, 0.0);
}

// Every kind of bad plan: one line, FILE:LINE:COLUMN of the offending place.
TEST(CalibrationExperiment, BadPlansGiveOneLineWithThePlace) {
  const std::string run = "[[run]]\nname = \"r\"\n";
  struct Case {
    std::string text;
    std::string expected;  // the whole message, or its start when it ends with "..."
  };
  const std::vector<Case> cases = {
      {"[[run]]\nname = \"a\nmethods = [\"two-step\"]\n",
       "plan.toml:2:10: Error while parsing string: ..."},
      {"titel = \"x\"\n" + run + "methods = [\"at\"]\n",
       "plan.toml:1:1: titel: unknown key; expected one of title, ..."},
      {run + "methods = [\"at\"]\n  contrl = 3\n",
       "plan.toml:4:3: run 'r': contrl: unknown key; expected one of name, strips, ..."},
      {"[[run]]\nmethods = [\"at\"]\n",
       "plan.toml:1:1: run 1: name: missing; expected a "
       "non-empty string"},
      {run + "methods = [\"at\"]\n" + run + "methods = [\"at\"]\n",
       "plan.toml:5:8: run 2: name: 'r' is the name of an earlier run (at plan.toml:1:1)"},
      {run + "methods = [\"at\"]\nstrips = [1, 0]\n",
       "plan.toml:4:14: run 'r': strips: expected strip numbers >= 1 (nav.csv's strip)"},
      {run + "methods = [\"at\"]\nstrips = [2, 2]\n",
       "plan.toml:4:14: run 'r': strips: strip 2 appears twice"},
      {run + "methods = [\"at\"]\nstrips = \"1-3\"\n",
       "plan.toml:4:10: run 'r': strips: expected an array of strip numbers >= 1 ([] for all)"},
      {run + "methods = [\"at\"]\ncontrol = \"some\"\n",
       "plan.toml:4:11: run 'r': control: expected \"all\", an array of ground point ids or a "
       "count >= 1, not \"some\""},
      {run + "methods = [\"at\"]\ncontrol = 0\n",
       "plan.toml:4:11: run 'r': control: expected "
       "\"all\", an array of ground point ids or a "
       "count >= 1, not 0"},
      {run + "methods = [\"at\"]\ncontrol = [\"A1\", 7]\n",
       "plan.toml:4:18: run 'r': control: expected ground point ids (strings)"},
      {run + "methods = [\"two-step\", \"nope\"]\n",
       "plan.toml:3:24: run 'r': methods: unknown method 'nope'; expected one of at, two-step, "
       "two-step-full, one-step, one-step-corr, two-step-corr"},
      {run + "methods = [\"at\", \"at\"]\n",
       "plan.toml:3:18: run 'r': methods: 'at' appears twice"},
      {run + "methods = []\n",
       "plan.toml:3:11: run 'r': methods: expected a non-empty array of "
       "method names (at, ..."},
      {run,
       "plan.toml:1:1: run 'r': methods: missing (no top-level methods either); expected an "
       "array of at, ..."},
      {run + "methods = [\"at\"]\nnav_position_sigma_m = [0.05, -0.05, 0.1]\n",
       "plan.toml:4:31: run 'r': nav_position_sigma_m: expected an array of 3 numbers > 0 "
       "(metres: east, north, up)"},
      {run + "methods = [\"at\"]\nnav_attitude_sigma_mgon = [8, 8]\n",
       "plan.toml:4:27: run 'r': nav_attitude_sigma_mgon: expected an array of 3 numbers > 0 "
       "(mgon: roll, pitch, heading)"},
      {"nav_correlation_s = 0\n" + run + "methods = [\"at\"]\n",
       "plan.toml:1:21: nav_correlation_s: expected a number > 0 (seconds), not 0"},
      {run + "methods = [\"at\"]\nnav_row_sigmas = 1\n",
       "plan.toml:4:18: run 'r': nav_row_sigmas: expected true or false"},
      {run + "methods = [\"one-step\"]\nstart = \"elsewhere\"\n",
       "plan.toml:4:9: run 'r': start: expected \"two-step\", \"nominal\" or the name of an "
       "earlier run, not \"elsewhere\""},
      {run + "methods = [\"at\"]\n[[run]]\nname = \"s\"\nmethods = [\"one-step\"]\nstart = "
             "\"r\"\n",
       "plan.toml:7:9: run 's': start: run 'r' has no two-step or two-step-full method to start "
       "from"},
      {"title = \"only a title\"\n",
       "plan.toml:1:1: run: missing; expected at least one [[run]] "
       "table"},
      {"run = 3\n", "plan.toml:1:7: run: expected [[run]] tables"},
      {"nominal_boresight_deg = [180, 0]\n" + run + "methods = [\"at\"]\n",
       "plan.toml:1:25: nominal_boresight_deg: expected an array of 3 finite numbers (degrees: "
       "omega, phi, kappa)"},
  };
  for (const Case& c : cases) {
    const std::string got = plan_error(c.text);
    EXPECT_EQ(got.find('\n'), std::string::npos) << got;
    if (c.expected.size() > 3 && c.expected.substr(c.expected.size() - 3) == "...") {
      const std::string start = c.expected.substr(0, c.expected.size() - 3);
      EXPECT_EQ(got.substr(0, start.size()), start) << "plan:\n" << c.text;
    } else {
      EXPECT_EQ(got, c.expected) << "plan:\n" << c.text;
    }
  }
  EXPECT_EQ(plan_error(""), "plan.toml:1:1: run: missing; expected at least one [[run]] table");
  try {
    (void)hc::read_plan("/nonexistent/plan.toml");
    ADD_FAILURE() << "no error";
  } catch (const hc::PlanError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/plan.toml: cannot open for reading");
  }
}

// The spread choice on a hand-made layout: control points on a 5 x 4 grid (100 m), listed row by
// row from the south-west; a control point in only one image and a check point outside the grid
// (both nearer to the south-west corner than any candidate) must never be chosen.
TEST(CalibrationExperiment, SpreadControlPointsAreTheCornersThenTheCentre) {
  hp::Project p;
  p.folder = "grid";
  for (int i = 0; i < 2; ++i) {
    hp::Image im;
    im.id = "img" + std::to_string(i);
    p.images.push_back(im);
  }
  const auto add = [&](const std::string& id, double x, double y, hp::Role role, int images) {
    hp::GroundPoint g;
    g.id = id;
    g.p_L = Eigen::Vector3d(x, y, 80.0);
    g.kind = "AGCP";
    g.role = role;
    hp::Point pt;
    pt.id = id;
    pt.ground = p.ground_points.size();
    p.ground_points.push_back(g);
    for (int i = 0; i < images; ++i) {
      p.image_points.push_back(hp::ImagePoint{static_cast<std::size_t>(i), p.points.size(), 0, 0});
    }
    p.points.push_back(pt);
  };
  add("lonely", -50, -50, hp::Role::control, 1);
  add("check", -60, -60, hp::Role::check, 2);
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 5; ++i) {
      add("G" + std::to_string(100 * i) + "_" + std::to_string(100 * j), 100.0 * i, 100.0 * j,
          hp::Role::control, 2);
    }
  }
  hp::reindex(p);
  using V = std::vector<std::string>;
  // 1: the centre (200, 150): (200, 100) and (200, 200) are both 50 m away, the first listed wins.
  EXPECT_EQ(hc::spread_control_points(p, 1), V{"G200_100"});
  EXPECT_EQ(hc::spread_control_points(p, 2), (V{"G0_0", "G400_300"}));
  EXPECT_EQ(hc::spread_control_points(p, 4), (V{"G0_0", "G400_300", "G400_0", "G0_300"}));
  EXPECT_EQ(hc::spread_control_points(p, 5),
            (V{"G0_0", "G400_300", "G400_0", "G0_300", "G200_100"}));
  // 6th: the candidate farthest from those five: (200, 300), 200 m from its nearest.
  const V six = hc::spread_control_points(p, 6);
  EXPECT_EQ(six.back(), "G200_300");
  EXPECT_EQ(hc::spread_control_points(p, 6), six);  // deterministic
  EXPECT_EQ(hc::spread_control_points(p, 20).size(), 20u);
  const V all = hc::spread_control_points(p, 20);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()).count("lonely"), 0u);
  EXPECT_THROW((void)hc::spread_control_points(p, 21), hc::CalibrationError);
}

TEST(CalibrationExperiment, UnknownMethodListsTheKnownOnes) {
  const hp::Project p;
  try {
    (void)hc::run_method("three-step", p, {});
    ADD_FAILURE() << "no error";
  } catch (const hc::CalibrationError& e) {
    EXPECT_STREQ(e.what(),
                 "unknown method 'three-step'; expected one of at, two-step, two-step-full, "
                 "one-step, one-step-corr, two-step-corr");
  }
}

// A two-step plan on a small simulated block: every number of the rows equals run_at + two_step
// + evaluate on the whole block called directly; the CSV carries them exactly, the Markdown in cm.
TEST(CalibrationExperiment, TwoStepPlanEqualsTheDirectCalls) {
  const hp::Simulation sim = small_block();
  const hp::Project full = project_from_simulation(sim);
  // Strips of the small block: 1, 2 cross forth; 3, 4 the first east-west line back and forth;
  // 5, 6 the other east-west lines; 7, 8 cross back.
  const hc::Plan plan = hc::parse_plan(R"(
title = "small"
[[run]]
name = "whole, all control"
methods = ["two-step", "at"]

[[run]]
name = "cross, 4 GCP"
strips = [1, 3, 4, 8]
control = 4
methods = ["two-step-full", "two-step"]

[[run]]
name = "bad"
strips = [5]
control = 1
methods = ["two-step"]
)",
                                       "small.toml");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> progress;
  hc::ExperimentOptions options;
  options.progress = [&](const std::string& line) { progress.push_back(line); };
  const hc::ExperimentResult r = hc::run_experiment(plan, full, options);
  std::printf("experiment: %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  ASSERT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.images, sim.images.size());
  // The columns: the whole block's check points per kind.
  std::size_t agcp_check = 0, ngcp_check = 0;
  for (const hp::SimPoint& sp : sim.points) {
    if (sp.kind == hp::PointKind::agcp && !sp.control) ++agcp_check;
    if (sp.kind == hp::PointKind::ngcp && !sp.control) ++ngcp_check;
  }
  ASSERT_EQ(r.check_kinds.size(), 2u);
  EXPECT_EQ(r.check_kinds[0], (std::pair<std::string, std::size_t>{"AGCP", agcp_check}));
  EXPECT_EQ(r.check_kinds[1], (std::pair<std::string, std::size_t>{"NGCP", ngcp_check}));

  // Expected rows, computed directly.
  struct Direct {
    hp::Calibration cal;
    hc::Evaluation ev;
  };
  const auto direct = [&](const hp::Project& selected, const hc::AtResult& at,
                          hc::TwoStepWeights w) {
    hc::TwoStepOptions o;
    o.weights = w;
    o.navigation_model = hc::NavigationErrorModel{};  // every method's default model
    const hc::TwoStepResult ts = hc::two_step(selected, at, o);
    Direct d{hc::to_calibration(selected, at, ts), {}};
    d.cal.project = full.folder.string();
    d.ev = hc::evaluate(full, d.cal, d.cal.method);
    return d;
  };
  const auto expect_row = [&](const hc::ExperimentRow& row, const Direct& d) {
    ASSERT_TRUE(row.ok) << row.error;
    ASSERT_TRUE(row.calibration.has_value());
    EXPECT_EQ(row.calibration->boresight_opk_deg, d.cal.boresight_opk_deg);
    EXPECT_EQ(row.calibration->lever_arm_m, d.cal.lever_arm_m);
    EXPECT_EQ(row.calibration->lever_arm_sigma_m, d.cal.lever_arm_sigma_m);
    EXPECT_EQ(row.calibration->images, d.cal.images);
    EXPECT_EQ(row.calibration->control_points, d.cal.control_points);
    // The model the plan's two-step used: the default (nav.csv's row sigmas, white).
    ASSERT_TRUE(row.calibration->navigation_model.has_value());
    const hp::NavigationModelRecord& m = *row.calibration->navigation_model;
    EXPECT_TRUE(m.row_sigmas);
    EXPECT_EQ(m.correlation_time_s, 0.0);
    EXPECT_EQ(m.attitude_correlation_time_s, 0.0);
    EXPECT_EQ(m.source, "given");
    hp::Calibration expected = d.cal;
    expected.navigation_model = m;
    EXPECT_EQ(hp::format_calibration_json(*row.calibration), hp::format_calibration_json(expected));
    EXPECT_EQ(row.images, d.cal.images.size());
    EXPECT_EQ(row.control_points, d.cal.control_points.size());
    EXPECT_EQ(row.sigma0_um, d.ev.sigma0_um);
    EXPECT_EQ(row.method_sigma0_um, *d.cal.sigma0_um);
    ASSERT_EQ(row.summary.checkpoints.size(), d.ev.summary.checkpoints.size());
    for (std::size_t k = 0; k < row.summary.checkpoints.size(); ++k) {
      EXPECT_EQ(row.summary.checkpoints[k].kind, d.ev.summary.checkpoints[k].kind);
      EXPECT_EQ(row.summary.checkpoints[k].count, d.ev.summary.checkpoints[k].count);
      EXPECT_EQ(row.summary.checkpoints[k].rms_m, d.ev.summary.checkpoints[k].rms_m);
    }
    EXPECT_EQ(row.checkpoints.size(), agcp_check + ngcp_check);
  };

  // Run 1: the whole block, ground_points.csv's control.
  const hc::ExperimentRun& whole = r.runs[0];
  ASSERT_EQ(whole.rows.size(), 2u);
  EXPECT_EQ(whole.control.size(), sim.control_count());
  gb::Options keep;  // as run_method: the factor kept for the two-step's propagated covariance
  keep.keep_factor = true;
  const hc::AtResult at_full = hc::run_at(full, {}, keep);
  const Direct d1 = direct(full, at_full, hc::TwoStepWeights::diagonal);
  expect_row(whole.rows[0], d1);
  EXPECT_EQ(whole.rows[0].method, "two-step");
  // Its "at" row: the AT's own adjusted check points.
  const hc::ExperimentRow& at_row = whole.rows[1];
  ASSERT_TRUE(at_row.ok) << at_row.error;
  EXPECT_FALSE(at_row.calibration.has_value());
  EXPECT_EQ(at_row.sigma0_um, at_full.solution.sigma0_um);
  ASSERT_EQ(at_row.checkpoints.size(), at_full.checkpoints.size());
  const auto at_stats = hp::checkpoint_statistics(at_full.checkpoints);
  ASSERT_EQ(at_row.summary.checkpoints.size(), at_stats.size());
  for (std::size_t k = 0; k < at_stats.size(); ++k) {
    EXPECT_EQ(at_row.summary.checkpoints[k].rms_m, at_stats[k].rms_m);
  }
  // The noise model: a direct georeferencing is worse than the AT at the check points.
  EXPECT_GT(whole.rows[0].summary.checkpoints.back().rms_m[2], at_stats.back().rms_m[2]);

  // Run 2: 4 strips, 4 spread control points (the spread function is tested above).
  const hc::ExperimentRun& cross = r.runs[1];
  const hp::Project strips = hp::select_strips(full, {1, 3, 4, 8});
  const std::vector<std::string> four = hc::spread_control_points(strips, 4);
  EXPECT_EQ(cross.control, four);
  const hp::Project selected = hp::select_control(strips, four);
  EXPECT_EQ(cross.selected.images.size(), strips.images.size());
  EXPECT_EQ(cross.selected.control_point_count(), 4u);
  const hc::AtResult at_selected = hc::run_at(selected, {}, keep);
  expect_row(cross.rows[0], direct(selected, at_selected, hc::TwoStepWeights::full));
  EXPECT_EQ(cross.rows[0].method, "two-step-full");
  expect_row(cross.rows[1], direct(selected, at_selected, hc::TwoStepWeights::diagonal));

  // Run 3: one strip with one control point: the AT is not determined; the row says so and the
  // experiment went on.
  ASSERT_EQ(r.runs[2].rows.size(), 1u);
  EXPECT_FALSE(r.runs[2].rows[0].ok);
  EXPECT_NE(r.runs[2].rows[0].error.find("AT failed"), std::string::npos)
      << r.runs[2].rows[0].error;
  EXPECT_EQ(r.failures(), 1u);
  EXPECT_EQ(progress.size(), 3u + 5u);  // a line per run and per method

  // The CSV: a header and one row per method, every row as wide as the header, numbers exact.
  const std::string csv = hc::format_experiment_csv(r);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split_csv_line(line);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) rows.push_back(split_csv_line(line));
  ASSERT_EQ(rows.size(), 5u);
  for (const auto& row : rows) EXPECT_EQ(row.size(), header.size());
  const auto col = [&](const std::string& name) {
    for (std::size_t k = 0; k < header.size(); ++k) {
      if (header[k] == name) return k;
    }
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  const std::vector<std::string>& two = rows[0];
  EXPECT_EQ(two[col("run")], "whole, all control");
  EXPECT_EQ(two[col("method")], "two-step");
  EXPECT_EQ(two[col("status")], "ok");
  EXPECT_EQ(std::stod(two[col("sigma0_um")]), d1.ev.sigma0_um);
  EXPECT_EQ(std::stod(two[col("rms_AGCP_z_m")]), d1.ev.summary.checkpoints[0].rms_m[2]);
  EXPECT_EQ(std::stod(two[col("rms_NGCP_x_m")]), d1.ev.summary.checkpoints[1].rms_m[0]);
  EXPECT_EQ(std::stod(two[col("mean_NGCP_y_m")]), d1.ev.summary.checkpoints[1].mean_m[1]);
  EXPECT_EQ(std::stod(two[col("lever_x_m")]), d1.cal.lever_arm_m[0]);
  EXPECT_EQ(std::stod(two[col("kappa_deg")]), d1.cal.boresight_opk_deg[2]);
  EXPECT_EQ(std::stoul(two[col("images")]), d1.cal.images.size());
  EXPECT_EQ(rows[4][col("status")], "failed");
  EXPECT_NE(rows[4][col("note")].find("AT failed"), std::string::npos);

  // The Markdown: the seed's units (cm, one decimal), one table line per method.
  const std::string md = hc::format_experiment_markdown(r);
  char expected[256];
  std::snprintf(expected, sizeof expected,
                "| whole, all control | two-step | %zu | %zu | %.1f | %.1f |", d1.cal.images.size(),
                d1.cal.control_points.size(), d1.ev.sigma0_um,
                d1.ev.summary.checkpoints[0].rms_m[0] * 100.0);
  EXPECT_NE(md.find(expected), std::string::npos) << expected << "\n" << md;
  EXPECT_NE(md.find("| bad | two-step |"), std::string::npos);
  const std::string html = hc::format_experiment_html(r);
  std::size_t rows_html = 0;
  for (std::size_t at = html.find("<tr class=\"row\">"); at != std::string::npos;
       at = html.find("<tr class=\"row\">", at + 1)) {
    ++rows_html;
  }
  EXPECT_EQ(rows_html, 4u);
  EXPECT_NE(html.find("<svg id=\"block-3\""), std::string::npos);

  EXPECT_EQ(hc::run_folder_name(0, "whole block, 35 GCP"), "01-whole-block-35-gcp");
  EXPECT_EQ(hc::run_folder_name(11, "--"), "12-run");
}

// A selection the project refuses is a plan error at the run's key, before anything runs.
TEST(CalibrationExperiment, SelectionErrorsNameThePlanPlace) {
  const hp::Project full = project_from_simulation(small_block());
  const auto error = [&](const std::string& text) {
    try {
      (void)hc::prepare_experiment(hc::parse_plan(text, "p.toml"), full);
    } catch (const hc::PlanError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error("[[run]]\nname = \"r\"\nstrips = [99]\nmethods = [\"at\"]\n"),
            "p.toml:3:10: run 'r': strips: strip 99 is not in nav.csv");
  EXPECT_EQ(error("[[run]]\nname = \"r\"\ncontrol = [\"A0001\", \"X\"]\nmethods = [\"at\"]\n"),
            "p.toml:3:11: run 'r': control: point 'X' is not in ground_points.csv");
  const std::string too_many =
      error("[[run]]\nname = \"r\"\nstrips = [5]\ncontrol = 40\nmethods = [\"at\"]\n");
  EXPECT_EQ(too_many.rfind("p.toml:4:11: run 'r': control = 40, but only ", 0), 0u) << too_many;
  EXPECT_NE(too_many.find("control points of ground_points.csv are seen in 2 or more images"),
            std::string::npos)
      << too_many;
  EXPECT_EQ(error("[[run]]\nname = \"r\"\nstrips = [5]\ncontrol = 1\nmethods = [\"at\"]\n"),
            "(no error)");
}
