#include "georef/host/project/simulate.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numeric>
#include <random>

#include <nlohmann/json.hpp>

#include "georef/core/geodetic.hpp"
#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/camera_json.hpp"

namespace georef::host::project {
namespace fs = std::filesystem;
using core::deg_to_rad;
using core::kPi;
using core::mgon_to_rad;
using core::rad_to_deg;
using core::rad_to_mgon;

namespace {

constexpr double kTwoPi = 2.0 * kPi;

// --- random numbers: mt19937_64 (its output is fixed by the standard) with our own uniform and
// normal transforms, so that a seed gives the same block with every standard library. ----------

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t stream) : gen_(splitmix64(seed ^ splitmix64(stream))) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0;
    do {
      u = uniform();
    } while (u <= 0.0);
    const double v = uniform();
    const double r = std::sqrt(-2.0 * std::log(u));
    spare_ = r * std::sin(kTwoPi * v);
    has_spare_ = true;
    return r * std::cos(kTwoPi * v);
  }
  std::uint64_t below(std::uint64_t n) {
    return static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
  }

 private:
  std::mt19937_64 gen_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

enum Stream : std::uint64_t { kGeometry = 1, kNav = 2, kImage = 3, kSurvey = 4, kBlunder = 5 };

// --- the block --------------------------------------------------------------------------------

struct Wander {
  double lateral_m = 4.0, lateral_period_s = 70.0, lateral_phase = 0.0;
  double vertical_m = 3.0, vertical_period_s = 90.0, vertical_phase = 0.0;
  double roll1_rad = deg_to_rad(0.8), roll1_period_s = 47.0, roll1_phase = 0.0;
  double roll2_rad = deg_to_rad(0.3), roll2_period_s = 13.0, roll2_phase = 0.0;
  double pitch0_rad = deg_to_rad(1.2);
  double pitch1_rad = deg_to_rad(0.3), pitch1_period_s = 61.0, pitch1_phase = 0.0;
  double crab1_rad = deg_to_rad(0.3), crab1_period_s = 37.0, crab1_phase = 0.0;
};

struct Pass {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // first exposure, L horizontal
  Eigen::Vector2d dir = Eigen::Vector2d::UnitX();
  Eigen::Vector2d left = Eigen::Vector2d::UnitY();
  double t0 = 0.0;
  int images = 0;
  double crab_rad = 0.0;
  Wander w;
};

struct ImuState {
  core::Geodetic imu;
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
  core::RollPitchHeading rph;
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();
};

class Trajectory {
 public:
  Trajectory(const core::LocalFrame& frame, double height_m, double speed_mps)
      : frame_(frame), height_m_(height_m), speed_(speed_mps) {}

  [[nodiscard]] Eigen::Vector3d position_L(const Pass& p, double t, core::Geodetic* geo) const {
    const double tau = t - p.t0;
    const Eigen::Vector2d h =
        p.start + p.dir * (speed_ * tau) +
        p.left *
            (p.w.lateral_m * std::sin(kTwoPi * tau / p.w.lateral_period_s + p.w.lateral_phase));
    core::Geodetic g = frame_.geodetic_from_local(Eigen::Vector3d(h.x(), h.y(), 0.0));
    g.h_ell_m = height_m_ + p.w.vertical_m *
                                std::sin(kTwoPi * tau / p.w.vertical_period_s + p.w.vertical_phase);
    if (geo != nullptr) *geo = g;
    return frame_.local_from_geodetic(g);
  }

  // Attitude at t; v_n from the motion, heading = track + crab.
  [[nodiscard]] core::RollPitchHeading attitude(const Pass& p, double t, core::Geodetic* geo,
                                                Eigen::Vector3d* p_L, Eigen::Vector3d* v_n) const {
    constexpr double h = 0.005;
    core::Geodetic g;
    const Eigen::Vector3d here = position_L(p, t, &g);
    const Eigen::Vector3d v_L =
        (position_L(p, t + h, nullptr) - position_L(p, t - h, nullptr)) / (2.0 * h);
    const Eigen::Vector3d vn = frame_.R_L_n(g.lat_rad, g.lon_rad).transpose() * v_L;
    const double track = std::atan2(vn.y(), vn.x());
    const double tau = t - p.t0;
    const Wander& w = p.w;
    core::RollPitchHeading rph;
    rph.roll_rad = w.roll1_rad * std::sin(kTwoPi * tau / w.roll1_period_s + w.roll1_phase) +
                   w.roll2_rad * std::sin(kTwoPi * tau / w.roll2_period_s + w.roll2_phase);
    rph.pitch_rad =
        w.pitch0_rad + w.pitch1_rad * std::sin(kTwoPi * tau / w.pitch1_period_s + w.pitch1_phase);
    rph.heading_rad =
        core::wrap_two_pi(track + p.crab_rad +
                          w.crab1_rad * std::sin(kTwoPi * tau / w.crab1_period_s + w.crab1_phase));
    if (geo != nullptr) *geo = g;
    if (p_L != nullptr) *p_L = here;
    if (v_n != nullptr) *v_n = vn;
    return rph;
  }

  [[nodiscard]] ImuState state(const Pass& p, double t) const {
    ImuState s;
    s.rph = attitude(p, t, &s.imu, &s.p_L, &s.v_n);
    // Body rates of b relative to the Earth, in b (as georefd's EO log has them): the skew part
    // of R_G_b^T dR_G_b/dt, R_G_b = R_G_n(lat, lon) R_n_b.
    constexpr double h = 0.05;
    const auto R_G_b = [&](double at) {
      core::Geodetic g;
      const core::RollPitchHeading a = attitude(p, at, &g, nullptr, nullptr);
      return Eigen::Matrix3d(core::R_G_n(g.lat_rad, g.lon_rad) * core::R_n_b_from_rph(a));
    };
    const Eigen::Matrix3d R =
        core::R_G_n(s.imu.lat_rad, s.imu.lon_rad) * core::R_n_b_from_rph(s.rph);
    const Eigen::Matrix3d W = R.transpose() * (R_G_b(t + h) - R_G_b(t - h)) / (2.0 * h);
    s.omega_b = Eigen::Vector3d(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
                                0.5 * (W(1, 0) - W(0, 1)));
    return s;
  }

