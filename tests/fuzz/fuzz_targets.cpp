// Fuzz targets (see fuzz_targets.hpp for the contract each one checks).
#include "fuzz_targets.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "turbojav/aero_table.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/track.hpp"
#include "turbojav/wind_tunnel.hpp"
#ifdef TURBOJAV_FUZZ_WITH_TRACKER
#include "turbojav/tracker.hpp"
#endif

namespace turbojav::fuzz {
namespace fs = std::filesystem;

void fuzz_fail(const std::string& target, const std::string& what) {
  std::cerr << "FUZZ FINDING [" << target << "]: " << what << std::endl;
  std::abort();
}

namespace {

struct Scratch {
  std::string dir;
  Scratch() {
    std::string tmpl = (fs::temp_directory_path() / "turbojav_fuzz.XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    dir = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

/// Write bytes to the scratch folder under name; returns the path.
std::string put(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) fuzz_fail("driver", "cannot write scratch file " + path);
  return path;
}

/// Run fn; DataError and InvalidInput are the contract's clear errors, anything else a finding.
template <class F>
void expect_clear_error_or_value(const std::string& target, F&& fn) {
  try {
    fn();
  } catch (const DataError& e) {
    if (std::string(e.what()).empty()) fuzz_fail(target, "DataError with an empty message");
  } catch (const InvalidInput& e) {
    if (std::string(e.what()).empty()) fuzz_fail(target, "InvalidInput with an empty message");
  } catch (const std::exception& e) {
    fuzz_fail(target,
              std::string("unexpected exception type (not DataError/InvalidInput): ") + e.what());
  } catch (...) {
    fuzz_fail(target, "unexpected non-std exception");
  }
}

void require_finite(const std::string& target, double v, const std::string& what) {
  if (!std::isfinite(v)) fuzz_fail(target, what + " is not finite after a successful parse");
}

// ---- targets ---------------------------------------------------------------------------

void aero_csv(const uint8_t* d, size_t n) {
  const std::string p = put("aero.csv", d, n);
  expect_clear_error_or_value("aero_csv", [&] {
    const AeroTable t = read_aero_csv(p);
    const auto& a = t.data();
    double vmax = 0.0;
    for (const auto* v : {&a.cd, &a.cl, &a.cm, &a.dcd_dlnre, &a.dcl_dlnre, &a.dcm_dlnre})
      for (double x : *v) vmax = std::max(vmax, std::fabs(x));
    // A spline through values far below the overflow limit must stay finite everywhere.
    if (vmax < 1e100)
      for (double alpha_deg = -180.0; alpha_deg <= 180.0; alpha_deg += 7.3) {
        const auto c = t.eval(deg_to_rad(alpha_deg), a.re_ref > 0 ? a.re_ref * 1.3 : 0.0);
        require_finite("aero_csv", c.cd + c.cl + c.cm,
                       "eval(alpha) at " + std::to_string(alpha_deg));
      }
  });
}

void wind_tunnel_csv(const uint8_t* d, size_t n) {
  const std::string p = put("wind_tunnel.csv", d, n);
  expect_clear_error_or_value("wind_tunnel_csv", [&] {
    const WindTunnelData w = read_wind_tunnel_csv(p);
    if (w.samples.empty()) fuzz_fail("wind_tunnel_csv", "no samples but no error");
    for (const auto& s : w.samples) {
      require_finite("wind_tunnel_csv",
                     s.U_mps + s.alpha_deg + s.drag_N + s.lift_N + s.moment_Nm + s.temperature_C +
                         s.pressure_Pa,
                     "a sample field");
      if (!(s.U_mps > 0) || !(std::fabs(s.alpha_deg) < 89))
        fuzz_fail("wind_tunnel_csv", "sample outside the documented domain accepted");
    }
    // Small accepted inputs go through the reduction as well (the user's next step).
    if (w.samples.size() <= 400) {
      const AeroReduction r = reduce_wind_tunnel(w);
      for (size_t i = 0; i < r.table.alpha_deg.size(); ++i)
        require_finite("wind_tunnel_csv", r.table.cd[i] + r.table.cl[i] + r.table.cm[i],
                       "reduced coefficient");
    }
  });
}

void check_track(const std::string& target, const Track& t, size_t min_samples) {
  try {
    validate_track(t, min_samples);
  } catch (const DataError& e) {
    fuzz_fail(target, std::string("accepted track breaks the Track invariant: ") + e.what());
  }
  (void)find_track_gaps(t, 1.5);
  require_finite(target, median_time_step(t), "median time step");
}

void track_csv(const uint8_t* d, size_t n) {
  const std::string p = put("track.csv", d, n);
  expect_clear_error_or_value("track_csv", [&] {
    const Track t = read_track_csv(p, 5);
    check_track("track_csv", t, 5);
    // Round trip: the writer's text reads back to the same samples.
    const std::string text = track_csv(t);
    const std::string p2 =
        put("track_rt.csv", reinterpret_cast<const uint8_t*>(text.data()), text.size());
    const Track u = read_track_csv(p2, 5);
    if (u.t_s != t.t_s || u.x_m != t.x_m || u.y_m != t.y_m)
      fuzz_fail("track_csv", "track_csv() text does not read back to the same samples");
  });
}

void campaign(const uint8_t* d, size_t n) {
  const std::string text(reinterpret_cast<const char*>(d), n);
  const auto files = split_files(text);
  static long counter = 0;
  const fs::path dir = fs::path(scratch_dir()) / ("campaign_" + std::to_string(counter++));
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir / "tracks" / "release");
  fs::create_directories(dir / "tracks" / "flight");
  for (const auto& [rel, content] : files) {
    const fs::path p = dir / rel;
    fs::create_directories(p.parent_path(), ec);
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << content;
  }
  const bool skip_bad = text.find("skip_bad") < text.find("===");
  expect_clear_error_or_value("campaign", [&] {
    const Campaign c = read_campaign(dir.string(), skip_bad);
    int last = 0;
    for (const auto& t : c.throws) {
      if (t.id <= last) fuzz_fail("campaign", "throws not sorted by unique id");
      last = t.id;
      if (!(t.landing_distance_m > 0) || !std::isfinite(t.landing_distance_m))
        fuzz_fail("campaign", "landing distance outside the documented domain accepted");
      check_track("campaign", t.release_track, 2);
      check_track("campaign", t.flight_track, 2);
    }
    require_finite("campaign", c.field_air.rho_kgm3 + c.field_air.mu_Pas, "field air");
  });
  fs::remove_all(dir, ec);
}

void javelin_json(const uint8_t* d, size_t n) {
  const std::string p = put("javelin.json", d, n);
  expect_clear_error_or_value("javelin_json", [&] {
    const JavelinModel m = read_javelin_json(p);
    try {
      m.validate();
    } catch (const InvalidInput& e) {
      fuzz_fail("javelin_json", std::string("accepted model fails validate(): ") + e.what());
    }
  });
}

void air_json(const uint8_t* d, size_t n) {
  const std::string p = put("field_conditions.json", d, n);
  expect_clear_error_or_value("air_json", [&] {
    const Air a = read_air_json(p);
    if (!(a.rho_kgm3 > 0) || !std::isfinite(a.rho_kgm3) || !(a.mu_Pas > 0) ||
        !std::isfinite(a.mu_Pas))
      fuzz_fail("air_json", "accepted air with non-physical rho or mu");
  });
}

void model_json(const uint8_t* d, size_t n) {
  const std::string p = put("model.json", d, n);
  expect_clear_error_or_value("model_json", [&] {
    const EffectList e = read_model_effects_json(p);
    for (const auto& x : e)
      if (!x) fuzz_fail("model_json", "null effect in an accepted model");
  });
}

#ifdef TURBOJAV_FUZZ_WITH_TRACKER
void calibration_json(const uint8_t* d, size_t n) {
  const std::string p = put("camera.calib.json", d, n);
  expect_clear_error_or_value("calibration_json", [&] {
    const Calibration c = read_calibration_json(p);
    if (!(c.fps > 0) || !std::isfinite(c.fps)) fuzz_fail("calibration_json", "fps accepted <= 0");
    if (c.width_px < 0 || c.height_px < 0) fuzz_fail("calibration_json", "negative image size");
    if (c.points.size() < 4) fuzz_fail("calibration_json", "fewer than 4 points accepted");
    for (double h : c.H.matrix()) require_finite("calibration_json", h, "homography entry");
    require_finite("calibration_json", c.reprojection_rms_px, "reprojection rms");
    (void)c.frame_time_s(10);
  });
}

void video(const uint8_t* d, size_t n) {
  const std::string p = put("clip.mp4", d, n);
  static const Calibration calib =
      read_calibration_json(default_data_dir() + "/footage/sample_release.calib.json");
  expect_clear_error_or_value("video", [&] {
    const TrackResult r = track_video(p, calib);
    long found = 0;
    for (const auto& f : r.frames) {
      if (f.quality > 0) {
        ++found;
        require_finite("video", f.x_m + f.y_m + f.phi_rad + f.t_s, "found frame position");
        if (f.quality > 1) fuzz_fail("video", "quality > 1");
      } else if (!std::isnan(f.x_m)) {
        fuzz_fail("video", "frame not found but has a number instead of NaN");
      }
    }
    if (found != r.n_found) fuzz_fail("video", "n_found disagrees with the frames");
    if (r.status == TrackStatus::kOk && found == 0) fuzz_fail("video", "status ok with no frame");
    if (r.message.empty() && r.status != TrackStatus::kOk)
      fuzz_fail("video", "partial/not-found result without a message");
    if (found > 0) (void)r.to_track(p);
    (void)r.csv();
  });
}
#endif

}  // namespace

const std::string& scratch_dir() {
  static Scratch s;
  return s.dir;
}

std::vector<std::pair<std::string, std::string>> split_files(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  size_t pos = 0;
  std::string* cur = nullptr;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string line = text.substr(pos, eol - pos);
    if (line.rfind("=== ", 0) == 0) {
      std::string name;
      for (char ch : line.substr(4))
        if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.' || ch == '/' ||
            ch == '-')
          name += ch;
      while (!name.empty() && name.front() == '/') name.erase(0, 1);
      if (name.empty() || name.find("..") != std::string::npos || name.size() > 100 ||
          name.back() == '/') {
        cur = nullptr;
      } else {
        out.emplace_back(name, std::string());
        cur = &out.back().second;
      }
    } else if (cur) {
      cur->append(text, pos, eol - pos);
      if (eol < text.size()) cur->push_back('\n');
    }
    pos = eol + 1;
  }
  return out;
}

std::string sample_video_path() { return default_data_dir() + "/footage/sample_release.mp4"; }

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"aero_csv", aero_csv, 1500},
      {"wind_tunnel_csv", wind_tunnel_csv, 500},
      {"track_csv", track_csv, 800},
      {"campaign", campaign, 200},
      {"javelin_json", javelin_json, 1500},
      {"air_json", air_json, 1500},
      {"model_json", model_json, 1500},
#ifdef TURBOJAV_FUZZ_WITH_TRACKER
      {"calibration_json", calibration_json, 1500},
      {"video", video, 8},
#endif
  };
  return t;
}

const Target* find_target(const std::string& name) {
  for (const auto& t : targets())
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace turbojav::fuzz
