// Judging a calibration as the seed does (docs/calibration.md): the calibration is applied to the
// navigation of every image of the block (core's chain, seed eq. 3), every check point is
// forward-intersected from the resulting EO with all images that see it (bundle's
// intersect_point), and the differences to the surveyed coordinates give RMS, mean and std per
// kind and axis (checkpoint_statistics), with the intersections' joint sigma0.
#pragma once

#include <string>
#include <vector>

#include "georef/host/bundle/pose.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

struct Evaluation {
  std::vector<bundle::Pose> poses;                  ///< per Project::images
  std::vector<project::EoRow> eo;                   ///< per Project::images (no sigmas)
  std::vector<project::CheckpointRow> checkpoints;  ///< intersected check points
  std::vector<std::string> warnings;                ///< check points not intersected, one line each
  /// Joint a-posteriori sigma0 of all intersections: sqrt(sum v^T P v / sum redundancy), unitless
  /// and in um (times the camera's sigma_image_um); 0 without redundancy.
  double sigma0 = 0.0;
  double sigma0_um = 0.0;
  long redundancy = 0;
  std::size_t image_points = 0;  ///< rays used
  project::Summary summary;
};

/// Evaluates `calibration` on `project` (its check points: role check). `method` goes to the
/// summary. Throws CalibrationError for a mount core refuses.
Evaluation evaluate(const project::Project& project, const project::Calibration& calibration,
                    const std::string& method);

}  // namespace georef::host::calibration
