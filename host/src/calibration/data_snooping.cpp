#include "georef/host/calibration/data_snooping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <unordered_set>
#include <utility>

#include "georef/host/project/atomic_write.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

const char* to_string(SnoopedKind kind) {
  return kind == SnoopedKind::image_point ? "image" : "control";
}

namespace {

std::string number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", value);
  return buf;
}

void check_options(const SnoopingOptions& o) {
  const auto bad = [](const char* field, const char* expected, double value) {
    throw CalibrationError(std::string("data snooping: ") + field + ": expected " + expected +
                           ", got " + number(value));
  };
  if (!std::isfinite(o.critical_w) || o.critical_w <= 0.0) bad("critical_w", "> 0", o.critical_w);
  if (!(o.min_redundancy >= 0.0 && o.min_redundancy < 1.0)) {
    bad("min_redundancy", "a value in [0, 1)", o.min_redundancy);
  }
  if (!(o.batch_factor >= 1.0)) bad("batch_factor", ">= 1 (or infinity)", o.batch_factor);
  if (o.max_iterations < 1) bad("max_iterations", ">= 1", o.max_iterations);
}

// One tested observation (image point or control point) of an AT run: its largest |w|.
struct Candidate {
  SnoopedKind kind = SnoopedKind::image_point;
  std::size_t index = 0;    // into the problem's image_observations() or control_points()
  std::uint32_t image = 0;  // bundle indices
  std::uint32_t point = 0;
  int component = 0;  // 0..1 (x, y) or 0..2 (e, n, u)
  double w = 0.0;
  double redundancy = 0.0;
  double residual = 0.0;  // um or m
  double sigma = 0.0;     // um or m
};

constexpr char kImageAxis[2] = {'x', 'y'};
constexpr char kControlAxis[3] = {'e', 'n', 'u'};

struct Tests {
  std::vector<Candidate> above;  // |w| > critical, worst first
  std::vector<Untestable> untestable;
  std::size_t tested = 0;
  double max_abs_w = 0.0;
  std::string worst;
};

Tests run_tests(const AtProblem& at, const bundle::Solution& s, const SnoopingOptions& o) {
  const bundle::Problem& problem = at.problem;
  Tests t;
  const auto& obs = problem.image_observations();
  if (s.image_redundancy.size() != obs.size() ||
      s.control_redundancy.size() != problem.control_points().size()) {
    throw CalibrationError("data snooping: the AT returned no redundancy numbers");
  }
  std::optional<Candidate> worst;
  const auto consider = [&](const Candidate& c) {
    ++t.tested;
    if (!worst || std::abs(c.w) > std::abs(worst->w)) worst = c;
  };
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const bundle::ImageObservation& ob = obs[k];
    const double sigma_um = ob.sigma_mm * 1000.0;
    std::optional<Candidate> best;
    for (int c = 0; c < 2; ++c) {
      const double red = s.image_redundancy[k][c];
      if (!(red >= o.min_redundancy)) {  // (a NaN would be untestable too)
        t.untestable.push_back({SnoopedKind::image_point, problem.image_name(ob.image),
                                problem.point_name(ob.point), kImageAxis[c], red});
        continue;
      }
      const double v_um = s.image_residuals_mm[k][c] * 1000.0;
      const Candidate cand{SnoopedKind::image_point,           k,   ob.image, ob.point, c,
                           v_um / (sigma_um * std::sqrt(red)), red, v_um,     sigma_um};
      consider(cand);
      if (!best || std::abs(cand.w) > std::abs(best->w)) best = cand;
    }
    if (best && std::abs(best->w) > o.critical_w) t.above.push_back(*best);
  }
  if (o.test_control) {
    const auto& controls = problem.control_points();
    for (std::size_t k = 0; k < controls.size(); ++k) {
      const bundle::ControlObservation& co = controls[k];
      // build_at_problem's control weights are diagonal (sigma_en, sigma_en, sigma_u), so the
      // whitened components are the L axes; a zero row is a free axis (no observation).
      const Eigen::Vector3d e = co.sqrt_weight * s.control_residuals_m[k];
      std::optional<Candidate> best;
      for (int c = 0; c < 3; ++c) {
        if (co.sqrt_weight.row(c).isZero()) continue;
        const double red = s.control_redundancy[k][c];
        if (!(red >= o.min_redundancy)) {
          t.untestable.push_back(
              {SnoopedKind::control_point, {}, problem.point_name(co.point), kControlAxis[c], red});
          continue;
        }
        const Candidate cand{SnoopedKind::control_point,
                             k,
                             0,
                             co.point,
                             c,
                             e[c] / std::sqrt(red),
                             red,
                             s.control_residuals_m[k][c],
                             1.0 / co.sqrt_weight(c, c)};
        consider(cand);
        if (!best || std::abs(cand.w) > std::abs(best->w)) best = cand;
      }
      if (best && std::abs(best->w) > o.critical_w) t.above.push_back(*best);
    }
  }
  std::sort(t.above.begin(), t.above.end(),
            [](const Candidate& a, const Candidate& b) { return std::abs(a.w) > std::abs(b.w); });
  if (worst) {
    t.max_abs_w = std::abs(worst->w);
    t.worst =
        worst->kind == SnoopedKind::image_point
            ? "image " + problem.image_name(worst->image) + " point " +
                  problem.point_name(worst->point) + " " + kImageAxis[worst->component]
            : "control " + problem.point_name(worst->point) + " " + kControlAxis[worst->component];
  }
  return t;
}

