#include "georef/host/calibration/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "georef/core/units.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

std::string format_fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string format_summary_table(const hp::Summary& s) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-8s %5s | %22s | %22s | %22s\n", "kind", "n", "RMS x y z (cm)",
                "mean x y z (cm)", "std x y z (cm)");
  out += buf;
  for (const hp::AxisStatistics& a : s.checkpoints) {
    std::snprintf(buf, sizeof buf,
                  "%-8s %5zu | %6.1f %6.1f %6.1f   | %6.1f %6.1f %6.1f   | %6.1f %6.1f %6.1f\n",
                  a.kind.c_str(), a.count, a.rms_m[0] * 100, a.rms_m[1] * 100, a.rms_m[2] * 100,
                  a.mean_m[0] * 100, a.mean_m[1] * 100, a.mean_m[2] * 100, a.std_m[0] * 100,
                  a.std_m[1] * 100, a.std_m[2] * 100);
    out += buf;
  }
  return out;
}

std::string format_calibration_text(const hp::Calibration& c) {
  std::string out;
  char buf[256];
  static const char* bn[3] = {"omega", "phi", "kappa"};
  for (std::size_t k = 0; k < 3; ++k) {
    std::snprintf(buf, sizeof buf, "  boresight %-5s %12.6f deg", bn[k], c.boresight_opk_deg[k]);
    out += buf;
    if (c.boresight_sigma_mgon) {
      std::snprintf(buf, sizeof buf, "  +- %7.3f mgon", (*c.boresight_sigma_mgon)[k]);
      out += buf;
    }
    out += "\n";
  }
  static const char* ln[3] = {"x", "y", "z"};
  for (std::size_t k = 0; k < 3; ++k) {
    std::snprintf(buf, sizeof buf, "  lever arm %-5s %12.4f m  ", ln[k], c.lever_arm_m[k]);
    out += buf;
    if (c.lever_arm_sigma_m) {
      std::snprintf(buf, sizeof buf, "  +- %7.4f m", (*c.lever_arm_sigma_m)[k]);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

namespace {

std::string esc(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string num(double v, int decimals) {
  return format_fixed(v, decimals);
}

// A linear map of a data range onto [p0, p1] pixels.
struct Axis {
  double lo = 0.0, hi = 1.0, p0 = 0.0, p1 = 1.0;
  [[nodiscard]] double operator()(double v) const { return p0 + (v - lo) / (hi - lo) * (p1 - p0); }
};

struct Bounds {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  void add(double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  [[nodiscard]] bool empty() const { return !(x1 >= x0); }
};

// The plan (x east, y north, equal scale) of the block; returns the two axes.
std::pair<Axis, Axis> plan_axes(const Bounds& b, double width, double height, double margin) {
  const double w = std::max(b.x1 - b.x0, 1.0), h = std::max(b.y1 - b.y0, 1.0);
  const double s = std::min((width - 2 * margin) / w, (height - 2 * margin) / h);
  const double cx = 0.5 * (b.x0 + b.x1), cy = 0.5 * (b.y0 + b.y1);
  Axis ax{cx - 0.5 * width / s, cx + 0.5 * width / s, 0.0, width};
  Axis ay{cy - 0.5 * height / s, cy + 0.5 * height / s, height, 0.0};
  return {ax, ay};
}

// The block's SVG; false (nothing written) when there is nothing to plot.
bool block_svg(std::ostringstream& o, const hp::Project& p, const std::string& id) {
  Bounds b;
  for (std::size_t i = 0; i < p.images.size(); ++i) {
    const Eigen::Vector3d q = p.imu_L(i);
    b.add(q.x(), q.y());
  }
  for (const hp::GroundPoint& g : p.ground_points) b.add(g.p_L.x(), g.p_L.y());
  if (b.empty()) return false;
  const double W = 760, H = 560;
  const auto [ax, ay] = plan_axes(b, W, H, 30);
  o << "<svg id=\"" << esc(id) << "\" class=\"plot\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" xmlns=\"http://www.w3.org/2000/svg\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << W << "\" height=\"" << H
    << "\" fill=\"#fafafa\" stroke=\"#ccc\"/>\n";
  // The flight lines: image centres of a strip joined.
  for (std::size_t i = 1; i < p.images.size(); ++i) {
    if (p.images[i].strip == 0 || p.images[i].strip != p.images[i - 1].strip) continue;
    const Eigen::Vector3d a = p.imu_L(i - 1), c = p.imu_L(i);
    o << "<line class=\"track\" x1=\"" << num(ax(a.x()), 1) << "\" y1=\"" << num(ay(a.y()), 1)
      << "\" x2=\"" << num(ax(c.x()), 1) << "\" y2=\"" << num(ay(c.y()), 1)
      << "\" stroke=\"#9bb\" stroke-width=\"0.8\"/>\n";
  }
  for (std::size_t i = 0; i < p.images.size(); ++i) {
    const Eigen::Vector3d q = p.imu_L(i);
    o << "<circle class=\"image\" cx=\"" << num(ax(q.x()), 1) << "\" cy=\"" << num(ay(q.y()), 1)
      << "\" r=\"3\" fill=\"#36c\"><title>image " << esc(p.images[i].id) << " (strip "
      << p.images[i].strip << ")</title></circle>\n";
  }
  for (const hp::GroundPoint& g : p.ground_points) {
    const double x = ax(g.p_L.x()), y = ay(g.p_L.y());
    if (g.role == hp::Role::control) {
      o << "<rect class=\"control\" x=\"" << num(x - 3.5, 1) << "\" y=\"" << num(y - 3.5, 1)
        << "\" width=\"7\" height=\"7\" fill=\"#d22\"><title>control " << esc(g.id) << " ("
        << esc(g.kind) << ")</title></rect>\n";
    } else {
      o << "<circle class=\"check\" cx=\"" << num(x, 1) << "\" cy=\"" << num(y, 1)
        << "\" r=\"2.5\" fill=\"none\" stroke=\"#2a2\"><title>check " << esc(g.id) << " ("
        << esc(g.kind) << ")</title></circle>\n";
    }
  }
  o << "</svg>\n";
  return true;
}

void block_plot(std::ostringstream& o, const hp::Project& p) {
  std::ostringstream svg;
  if (!block_svg(svg, p, "block")) return;
  o << "<h2>The block</h2>\n<p>Image centres (navigation, blue), control points (red squares), "
       "check points (green circles), in the local frame L (x east, y north).</p>\n";
  o << svg.str();
}

void residual_plot(std::ostringstream& o, const std::vector<hp::CheckpointRow>& rows) {
  if (rows.empty()) return;
  Bounds b;
  double dmax = 0.0;
  for (const hp::CheckpointRow& r : rows) {
    b.add(r.reference_L_m[0], r.reference_L_m[1]);
    const auto d = r.difference();
    dmax = std::max({dmax, std::hypot(d[0], d[1]), std::abs(d[2])});
  }
  const double W = 760, H = 560;
  const auto [ax, ay] = plan_axes(b, W, H, 40);
  // Scale: the largest residual is drawn as 60 px.
  const double px_per_m = dmax > 0.0 ? 60.0 / dmax : 1.0;
  const double bar_m = dmax > 0.0 ? std::pow(10.0, std::floor(std::log10(dmax))) : 0.1;
  o << "<h2>Check-point residuals</h2>\n<p>Planimetric residual vectors (estimated minus "
       "surveyed, black) and height residuals (vertical bars: red up, blue down); scale bar "
    << num(bar_m * 100.0, 0) << " cm.</p>\n";
  o << "<svg id=\"residuals\" class=\"plot\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" xmlns=\"http://www.w3.org/2000/svg\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << W << "\" height=\"" << H
    << "\" fill=\"#fafafa\" stroke=\"#ccc\"/>\n";
  for (const hp::CheckpointRow& r : rows) {
    const auto d = r.difference();
    const double x = ax(r.reference_L_m[0]), y = ay(r.reference_L_m[1]);
    o << "<circle cx=\"" << num(x, 1) << "\" cy=\"" << num(y, 1) << "\" r=\"1.5\" fill=\"#555\"/>";
    o << "<line class=\"height\" x1=\"" << num(x, 1) << "\" y1=\"" << num(y, 1) << "\" x2=\""
      << num(x, 1) << "\" y2=\"" << num(y - d[2] * px_per_m, 1) << "\" stroke=\""
      << (d[2] >= 0 ? "#d33" : "#33d") << "\" stroke-width=\"2\" opacity=\"0.6\"/>";
    o << "<line class=\"residual\" x1=\"" << num(x, 1) << "\" y1=\"" << num(y, 1) << "\" x2=\""
      << num(x + d[0] * px_per_m, 1) << "\" y2=\"" << num(y - d[1] * px_per_m, 1)
      << "\" stroke=\"#000\" stroke-width=\"1.2\"><title>" << esc(r.point) << " (" << esc(r.kind)
      << "): d = " << num(d[0] * 100, 1) << ", " << num(d[1] * 100, 1) << ", " << num(d[2] * 100, 1)
      << " cm</title></line>\n";
  }
  o << "<line x1=\"20\" y1=\"" << H - 20 << "\" x2=\"" << num(20 + bar_m * px_per_m, 1)
    << "\" y2=\"" << H - 20 << "\" stroke=\"#000\" stroke-width=\"3\"/><text x=\"20\" y=\""
    << H - 28 << "\" font-size=\"12\">" << num(bar_m * 100.0, 0) << " cm</text>\n";
  o << "</svg>\n";
}

void discrepancy_plot(std::ostringstream& o, const TwoStepResult& t) {
  if (t.images.empty()) return;
  // Panels: lever x, y, z (cm), boresight about camera x, y, z (mgon).
  static const char* names[6] = {"lever x_b (cm)",      "lever y_b (cm)",
                                 "lever z_b (cm)",      "rotation x_c (mgon)",
                                 "rotation y_c (mgon)", "rotation z_c (mgon)"};
  double t0 = t.images[0].time_s, t1 = t0;
  for (const ImageDiscrepancy& d : t.images) {
    t0 = std::min(t0, d.time_s);
    t1 = std::max(t1, d.time_s);
  }
  if (t1 <= t0) t1 = t0 + 1.0;
  const double W = 760, PH = 120;
  o << "<h2>AT minus navigation, per image</h2>\n<p>Residuals of each image's discrepancy from "
       "the estimated calibration (lever arm in the body frame, boresight as a rotation vector "
       "in the camera frame) over GPS time; colour by strip.</p>\n";
  o << "<svg id=\"discrepancies\" class=\"plot\" width=\"" << W << "\" height=\"" << 6 * PH
    << "\" viewBox=\"0 0 " << W << " " << 6 * PH << "\" xmlns=\"http://www.w3.org/2000/svg\">\n";
  const Axis at{t0, t1, 70.0, W - 10.0};
  for (int k = 0; k < 6; ++k) {
    const double scale = k < 3 ? 100.0 : core::rad_to_mgon(1.0);
    double m = 0.0;
    for (const ImageDiscrepancy& d : t.images) m = std::max(m, std::abs(d.residual[k] * scale));
    if (m <= 0.0) m = 1.0;
    const double top = k * PH;
    const Axis ay{-m, m, top + PH - 10.0, top + 18.0};
    o << "<rect x=\"70\" y=\"" << top + 18 << "\" width=\"" << W - 80 << "\" height=\"" << PH - 28
      << "\" fill=\"#fafafa\" stroke=\"#ccc\"/>";
    o << "<text x=\"72\" y=\"" << top + 14 << "\" font-size=\"12\">" << names[k] << "</text>";
    o << "<text x=\"4\" y=\"" << num(ay(m) + 4, 1) << "\" font-size=\"10\">" << num(m, 2)
      << "</text><text x=\"4\" y=\"" << num(ay(-m) + 4, 1) << "\" font-size=\"10\">" << num(-m, 2)
      << "</text>";
    o << "<line x1=\"70\" y1=\"" << num(ay(0), 1) << "\" x2=\"" << W - 10 << "\" y2=\""
      << num(ay(0), 1) << "\" stroke=\"#999\"/>\n";
    for (const ImageDiscrepancy& d : t.images) {
      const int hue = (d.strip * 67) % 360;
      o << "<circle class=\"discrepancy\" cx=\"" << num(at(d.time_s), 1) << "\" cy=\""
        << num(ay(d.residual[k] * scale), 1) << "\" r=\"2\" fill=\"hsl(" << hue << ",70%,40%)\"/>";
    }
    o << "\n";
  }
  o << "</svg>\n";
}

}  // namespace

std::string html_escape(const std::string& text) {
  return esc(text);
}

std::string html_page_begin(const std::string& title, const std::string& extra_css) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << esc(title) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em;max-width:64em;color:#222}\n"
    << "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px "
       "8px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}\n"
    << "svg.plot{display:block;margin:1em 0}\n"
    << "div.warnings{border:2px solid #b35900;background:#fff4e6;padding:0 1em;margin:1em 0}\n"
    << extra_css << "</style>\n</head>\n<body>\n";
  return o.str();
}

std::string html_page_end() {
  return "<p class=\"footer\">georef 0.1.0</p>\n</body>\n</html>\n";
}

std::string format_block_svg(const hp::Project& project, const std::string& id) {
  std::ostringstream o;
  block_svg(o, project, id);
  return o.str();
}

std::string format_report_html(const ReportInput& in) {
  std::ostringstream o;
  o << html_page_begin(in.title);
  o << "<h1>" << esc(in.title) << "</h1>\n";
  if (!in.warnings.empty()) {
    o << "<div class=\"warnings\" id=\"warnings\">\n<h2>Warnings</h2>\n<ul>\n";
    for (const std::string& w : in.warnings) o << "<li>" << esc(w) << "</li>\n";
    o << "</ul>\n</div>\n";
  }
  for (const std::string& n : in.notes) o << "<p class=\"note\">" << esc(n) << "</p>\n";

  if (in.calibration) {
    const hp::Calibration& c = *in.calibration;
    o << "<h2>Calibration</h2>\n<table id=\"calibration\">\n<tr><th class=\"l\">parameter</th>"
         "<th>value</th><th>sigma</th><th>unit</th></tr>\n";
    static const char* bn[3] = {"boresight omega", "boresight phi", "boresight kappa"};
    static const char* ln[3] = {"lever arm x", "lever arm y", "lever arm z"};
    for (std::size_t k = 0; k < 3; ++k) {
      o << "<tr><td class=\"l\">" << bn[k] << "</td><td>" << num(c.boresight_opk_deg[k], 6)
        << "</td><td>"
        << (c.boresight_sigma_mgon ? num((*c.boresight_sigma_mgon)[k], 3) + " mgon" : "")
        << "</td><td>deg</td></tr>\n";
    }
    for (std::size_t k = 0; k < 3; ++k) {
      o << "<tr><td class=\"l\">" << ln[k] << "</td><td>" << num(c.lever_arm_m[k], 4) << "</td><td>"
        << (c.lever_arm_sigma_m ? num((*c.lever_arm_sigma_m)[k], 4) + " m" : "")
        << "</td><td>m</td></tr>\n";
    }
    for (const hp::EstimatedParameter& p : c.parameters) {
      o << "<tr><td class=\"l\">" << esc(p.name) << "</td><td>" << num(p.value, 6) << "</td><td>"
        << (p.sigma ? num(*p.sigma, 6) : "") << "</td><td>" << esc(p.unit) << "</td></tr>\n";
    }
    o << "</table>\n<p>method " << esc(c.method);
    if (c.sigma0_um) o << ", sigma0 " << num(*c.sigma0_um, 2) << " um";
    if (c.iterations) o << ", " << *c.iterations << " iterations";
    o << ", " << c.images.size() << " images, " << c.control_points.size()
      << " control points</p>\n";
    if (c.navigation_model) {
      // The navigation error model the method weighted the navigation with.
      const hp::NavigationModelRecord& m = *c.navigation_model;
      o << "<h3>Navigation error model (" << esc(m.source) << ")</h3>\n"
        << "<table id=\"navigation-model\">\n<tr><th class=\"l\">group</th><th>sigma</th>"
           "<th>correlation time T</th></tr>\n";
      const auto three = [](const std::optional<std::array<double, 3>>& a, double f, int d,
                            const char* unit) {
        if (!a) return std::string("nav.csv's columns");
        return num((*a)[0] * f, d) + " " + num((*a)[1] * f, d) + " " + num((*a)[2] * f, d) + " " +
               unit;
      };
      const auto T = [](double t) { return t > 0.0 ? num(t, 0) + " s" : std::string("0 (white)"); };
      o << "<tr><td class=\"l\">position east north up</td><td>"
        << three(m.position_sigma_m, 100.0, 2, "cm") << "</td><td>" << T(m.correlation_time_s)
        << "</td></tr>\n<tr><td class=\"l\">attitude roll pitch heading</td><td>"
        << three(m.attitude_sigma_mgon, 1.0, 2, "mgon") << "</td><td>"
        << T(m.attitude_correlation_time_s) << "</td></tr>\n</table>\n<p>"
        << (m.row_sigmas ? "nav.csv's per-row sigmas replace these where a row has them."
                         : "One sigma per component for every image (nav.csv's sigma columns "
                           "not used).")
        << "</p>\n";
    }
    const std::size_t n = c.correlation_names.size();
    if (n > 0 && c.correlation.size() == n * n) {
      o << "<h3>Correlations</h3>\n<table id=\"correlation\">\n<tr><th></th>";
      for (const std::string& name : c.correlation_names) o << "<th>" << esc(name) << "</th>";
      o << "</tr>\n";
      for (std::size_t a = 0; a < n; ++a) {
        o << "<tr><th class=\"l\">" << esc(c.correlation_names[a]) << "</th>";
        for (std::size_t b = 0; b < n; ++b)
          o << "<td>" << num(c.correlation[a * n + b], 3) << "</td>";
        o << "</tr>\n";
      }
      o << "</table>\n";
    }
  }

  const hp::Summary& s = in.summary;
  o << "<h2>Check points</h2>\n<p>" << esc(s.method) << ": " << s.images << " images, "
    << s.image_points << " image points, " << s.control_points << " control points";
  if (s.sigma0_um) o << ", sigma0 " << num(*s.sigma0_um, 2) << " um";
  o << ". Differences estimated minus surveyed, in cm, axes of L.</p>\n";
  o << "<table id=\"summary\">\n<tr><th class=\"l\">kind</th><th>n</th><th>RMS x</th><th>RMS "
       "y</th><th>RMS z</th><th>mean x</th><th>mean y</th><th>mean z</th><th>std x</th><th>std "
       "y</th><th>std z</th></tr>\n";
  for (const hp::AxisStatistics& a : s.checkpoints) {
    o << "<tr><td class=\"l\">" << esc(a.kind) << "</td><td>" << a.count << "</td>";
    for (const auto* v : {&a.rms_m, &a.mean_m, &a.std_m}) {
      for (std::size_t k = 0; k < 3; ++k) o << "<td>" << num((*v)[k] * 100.0, 1) << "</td>";
    }
    o << "</tr>\n";
  }
  o << "</table>\n";
  if (in.project != nullptr) block_plot(o, *in.project);
  residual_plot(o, in.checkpoints);
  if (in.two_step != nullptr) discrepancy_plot(o, *in.two_step);
  o << html_page_end();
  return o.str();
}

}  // namespace georef::host::calibration
