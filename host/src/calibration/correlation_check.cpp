#include "georef/host/calibration/correlation_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_set>

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

constexpr const char* kComponentNames[6] = {"lever x",    "lever y",    "lever z",
                                            "rotation x", "rotation y", "rotation z"};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

double chi2_survival_even(double x, int dof) {
  // P(chi2(2m) > x) = exp(-x/2) sum_{j < m} (x/2)^j / j!
  const double h = 0.5 * std::max(0.0, x);
  double term = 1.0, sum = 1.0;
  for (int j = 1; j < dof / 2; ++j) {
    term *= h / j;
    sum += term;
  }
  return std::min(1.0, std::exp(-h) * sum);
}

CorrelationCheck check_navigation_correlation(const hp::Project& project,
                                              const TwoStepResult& two_step,
                                              const std::string& method,
                                              const CorrelationCheckOptions& options) {
  CorrelationCheck out;
  const auto& images = two_step.images;
  // Each strip's images in time order (indices into two_step.images).
  std::map<int, std::vector<std::size_t>> strips;
  for (std::size_t i = 0; i < images.size(); ++i) strips[images[i].strip].push_back(i);
  for (auto& [strip, v] : strips) {
    std::sort(v.begin(), v.end(),
              [&](std::size_t a, std::size_t b) { return images[a].time_s < images[b].time_s; });
  }
  // Which images share a point: the points of each project image.
  std::vector<std::vector<std::size_t>> points_of(project.images.size());
  for (const hp::ImagePoint& ip : project.image_points) points_of[ip.image].push_back(ip.point);
  for (auto& v : points_of) std::sort(v.begin(), v.end());
  const auto share = [&](std::size_t a, std::size_t b) {
    const auto& pa = points_of[images[a].image];
    const auto& pb = points_of[images[b].image];
    std::size_t i = 0, j = 0;
    while (i < pa.size() && j < pb.size()) {
      if (pa[i] == pb[j]) return true;
      (pa[i] < pb[j]) ? ++i : ++j;
    }
    return false;
  };
  // k0: the first lag at which fewer than 10 % of the pairs share a point.
  int k0 = 0;
  for (int k = 1; k <= 10 && k0 == 0; ++k) {
    std::size_t pairs = 0, sharing = 0;
    for (const auto& [strip, v] : strips) {
      for (std::size_t i = 0; i + static_cast<std::size_t>(k) < v.size(); ++i) {
        ++pairs;
        sharing += share(v[i], v[i + static_cast<std::size_t>(k)]) ? 1 : 0;
      }
    }
    if (pairs > 0 && static_cast<double>(sharing) < 0.1 * static_cast<double>(pairs)) k0 = k;
  }
  if (k0 == 0) return out;
  out.lag = k0;

  // Standardised components.
  const std::size_t n = images.size();
  std::array<double, 6> mean{}, sd{};
  for (const ImageDiscrepancy& d : images) {
    for (int c = 0; c < 6; ++c) mean[c] += d.residual[c] / static_cast<double>(n);
  }
  for (const ImageDiscrepancy& d : images) {
    for (int c = 0; c < 6; ++c) sd[c] += (d.residual[c] - mean[c]) * (d.residual[c] - mean[c]);
  }
  for (int c = 0; c < 6; ++c) sd[c] = std::sqrt(sd[c] / static_cast<double>(n));
  const auto z = [&](std::size_t i, int c) {
    return sd[c] > 0.0 ? (images[i].residual[c] - mean[c]) / sd[c] : 0.0;
  };
  std::vector<double> spans;
  for (int l = 0; l < 2; ++l) {
    const std::size_t k = static_cast<std::size_t>(k0 + l);
    std::array<double, 6> sum{};
    std::size_t pairs = 0;
    for (const auto& [strip, v] : strips) {
      for (std::size_t i = 0; i + k < v.size(); ++i) {
        ++pairs;
        for (int c = 0; c < 6; ++c) sum[c] += z(v[i], c) * z(v[i + k], c);
        if (l == 0) spans.push_back(images[v[i + k]].time_s - images[v[i]].time_s);
      }
    }
    out.pairs[l] = pairs;
    if (pairs < 20) return out;
    // Under independence sum[c] ~ N(0, pairs): each product has unit variance, and products
    // k apart share no factor.
    for (int c = 0; c < 6; ++c) {
      out.rho[c][l] = sum[c] / static_cast<double>(pairs);
      out.statistic += sum[c] * sum[c] / static_cast<double>(pairs);
    }
  }
  out.tested = true;
  out.lag_s = median(spans);
  out.p_value = chi2_survival_even(out.statistic, out.dof);
  out.correlated = out.p_value < options.alpha;
  if (out.correlated) {
    int worst = 0;
    for (int c = 1; c < 6; ++c) {
      if (std::fabs(out.rho[c][0]) > std::fabs(out.rho[worst][0])) worst = c;
    }
    char buf[480];
    std::snprintf(buf, sizeof buf,
                  "the navigation errors look correlated in time: the discrepancies of images "
                  "%.0f s apart (%d images, no common point) correlate %.2f (%s), chi2 %.1f with "
                  "%d dof, p = %.1e; the sigmas of %s, which takes them as independent, are too "
                  "optimistic: use --method two-step-corr or one-step-corr",
                  out.lag_s, k0, out.rho[worst][0], kComponentNames[worst], out.statistic, out.dof,
                  out.p_value, method.c_str());
    out.warning = buf;
  }
  return out;
}

}  // namespace georef::host::calibration