// The rejections of one iteration: the worst, then every further candidate far above the critical
// value whose image and point no rejection of this iteration has touched. A blunder shifts the
// residuals of its own point's other rays (through the point) and of its image's other points
// (through the EO) most; observations sharing neither are affected only at second hand.
std::vector<Candidate> select(const std::vector<Candidate>& above, const SnoopingOptions& o) {
  std::vector<Candidate> chosen;
  if (above.empty()) return chosen;
  chosen.push_back(above.front());
  if (!std::isfinite(o.batch_factor)) return chosen;
  std::unordered_set<std::uint32_t> images, points;
  const auto mark = [&](const Candidate& c) {
    if (c.kind == SnoopedKind::image_point) images.insert(c.image);
    points.insert(c.point);
  };
  mark(above.front());
  const double far = o.batch_factor * o.critical_w;
  for (std::size_t k = 1; k < above.size() && std::abs(above[k].w) >= far; ++k) {
    const Candidate& c = above[k];
    if (points.count(c.point) != 0) continue;
    if (c.kind == SnoopedKind::image_point && images.count(c.image) != 0) continue;
    chosen.push_back(c);
    mark(c);
  }
  return chosen;
}

// The AT problem of the next iteration derived from the last one: the rejected observations
// removed, the rejected control points freed, and the last solution as initial values, so that
// Gauss-Newton starts within the rejections' effect (cm) of the answer instead of at the
// navigation (m, 0.7 deg of boresight) and build_at_problem's forward intersections are skipped.
// It applies build_at_problem's rule that a point that is not control needs two images (and
// leaves out images without points); its no-depth rule (base angle < 2 deg) is left to the final
// run_at on the cleaned project, which snoop() always makes.
AtProblem derive_problem(const AtProblem& last, const bundle::Solution& solution,
                         const hp::Project& current, const std::vector<bool>& removed_observation,
                         const std::vector<bool>& freed_point, const AtOptions& options) {
  const bundle::Problem& prev = last.problem;
  const auto& obs = prev.image_observations();
  std::vector<bool> control(prev.point_count(), false);
  for (const bundle::ControlObservation& c : prev.control_points()) {
    control[c.point] = !freed_point[c.point];
  }
  std::vector<std::size_t> rays(prev.point_count(), 0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!removed_observation[k]) ++rays[obs[k].point];
  }
  std::vector<bool> keep(obs.size(), false);
  std::vector<std::size_t> per_image(prev.image_count(), 0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const std::uint32_t j = obs[k].point;
    keep[k] = !removed_observation[k] && (control[j] || rays[j] >= 2);
    if (keep[k]) ++per_image[obs[k].image];
  }
  AtProblem at(prev.interior());
  std::vector<std::int64_t> new_point(prev.point_count(), -1);
  try {
    for (std::uint32_t i = 0; i < prev.image_count(); ++i) {
      if (per_image[i] == 0) continue;
      at.problem.add_image(prev.image_name(i), solution.poses[i]);
      at.project_image.push_back(last.project_image[i]);
    }
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!keep[k]) continue;
      const bundle::ImageObservation& o = obs[k];
      const std::string& name = prev.point_name(o.point);
      at.problem.add_image_observation(prev.image_name(o.image), name, o.xy_mm.x(), o.xy_mm.y(),
                                       o.sigma_mm * 1000.0);
      if (new_point[o.point] < 0) {
        new_point[o.point] = static_cast<std::int64_t>(at.project_point.size());
        at.project_point.push_back(current.point_index.at(name));
        at.problem.set_point_initial(name, solution.points_L[o.point]);
      }
      ++at.image_points;
    }
    for (const bundle::ControlObservation& c : prev.control_points()) {
      if (!control[c.point] || new_point[c.point] < 0) continue;
      const std::string& name = prev.point_name(c.point);
      const hp::GroundPoint& g =
          current.ground_points[current.points[current.point_index.at(name)].ground];
      at.problem.add_control_point(name, g.p_L,
                                   g.sigma_en_m.value_or(options.default_control_sigma_en_m),
                                   g.sigma_u_m.value_or(options.default_control_sigma_u_m));
      ++at.control_points;
    }
  } catch (const bundle::InputError& e) {
    throw CalibrationError(e.what());
  }
  return at;
}

}  // namespace

