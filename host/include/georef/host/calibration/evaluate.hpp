// Judging a calibration as the seed does (docs/calibration.md): the calibration is applied to the
// navigation of every image of the block (core's chain, seed eq. 3), every check point is
// forward-intersected from the resulting EO with all images that see it (bundle's
// intersect_point), and the differences to the surveyed coordinates give RMS, mean and std per
// kind and axis (checkpoint_statistics), with the intersections' joint sigma0. A calibration
// that estimated the interior orientation (self-calibration) or a sync offset is applied with
// them; strip shifts and drifts are errors of one flight's GNSS solution and are not.
#pragma once

#include <optional>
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

/// The camera of `camera` with the calibration's self-calibrated interior parameters (its
/// `parameters` named focal, x0, y0, k1, k2, k3, p1, p2; others kept). CalibrationError for a
/// focal length that is not positive.
InteriorOrientation calibrated_interior(const InteriorOrientation& camera,
                                        const project::Calibration& calibration);

/// The calibration's `sync_offset` parameter (ms in the file) in s, if it has one.
std::optional<double> calibrated_sync_offset_s(const project::Calibration& calibration);

/// Evaluates `calibration` on `project` (its check points: role check). `method` goes to the
/// summary. Throws CalibrationError for a mount core refuses.
Evaluation evaluate(const project::Project& project, const project::Calibration& calibration,
                    const std::string& method);

}  // namespace georef::host::calibration
