#include "georef/import_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "georef/cli_errors.hpp"
#include "georef/core/units.hpp"
#include "georef/host/interchange/colmap.hpp"
#include "georef/host/interchange/crs.hpp"
#include "georef/host/interchange/map_attitude.hpp"
#include "georef/host/interchange/metashape.hpp"
#include "georef/host/interchange/odm.hpp"
#include "georef/host/interchange/patb.hpp"
#include "georef/host/interchange/pix4d.hpp"
#include "georef/host/interchange/project_writer.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/project/project.hpp"

namespace georef::tools {
namespace {

namespace hi = host::interchange;
namespace hp = host::project;
namespace fs = std::filesystem;

struct ImportOptions {
  std::string format;
  std::vector<std::string> sources;
  std::string out;
  std::string camera;
  std::string nav;
  std::string images;
  std::vector<int> image_size;
  double pixel_um = 0.0;
  std::string tie_points;
  std::string check;
  double sigma_en_m = 0.0;
  double sigma_u_m = 0.0;
  std::string crs;
  std::string geoid_grid;
  std::vector<double> origin;
  std::string control;
  bool drop_unmodelled = false;
  std::string marker_crs;
  std::string image_unit = "mm";
  std::string con_code_column = "none";
  std::string check_codes;
  bool force = false;
  bool quiet = false;
};

// A usage error: exit 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

hi::ImportedProject import_odm(const ImportOptions& o) {
  if (o.sources.size() != 1) throw UsageError("odm: give one gcp_list.txt");
  hi::OdmOptions odm;
  if (!o.camera.empty()) {
    // The camera's format in whole pixels: the image size when the images are not at hand.
    const hp::Camera c = hp::read_camera_json(o.camera);
    odm.pixel_um = c.io.pixel_um;
    odm.image_size_px =
        std::pair{static_cast<int>(std::lround(c.io.format_w_mm * 1e3 / c.io.pixel_um)),
                  static_cast<int>(std::lround(c.io.format_h_mm * 1e3 / c.io.pixel_um))};
  }
  if (o.pixel_um > 0.0) odm.pixel_um = o.pixel_um;
  if (!o.image_size.empty()) {
    if (o.image_size.size() != 2 || o.image_size[0] <= 0 || o.image_size[1] <= 0) {
      throw UsageError("--image-size: expected W,H in pixels (> 0)");
    }
    odm.image_size_px = std::pair{o.image_size[0], o.image_size[1]};
  }
  if (!o.images.empty()) {
    odm.image_sizes_px = hi::image_sizes_from_files(o.images);
    for (const auto& [file, size] : odm.image_sizes_px) odm.known_files.push_back(file);
    if (odm.known_files.empty()) {
      throw hi::ImportError(o.images + ": no image files that exiv2 can read");
    }
  }
  if (!o.check.empty()) odm.check_points = hp::parse_id_list(o.check, "--check");
  if (o.sigma_en_m > 0.0) odm.sigma_en_m = o.sigma_en_m;
  if (o.sigma_u_m > 0.0) odm.sigma_u_m = o.sigma_u_m;
  hi::ImportedProject p = hi::read_odm_gcp_list(o.sources[0], odm);
  if (!o.tie_points.empty()) hi::read_odm_tie_points(o.tie_points, odm, p);
  return p;
}

hi::ImportedProject import_colmap(const ImportOptions& o) {
  if (o.sources.size() != 1) throw UsageError("colmap: give one model folder");
  hi::ColmapOptions c;
  if (o.pixel_um > 0.0) c.pixel_um = o.pixel_um;
  return hi::read_colmap_text(o.sources[0], c);
}

hi::ImportedProject import_metashape(const ImportOptions& o) {
  if (o.sources.size() != 1) throw UsageError("metashape: give one camera XML");
  hi::MetashapeOptions m;
  if (o.pixel_um > 0.0) m.pixel_um = o.pixel_um;
  m.drop_unmodelled_terms = o.drop_unmodelled;
  m.marker_crs = o.marker_crs;
  return hi::read_metashape_xml(o.sources[0], m);
}

// Pix4D's positions and rotations are in its output CRS, taken as Cartesian (grid axes): with
// the CRS known they become georeferenced poses (R_G_c through the grid's frame at each camera).
void georeference_map_poses(hi::ImportedProject& p, const hi::Crs& crs) {
  for (hi::ImportedImage& im : p.images) {
    if (!im.pose_model || im.pose_G) continue;
    core::Geodetic g;
    Eigen::Matrix3d R_G_c;
    if (!crs.to_geodetic(im.pose_model->p_c_F, g) ||
        !hi::R_G_c_from_R_M_c(crs, g, im.pose_model->R_F_c, R_G_c)) {
      throw hi::ImportError("image '" + im.id + "': its position cannot be transformed from " +
                            crs.definition());
    }
    im.pose_G = hi::Pose{core::ecef_from_geodetic(g), R_G_c};
    im.pose_model.reset();
  }
}

hi::ImportedProject import_pix4d(const ImportOptions& o) {
  if (o.sources.size() != 1) throw UsageError("pix4d: give the params folder");
  hi::Pix4dOptions x;
  x.crs = o.crs;
  if (o.pixel_um > 0.0) x.pixel_um = o.pixel_um;
  return hi::read_pix4d_params(hi::find_pix4d_files(o.sources[0]), x);
}

hi::ImportedProject import_patb(const ImportOptions& o) {
  if (o.sources.size() != 1) throw UsageError("patb: give the .im file (and --control FILE.con)");
  hi::PatbOptions x;
  x.crs = o.crs;
  if (o.image_unit == "um") {
    x.image_unit = hi::PatbImageUnit::um;
  } else if (o.image_unit != "mm") {
    throw UsageError("--image-unit: '" + o.image_unit + "', expected mm or um");
  }
  if (o.con_code_column == "second") {
    x.con_code_column = hi::PatbCodeColumn::second;
  } else if (o.con_code_column == "last") {
    x.con_code_column = hi::PatbCodeColumn::last;
  } else if (o.con_code_column != "none") {
    throw UsageError("--con-code-column: '" + o.con_code_column +
                     "', expected none, second or last");
  }
  if (!o.check_codes.empty()) {
    for (const std::string& c : hp::parse_id_list(o.check_codes, "--check-codes")) {
      x.check_codes.insert(c);
    }
  }
  std::optional<fs::path> con;
  if (!o.control.empty()) con = o.control;
  hi::ImportedProject p = hi::read_patb(o.sources[0], con, x);
  if (!o.camera.empty()) {
    // The reader's reminder that PAT-B has no interior orientation is answered by --camera.
    std::erase_if(p.warnings, [](const std::string& w) {
      return w.find("carries no interior orientation") != std::string::npos;
    });
  }
  if (!o.check.empty()) {
    const std::vector<std::string> check = hp::parse_id_list(o.check, "--check");
    for (hi::ImportedGroundPoint& g : p.ground_points) {
      if (std::find(check.begin(), check.end(), g.id) != check.end()) g.control = false;
    }
  }
  return p;
}

int run_import(const ImportOptions& o) {
  const char* me = "georef import";
  const auto t0 = std::chrono::steady_clock::now();
  try {
    if (o.out.empty()) throw UsageError("--out DIR is required");
    if (o.sigma_en_m < 0.0 || o.sigma_u_m < 0.0 || !std::isfinite(o.sigma_en_m) ||
        !std::isfinite(o.sigma_u_m)) {
      throw UsageError("--sigma-en-m, --sigma-u-m: expected sigmas > 0 (metres)");
    }
    // A source that names a file is checked here (colmap and pix4d take folders): a folder or a
    // missing file would otherwise fail deep in a reader without the file's name.
    if (o.format == "odm" || o.format == "metashape" || o.format == "patb") {
      for (const std::string& source : o.sources) require_input_file(source);
    }
    hi::ImportedProject p;
    if (o.format == "odm") {
      p = import_odm(o);
    } else if (o.format == "colmap") {
      p = import_colmap(o);
    } else if (o.format == "metashape") {
      p = import_metashape(o);
    } else if (o.format == "pix4d") {
      p = import_pix4d(o);
    } else if (o.format == "patb") {
      p = import_patb(o);
    } else {
      throw UsageError("FORMAT '" + o.format + "': expected odm, colmap, metashape, pix4d or patb");
    }
    if (!o.crs.empty()) p.crs = o.crs;
    // The CRS is checked now, so that a project that cannot be read is never written.
    if (!p.crs.empty()) {
      const hi::Crs crs(
          p.crs, o.geoid_grid.empty() ? std::nullopt : std::optional<fs::path>(o.geoid_grid));
      p.crs = crs.definition();
      if (o.format == "pix4d") georeference_map_poses(p, crs);
      for (const hi::ImportedGroundPoint& g : p.ground_points) {
        core::Geodetic position;
        if (!g.geodetic && !crs.to_geodetic(g.xyz, position)) {
          throw hi::ImportError(o.sources.front() + ":" + std::to_string(g.line) + ": point '" +
                                g.id + "' cannot be transformed from " + p.crs);
        }
      }
    }
    hi::ProjectWriteOptions w;
    if (!o.camera.empty()) w.camera_json = o.camera;
    if (!o.nav.empty()) w.nav_csv = o.nav;
    if (!o.geoid_grid.empty()) w.geoid_grid = o.geoid_grid;
    if (!o.origin.empty()) {
      if (o.origin.size() != 2 || std::abs(o.origin[0]) > 90.0 || std::abs(o.origin[1]) > 180.0) {
        throw UsageError("--origin: expected LAT,LON in degrees");
      }
      w.origin_lat_lon_deg = std::array<double, 2>{o.origin[0], o.origin[1]};
    }
    w.force = o.force;
    const hi::ProjectWriteSummary s = hi::write_project_folder(o.out, p, w);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o.quiet) {
      for (const std::string& warning : s.warnings) std::printf("warning: %s\n", warning.c_str());
    }
    std::printf(
        "%s %s: %zu images, %zu ground points, %zu tie points, %zu image points%s (%.3f s)\n", me,
        o.format.c_str(), s.images, s.ground_points, s.tie_points, s.image_points,
        p.crs.empty() ? "" : (", CRS " + p.crs).c_str(), seconds);
    if (o.nav.empty()) {
      std::printf("note: no --nav: add the navigation (nav.csv) before georef at / calibrate\n");
    }
    std::printf("-> %s\n", o.out.c_str());
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", me, e.what());
    return 1;
  }
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "import",
      "Writes a calibration project folder (camera.json, image_points.csv, ground_points.csv, "
      "project.json with the CRS, images.csv; nav.csv with --nav) from a photogrammetry tool's "
      "files (docs/interchange.md). Exit 0 ok, 1 bad input (one line, file:line; nothing "
      "written), 2 usage.");
  cmd->add_option("FORMAT", o->format,
                  "odm (gcp_list.txt), colmap (a text model folder), metashape (camera XML), pix4d "
                  "(the params folder) or patb (.im)")
      ->required();
  cmd->add_option("SRC", o->sources, "the source file(s) or folder")->required();
  cmd->add_option("--out,-o", o->out, "the project folder to write (must not exist or be empty)")
      ->required();
  cmd->add_option("--camera", o->camera,
                  "a georef camera.json (odm, patb: the camera; its pixel size and format give "
                  "the pixel -> mm conversion)");
  cmd->add_option("--nav", o->nav, "a nav.csv to copy into the project (its image ids must match)");
  cmd->add_option("--images", o->images,
                  "odm: the folder of the image files (sizes from the images, exiv2; rows of "
                  "other images are skipped, as ODM does)");
  cmd->add_option("--image-size", o->image_size, "odm: W,H in pixels of every image")
      ->delimiter(',');
  cmd->add_option("--pixel-um", o->pixel_um,
                  "the pixel pitch (um) where --camera does not give it");
  cmd->add_option("--tie-points", o->tie_points,
                  "odm: tie point observations, CSV image,point,x_px,y_px in ODM's pixel "
                  "convention");
  cmd->add_option("--check", o->check, "these ground points are check points, all others control");
  cmd->add_option("--sigma-en-m", o->sigma_en_m,
                  "survey sigma (m) east/north of every ground point");
  cmd->add_option("--sigma-u-m", o->sigma_u_m, "survey sigma (m) up of every ground point");
  cmd->add_option("--crs", o->crs,
                  "the CRS of the ground points where the source does not name it");
  cmd->add_option(
      "--geoid-grid", o->geoid_grid,
      "a geoid grid (GTX or GeoTIFF) for orthometric heights whose model proj-data lacks");
  cmd->add_option("--origin", o->origin,
                  "LAT,LON (deg) of the local frame L in project.json (default: the mean camera "
                  "position of georeferenced poses, else the mean of the ground points)")
      ->delimiter(',');
  cmd->add_option("--control", o->control, "patb: the control points (.con)");
  cmd->add_option("--image-unit", o->image_unit, "patb: the .im coordinates' unit, mm or um")
      ->capture_default_str();
  cmd->add_option("--con-code-column", o->con_code_column,
                  "patb: a code column in the .con: none, second or last")
      ->capture_default_str();
  cmd->add_option("--check-codes", o->check_codes, "patb: .con codes that mark check points");
  cmd->add_flag(
      "--drop-unmodelled", o->drop_unmodelled,
      "metashape: drop b1, b2 (affinity, skew), p3, p4 with a warning instead of refusing");
  cmd->add_option("--marker-crs", o->marker_crs,
                  "metashape: the CRS of the markers (default: the file's marker reference)");
  cmd->add_flag("--force", o->force, "replace a non-empty --out folder");
  cmd->add_flag("--quiet,-q", o->quiet, "no warnings");
  cmd->callback([o]() { throw CLI::RuntimeError(run_import(*o)); });
}

}  // namespace georef::tools
