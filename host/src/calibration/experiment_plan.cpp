// The experiment's plan (experiment.hpp, docs/experiment.md): the TOML text to a Plan, every
// error at its place in the file.
#include "georef/host/calibration/experiment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string_view>

#include <toml++/toml.h>

#include "georef/core/units.hpp"

namespace georef::host::calibration {

namespace {

std::string join(std::initializer_list<std::string_view> items) {
  std::string out;
  for (auto i : items) {
    if (!out.empty()) out += ", ";
    out += i;
  }
  return out;
}

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// What the plan's top level may hold before [[run]] tables override it per run.
struct Defaults {
  std::vector<std::string> methods;
  std::string methods_where;
  NavigationErrorModel navigation;
  double correlation_time_s = 600.0;
  std::optional<double> attitude_correlation_time_s;
};

// project.json's navigation as the plan's defaults (the plan's keys then override them), as
// `georef calibrate` takes it under its options.
void apply_project_navigation(const project::NavigationSettings& nav, Defaults& d) {
  if (nav.position_sigma_m) {
    for (std::size_t k = 0; k < 3; ++k) d.navigation.sigma[k] = (*nav.position_sigma_m)[k];
  }
  if (nav.attitude_sigma_mgon) {
    for (std::size_t k = 0; k < 3; ++k) {
      d.navigation.sigma[3 + k] = core::mgon_to_rad((*nav.attitude_sigma_mgon)[k]);
    }
  }
  if (nav.row_sigmas) d.navigation.row_sigmas = *nav.row_sigmas;
  if (nav.max_gap_s) d.navigation.max_gap_s = *nav.max_gap_s;
  if (nav.position_correlation_s || nav.attitude_correlation_s) {
    const double T_position = nav.position_correlation_s.value_or(0.0);
    const double T_attitude = nav.attitude_correlation_s.value_or(T_position);
    d.navigation.correlation_time_s = T_position;
    d.navigation.attitude_correlation_time_s = T_attitude;
    // The -corr methods need T > 0; a white group of project.json keeps their default.
    if (T_position > 0.0) d.correlation_time_s = T_position;
    if (T_attitude > 0.0) d.attitude_correlation_time_s = T_attitude;
  }
}

class PlanReader {
 public:
  explicit PlanReader(std::string file) : file_(std::move(file)) {}

  [[nodiscard]] std::string where(const toml::source_region& src) const {
    return file_ + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
  }
  [[nodiscard]] std::string where(const toml::node& node) const { return where(node.source()); }

  [[noreturn]] void fail(const std::string& at, const std::string& context, const std::string& key,
                         const std::string& what) const {
    throw PlanError(at + ": " + context + key + ": " + what);
  }

  // Keys of `table` must be in `allowed` (a typo is an error at its own line).
  void check_keys(const toml::table& table, std::initializer_list<std::string_view> allowed,
                  const std::string& context) const {
    for (auto&& [key, value] : table) {
      bool known = false;
      for (auto a : allowed) known = known || key.str() == a;
      if (!known) {
        fail(where(key.source()), context, std::string(key.str()),
             "unknown key; expected one of " + join(allowed));
      }
    }
  }

  [[nodiscard]] std::string string(const toml::node& n, const std::string& context,
                                   const std::string& key) const {
    if (!n.is_string() || n.as_string()->get().empty()) {
      fail(where(n), context, key, "expected a non-empty string");
    }
    return n.as_string()->get();
  }

  [[nodiscard]] double positive(const toml::node& n, const std::string& context,
                                const std::string& key, const std::string& unit) const {
    double v = 0.0;
    if (n.is_integer()) {
      v = static_cast<double>(n.as_integer()->get());
    } else if (n.is_floating_point()) {
      v = n.as_floating_point()->get();
    } else {
      fail(where(n), context, key, "expected a number > 0 (" + unit + ")");
    }
    if (!std::isfinite(v) || v <= 0.0) {
      fail(where(n), context, key, "expected a number > 0 (" + unit + "), not " + number_text(v));
    }
    return v;
  }