 private:
  const core::LocalFrame& frame_;
  double height_m_;
  double speed_;
};

double terrain_h(const BlockDesign& d, double x, double y) {
  const double u = 0.6 * std::sin(kTwoPi * x / 5000.0 + 0.7) * std::cos(kTwoPi * y / 3700.0 + 0.3) +
                   0.4 * std::sin(kTwoPi * (x + y) / 2300.0 + 1.9);
  return d.terrain_h_m + d.terrain_amplitude_m * u;
}

// Images indexed by the horizontal position of their projection centre.
class ImageGrid {
 public:
  ImageGrid(const std::vector<SimImage>& images, double cell_m) : images_(images), cell_(cell_m) {
    for (std::size_t i = 0; i < images.size(); ++i) {
      const Eigen::Vector3d& p = images[i].camera.p_c_L;
      cells_[key(cell_of(p.x()), cell_of(p.y()))].push_back(static_cast<std::uint32_t>(i));
    }
  }
  template <typename F>
  void near(double x, double y, F&& f) const {
    const long long cx = cell_of(x), cy = cell_of(y);
    for (long long dx = -1; dx <= 1; ++dx) {
      for (long long dy = -1; dy <= 1; ++dy) {
        const auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (std::uint32_t i : it->second) f(i);
      }
    }
  }

