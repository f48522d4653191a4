// The pieces of the experiment (experiment.hpp), private to the library:
//  - the plan (experiment_plan.cpp): parse_plan, read_plan;
//  - the runs (experiment_run.cpp): the selections of the runs (spread_control_points,
//    prepare_experiment) and run_experiment;
//  - the tables (experiment_format.cpp): Markdown, CSV and HTML;
//  - the output folder (experiment_write.cpp): run_folder_name, write_experiment.
// What more than one of them uses is declared here.
#pragma once

#include <string>

#include "georef/host/calibration/experiment.hpp"
#include "georef/host/project/results.hpp"

namespace georef::host::calibration::experiment_detail {

/// `v` with `decimals` decimals (report.hpp's format_fixed).
std::string fixed(double v, int decimals);

/// The check-point statistics of `kind` in `s`; nullptr when it has none.
const project::AxisStatistics* kind_stats(const project::Summary& s, const std::string& kind);

}  // namespace georef::host::calibration::experiment_detail