  [[nodiscard]] std::array<double, 3> triple(const toml::node& n, const std::string& context,
                                             const std::string& key, const std::string& unit,
                                             bool must_be_positive) const {
    const std::string expected = std::string("expected an array of 3 ") +
                                 (must_be_positive ? "numbers > 0" : "finite numbers") + " (" +
                                 unit + ")";
    const toml::array* a = n.as_array();
    if (a == nullptr || a->size() != 3) fail(where(n), context, key, expected);
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      double v = std::numeric_limits<double>::quiet_NaN();
      if (e.is_integer()) {
        v = static_cast<double>(e.as_integer()->get());
      } else if (e.is_floating_point()) {
        v = e.as_floating_point()->get();
      }
      if (!std::isfinite(v) || (must_be_positive && v <= 0.0))
        fail(where(e), context, key, expected);
      out[i] = v;
    }
    return out;
  }

  [[nodiscard]] bool boolean(const toml::node& n, const std::string& context,
                             const std::string& key) const {
    if (!n.is_boolean()) fail(where(n), context, key, "expected true or false");
    return n.as_boolean()->get();
  }

  // methods = ["two-step", ...]: known names, unique, at least one.
  [[nodiscard]] std::vector<std::string> methods(const toml::node& n,
                                                 const std::string& context) const {
    const toml::array* a = n.as_array();
    if (a == nullptr || a->empty()) {
      fail(where(n), context, "methods",
           "expected a non-empty array of method names (" + method_list() + ")");
    }
    std::vector<std::string> out;
    for (const toml::node& e : *a) {
      if (!e.is_string()) {
        fail(where(e), context, "methods", "expected method names (" + method_list() + ")");
      }
      const std::string m = e.as_string()->get();
      const auto& known = method_names();
      if (std::find(known.begin(), known.end(), m) == known.end()) {
        fail(where(e), context, "methods",
             "unknown method '" + m + "'; expected one of " + method_list());
      }
      if (std::find(out.begin(), out.end(), m) != out.end()) {
        fail(where(e), context, "methods", "'" + m + "' appears twice");
      }
      out.push_back(m);
    }
    return out;
  }

  // The navigation keys shared by the top level and the runs.
  void navigation(const toml::table& t, const std::string& context, NavigationErrorModel& model,
                  double& correlation_time_s) const {
    if (const toml::node* n = t.get("nav_position_sigma_m")) {
      const auto s = triple(*n, context, "nav_position_sigma_m", "metres: east, north, up", true);
      model.sigma[0] = s[0];
      model.sigma[1] = s[1];
      model.sigma[2] = s[2];
    }
    if (const toml::node* n = t.get("nav_attitude_sigma_mgon")) {
      const auto s =
          triple(*n, context, "nav_attitude_sigma_mgon", "mgon: roll, pitch, heading", true);
      for (std::size_t k = 0; k < 3; ++k) model.sigma[3 + k] = core::mgon_to_rad(s[k]);
    }
    if (const toml::node* n = t.get("nav_row_sigmas")) {
      model.row_sigmas = boolean(*n, context, "nav_row_sigmas");
    }
    if (const toml::node* n = t.get("nav_correlation_s")) {
      correlation_time_s = positive(*n, context, "nav_correlation_s", "seconds");
    }
  }

