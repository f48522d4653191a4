// project.json's `navigation` (host/project/project.hpp's NavigationSettings) as defaults for
// the command-line options of `georef calibrate` and `georef montecarlo`: an option given on
// the command line always wins.
#pragma once

#include <array>
#include <vector>

#include "georef/host/project/project.hpp"

namespace georef::tools {

/// The sigma options (E,N,U in m; R,P,H in mgon) left empty on the command line take
/// project.json's.
inline void sigmas_from_project(const host::project::NavigationSettings& nav,
                                std::vector<double>& position_sigma_m,
                                std::vector<double>& attitude_sigma_mgon) {
  const auto to_vector = [](const std::array<double, 3>& a) {
    return std::vector<double>(a.begin(), a.end());
  };
  if (position_sigma_m.empty() && nav.position_sigma_m) {
    position_sigma_m = to_vector(*nav.position_sigma_m);
  }
  if (attitude_sigma_mgon.empty() && nav.attitude_sigma_mgon) {
    attitude_sigma_mgon = to_vector(*nav.attitude_sigma_mgon);
  }
}

}  // namespace georef::tools