 private:
  [[nodiscard]] long long cell_of(double v) const {
    return static_cast<long long>(std::floor(v / cell_));
  }
  static std::uint64_t key(long long cx, long long cy) {
    return (static_cast<std::uint64_t>(cx + (1ll << 31)) << 32) ^
           static_cast<std::uint64_t>(cy + (1ll << 31));
  }
  const std::vector<SimImage>& images_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

struct Sighting {
  std::uint32_t image;
  double x_mm, y_mm;
};

std::vector<Sighting> sightings(const ImageGrid& grid, const std::vector<SimImage>& images,
                                const InteriorOrientation& io, const Eigen::Vector3d& p_L) {
  std::vector<Sighting> out;
  const double hw = 0.5 * io.format_w_mm, hh = 0.5 * io.format_h_mm;
  grid.near(p_L.x(), p_L.y(), [&](std::uint32_t i) {
    const core::CameraPoseLocal& c = images[i].camera;
    const Eigen::Vector3d v_c = c.R_L_c.transpose() * (p_L - c.p_c_L);
    if (v_c.z() >= 0.0) return;
    const Eigen::Vector2d xy = project_camera_point_mm(io, v_c);
    if (std::abs(xy.x()) <= hw && std::abs(xy.y()) <= hh) out.push_back({i, xy.x(), xy.y()});
  });
  std::sort(out.begin(), out.end(),
            [](const Sighting& a, const Sighting& b) { return a.image < b.image; });
  return out;
}

std::string padded_id(char prefix, std::size_t n, std::size_t total) {
  const std::size_t width = std::max<std::size_t>(4, std::to_string(total).size());
  std::string digits = std::to_string(n);
  return std::string(1, prefix) + std::string(width - std::min(width, digits.size()), '0') + digits;
}

core::Geodetic shifted(const core::Geodetic& g, const Eigen::Vector3d& enu) {
  const Eigen::Vector3d p_G =
      core::ecef_from_geodetic(g) + core::R_G_enu(g.lat_rad, g.lon_rad) * enu;
  return core::geodetic_from_ecef(p_G);
}

// --- output helpers ----------------------------------------------------------------------------

// Shortest text that reads back to the same double (JSON-safe: the values are finite).
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string num3(const std::array<double, 3>& a) {
  return "[" + num(a[0]) + "," + num(a[1]) + "," + num(a[2]) + "]";
}

std::string json_string(const std::string& s) {
  return nlohmann::json(s).dump();
}

// --- the steps of simulate ----------------------------------------------------------------------

// One pass of the flight plan.
struct PassPlan {
  bool cross;
  int line;
  int sign;  // +1: toward east / north
};

// Set-up: the origin, the local frame, the mount and the block's geometry (base, line spacing,
// flying height).
void set_up(const SimulationConfig& config, Simulation& sim) {
  const BlockDesign& d = config.design;
  const InteriorOrientation& io = config.camera.io;
  sim.origin.lat_deg = d.origin_lat_deg;
  sim.origin.lon_deg = d.origin_lon_deg;
  sim.origin.source = OriginSource::project_json;
  if (const core::ConfigCheck c =
          sim.frame.configure(deg_to_rad(d.origin_lat_deg), deg_to_rad(d.origin_lon_deg));
      !c.ok()) {
    throw ProjectError(std::string("origin: ") + c.field + ": expected " + c.expected);
  }
  if (const core::ConfigCheck c = sim.mount.configure(config.mount); !c.ok()) {
    throw ProjectError(std::string("mount: ") + c.field + ": expected " + c.expected);
  }
  const double footprint_m = io.format_w_mm * 1e-3 * d.scale;
  sim.base_m = footprint_m * (1.0 - d.forward_overlap);
  sim.line_spacing_m = footprint_m * (1.0 - d.side_overlap);
  sim.flying_height_m = d.terrain_h_m + d.scale * io.focal_mm * 1e-3;
}

// The passes in flight order: cross lines forth, east-west lines (the first ew_repeated of
// them back and forth), cross lines back in reverse order.
std::vector<PassPlan> flight_plan(const BlockDesign& d) {
  std::vector<PassPlan> plan;
  for (int i = 0; i < d.cross_lines; ++i) plan.push_back({true, i, i % 2 == 0 ? +1 : -1});
  int sign = +1;
  for (int j = 0; j < d.ew_lines; ++j) {
    const int passes = j < d.ew_repeated ? 2 : 1;
    for (int k = 0; k < passes; ++k) {
      plan.push_back({false, j, sign});
      sign = -sign;
    }
  }
  if (d.cross_both_directions) {
    for (int i = d.cross_lines - 1; i >= 0; --i) plan.push_back({true, i, i % 2 == 0 ? -1 : +1});
  }
  return plan;
}

// The passes of the plan: their lines, times (turns between them), crab from the wind and
// wander phases (geo, in flight order).
std::vector<Pass> fly_passes(const BlockDesign& d, const Simulation& sim,
                             const std::vector<PassPlan>& plan, double dt, Rng& geo) {
  const double wind_to = geo.uniform(0.0, kTwoPi);  // azimuth the wind blows toward
  const double ew_half = 0.5 * (d.ew_images - 1) * sim.base_m;
  const double ns_half = 0.5 * (d.cross_images - 1) * sim.base_m;
  std::vector<Pass> passes;
  double t = d.start_time_s;
  for (std::size_t s = 0; s < plan.size(); ++s) {
    const PassPlan& pl = plan[s];
    Pass p;
    if (pl.cross) {
      const double x = d.cross_lines == 1 ? 0.0
                                          : -0.45 * d.field_w_m +
                                                pl.line * 0.9 * d.field_w_m / (d.cross_lines - 1);
      p.dir = Eigen::Vector2d(0.0, pl.sign);
      p.start = Eigen::Vector2d(x, -pl.sign * ns_half);
      p.images = d.cross_images;
    } else {
      const double y = (pl.line - 0.5 * (d.ew_lines - 1)) * sim.line_spacing_m;
      p.dir = Eigen::Vector2d(pl.sign, 0.0);
      p.start = Eigen::Vector2d(-pl.sign * ew_half, y);
      p.images = d.ew_images;
    }
    p.left = Eigen::Vector2d(-p.dir.y(), p.dir.x());
    if (s > 0) t += d.turn_s + geo.uniform(0.0, 60.0);
    p.t0 = t;
    t += (p.images - 1) * dt;
    // Crab from the wind: heading is the azimuth of the air velocity (ground velocity - wind).
    const double track = std::atan2(p.dir.x(), p.dir.y());  // azimuth from north (L ~ n here)
    const double an = d.speed_mps * std::cos(track) - d.wind_mps * std::cos(wind_to);
    const double ae = d.speed_mps * std::sin(track) - d.wind_mps * std::sin(wind_to);
    p.crab_rad = core::wrap_pi(std::atan2(ae, an) - track);
    Wander& w = p.w;
    w.lateral_phase = geo.uniform(0.0, kTwoPi);
    w.vertical_phase = geo.uniform(0.0, kTwoPi);
    w.roll1_phase = geo.uniform(0.0, kTwoPi);
    w.roll2_phase = geo.uniform(0.0, kTwoPi);
    w.pitch1_phase = geo.uniform(0.0, kTwoPi);
    w.crab1_phase = geo.uniform(0.0, kTwoPi);
    passes.push_back(p);
  }
  if (t > 604800.0)
    throw ProjectError("block design: the flight runs past the end of the GPS week");
  return passes;
}

// The images of every pass: the true IMU state and camera EO, and the navigation's sample (the
// sync offset applied; its errors are added by add_navigation_errors).
void take_images(const SimulationConfig& config, const std::vector<PassPlan>& plan,
                 const std::vector<Pass>& passes, double dt, Simulation& sim) {
  const Trajectory traj(sim.frame, sim.flying_height_m, config.design.speed_mps);
  const double offset_s = config.sync_offset_ms * 1e-3;
  for (std::size_t s = 0; s < passes.size(); ++s) {
    const Pass& p = passes[s];
    SimStrip strip;
    strip.number = static_cast<int>(s) + 1;
    strip.cross = plan[s].cross;
    strip.line = plan[s].line;
    strip.direction = strip.cross ? (plan[s].sign > 0 ? 'N' : 'S') : (plan[s].sign > 0 ? 'E' : 'W');
    strip.first_image = sim.images.size();
    strip.images = static_cast<std::size_t>(p.images);
    strip.crab_deg = rad_to_deg(p.crab_rad);
    for (int k = 0; k < p.images; ++k) {
      SimImage im;
      im.id = std::to_string(sim.images.size() + 1);
      im.strip = strip.number;
      im.time_s = p.t0 + k * dt;
      const ImuState truth = traj.state(p, im.time_s);
      im.imu = truth.imu;
      im.imu_L = truth.p_L;
      im.rph = truth.rph;
      im.v_n_mps = truth.v_n;
      im.omega_b_radps = truth.omega_b;
      im.camera =
          core::camera_pose_local(sim.frame, im.imu, core::R_n_b_from_rph(im.rph), sim.mount);
      im.camera_geodetic = sim.frame.geodetic_from_local(im.camera.p_c_L);
      im.camera_opk = core::opk_from_R(im.camera.R_L_c);
      // The navigation's sample for this exposure (errors are added below).
      const ImuState sampled = offset_s == 0.0 ? truth : traj.state(p, im.time_s + offset_s);
      im.nav.id = im.id;
      im.nav.time_s = im.time_s;
      im.nav.imu = sampled.imu;
      im.nav.rph = sampled.rph;
      im.nav.strip = strip.number;
      im.nav.v_n_mps = sampled.v_n;
      im.nav.omega_b_radps = sampled.omega_b;
      sim.images.push_back(std::move(im));
    }
    sim.strips.push_back(strip);
  }
}

// Navigation errors: first-order Gauss-Markov per component along the whole recording.
void add_navigation_errors(const SimulationConfig& config, Simulation& sim) {
  Rng rng(config.seed, kNav);
  const std::array<double, 6> sigma{config.nav_position_sigma_m[0],
                                    config.nav_position_sigma_m[1],
                                    config.nav_position_sigma_m[2],
                                    mgon_to_rad(config.nav_attitude_sigma_mgon[0]),
                                    mgon_to_rad(config.nav_attitude_sigma_mgon[1]),
                                    mgon_to_rad(config.nav_attitude_sigma_mgon[2])};
  const bool all_sigmas = std::all_of(sigma.begin(), sigma.end(), [](double s) { return s > 0.0; });
  std::array<double, 6> e{};
  for (std::size_t i = 0; i < sim.images.size(); ++i) {
    SimImage& im = sim.images[i];
    const double dt = i == 0 ? 0.0 : im.time_s - sim.images[i - 1].time_s;
    const double T_attitude = config.nav_attitude_correlation_s > 0.0
                                  ? config.nav_attitude_correlation_s
                                  : config.nav_correlation_s;
    for (std::size_t c = 0; c < 6; ++c) {
      const double rho =
          i == 0 ? 0.0 : std::exp(-dt / (c < 3 ? config.nav_correlation_s : T_attitude));
      const double q = std::sqrt(1.0 - rho * rho);
      e[c] = rho * e[c] + q * sigma[c] * rng.normal();
    }
    im.nav_error = e;
    const Eigen::Vector3d enu(e[0] + config.gnss_bias_m[0], e[1] + config.gnss_bias_m[1],
                              e[2] + config.gnss_bias_m[2]);
    if (!enu.isZero(0.0)) im.nav.imu = shifted(im.nav.imu, enu);
    im.nav.rph.roll_rad = core::wrap_pi(im.nav.rph.roll_rad + e[3]);
    im.nav.rph.pitch_rad += e[4];
    im.nav.rph.heading_rad = core::wrap_two_pi(im.nav.rph.heading_rad + e[5]);
    if (all_sigmas) {
      im.nav.sigmas = NavSigmas{sigma[1], sigma[0], sigma[2], sigma[3], sigma[4], sigma[5]};
    }
  }
}

// Points: AGCP, NGCP over the field, tie points over the east-west block; each in >= 2 images
// (geo, after the passes). Returns each point's sightings.
std::vector<std::vector<Sighting>> place_points(const SimulationConfig& config, Rng& geo,
                                                Simulation& sim) {
  const BlockDesign& d = config.design;
  const InteriorOrientation& io = config.camera.io;
  const double footprint_m = io.format_w_mm * 1e-3 * d.scale;
  const ImageGrid grid(sim.images, 0.75 * footprint_m + 300.0);
  const auto make_point = [&](double x, double y) {
    SimPoint pt;
    pt.geodetic = sim.frame.geodetic_from_local(Eigen::Vector3d(x, y, 0.0));
    pt.geodetic.h_ell_m = terrain_h(d, x, y);
    pt.p_L = sim.frame.local_from_geodetic(pt.geodetic);
    pt.surveyed = pt.geodetic;
    return pt;
  };
  std::vector<std::vector<Sighting>> seen;
  const auto place = [&](PointKind kind, int count, double half_w, double half_h) {
    int made = 0;
    const long long limit = 100ll * count + 1000;
    for (long long attempt = 0; made < count; ++attempt) {
      if (attempt > limit) {
        throw ProjectError(std::string("block design: cannot place the ") + to_string(kind) +
                           " points in two images each");
      }
      SimPoint pt = make_point(geo.uniform(-half_w, half_w), geo.uniform(-half_h, half_h));
      std::vector<Sighting> s = sightings(grid, sim.images, io, pt.p_L);
      if (s.size() < 2) continue;
      pt.kind = kind;
      ++made;
      const char prefix = kind == PointKind::tie ? 'T' : kind == PointKind::agcp ? 'A' : 'N';
      pt.id = padded_id(prefix, static_cast<std::size_t>(made), static_cast<std::size_t>(count));
      pt.observations = s.size();
      sim.points.push_back(std::move(pt));
      seen.push_back(std::move(s));
    }
  };
  place(PointKind::agcp, d.agcp, 0.5 * d.field_w_m, 0.5 * d.field_h_m);
  place(PointKind::ngcp, d.ngcp, 0.5 * d.field_w_m, 0.5 * d.field_h_m);
  // Tie points anywhere in the block's coverage (the bounding box of the projection centres,
  // widened by 0.4 footprint), so that every image has some.
  double tie_half_w = 0.0, tie_half_h = 0.0;
  for (const SimImage& im : sim.images) {
    tie_half_w = std::max(tie_half_w, std::abs(im.camera.p_c_L.x()));
    tie_half_h = std::max(tie_half_h, std::abs(im.camera.p_c_L.y()));
  }
  place(PointKind::tie, d.tie_points, tie_half_w + 0.4 * footprint_m,
        tie_half_h + 0.4 * footprint_m);
  return seen;
}

// Control: the AGCP nearest to the nodes of a regular grid over the field.
void choose_control(const BlockDesign& d, Simulation& sim) {
  if (d.control <= 0) return;
  const int nx =
      std::max(1, static_cast<int>(std::lround(std::sqrt(d.control * d.field_w_m / d.field_h_m))));
  const int ny = (d.control + nx - 1) / nx;
  int chosen = 0;
  for (int iy = 0; iy < ny && chosen < d.control; ++iy) {
    for (int ix = 0; ix < nx && chosen < d.control; ++ix) {
      const double x = -0.5 * d.field_w_m + (ix + 0.5) * d.field_w_m / nx;
      const double y = -0.5 * d.field_h_m + (iy + 0.5) * d.field_h_m / ny;
      std::size_t best = Point::npos;
      double best_d2 = 0.0;
      for (std::size_t i = 0; i < static_cast<std::size_t>(d.agcp); ++i) {
        if (sim.points[i].control) continue;
        const double d2 =
            std::pow(sim.points[i].p_L.x() - x, 2) + std::pow(sim.points[i].p_L.y() - y, 2);
        if (best == Point::npos || d2 < best_d2) {
          best = i;
          best_d2 = d2;
        }
      }
      sim.points[best].control = true;
      ++chosen;
    }
  }
}

// Survey noise of the ground points.
void add_survey_noise(const SimulationConfig& config, Simulation& sim) {
  Rng rng(config.seed, kSurvey);
  for (SimPoint& pt : sim.points) {
    if (pt.kind == PointKind::tie) continue;
    const std::array<double, 2>& s =
        pt.kind == PointKind::agcp ? config.agcp_sigma_m : config.ngcp_sigma_m;
    pt.sigma_en_m = s[0];
    pt.sigma_u_m = s[1];
    pt.survey_error_enu_m = {s[0] * rng.normal(), s[0] * rng.normal(), s[1] * rng.normal()};
    const Eigen::Vector3d e(pt.survey_error_enu_m[0], pt.survey_error_enu_m[1],
                            pt.survey_error_enu_m[2]);
    if (!e.isZero(0.0)) pt.surveyed = shifted(pt.geodetic, e);
  }
}

// Observations, sorted by image then point, with image noise.
void observe(const SimulationConfig& config, const std::vector<std::vector<Sighting>>& seen,
             Simulation& sim) {
  std::size_t total = 0;
  for (const auto& s : seen) total += s.size();
  sim.observations.reserve(total);
  for (std::size_t p = 0; p < seen.size(); ++p) {
    for (const Sighting& s : seen[p]) {
      SimObservation o;
      o.image = s.image;
      o.point = static_cast<std::uint32_t>(p);
      o.x_true_mm = o.x_mm = s.x_mm;
      o.y_true_mm = o.y_mm = s.y_mm;
      sim.observations.push_back(o);
    }
  }
  std::sort(sim.observations.begin(), sim.observations.end(),
            [](const SimObservation& a, const SimObservation& b) {
              return a.image != b.image ? a.image < b.image : a.point < b.point;
            });
  Rng noise(config.seed, kImage);
  const double sigma_mm = config.image_sigma_um * 1e-3;
  if (sigma_mm > 0.0) {
    for (SimObservation& o : sim.observations) {
      o.x_mm += sigma_mm * noise.normal();
      o.y_mm += sigma_mm * noise.normal();
    }
  }
}

// Blunders: blunder_fraction of the observations, drawn without replacement.
void add_blunders(const SimulationConfig& config, Simulation& sim) {
  const auto n_blunders = static_cast<std::size_t>(
      std::llround(config.blunder_fraction * static_cast<double>(sim.observations.size())));
  if (n_blunders == 0) return;
  Rng rng(config.seed, kBlunder);
  std::vector<std::uint32_t> index(sim.observations.size());
  std::iota(index.begin(), index.end(), 0u);
  for (std::size_t i = 0; i < n_blunders; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng.below(index.size() - i));
    std::swap(index[i], index[j]);
  }
  std::sort(index.begin(), index.begin() + static_cast<std::ptrdiff_t>(n_blunders));
  for (std::size_t i = 0; i < n_blunders; ++i) {
    SimObservation& o = sim.observations[index[i]];
    const double size = rng.uniform(config.blunder_um[0], config.blunder_um[1]);
    const double angle = rng.uniform(0.0, kTwoPi);
    SimBlunder b{o.image, o.point, size * std::cos(angle), size * std::sin(angle)};
    o.x_mm += b.dx_um * 1e-3;
    o.y_mm += b.dy_um * 1e-3;
    o.blunder = true;
    sim.blunders.push_back(b);
  }
}

}  // namespace