 private:
  std::string file_;
};

const std::initializer_list<std::string_view> kTopKeys = {"title",
                                                          "nominal_boresight_deg",
                                                          "methods",
                                                          "nav_position_sigma_m",
                                                          "nav_attitude_sigma_mgon",
                                                          "nav_row_sigmas",
                                                          "nav_correlation_s",
                                                          "run"};
const std::initializer_list<std::string_view> kRunKeys = {"name",
                                                          "strips",
                                                          "control",
                                                          "methods",
                                                          "start",
                                                          "nav_position_sigma_m",
                                                          "nav_attitude_sigma_mgon",
                                                          "nav_row_sigmas",
                                                          "nav_correlation_s"};

// strips = [1, 3]: nav.csv strip numbers >= 1, each once; omitted: every image.
void parse_strips(const PlanReader& r, const toml::table& t, const std::string& context,
                  PlanRun& run) {
  if (const toml::node* n = t.get("strips")) {
    run.strips_where = r.where(*n);
    const toml::array* a = n->as_array();
    if (a == nullptr)
      r.fail(run.strips_where, context, "strips",
             "expected an array of strip numbers >= 1 ([] for all)");
    for (const toml::node& e : *a) {
      if (!e.is_integer() || e.as_integer()->get() < 1 ||
          e.as_integer()->get() > std::numeric_limits<int>::max()) {
        r.fail(r.where(e), context, "strips", "expected strip numbers >= 1 (nav.csv's strip)");
      }
      const int s = static_cast<int>(e.as_integer()->get());
      if (std::find(run.strips.begin(), run.strips.end(), s) != run.strips.end()) {
        r.fail(r.where(e), context, "strips", "strip " + std::to_string(s) + " appears twice");
      }
      run.strips.push_back(s);
    }
  } else {
    run.strips_where = run.where;
  }
}

// control = "all" | ["A0001", ...] | N; omitted: "all".
void parse_control(const PlanReader& r, const toml::table& t, const std::string& context,
                   PlanRun& run) {
  const std::string control_expected =
      "expected \"all\", an array of ground point ids or a count >= 1";
  if (const toml::node* n = t.get("control")) {
    run.control_where = r.where(*n);
    if (n->is_string()) {
      if (n->as_string()->get() != "all") {
        r.fail(run.control_where, context, "control",
               control_expected + ", not \"" + n->as_string()->get() + "\"");
      }
      run.control = ControlChoice::file;
    } else if (n->is_integer()) {
      if (n->as_integer()->get() < 1 || n->as_integer()->get() > 1000000) {
        r.fail(run.control_where, context, "control",
               control_expected + ", not " + std::to_string(n->as_integer()->get()));
      }
      run.control = ControlChoice::count;
      run.control_count = static_cast<std::size_t>(n->as_integer()->get());
    } else if (const toml::array* a = n->as_array()) {
      if (a->empty()) r.fail(run.control_where, context, "control", control_expected + ", not []");
      run.control = ControlChoice::list;
      for (const toml::node& e : *a) {
        if (!e.is_string() || e.as_string()->get().empty()) {
          r.fail(r.where(e), context, "control", "expected ground point ids (strings)");
        }
        const std::string id = e.as_string()->get();
        if (std::find(run.control_ids.begin(), run.control_ids.end(), id) !=
            run.control_ids.end()) {
          r.fail(r.where(e), context, "control", "point '" + id + "' appears twice");
        }
        run.control_ids.push_back(id);
      }
    } else {
      r.fail(run.control_where, context, "control", control_expected);
    }
  } else {
    run.control_where = run.where;
  }
}

// start = "two-step" | "nominal" | an earlier run with a two-step or two-step-full method.
void parse_start(const PlanReader& r, const toml::table& t, const std::string& context,
                 const std::vector<PlanRun>& earlier, PlanRun& run) {
  run.start_where = run.where;
  if (const toml::node* n = t.get("start")) {
    run.start_where = r.where(*n);
    run.start = r.string(*n, context, "start");
    if (run.start != "two-step" && run.start != "nominal") {
      const auto e = std::find_if(earlier.begin(), earlier.end(),
                                  [&](const PlanRun& p) { return p.name == run.start; });
      if (e == earlier.end()) {
        r.fail(run.start_where, context, "start",
               "expected \"two-step\", \"nominal\" or the name of an earlier run, not \"" +
                   run.start + "\"");
      }
      const auto has = [&](const char* m) {
        return std::find(e->methods.begin(), e->methods.end(), m) != e->methods.end();
      };
      if (!has("two-step") && !has("two-step-full")) {
        r.fail(run.start_where, context, "start",
               "run '" + run.start + "' has no two-step or two-step-full method to start from");
      }
    }
  }
}

PlanRun parse_run(const PlanReader& r, const toml::table& t, std::size_t index, const Defaults& d,
                  const std::vector<PlanRun>& earlier) {
  PlanRun run;
  run.where = r.where(t);
  // The name first, so that every later message can say which run it is about.
  std::string context = "run " + std::to_string(index + 1) + ": ";
  const toml::node* name = t.get("name");
  if (name == nullptr) {
    r.check_keys(t, kRunKeys, context);
    throw PlanError(run.where + ": " + context + "name: missing; expected a non-empty string");
  }
  run.name = r.string(*name, context, "name");
  for (const PlanRun& e : earlier) {
    if (e.name == run.name) {
      r.fail(r.where(*name), context, "name",
             "'" + run.name + "' is the name of an earlier run (at " + e.where + ")");
    }
  }
  context = "run '" + run.name + "': ";
  r.check_keys(t, kRunKeys, context);

  parse_strips(r, t, context, run);
  parse_control(r, t, context, run);
  if (const toml::node* n = t.get("methods")) {
    run.methods = r.methods(*n, context);
  } else if (!d.methods.empty()) {
    run.methods = d.methods;
  } else {
    throw PlanError(run.where + ": " + context +
                    "methods: missing (no top-level methods either); expected an array of " +
                    method_list());
  }
  parse_start(r, t, context, earlier, run);

  run.navigation = d.navigation;
  run.correlation_time_s = d.correlation_time_s;
  run.attitude_correlation_time_s = d.attitude_correlation_time_s;
  r.navigation(t, context, run.navigation, run.correlation_time_s);
  // The run's own nav_correlation_s is one T for both groups, as the top level's.
  if (t.get("nav_correlation_s") != nullptr) run.attitude_correlation_time_s.reset();
  return run;
}

}  // namespace

