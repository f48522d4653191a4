// The robust first pass (host/calibration/gross_errors.hpp) on simulated pavia blocks: blunders
// planted by the test (which the pass never sees as such) must be named, every one and nothing
// else, with their size; the calibration after it must be the one of the same block without the
// blunders; a clean block costs nothing (the AT is handed back for reuse); and with 1 % of the
// image points off by 50-500 um the pass and data snooping together find them all.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "georef/core/units.hpp"
#include "georef/host/calibration/data_snooping.hpp"
#include "georef/host/calibration/gross_errors.hpp"
#include "georef/host/calibration/methods.hpp"
#include "test_calibration_common.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
using hc::testing::project_from_simulation;

namespace {

using Key = std::pair<std::string, std::string>;  // image id, point id

hp::Simulation pavia(std::uint64_t seed, double blunder_fraction = 0.0) {
  hp::SimulationConfig c = hp::preset_config("pavia");
  c.seed = seed;
  c.blunder_fraction = blunder_fraction;
  c.blunder_um = {50.0, 500.0};
  return hp::simulate(c);
}

// Plants a blunder (dx, dy in mm) on the k-th image point of the project; returns its key.
Key plant(hp::Project& p, std::size_t k, double dx_mm, double dy_mm) {
  p.image_points[k].x_mm += dx_mm;
  p.image_points[k].y_mm += dy_mm;
  return {p.images[p.image_points[k].image].id, p.points[p.image_points[k].point].id};
}

hc::MethodOptions two_step_options() {
  hc::MethodOptions mo;
  return mo;
}

TEST(GrossErrors, PlantedBlundersOfMillimetresToDecimetresAreNamedAndLeftOut) {
  const hp::Simulation sim = pavia(3);
  const hp::Project clean = project_from_simulation(sim);
  hp::Project dirty = clean;
  // Image points of tie points seen in many images (so that the pass can tell), spread over the
  // block: 0.8 mm, 3 mm, 40 mm and 150 mm (a wrong point id, a swapped axis, a typing error).
  std::map<Key, double> planted;  // -> |blunder| (um)
  const std::size_t n = dirty.image_points.size();
  const double sizes_mm[] = {0.8, 3.0, 40.0, 150.0};
  for (int i = 0; i < 4; ++i) {
    const double d = sizes_mm[i];
    const double dx = i % 2 == 0 ? d : 0.0, dy = i % 2 == 0 ? 0.0 : -d;
    // A point with at least 4 rays whose blundered coordinate stays inside the format (one
    // beyond it is left out when read: another path, ProjectRead.OutsideFormatIsLeftOutAndNamed).
    std::size_t k = (2 * i + 1) * n / 9;
    const auto fits = [&](std::size_t at) {
      const hp::ImagePoint& ip = dirty.image_points[at];
      return dirty.points[ip.point].observations >= 4 && std::abs(ip.x_mm + dx) < 110.0 &&
             std::abs(ip.y_mm + dy) < 110.0;
    };
    while (!fits(k)) ++k;
    planted[plant(dirty, k, dx, dy)] = 1000.0 * d;
  }
  const hc::MethodOptions mo = two_step_options();
  const hc::GrossErrorResult r =
      hc::remove_gross_errors(dirty, hc::method_at_options(mo), hc::method_at_solver(mo));
  EXPECT_FALSE(r.clean_at);
  ASSERT_EQ(r.removed.size(), planted.size());
  for (const hc::GrossError& e : r.removed) {
    const auto it = planted.find({e.image, e.point});
    ASSERT_NE(it, planted.end()) << e.image << "/" << e.point << " is not a planted blunder";
    // The robust solution is not pulled by the blunder: its residual is the blunder, to the
    // image noise (5 um) and the point's share.
    EXPECT_NEAR(e.residual_um, it->second, 0.02 * it->second + 15.0) << hc::describe(e);
    std::printf("  %s\n", hc::describe(e).c_str());
  }
  EXPECT_EQ(r.project.image_points.size(), dirty.image_points.size() - planted.size());

  // The calibration after the pass is the one of the clean block less those four points: the
  // same within a small fraction of its sigmas.
  hc::MethodCache cache;
  const hc::MethodRun after = hc::run_method("two-step", r.project, mo, &cache);
  const hc::MethodRun reference = hc::run_method("two-step", clean, mo);
  ASSERT_TRUE(after.calibration && reference.calibration);
  const auto& a = *after.calibration;
  const auto& b = *reference.calibration;
  ASSERT_TRUE(b.lever_arm_sigma_m && b.boresight_sigma_mgon);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.lever_arm_m[k], b.lever_arm_m[k], 0.05 * (*b.lever_arm_sigma_m)[k]) << k;
    const double d_mgon = georef::core::rad_to_mgon(
        georef::core::deg_to_rad(a.boresight_opk_deg[k] - b.boresight_opk_deg[k]));
    EXPECT_NEAR(d_mgon, 0.0, 0.05 * (*b.boresight_sigma_mgon)[k]) << k;
  }
}

