// The experiment's output folder (experiment.hpp): the tables, the plan and per run and method
// the calibration, check points and summary.
#include "georef/host/calibration/experiment.hpp"

#include <cctype>
#include <cstdio>
#include <system_error>

#include "georef/host/project/atomic_write.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

std::string run_folder_name(std::size_t index, const std::string& name) {
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "%02zu-", index + 1);
  std::string slug;
  for (const char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u) != 0 && u < 128) {
      slug += static_cast<char>(std::tolower(u));
    } else if (!slug.empty() && slug.back() != '-') {
      slug += '-';
    }
  }
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  if (slug.size() > 40) slug.resize(40);
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  return prefix + (slug.empty() ? std::string("run") : slug);
}

void write_experiment(const std::filesystem::path& out, bool force, const ExperimentResult& r,
                      const Plan& plan) {
  hp::write_folder_atomically(out, force, [&](const std::filesystem::path& tmp) {
    hp::write_file_atomically(tmp / "table.md", format_experiment_markdown(r));
    hp::write_file_atomically(tmp / "table.csv", format_experiment_csv(r));
    hp::write_file_atomically(tmp / "report.html", format_experiment_html(r));
    hp::write_file_atomically(tmp / "plan.toml", plan.text);
    for (std::size_t k = 0; k < r.runs.size(); ++k) {
      const std::filesystem::path dir = tmp / "runs" / run_folder_name(k, r.runs[k].name);
      for (const ExperimentRow& row : r.runs[k].rows) {
        if (!row.ok) continue;
        const std::filesystem::path m = dir / row.method;
        std::error_code ec;
        std::filesystem::create_directories(m, ec);
        if (ec) throw hp::WriteError(m.string() + ": cannot create folder: " + ec.message());
        if (row.calibration) hp::write_calibration_json(m / "calibration.json", *row.calibration);
        hp::write_checkpoints_csv(m / "checkpoints.csv", row.checkpoints, r.frame_note);
        hp::write_summary_json(m / "summary.json", row.summary);
        hp::fsync_path(m);
      }
      if (std::filesystem::is_directory(dir)) hp::fsync_path(dir);
    }
    // write_folder_atomically syncs the files at the top; the folders below are synced here.
    if (std::filesystem::is_directory(tmp / "runs")) hp::fsync_path(tmp / "runs");
  });
}

}  // namespace georef::host::calibration