const char* to_string(PointKind kind) {
  switch (kind) {
    case PointKind::tie:
      return "tie";
    case PointKind::agcp:
      return "AGCP";
    case PointKind::ngcp:
      return "NGCP";
  }
  return "?";
}

void SimulationConfig::make_noise_free() {
  image_sigma_um = 0.0;
  nav_position_sigma_m = {0.0, 0.0, 0.0};
  nav_attitude_sigma_mgon = {0.0, 0.0, 0.0};
  agcp_sigma_m = {0.0, 0.0};
  ngcp_sigma_m = {0.0, 0.0};
}

std::vector<std::string> simulation_presets() {
  return {"pavia", "block2000", "block10000"};
}

SimulationConfig preset_config(const std::string& preset) {
  SimulationConfig c;
  c.preset = preset;
  // The seed's camera (Wild RC30, 300 mm, 230 mm format scanned at 14 um) and its calibration.
  c.camera.io.focal_mm = 300.0;
  c.camera.io.x0_mm = 0.004;
  c.camera.io.y0_mm = -0.006;
  c.camera.io.format_w_mm = 230.0;
  c.camera.io.format_h_mm = 230.0;
  c.camera.io.pixel_um = 14.0;
  c.camera.sigma_image_um = 5.0;
  c.mount.boresight =
      core::OmegaPhiKappa{deg_to_rad(180.6665), deg_to_rad(-0.1365), deg_to_rad(179.9778)};
  c.mount.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  BlockDesign& d = c.design;
  if (preset == "pavia") {
    return c;  // the defaults of BlockDesign are the seed's block
  }
  if (preset == "block2000") {
    d.ew_lines = 40;
    d.ew_images = 45;
    d.cross_images = 45;
    d.field_w_m = 29000.0;
    d.field_h_m = 28000.0;
    d.tie_points = 32000;
    d.agcp = 600;
    d.ngcp = 150;
    d.control = 100;
    return c;
  }
  if (preset == "block10000") {
    d.ew_lines = 90;
    d.ew_images = 105;
    d.cross_images = 95;
    d.field_w_m = 73000.0;
    d.field_h_m = 65000.0;
    d.tie_points = 160000;
    d.agcp = 2000;
    d.ngcp = 500;
    d.control = 300;
    return c;
  }
  throw ProjectError("--preset '" + preset + "': expected pavia, block2000 or block10000");
}