SnoopingResult snoop(const hp::Project& project, const AtOptions& at_options,
                     const bundle::Options& solver, const SnoopingOptions& options,
                     const std::function<void(const SnoopingIteration&)>& on_iteration) {
  check_options(options);
  bundle::Options so = solver;
  so.compute_covariance = true;  // the redundancy numbers come with the point covariances
  so.compute_point_covariance = true;
  hp::Project current = project;
  std::vector<Rejection> rejections;
  // The adjustment being tested: a full run_at of `current` (`fresh`), or a problem derived from
  // the previous one (`derived` with `derived_solution`).
  std::optional<AtResult> fresh;
  std::optional<AtProblem> derived;
  bundle::Solution derived_solution;
  Tests tests;
  int iteration = 0;
  bool converged = false;
  std::size_t rejected_image = 0, rejected_control = 0;
  const auto run_fresh = [&]() {
    try {
      fresh.emplace(run_at(current, at_options, so));
    } catch (const CalibrationError& e) {
      throw CalibrationError("data snooping iteration " + std::to_string(iteration) + ": " +
                             e.what());
    }
    derived.reset();
  };
  while (iteration < options.max_iterations) {
    ++iteration;
    const auto t0 = std::chrono::steady_clock::now();
    // The last allowed run is the result, so it is a run_at of the project it adjusted.
    if (iteration == options.max_iterations) derived.reset();
    if (!fresh && !derived) run_fresh();
    if (derived) {
      derived_solution = bundle::solve(derived->problem, so);
      if (!derived_solution.ok()) run_fresh();  // let run_at judge (and name) the defect
    }
    tests = fresh ? run_tests(fresh->at, fresh->solution, options)
                  : run_tests(*derived, derived_solution, options);
    if (tests.above.empty() && !fresh) {
      // The derived problem is clean: confirm on the project's own AT, which is the result.
      run_fresh();
      tests = run_tests(fresh->at, fresh->solution, options);
    }
    const AtProblem& tested = fresh ? fresh->at : *derived;
    const bundle::Solution& tested_solution = fresh ? fresh->solution : derived_solution;
    converged = tests.above.empty();
    std::vector<Candidate> chosen;
    if (!converged && iteration < options.max_iterations) chosen = select(tests.above, options);
    const bundle::Problem& problem = tested.problem;
    std::vector<bool> removed(problem.image_observations().size(), false);
    std::vector<bool> freed(problem.point_count(), false);
    std::unordered_set<std::uint64_t> drop;
    for (const Candidate& c : chosen) {
      Rejection rej;
      rej.iteration = iteration;
      rej.kind = c.kind;
      rej.point = problem.point_name(c.point);
      rej.w = c.w;
      rej.redundancy = c.redundancy;
      rej.residual = c.residual;
      rej.sigma = c.sigma;
      const std::size_t pp = tested.project_point[c.point];
      if (c.kind == SnoopedKind::image_point) {
        rej.image = problem.image_name(c.image);
        rej.component = kImageAxis[c.component];
        removed[c.index] = true;
        drop.insert((static_cast<std::uint64_t>(tested.project_image[c.image]) << 32) | pp);
        ++rejected_image;
      } else {
        rej.component = kControlAxis[c.component];
        freed[c.point] = true;
        current.ground_points.at(current.points.at(pp).ground).role = hp::Role::check;
        ++rejected_control;
      }
      rejections.push_back(std::move(rej));
    }
    if (on_iteration) {
      SnoopingIteration it;
      it.iteration = iteration;
      it.sigma0_um = tested_solution.sigma0_um;
      it.redundancy = tested_solution.redundancy;
      it.tested = tests.tested;
      it.untestable = tests.untestable.size();
      it.above_critical = tests.above.size();
      it.max_abs_w = tests.max_abs_w;
      it.worst = tests.worst;
      it.rejected = chosen.size();
      it.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      on_iteration(it);
    }
    if (chosen.empty()) break;
    std::erase_if(current.image_points, [&](const hp::ImagePoint& ip) {
      return drop.count((static_cast<std::uint64_t>(ip.image) << 32) | ip.point) != 0;
    });
    hp::reindex(current);
    AtProblem next = derive_problem(tested, tested_solution, current, removed, freed, at_options);
    fresh.reset();
    derived.emplace(std::move(next));
  }
  SnoopingResult result{
      std::move(current), std::move(*fresh), std::move(rejections), std::move(tests.untestable),
      iteration,          converged,         rejected_image,        rejected_control,
      tests.max_abs_w};
  return result;
}