TEST(GrossErrors, ACleanBlockCostsOneAtThatIsReused) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const hp::Project clean = project_from_simulation(pavia(seed));
    const hc::MethodOptions mo = two_step_options();
    const hc::GrossErrorResult r =
        hc::remove_gross_errors(clean, hc::method_at_options(mo), hc::method_at_solver(mo));
    EXPECT_TRUE(r.removed.empty()) << "seed " << seed << ": " << hc::describe(r.removed.front());
    EXPECT_EQ(r.rounds, 0) << seed;
    ASSERT_TRUE(r.clean_at) << seed;
    EXPECT_EQ(r.clean_at->solution.termination, georef::host::bundle::Termination::kConverged);
  }
}

TEST(GrossErrors, OnePercentOfSmallBlundersTheRobustPassAndSnoopingFindThemAll) {
  // Blunders in points of three rays and more must all be found. In a point of two rays only the
  // blunder's component across the epipolar line shows (the one redundancy of four coordinates
  // and three unknowns); along it the point moves and nothing tells: those are counted apart.
  std::size_t blunders = 0, found_by_pass = 0, found = 0, false_alarms = 0;
  std::size_t in_two_ray_points = 0, found_in_two_ray_points = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const hp::Simulation sim = pavia(seed, 0.01);
    const hp::Project dirty = project_from_simulation(sim);
    std::set<Key> planted, two_ray;
    for (const hp::SimBlunder& b : sim.blunders) {
      const Key k{sim.images[b.image].id, sim.points[b.point].id};
      planted.insert(k);
      if (dirty.points[dirty.point_index.at(k.second)].observations == 2) two_ray.insert(k);
    }
    const hc::MethodOptions mo = two_step_options();
    const hc::GrossErrorResult r =
        hc::remove_gross_errors(dirty, hc::method_at_options(mo), hc::method_at_solver(mo));
    std::set<Key> out;
    for (const hc::GrossError& e : r.removed) out.insert({e.image, e.point});
    for (const Key& k : out) found_by_pass += planted.count(k);
    const hc::SnoopingResult s = hc::snoop(r.project, hc::method_at_options(mo), {}, {});
    for (const hc::Rejection& x : s.rejections) {
      if (x.kind == hc::SnoopedKind::image_point) out.insert({x.image, x.point});
    }
    for (const Key& k : planted) {
      if (two_ray.count(k) != 0) {
        ++in_two_ray_points;
        found_in_two_ray_points += out.count(k);
      } else {
        ++blunders;
        found += out.count(k);
      }
    }
    for (const Key& k : out) false_alarms += planted.count(k) == 0 ? 1 : 0;
  }
  std::printf(
      "  %zu blunders of 50-500 um in points of 3+ rays: %zu found (the robust pass and "
      "snooping); %zu in points of 2 rays: %zu found; %zu found by the robust pass "
      "alone; %zu good image points left out\n",
      blunders, found, in_two_ray_points, found_in_two_ray_points, found_by_pass, false_alarms);
  EXPECT_GT(blunders, 100u);
  EXPECT_EQ(found, blunders);
  EXPECT_GE(found_in_two_ray_points + 2, in_two_ray_points);
  // A blunder in a point seen twice takes its other ray with it (the test cannot tell which),
  // and snooping's own false alarms are ~0.1 %: a few good points go.
  EXPECT_LE(false_alarms, (blunders + in_two_ray_points) / 10);
}

}  // namespace
