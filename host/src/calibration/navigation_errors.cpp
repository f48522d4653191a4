#include "georef/host/calibration/navigation_errors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "georef/host/calibration/at.hpp"

namespace georef::host::calibration {

std::string check(const NavigationErrorModel& model) {
  static const char* const names[6] = {"east", "north", "up", "roll", "pitch", "heading"};
  for (std::size_t k = 0; k < 6; ++k) {
    if (!std::isfinite(model.sigma[k]) || !(model.sigma[k] > 0.0)) {
      return std::string("navigation error model: sigma ") + names[k] + " must be finite and > 0";
    }
  }
  if (!std::isfinite(model.correlation_time_s) || model.correlation_time_s < 0.0) {
    return "navigation error model: correlation_time_s must be finite and >= 0";
  }
  if (model.attitude_correlation_time_s && (!std::isfinite(*model.attitude_correlation_time_s) ||
                                            *model.attitude_correlation_time_s < 0.0)) {
    return "navigation error model: attitude_correlation_time_s must be finite and >= 0";
  }
  // infinity is allowed (one chain per recording), NaN is not.
  if (std::isnan(model.max_gap_s) || !(model.max_gap_s > 0.0)) {
    return "navigation error model: max_gap_s must be > 0";
  }
  return {};
}

std::array<double, 6> navigation_sigma(const project::Image& image,
                                       const NavigationErrorModel& model) {
  if (!model.row_sigmas || !image.sigmas) return model.sigma;
  // nav.csv gives NED sigmas; the error vector is east, north, up (a sign flip leaves a sigma).
  const project::NavSigmas& s = *image.sigmas;
  return {s.east_m, s.north_m, s.down_m, s.roll_rad, s.pitch_rad, s.heading_rad};
}

double navigation_correlation(double dt_s, const NavigationErrorModel& model, int component) {
  const double dt = std::abs(dt_s);
  const double T = model.group_correlation_time_s(component);
  // White errors: an epoch is correlated only with itself.
  if (T == 0.0) return dt == 0.0 ? 1.0 : 0.0;
  return std::exp(-dt / T);
}

std::vector<ChainLink> navigation_chains(const std::vector<double>& times_s,
                                         const NavigationErrorModel& model) {
  if (const std::string e = check(model); !e.empty()) throw CalibrationError(e);
  for (std::size_t i = 0; i < times_s.size(); ++i) {
    if (!std::isfinite(times_s[i])) {
      throw CalibrationError("navigation chains: item " + std::to_string(i) +
                             " has a non-finite time");
    }
  }
  std::vector<std::size_t> order(times_s.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Stable: items with equal times keep their given order (only legal when uncorrelated).
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return times_s[a] < times_s[b]; });

  const bool correlated = model.correlated();
  // rho and 1 / sqrt(1 - rho^2) of a group over dt (1 - rho^2 = -expm1(-2 dt / T): no
  // cancellation for images close in time); a white group has 0 and 1.
  const auto link_of = [](double dt, double T, double& rho, double& scale) {
    if (T <= 0.0) return;
    rho = std::exp(-dt / T);
    scale = 1.0 / std::sqrt(-std::expm1(-2.0 * dt / T));
  };
  std::vector<ChainLink> links;
  links.reserve(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    ChainLink link;
    link.item = order[k];
    if (k > 0 && correlated) {
      const std::size_t prev = order[k - 1];
      const double dt = times_s[link.item] - times_s[prev];
      if (dt <= model.max_gap_s) {
        if (dt == 0.0) {
          char t[32];
          std::snprintf(t, sizeof t, "%.9g", times_s[prev]);
          throw CalibrationError("navigation chains: items " + std::to_string(prev) + " and " +
                                 std::to_string(link.item) + " have the same time " + t +
                                 " s in a correlated chain (rho = 1)");
        }
        link.previous = prev;
        link_of(dt, model.group_correlation_time_s(0), link.rho, link.scale);
        link_of(dt, model.group_correlation_time_s(3), link.attitude_rho, link.attitude_scale);
      }
    }
    links.push_back(link);
  }
  return links;
}

}  // namespace georef::host::calibration
