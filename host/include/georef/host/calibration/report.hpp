// report.html: the results of `georef calibrate` / `georef evaluate` for people. One
// self-contained file (inline CSS and SVG, no script, nothing fetched): the calibration with its
// sigmas and correlations, the check-point statistics (the seed's Tables 5/9/10), and plots -- the
// block (image centres, control and check points: the seed's Figure 1), the check-point residual
// vectors (Figure 6) and, for the two-step method, the AT-minus-navigation discrepancies of every
// image over time.
//
// Markers carry classes the tests count: circle.image (one per image), rect.control and
// circle.check (one per ground point), line.residual (one per check point row), circle.discrepancy
// (one per image and component, 6 per image).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "georef/host/calibration/two_step.hpp"
#include "georef/host/project/project.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration {

struct ReportInput {
  std::string title;
  const project::Project* project = nullptr;  ///< the block plotted (images, ground points)
  std::optional<project::Calibration> calibration;
  project::Summary summary;
  std::vector<project::CheckpointRow> checkpoints;
  const TwoStepResult* two_step = nullptr;  ///< discrepancy plot when given
  std::vector<std::string> notes;           ///< free lines (what was run)
  /// What the user must read before trusting the result (a box at the top of the page): gross
  /// errors left out, navigation errors that look correlated, ... One line each.
  std::vector<std::string> warnings;
};

/// The HTML text.
std::string format_report_html(const ReportInput& input);

/// The check-point statistics as a text table (cm), for the terminal.
std::string format_summary_table(const project::Summary& summary);

/// The calibration (values and sigmas) as text lines, for the terminal.
std::string format_calibration_text(const project::Calibration& calibration);

/// Formats used in the report's calibration table (the tests compare with them).
std::string format_fixed(double value, int decimals);

/// Pieces of report.html for other pages (the experiment's report.html): text escaped for HTML
/// (& < > "), the page up to and including <body> with report.html's style (plus `extra_css`),
/// the page's end.
std::string html_escape(const std::string& text);
std::string html_page_begin(const std::string& title, const std::string& extra_css = "");
std::string html_page_end();
/// The block plot (SVG with the marker classes above) of `project`: image centres, control
/// points, check points; `id` is the svg element's id (unique within a page). Empty when the
/// project has no images and no ground points.
std::string format_block_svg(const project::Project& project, const std::string& id);

}  // namespace georef::host::calibration
