#include "georef/host/bundle/diagnostics.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <numeric>
#include <string>

namespace georef::host::bundle {

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

// Positions spanning less than this fraction of their extent across their main line are
// collinear for the datum: the block could rotate about that line (weakly determined).
constexpr double kCollinearRatio = 1e-3;

bool collinear(const std::vector<Eigen::Vector3d>& points, bool plan_only) {
  if (points.size() < 3) return true;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    Eigen::Vector3d d = p - mean;
    if (plan_only) d.z() = 0.0;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  return ev(1) <= kCollinearRatio * ev(2);
}

std::string part_name(int part, int parts, std::size_t images) {
  const std::string n = std::to_string(images) + " image" + (images == 1 ? "" : "s");
  if (parts == 1) return "block (" + n + ")";
  return "block part " + std::to_string(part + 1) + " of " + std::to_string(parts) + " (" + n + ")";
}

}  // namespace

std::vector<int> image_components(const Problem& problem, int* part_count) {
  const std::size_t n_images = problem.image_count();
  const std::size_t n_points = problem.point_count();
  // Nodes: images 0..n_images-1, points n_images..; an observation joins its image and point.
  UnionFind uf(n_images + n_points);
  for (const ImageObservation& o : problem.image_observations()) {
    uf.unite(o.image, static_cast<std::uint32_t>(n_images + o.point));
  }
  std::vector<int> part(n_images, -1);
  std::vector<int> label(n_images + n_points, -1);
  int parts = 0;
  for (std::size_t i = 0; i < n_images; ++i) {
    const std::uint32_t root = uf.find(static_cast<std::uint32_t>(i));
    if (label[root] < 0) label[root] = parts++;
    part[i] = label[root];
  }
  if (part_count != nullptr) *part_count = parts;
  return part;
}

std::vector<Diagnostic> diagnose(const Problem& problem) {
  std::vector<Diagnostic> out;
  const std::size_t n_images = problem.image_count();
  const std::size_t n_points = problem.point_count();

  std::vector<std::vector<std::uint32_t>> images_of_point(n_points);
  std::vector<std::uint32_t> points_of_image(n_images, 0);
  for (const ImageObservation& o : problem.image_observations()) {
    images_of_point[o.point].push_back(o.image);
    ++points_of_image[o.image];
  }
  std::vector<const ControlObservation*> control(n_points, nullptr);
  for (const ControlObservation& c : problem.control_points()) control[c.point] = &c;
  std::vector<bool> has_prior(n_images, false);
  for (const PosePriorObservation& p : problem.pose_priors()) has_prior[p.image] = true;
  // A navigation observation holds an image like a pose prior (through the mount, which the
  // navigation of the other images determines).
  for (const NavigationObservation& n : problem.navigation_observations()) {
    has_prior[n.image] = true;
  }

  // Points: a tie point needs two rays; a control point one ray and some control, or none and
  // full control (then it is inert).
  for (std::size_t j = 0; j < n_points; ++j) {
    const auto& imgs = images_of_point[j];
    const int rank = control[j] != nullptr ? control[j]->rank : 0;
    if (imgs.size() >= 2) continue;
    if (imgs.size() == 1 && rank >= 1) continue;
    if (imgs.empty() && rank == 3) continue;
    std::string msg = "point " + problem.point_name(static_cast<std::uint32_t>(j)) + ": seen in " +
                      std::to_string(imgs.size()) + " image" + (imgs.size() == 1 ? "" : "s");
    if (imgs.size() == 1) msg += " (" + problem.image_name(imgs[0]) + ")";
    msg +=
        rank == 0 ? ", needs >= 2" : ", and controlled in " + std::to_string(rank) + " of 3 axes";
    out.push_back({DiagnosticKind::kPointTooFewRays, msg});
  }

  // Images: 6 unknowns need >= 3 points, unless a pose prior holds them.
  for (std::size_t i = 0; i < n_images; ++i) {
    if (points_of_image[i] >= 3 || has_prior[i]) continue;
    out.push_back({DiagnosticKind::kImageTooFewPoints,
                   "image " + problem.image_name(static_cast<std::uint32_t>(i)) + ": " +
                       std::to_string(points_of_image[i]) + " point" +
                       (points_of_image[i] == 1 ? "" : "s") +
                       " observed, needs >= 3 (or a pose prior)"});
  }

  // Datum per connected part of the image-point graph: 7 (a similarity transformation) must be
  // fixed by control (>= 2 plan points, >= 3 non-collinear height points) or by pose priors.
  int parts = 0;
  const std::vector<int> part = image_components(problem, &parts);
  std::vector<std::size_t> images_in_part(parts, 0);
  std::vector<int> priors_in_part(parts, 0);
  std::vector<std::uint32_t> first_image(parts, 0);
  for (std::size_t i = n_images; i-- > 0;) {
    ++images_in_part[part[i]];
    first_image[part[i]] = static_cast<std::uint32_t>(i);
    if (has_prior[i]) ++priors_in_part[part[i]];
  }
  std::vector<int> constraints(parts, 0);
  std::vector<std::vector<Eigen::Vector3d>> plan(parts), height(parts);
  for (const ControlObservation& c : problem.control_points()) {
    const auto& imgs = images_of_point[c.point];
    if (imgs.empty()) continue;  // inert: not tied to any image
    const int p = part[imgs[0]];
    constraints[p] += c.rank;
    if (c.horizontal) plan[p].push_back(c.p_L);
    if (c.vertical) height[p].push_back(c.p_L);
  }
  for (int p = 0; p < parts; ++p) {
    if (priors_in_part[p] >= 2) continue;  // two poses fix position, attitude and scale
    if (priors_in_part[p] == 1 && images_in_part[p] == 1) continue;  // a lone image, held
    const std::string who = part_name(p, parts, images_in_part[p]);
    const std::string where =
        parts > 1 ? " (the block falls apart into " + std::to_string(parts) +
                        " parts without common points; this one starts at image " +
                        problem.image_name(first_image[p]) + " and needs its own datum)"
                  : "";
    const DiagnosticKind kind =
        parts > 1 ? DiagnosticKind::kDisconnectedBlock : DiagnosticKind::kTooLittleControl;
    const int total = constraints[p] + 6 * priors_in_part[p];
    if (total < 7) {
      out.push_back({kind, "too little control in " + who + ": " + std::to_string(total) +
                               " datum constraints, needs >= 7 (or pose priors)" + where});
      continue;
    }
    if (priors_in_part[p] == 1) continue;  // one pose + any scale information
    if (plan[p].size() < 2) {
      out.push_back({kind, "too little control in " + who + ": " + std::to_string(plan[p].size()) +
                               " plan control point(s), needs >= 2" + where});
    } else if (height[p].size() < 3) {
      out.push_back({kind, "too little control in " + who + ": " +
                               std::to_string(height[p].size()) +
                               " height control point(s), needs >= 3 not on a line" + where});
    } else if (collinear(height[p], true)) {
      out.push_back({DiagnosticKind::kControlCollinear,
                     "control collinear in " + who + ": the " + std::to_string(height[p].size()) +
                         " height control points lie on a line, the block can rotate about it" +
                         where});
    }
  }
  return out;
}

}  // namespace georef::host::bundle