const char* rejected_csv_header() {
  return "iteration,kind,image,point,component,w,redundancy,residual_um,sigma_um,residual_m,"
         "sigma_m";
}

void write_rejected_csv(const std::filesystem::path& path, const std::vector<Rejection>& rows) {
  hp::AtomicFile f(path);
  f.printf("%s\n", rejected_csv_header());
  for (const Rejection& r : rows) {
    if (r.kind == SnoopedKind::image_point) {
      f.printf("%d,image,%s,%s,%c,%.3f,%.4f,%.2f,%.2f,,\n", r.iteration, r.image.c_str(),
               r.point.c_str(), r.component, r.w, r.redundancy, r.residual, r.sigma);
    } else {
      f.printf("%d,control,,%s,%c,%.3f,%.4f,,,%.4f,%.4f\n", r.iteration, r.point.c_str(),
               r.component, r.w, r.redundancy, r.residual, r.sigma);
    }
  }
  f.commit();
}

const char* untestable_csv_header() {
  return "kind,image,point,component,redundancy";
}

void write_untestable_csv(const std::filesystem::path& path, const std::vector<Untestable>& rows) {
  hp::AtomicFile f(path);
  f.printf("%s\n", untestable_csv_header());
  for (const Untestable& u : rows) {
    f.printf("%s,%s,%s,%c,%.4f\n", to_string(u.kind), u.image.c_str(), u.point.c_str(), u.component,
             u.redundancy);
  }
  f.commit();
}

}  // namespace georef::host::calibration
