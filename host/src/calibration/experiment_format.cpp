// The experiment's tables (experiment.hpp): Markdown (cm, like the seed), CSV (metres, shortest
// round-trip numbers) and HTML (the table, then each run's block plot and calibrations).
#include <algorithm>
#include <charconv>
#include <sstream>

#include "experiment_internal.hpp"
#include "georef/host/calibration/report.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace experiment_detail {

std::string fixed(double v, int decimals) {
  return format_fixed(v, decimals);
}

const hp::AxisStatistics* kind_stats(const hp::Summary& s, const std::string& kind) {
  for (const hp::AxisStatistics& a : s.checkpoints) {
    if (a.kind == kind) return &a;
  }
  return nullptr;
}

}  // namespace experiment_detail

using experiment_detail::fixed;
using experiment_detail::kind_stats;

namespace {

// Shortest text that reads back to the same double.
std::string exact(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string markdown_cell(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out;
}

std::string lever_cm(const hp::Calibration& c) {
  return fixed(c.lever_arm_m[0] * 100.0, 1) + " " + fixed(c.lever_arm_m[1] * 100.0, 1) + " " +
         fixed(c.lever_arm_m[2] * 100.0, 1);
}

std::string boresight_deg(const hp::Calibration& c) {
  return fixed(c.boresight_opk_deg[0], 4) + " " + fixed(c.boresight_opk_deg[1], 4) + " " +
         fixed(c.boresight_opk_deg[2], 4);
}

std::string check_kinds_text(const ExperimentResult& r) {
  std::string out;
  for (const auto& [kind, n] : r.check_kinds) {
    out += (out.empty() ? "" : ", ") + std::to_string(n) + " " + kind;
  }
  return out.empty() ? "none" : out;
}

std::string esc(const std::string& s) {
  return html_escape(s);
}

// The HTML table: a row per run and method.
void html_table(std::ostringstream& o, const ExperimentResult& r) {
  o << "<table id=\"experiment\">\n<tr><th class=\"l\" rowspan=\"2\">calibration</th><th "
       "class=\"l\" rowspan=\"2\">method</th><th rowspan=\"2\">images</th><th "
       "rowspan=\"2\">GCP</th><th rowspan=\"2\">sigma0</th>";
  for (const auto& [kind, n] : r.check_kinds) {
    o << "<th colspan=\"3\">RMS " << esc(kind) << " (" << n << ")</th>";
  }
  o << "<th colspan=\"3\">lever arm (cm)</th><th colspan=\"3\">boresight (deg)</th></tr>\n<tr>";
  for (std::size_t k = 0; k < r.check_kinds.size(); ++k) o << "<th>X</th><th>Y</th><th>Z</th>";
  o << "<th>x</th><th>y</th><th>z</th><th>omega</th><th>phi</th><th>kappa</th></tr>\n";
  for (const ExperimentRun& run : r.runs) {
    for (const ExperimentRow& row : run.rows) {
      o << "<tr class=\"" << (row.ok ? "row" : "failed") << "\"><td class=\"l\">" << esc(run.name)
        << "</td><td class=\"l\">" << esc(row.method) << "</td>";
      if (!row.ok) {
        o << "<td class=\"l\" colspan=\"" << 9 + 3 * r.check_kinds.size()
          << "\">failed: " << esc(row.error) << "</td></tr>\n";
        continue;
      }
      o << "<td>" << row.images << "</td><td>" << row.control_points << "</td><td>"
        << fixed(row.sigma0_um, 1) << "</td>";
      for (const auto& [kind, n] : r.check_kinds) {
        const hp::AxisStatistics* a = kind_stats(row.summary, kind);
        for (std::size_t k = 0; k < 3; ++k) {
          o << "<td>" << (a != nullptr ? fixed(a->rms_m[k] * 100.0, 1) : "") << "</td>";
        }
      }
      if (row.calibration) {
        for (std::size_t k = 0; k < 3; ++k) {
          o << "<td>" << fixed(row.calibration->lever_arm_m[k] * 100.0, 1) << "</td>";
        }
        for (std::size_t k = 0; k < 3; ++k) {
          o << "<td>" << fixed(row.calibration->boresight_opk_deg[k], 4) << "</td>";
        }
      } else {
        o << "<td></td><td></td><td></td><td></td><td></td><td></td>";
      }
      o << "</tr>\n";
    }
  }
  o << "</table>\n";
}

// Run `k` below the table: its selection, block plot, each method's calibration and sigmas, the
// AT's warnings once.
void html_run(std::ostringstream& o, const ExperimentRun& run, std::size_t k) {
  o << "<h2>" << esc(run.name) << "</h2>\n<p>" << run.selected.images.size() << " images (strips";
  for (const int s : run.selected.strips()) o << " " << s;
  o << "), " << run.control.size() << " control points:";
  for (const std::string& id : run.control) o << " " << esc(id);
  o << ".</p>\n";
  for (const std::string& w : run.warnings)
    o << "<p class=\"note\">warning: " << esc(w) << "</p>\n";
  o << format_block_svg(run.selected, "block-" + std::to_string(k + 1));
  o << "<ul>\n";
  for (const ExperimentRow& row : run.rows) {
    o << "<li>" << esc(row.method) << ": ";
    if (!row.ok) {
      o << "failed: " << esc(row.error) << "</li>\n";
      continue;
    }
    o << esc(row.note) << " (" << fixed(row.seconds, 2) << " s)";
    if (row.calibration) {
      const hp::Calibration& c = *row.calibration;
      o << "<br>lever arm " << fixed(c.lever_arm_m[0], 4) << " " << fixed(c.lever_arm_m[1], 4)
        << " " << fixed(c.lever_arm_m[2], 4) << " m";
      if (c.lever_arm_sigma_m) {
        o << " +- " << fixed((*c.lever_arm_sigma_m)[0], 4) << " "
          << fixed((*c.lever_arm_sigma_m)[1], 4) << " " << fixed((*c.lever_arm_sigma_m)[2], 4);
      }
      o << "; boresight " << fixed(c.boresight_opk_deg[0], 6) << " "
        << fixed(c.boresight_opk_deg[1], 6) << " " << fixed(c.boresight_opk_deg[2], 6) << " deg";
      if (c.boresight_sigma_mgon) {
        o << " +- " << fixed((*c.boresight_sigma_mgon)[0], 3) << " "
          << fixed((*c.boresight_sigma_mgon)[1], 3) << " " << fixed((*c.boresight_sigma_mgon)[2], 3)
          << " mgon";
      }
    }
    o << "</li>\n";
  }
  o << "</ul>\n";
  // The methods of a run share the AT, and so its warnings: each is listed once.
  std::vector<std::string> warnings;
  for (const ExperimentRow& row : run.rows) {
    for (const std::string& w : row.warnings) {
      if (std::find(warnings.begin(), warnings.end(), w) == warnings.end()) warnings.push_back(w);
    }
  }
  if (!warnings.empty()) {
    o << "<details><summary>" << warnings.size() << " warnings</summary><ul>\n";
    for (const std::string& w : warnings) o << "<li>" << esc(w) << "</li>\n";
    o << "</ul></details>\n";
  }
}

}  // namespace

std::string format_experiment_markdown(const ExperimentResult& r) {
  std::ostringstream o;
  o << "# " << r.title << "\n\n";
  o << "Project `" << r.project << "`, plan `" << r.plan << "`: " << r.images
    << " images; check points of the whole block: " << check_kinds_text(r) << ".\n";
  o << "Each calibration applied to the navigation of all images, check points by forward "
       "intersection (seed, Tables 5, 9, 10); `at` rows: the AT's own check points. RMS in cm "
       "(X east, Y north, Z up); sigma0 in um; lever arm in cm (body frame); boresight omega phi "
       "kappa of R_b_c in deg.\n\n";
  o << "| calibration | method | images | GCP | sigma0 (um) |";
  for (const auto& [kind, n] : r.check_kinds) {
    o << " " << markdown_cell(kind) << " X | " << markdown_cell(kind) << " Y | "
      << markdown_cell(kind) << " Z |";
  }
  o << " lever arm (cm) | boresight (deg) |\n|:---|:---|---:|---:|---:|";
  for (std::size_t k = 0; k < r.check_kinds.size(); ++k) o << "---:|---:|---:|";
  o << ":---|:---|\n";
  std::vector<std::string> failures;
  for (const ExperimentRun& run : r.runs) {
    for (const ExperimentRow& row : run.rows) {
      o << "| " << markdown_cell(run.name) << " | " << row.method << " | ";
      if (!row.ok) {
        o << " |  | failed |";
        for (std::size_t k = 0; k < r.check_kinds.size(); ++k) o << " | | |";
        o << " | |\n";
        failures.push_back(run.name + " / " + row.method + ": " + row.error);
        continue;
      }
      o << row.images << " | " << row.control_points << " | " << fixed(row.sigma0_um, 1) << " |";
      for (const auto& [kind, n] : r.check_kinds) {
        const hp::AxisStatistics* a = kind_stats(row.summary, kind);
        for (std::size_t k = 0; k < 3; ++k) {
          o << " " << (a != nullptr ? fixed(a->rms_m[k] * 100.0, 1) : "") << " |";
        }
      }
      if (row.calibration) {
        o << " " << lever_cm(*row.calibration) << " | " << boresight_deg(*row.calibration) << " |";
      } else {
        o << " | |";
      }
      o << "\n";
    }
  }
  if (!failures.empty()) {
    o << "\nFailed:\n\n";
    for (const std::string& f : failures) o << "- " << markdown_cell(f) << "\n";
  }
  return o.str();
}

std::string format_experiment_csv(const ExperimentResult& r) {
  std::ostringstream o;
  o << "run,method,status,images,control_points,sigma0_um,method_sigma0_um";
  for (const auto& [kind, n] : r.check_kinds) {
    const std::string k = csv_field(kind);
    o << ",n_" << k << ",rms_" << k << "_x_m,rms_" << k << "_y_m,rms_" << k << "_z_m,mean_" << k
      << "_x_m,mean_" << k << "_y_m,mean_" << k << "_z_m";
  }
  o << ",lever_x_m,lever_y_m,lever_z_m,omega_deg,phi_deg,kappa_deg,sigma_lever_x_m,"
       "sigma_lever_y_m,sigma_lever_z_m,sigma_omega_mgon,sigma_phi_mgon,sigma_kappa_mgon,seconds,"
       "note\n";
  for (const ExperimentRun& run : r.runs) {
    for (const ExperimentRow& row : run.rows) {
      o << csv_field(run.name) << "," << row.method << "," << (row.ok ? "ok" : "failed");
      if (!row.ok) {
        o << ",,,,";
        for (std::size_t k = 0; k < r.check_kinds.size(); ++k) o << ",,,,,,,";
        o << ",,,,,,,,,,,,," << fixed(row.seconds, 3) << "," << csv_field(row.error) << "\n";
        continue;
      }
      o << "," << row.images << "," << row.control_points << "," << exact(row.sigma0_um) << ","
        << exact(row.method_sigma0_um);
      for (const auto& [kind, n] : r.check_kinds) {
        const hp::AxisStatistics* a = kind_stats(row.summary, kind);
        if (a == nullptr) {
          o << ",0,,,,,,";
          continue;
        }
        o << "," << a->count;
        for (const auto* v : {&a->rms_m, &a->mean_m}) {
          for (std::size_t k = 0; k < 3; ++k) o << "," << exact((*v)[k]);
        }
      }
      if (row.calibration) {
        const hp::Calibration& c = *row.calibration;
        for (std::size_t k = 0; k < 3; ++k) o << "," << exact(c.lever_arm_m[k]);
        for (std::size_t k = 0; k < 3; ++k) o << "," << exact(c.boresight_opk_deg[k]);
        for (std::size_t k = 0; k < 3; ++k) {
          o << "," << (c.lever_arm_sigma_m ? exact((*c.lever_arm_sigma_m)[k]) : "");
        }
        for (std::size_t k = 0; k < 3; ++k) {
          o << "," << (c.boresight_sigma_mgon ? exact((*c.boresight_sigma_mgon)[k]) : "");
        }
      } else {
        o << ",,,,,,,,,,,,";
      }
      o << "," << fixed(row.seconds, 3) << "," << csv_field(row.note) << "\n";
    }
  }
  return o.str();
}

std::string format_experiment_html(const ExperimentResult& r) {
  std::ostringstream o;
  // The table is wider than report.html's text column; failed rows stand out.
  o << html_page_begin(r.title,
                       "body{max-width:none}table#experiment td{white-space:nowrap}\n"
                       "tr.failed td{color:#a00}\n");
  o << "<h1>" << esc(r.title) << "</h1>\n";
  o << "<p class=\"note\">Project " << esc(r.project) << ", plan " << esc(r.plan) << ": "
    << r.images << " images; check points of the whole block: " << esc(check_kinds_text(r))
    << ".</p>\n";
  o << "<p class=\"note\">Each calibration applied to the navigation of all images, check points "
       "by forward intersection; at rows: the AT's own check points. RMS in cm (X east, Y north, "
       "Z up), sigma0 in um, lever arm in cm (body frame), boresight omega phi kappa of R_b_c in "
       "deg.</p>\n";
  html_table(o, r);
  for (std::size_t k = 0; k < r.runs.size(); ++k) html_run(o, r.runs[k], k);
  o << html_page_end();
  return o.str();
}

}  // namespace georef::host::calibration