std::string check_config(const SimulationConfig& c) {
  const auto bad = [](double v) { return !std::isfinite(v) || v < 0.0; };
  if (bad(c.image_sigma_um)) return "--image-sigma-um: expected a number >= 0";
  for (double v : c.nav_position_sigma_m) {
    if (bad(v)) return "--nav-position-sigma-m: expected E,N,U >= 0 (metres)";
  }
  for (double v : c.nav_attitude_sigma_mgon) {
    if (bad(v)) return "--nav-attitude-sigma-mgon: expected R,P,H >= 0 (mgon)";
  }
  if (!std::isfinite(c.nav_correlation_s) || c.nav_correlation_s <= 0.0) {
    return "--nav-correlation-s: expected a number > 0 (seconds)";
  }
  if (!std::isfinite(c.nav_attitude_correlation_s) || c.nav_attitude_correlation_s < 0.0) {
    return "--nav-attitude-correlation-s: expected a number > 0 (seconds)";
  }
  for (double v : c.gnss_bias_m) {
    if (!std::isfinite(v) || std::abs(v) > 100.0)
      return "--gnss-bias-m: expected E,N,U within +-100 m";
  }
  if (!std::isfinite(c.blunder_fraction) || c.blunder_fraction < 0.0 || c.blunder_fraction > 1.0) {
    return "--blunders: expected a fraction in [0, 1]";
  }
  if (bad(c.blunder_um[0]) || bad(c.blunder_um[1]) || c.blunder_um[1] < c.blunder_um[0]) {
    return "--blunder-um: expected MIN,MAX with 0 <= MIN <= MAX (um)";
  }
  if (!std::isfinite(c.sync_offset_ms) || std::abs(c.sync_offset_ms) > 1000.0) {
    return "--sync-offset-ms: expected a number within +-1000 ms";
  }
  for (double v : {c.agcp_sigma_m[0], c.agcp_sigma_m[1], c.ngcp_sigma_m[0], c.ngcp_sigma_m[1]}) {
    if (bad(v)) return "ground point sigmas: expected >= 0";
  }
  const BlockDesign& d = c.design;
  if (d.ew_lines < 1 || d.ew_images < 2 || d.cross_lines < 0 || d.ew_repeated < 0 ||
      d.ew_repeated > d.ew_lines || (d.cross_lines > 0 && d.cross_images < 2)) {
    return "block design: expected >= 1 east-west line of >= 2 images";
  }
  if (d.control > d.agcp || d.tie_points < 0 || d.agcp < 0 || d.ngcp < 0 || d.control < 0) {
    return "block design: expected 0 <= control <= AGCP";
  }
  return {};
}