Plan parse_plan(const std::string& text, const std::string& name,
                const project::NavigationSettings* project_navigation) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw PlanError(name + ":" + std::to_string(src.begin.line) + ":" +
                    std::to_string(src.begin.column) + ": " + std::string(e.description()));
  }
  const PlanReader r(name);
  r.check_keys(root, kTopKeys, "");
  Plan plan;
  plan.file = name;
  plan.text = text;
  plan.title = "georef experiment";
  if (const toml::node* n = root.get("title")) plan.title = r.string(*n, "", "title");
  if (const toml::node* n = root.get("nominal_boresight_deg")) {
    const auto b = r.triple(*n, "", "nominal_boresight_deg", "degrees: omega, phi, kappa", false);
    plan.nominal_mount.boresight = {core::deg_to_rad(b[0]), core::deg_to_rad(b[1]),
                                    core::deg_to_rad(b[2])};
    core::CameraMountModel check;
    if (const core::ConfigCheck c = check.configure(plan.nominal_mount); !c.ok()) {
      r.fail(r.where(*n), "", "nominal_boresight_deg", std::string("expected ") + c.expected);
    }
  }
  Defaults d;
  if (project_navigation != nullptr) apply_project_navigation(*project_navigation, d);
  if (const toml::node* n = root.get("methods")) d.methods = r.methods(*n, "");
  r.navigation(root, "", d.navigation, d.correlation_time_s);
  if (root.get("nav_correlation_s") != nullptr) d.attitude_correlation_time_s.reset();

  const toml::node* runs = root.get("run");
  if (runs == nullptr) {
    throw PlanError(name + ":1:1: run: missing; expected at least one [[run]] table");
  }
  const toml::array* a = runs->as_array();
  if (a == nullptr || a->empty() || !a->is_array_of_tables()) {
    r.fail(r.where(*runs), "", "run", "expected [[run]] tables");
  }
  for (std::size_t i = 0; i < a->size(); ++i) {
    plan.runs.push_back(parse_run(r, *a->get(i)->as_table(), i, d, plan.runs));
  }
  return plan;
}

Plan read_plan(const std::filesystem::path& path,
               const project::NavigationSettings* project_navigation) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PlanError(path.string() + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw PlanError(path.string() + ": read error");
  return parse_plan(text.str(), path.string(), project_navigation);
}

}  // namespace georef::host::calibration
