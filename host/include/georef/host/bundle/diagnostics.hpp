// Rank-deficiency diagnostics of a bundle problem, by name, before the solve (and the kinds the
// solve itself may report). Each message is one line naming the image / point / block part.
#pragma once

#include <string>
#include <vector>

#include "georef/host/bundle/problem.hpp"

namespace georef::host::bundle {

enum class DiagnosticKind {
  kPointTooFewRays,    ///< a tie point seen in < 2 images (or a control point underdetermined)
  kImageTooFewPoints,  ///< an image with < 3 points and no pose prior
  kDisconnectedBlock,  ///< the image-point graph falls apart and a part has no datum of its own
  kTooLittleControl,  ///< fewer than 7 datum constraints (no pose priors), or < 2 plan / < 3 height
  kControlCollinear,  ///< the height control points (or all control) lie on a line
  kInitialValues,     ///< a point could not be intersected for its initial value
  kNotPositivePivot,  ///< during the solve: a non-positive (or vanishing) pivot
};

struct Diagnostic {
  DiagnosticKind kind = DiagnosticKind::kPointTooFewRays;
  std::string message;
};

/// Structural checks (observation counts, connectivity, datum per connected part). Empty when the
/// problem can be solved as far as its structure tells.
std::vector<Diagnostic> diagnose(const Problem& problem);

/// Connected parts of the image-point graph: part index of every image (0-based, images in the
/// order of their first index). Points without images belong to no part.
std::vector<int> image_components(const Problem& problem, int* part_count);

}  // namespace georef::host::bundle