std::size_t Simulation::count(PointKind kind) const {
  return static_cast<std::size_t>(std::count_if(
      points.begin(), points.end(), [kind](const SimPoint& p) { return p.kind == kind; }));
}

std::size_t Simulation::control_count() const {
  return static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const SimPoint& p) { return p.control; }));
}

Simulation simulate(const SimulationConfig& config) {
  if (const std::string e = check_config(config); !e.empty()) throw ProjectError(e);
  Simulation sim;
  sim.config = config;
  set_up(config, sim);
  const double dt = sim.base_m / config.design.speed_mps;
  Rng geo(config.seed, kGeometry);
  const std::vector<PassPlan> plan = flight_plan(config.design);
  const std::vector<Pass> passes = fly_passes(config.design, sim, plan, dt, geo);
  take_images(config, plan, passes, dt, sim);
  add_navigation_errors(config, sim);
  const std::vector<std::vector<Sighting>> seen = place_points(config, geo, sim);
  choose_control(config.design, sim);
  add_survey_noise(config, sim);
  observe(config, seen, sim);
  add_blunders(config, sim);
  return sim;
}

// -----------------------------------------------------------------------------------------------

namespace {

void write_camera_json(const fs::path& path, const Camera& c, double image_sigma_um) {
  write_file_atomically(path, camera_json(c.io, image_sigma_um).dump(2) + "\n");
}

void write_nav_csv(const fs::path& path, const Simulation& sim) {
  AtomicFile f(path);
  f.printf(
      "# simulated navigation (georef simulate --preset %s --seed %llu): the IMU solution at "
      "each exposure\n",
      sim.config.preset.c_str(), static_cast<unsigned long long>(sim.config.seed));
  f.printf(
      "image,strip,gps_week,time_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,vn_mps,"
      "ve_mps,vd_mps,wx_dps,wy_dps,wz_dps,sigma_north_m,sigma_east_m,sigma_down_m,"
      "sigma_roll_mgon,sigma_pitch_mgon,sigma_heading_mgon\n");
  for (const SimImage& im : sim.images) {
    const Image& n = im.nav;
    f.printf("%s,%d,%d,%.6f,%.11f,%.11f,%.5f,%.10f,%.10f,%.10f,%.5f,%.5f,%.5f,%.7f,%.7f,%.7f",
             n.id.c_str(), n.strip, sim.config.design.gps_week, n.time_s, rad_to_deg(n.imu.lat_rad),
             rad_to_deg(n.imu.lon_rad), n.imu.h_ell_m, rad_to_deg(n.rph.roll_rad),
             rad_to_deg(n.rph.pitch_rad), rad_to_deg(n.rph.heading_rad), n.v_n_mps->x(),
             n.v_n_mps->y(), n.v_n_mps->z(), rad_to_deg(n.omega_b_radps->x()),
             rad_to_deg(n.omega_b_radps->y()), rad_to_deg(n.omega_b_radps->z()));
    if (n.sigmas) {
      f.printf(",%.4f,%.4f,%.4f,%.3f,%.3f,%.3f\n", n.sigmas->north_m, n.sigmas->east_m,
               n.sigmas->down_m, rad_to_mgon(n.sigmas->roll_rad), rad_to_mgon(n.sigmas->pitch_rad),
               rad_to_mgon(n.sigmas->heading_rad));
    } else {
      f.printf(",,,,,,\n");
    }
  }
  f.commit();
}

void write_image_points_csv(const fs::path& path, const Simulation& sim) {
  AtomicFile f(path);
  f.printf("image,point,x_mm,y_mm\n");
  for (const SimObservation& o : sim.observations) {
    f.printf("%s,%s,%.6f,%.6f\n", sim.images[o.image].id.c_str(), sim.points[o.point].id.c_str(),
             o.x_mm, o.y_mm);
  }
  f.commit();
}

void write_ground_points_csv(const fs::path& path, const Simulation& sim) {
  AtomicFile f(path);
  f.printf("point,kind,role,lat_deg,lon_deg,h_m,sigma_en_m,sigma_u_m\n");
  for (const SimPoint& p : sim.points) {
    if (p.kind == PointKind::tie) continue;
    f.printf("%s,%s,%s,%.11f,%.11f,%.5f,", p.id.c_str(), to_string(p.kind),
             p.control ? "control" : "check", rad_to_deg(p.surveyed.lat_rad),
             rad_to_deg(p.surveyed.lon_rad), p.surveyed.h_ell_m);
    if (p.sigma_en_m > 0.0) f.printf("%.4f", p.sigma_en_m);
    f.printf(",");
    if (p.sigma_u_m > 0.0) f.printf("%.4f", p.sigma_u_m);
    f.printf("\n");
  }
  f.commit();
}

void write_project_json(const fs::path& path, const Simulation& sim) {
  nlohmann::ordered_json j;
  j["format"] = "georef-project";
  j["version"] = 1;
  j["description"] = "simulated calibration flight (georef simulate --preset " + sim.config.preset +
                     " --seed " + std::to_string(sim.config.seed) + ")";
  j["origin"] = {{"lat_deg", sim.origin.lat_deg}, {"lon_deg", sim.origin.lon_deg}};
  write_file_atomically(path, j.dump(2) + "\n");
}

void write_truth_json(const fs::path& path, const Simulation& sim) {
  const SimulationConfig& c = sim.config;
  const BlockDesign& d = c.design;
  AtomicFile f(path);
  const auto line = [&](const std::string& s) { f.write(s); };
  line("{\n");
  line("  \"format\": \"georef-simulation-truth\",\n  \"version\": 1,\n");
  line("  \"preset\": " + json_string(c.preset) + ",\n  \"seed\": " + std::to_string(c.seed) +
       ",\n");
  line("  \"origin\": {\"lat_deg\": " + num(sim.origin.lat_deg) +
       ", \"lon_deg\": " + num(sim.origin.lon_deg) + ", \"h_m\": 0},\n");
  const core::OmegaPhiKappa& b = c.mount.boresight;
  line("  \"calibration\": {\"boresight_opk_deg\": " +
       num3({rad_to_deg(b.omega_rad), rad_to_deg(b.phi_rad), rad_to_deg(b.kappa_rad)}) +
       ", \"lever_arm_m\": " +
       num3({c.mount.lever_b.x(), c.mount.lever_b.y(), c.mount.lever_b.z()}) +
       ", \"sync_offset_ms\": " + num(c.sync_offset_ms) +
       ", \"gnss_bias_m\": " + num3(c.gnss_bias_m) + "},\n");
  const InteriorOrientation& io = c.camera.io;
  line("  \"camera\": {\"focal_mm\": " + num(io.focal_mm) + ", \"principal_point_mm\": [" +
       num(io.x0_mm) + "," + num(io.y0_mm) + "], \"format_mm\": [" + num(io.format_w_mm) + "," +
       num(io.format_h_mm) + "], \"pixel_um\": " + num(io.pixel_um) + "},\n");
  line("  \"parameters\": {\n");
  line("    \"image_sigma_um\": " + num(c.image_sigma_um) + ",\n");
  line("    \"nav_position_sigma_m\": " + num3(c.nav_position_sigma_m) + ",\n");
  line("    \"nav_attitude_sigma_mgon\": " + num3(c.nav_attitude_sigma_mgon) + ",\n");
  line("    \"nav_correlation_s\": " + num(c.nav_correlation_s) + ",\n");
  line(
      "    \"nav_attitude_correlation_s\": " +
      num(c.nav_attitude_correlation_s > 0.0 ? c.nav_attitude_correlation_s : c.nav_correlation_s) +
      ",\n");
  line("    \"gnss_bias_m\": " + num3(c.gnss_bias_m) + ",\n");
  line("    \"sync_offset_ms\": " + num(c.sync_offset_ms) + ",\n");
  line("    \"blunder_fraction\": " + num(c.blunder_fraction) + ",\n");
  line("    \"blunder_um\": [" + num(c.blunder_um[0]) + "," + num(c.blunder_um[1]) + "],\n");
  line("    \"agcp_sigma_m\": [" + num(c.agcp_sigma_m[0]) + "," + num(c.agcp_sigma_m[1]) + "],\n");
  line("    \"ngcp_sigma_m\": [" + num(c.ngcp_sigma_m[0]) + "," + num(c.ngcp_sigma_m[1]) + "],\n");
  line("    \"scale\": " + num(d.scale) + ",\n");
  line("    \"flying_height_m\": " + num(sim.flying_height_m) + ",\n");
  line("    \"terrain_h_m\": " + num(d.terrain_h_m) + ",\n");
  line("    \"terrain_amplitude_m\": " + num(d.terrain_amplitude_m) + ",\n");
  line("    \"forward_overlap\": " + num(d.forward_overlap) + ",\n");
  line("    \"side_overlap\": " + num(d.side_overlap) + ",\n");
  line("    \"base_m\": " + num(sim.base_m) + ",\n");
  line("    \"line_spacing_m\": " + num(sim.line_spacing_m) + ",\n");
  line("    \"speed_mps\": " + num(d.speed_mps) + ",\n");
  line("    \"field_m\": [" + num(d.field_w_m) + "," + num(d.field_h_m) + "],\n");
  line("    \"gps_week\": " + std::to_string(d.gps_week) + "\n");
  line("  },\n");
  line("  \"counts\": {\"images\": " + std::to_string(sim.images.size()) +
       ", \"strips\": " + std::to_string(sim.strips.size()) +
       ", \"tie_points\": " + std::to_string(sim.count(PointKind::tie)) +
       ", \"agcp\": " + std::to_string(sim.count(PointKind::agcp)) +
       ", \"ngcp\": " + std::to_string(sim.count(PointKind::ngcp)) +
       ", \"control\": " + std::to_string(sim.control_count()) +
       ", \"image_points\": " + std::to_string(sim.observations.size()) +
       ", \"blunders\": " + std::to_string(sim.blunders.size()) + "},\n");
  line("  \"strips\": [\n");
  for (std::size_t i = 0; i < sim.strips.size(); ++i) {
    const SimStrip& s = sim.strips[i];
    line("    {\"strip\": " + std::to_string(s.number) + ", \"kind\": \"" +
         (s.cross ? "cross" : "east-west") + "\", \"line\": " + std::to_string(s.line) +
         ", \"direction\": \"" + std::string(1, s.direction) + "\", \"first_image\": " +
         json_string(sim.images[s.first_image].id) + ", \"images\": " + std::to_string(s.images) +
         ", \"crab_deg\": " + num(s.crab_deg) + "}" + (i + 1 < sim.strips.size() ? ",\n" : "\n"));
  }
  line("  ],\n  \"images\": [\n");
  for (std::size_t i = 0; i < sim.images.size(); ++i) {
    const SimImage& im = sim.images[i];
    f.printf("    {\"image\": %s, \"strip\": %d, \"time_s\": %s,\n", json_string(im.id).c_str(),
             im.strip, num(im.time_s).c_str());
    f.printf(
        "     \"imu\": {\"lat_deg\": %s, \"lon_deg\": %s, \"h_m\": %s, \"x_L_m\": %s, \"y_L_m\": "
        "%s, \"z_L_m\": %s, \"roll_deg\": %s, \"pitch_deg\": %s, \"heading_deg\": %s, "
        "\"v_n_mps\": %s, \"omega_b_dps\": %s},\n",
        num(rad_to_deg(im.imu.lat_rad)).c_str(), num(rad_to_deg(im.imu.lon_rad)).c_str(),
        num(im.imu.h_ell_m).c_str(), num(im.imu_L.x()).c_str(), num(im.imu_L.y()).c_str(),
        num(im.imu_L.z()).c_str(), num(rad_to_deg(im.rph.roll_rad)).c_str(),
        num(rad_to_deg(im.rph.pitch_rad)).c_str(), num(rad_to_deg(im.rph.heading_rad)).c_str(),
        num3({im.v_n_mps.x(), im.v_n_mps.y(), im.v_n_mps.z()}).c_str(),
        num3({rad_to_deg(im.omega_b_radps.x()), rad_to_deg(im.omega_b_radps.y()),
              rad_to_deg(im.omega_b_radps.z())})
            .c_str());
    const Eigen::Vector3d& pc = im.camera.p_c_L;
    f.printf(
        "     \"camera\": {\"x_L_m\": %s, \"y_L_m\": %s, \"z_L_m\": %s, \"lat_deg\": %s, "
        "\"lon_deg\": %s, \"h_m\": %s, \"omega_deg\": %s, \"phi_deg\": %s, \"kappa_deg\": %s},\n",
        num(pc.x()).c_str(), num(pc.y()).c_str(), num(pc.z()).c_str(),
        num(rad_to_deg(im.camera_geodetic.lat_rad)).c_str(),
        num(rad_to_deg(im.camera_geodetic.lon_rad)).c_str(),
        num(im.camera_geodetic.h_ell_m).c_str(), num(rad_to_deg(im.camera_opk.omega_rad)).c_str(),
        num(rad_to_deg(im.camera_opk.phi_rad)).c_str(),
        num(rad_to_deg(im.camera_opk.kappa_rad)).c_str());
    const auto& e = im.nav_error;
    f.printf(
        "     \"nav_error\": {\"e_m\": %s, \"n_m\": %s, \"u_m\": %s, \"roll_mgon\": %s, "
        "\"pitch_mgon\": %s, \"heading_mgon\": %s}}%s\n",
        num(e[0]).c_str(), num(e[1]).c_str(), num(e[2]).c_str(), num(rad_to_mgon(e[3])).c_str(),
        num(rad_to_mgon(e[4])).c_str(), num(rad_to_mgon(e[5])).c_str(),
        i + 1 < sim.images.size() ? "," : "");
  }
  line("  ],\n  \"points\": [\n");
  for (std::size_t i = 0; i < sim.points.size(); ++i) {
    const SimPoint& p = sim.points[i];
    const char* role = p.kind == PointKind::tie ? "tie" : p.control ? "control" : "check";
    f.printf(
        "    {\"point\": %s, \"kind\": \"%s\", \"role\": \"%s\", \"images\": %zu, \"x_L_m\": %s, "
        "\"y_L_m\": %s, \"z_L_m\": %s, \"lat_deg\": %s, \"lon_deg\": %s, \"h_m\": %s",
        json_string(p.id).c_str(), to_string(p.kind), role, p.observations, num(p.p_L.x()).c_str(),
        num(p.p_L.y()).c_str(), num(p.p_L.z()).c_str(), num(rad_to_deg(p.geodetic.lat_rad)).c_str(),
        num(rad_to_deg(p.geodetic.lon_rad)).c_str(), num(p.geodetic.h_ell_m).c_str());
    if (p.kind != PointKind::tie) {
      f.printf(", \"survey_error_enu_m\": %s", num3(p.survey_error_enu_m).c_str());
    }
    f.printf("}%s\n", i + 1 < sim.points.size() ? "," : "");
  }
  line("  ],\n  \"blunders\": [\n");
  for (std::size_t i = 0; i < sim.blunders.size(); ++i) {
    const SimBlunder& bl = sim.blunders[i];
    f.printf("    {\"image\": %s, \"point\": %s, \"dx_um\": %s, \"dy_um\": %s}%s\n",
             json_string(sim.images[bl.image].id).c_str(),
             json_string(sim.points[bl.point].id).c_str(), num(bl.dx_um).c_str(),
             num(bl.dy_um).c_str(), i + 1 < sim.blunders.size() ? "," : "");
  }
  line("  ]\n}\n");
  f.commit();
}

}  // namespace

std::vector<std::pair<std::string, std::uintmax_t>> write_simulation(const Simulation& sim,
                                                                     const fs::path& out,
                                                                     bool force) {
  static const char* const kFiles[] = {"camera.json",      "project.json",      "nav.csv",
                                       "image_points.csv", "ground_points.csv", "truth.json"};
  write_folder_atomically(out, force, [&](const fs::path& tmp) {
    write_camera_json(tmp / "camera.json", sim.config.camera, sim.config.image_sigma_um);
    write_project_json(tmp / "project.json", sim);
    write_nav_csv(tmp / "nav.csv", sim);
    write_image_points_csv(tmp / "image_points.csv", sim);
    write_ground_points_csv(tmp / "ground_points.csv", sim);
    write_truth_json(tmp / "truth.json", sim);
  });
  std::vector<std::pair<std::string, std::uintmax_t>> sizes;
  for (const char* name : kFiles) {
    std::error_code ec;
    sizes.emplace_back(name, fs::file_size(out / name, ec));
  }
  return sizes;
}

}  // namespace georef::host::project
