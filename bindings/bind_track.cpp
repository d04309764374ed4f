// Video tracking (tracker.hpp): track_video() on a video file with its calibration returns a
// TrackResult (per-frame numpy columns, frames not found NaN with quality 0; to_dict() the dict it
// returned before), and read_calibration() (a dict: it mirrors the calibration JSON file).
#include <cmath>

#include "common.hpp"
#include "turbojav/tracker.hpp"

namespace turbojav::py_bindings {

namespace {

Calibration calib_from_arg(const py::object& calib, const std::string& video) {
  std::string p;
  if (calib.is_none()) {
    p = default_calibration_path(video);
    if (p.empty())
      throw DataError(video, 0, "no calibration given and no <stem>.calib.json beside the video");
  } else if (!as_path(calib, p)) {
    throw InvalidInput("calib = " + py::repr(calib).cast<std::string>() +
                       ", need a calibration JSON path");
  }
  return read_calibration_json(p);
}

py::dict calib_dict(const Calibration& c) {
  py::dict d;
  d["source"] = c.source;
  d["camera"] = c.camera;
  d["fps"] = c.fps;
  d["t0_s"] = c.t0_s;
  d["width_px"] = c.width_px;
  d["height_px"] = c.height_px;
  d["n_points"] = c.points.size();
  d["reprojection_rms_px"] = c.reprojection_rms_px;
  py::array_t<double> h({3, 3});
  std::copy(c.H.matrix().begin(), c.H.matrix().end(), h.mutable_data());
  d["homography"] = h;
  d["lens_distortion"] = c.lens.enabled;
  if (c.lens.enabled) {
    py::array_t<double> k({3, 3}), dc(5);
    std::copy(c.lens.camera_matrix.begin(), c.lens.camera_matrix.end(), k.mutable_data());
    std::copy(c.lens.dist_coeffs.begin(), c.lens.dist_coeffs.end(), dc.mutable_data());
    d["camera_matrix"] = k;
    d["dist_coeffs"] = dc;
  }
  return d;
}

/// A tracking result with the calibration it used (what to_dict()['calibration'] shows).
struct PyTrack {
  TrackResult r;
  Calibration cal;
};

/// The per-frame columns, one row per decoded frame: frame (int64), found, partial,
/// inconsistent (bool), then t_s .. sigma_phi_deg (float64; NaN where the frame was not found,
/// except t_s and quality).
py::dict frame_table(const TrackResult& r) {
  const auto n = static_cast<py::ssize_t>(r.frames.size());
  py::array_t<long long> frame(n);
  py::array_t<bool> found(n), partial(n), inconsistent(n);
  std::vector<py::array_t<double>> cols;
  constexpr int kCols = 13;
  const char* names[kCols] = {"t_s",          "x_m",     "y_m",           "phi_deg",
                              "u_px",         "v_px",    "tip_u_px",      "tip_v_px",
                              "length_m",     "quality", "sigma_along_m", "sigma_cross_m",
                              "sigma_phi_deg"};
  for (int c = 0; c < kCols; ++c) cols.emplace_back(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const TrackedFrame& f = r.frames[static_cast<size_t>(i)];
    const bool ok = f.quality > 0;
    frame.mutable_data()[i] = f.frame;
    found.mutable_data()[i] = ok;
    partial.mutable_data()[i] = f.partial;
    inconsistent.mutable_data()[i] = f.inconsistent;
    const double nan = std::nan("");
    const double v[kCols] = {f.t_s,
                             ok ? f.x_m : nan,
                             ok ? f.y_m : nan,
                             ok ? rad_to_deg(f.phi_rad) : nan,
                             ok ? f.u_px : nan,
                             ok ? f.v_px : nan,
                             ok ? f.tip_u_px : nan,
                             ok ? f.tip_v_px : nan,
                             ok ? f.length_m : nan,
                             f.quality,
                             ok ? f.sigma_along_m : nan,
                             ok ? f.sigma_cross_m : nan,
                             ok ? rad_to_deg(f.sigma_phi_rad) : nan};
    for (int c = 0; c < kCols; ++c) cols[c].mutable_data()[i] = v[c];
  }
  py::dict d;
  d["frame"] = frame;
  d["found"] = found;
  d["partial"] = partial;
  d["inconsistent"] = inconsistent;
  for (int c = 0; c < kCols; ++c) d[names[c]] = cols[c];
  return d;
}

/// The dict track_video() returned before it returned a TrackResult (same keys and values).
py::dict track_dict(const PyTrack& t) {
  const TrackResult& r = t.r;
  py::dict d;
  d["status"] = to_string(r.status);
  d["message"] = r.message;
  d["warnings"] = r.warnings;
  d["n_frames"] = static_cast<py::ssize_t>(r.frames.size());
  d["n_found"] = r.n_found;
  d["container_fps"] = r.container_fps;
  d["width_px"] = r.width_px;
  d["height_px"] = r.height_px;
  d["noise_sigma"] = r.noise_sigma;
  for (auto item : frame_table(r)) d[item.first] = item.second;
  d["csv"] = r.csv();
  d["calibration"] = calib_dict(t.cal);
  d["brief_report"] = r.brief_report();
  return d;
}

PyTrack run_track(const py::object& video, const py::object& calib, const py::object& javelin,
                  double threshold_sigma, double end_fraction, int background_samples,
                  double max_speed_mps, double min_length_fraction, double max_length_fraction,
                  const py::object& overlay_path) {
  std::string vp;
  if (!as_path(video, vp))
    throw InvalidInput("video = " + py::repr(video).cast<std::string>() + ", need a path");
  PyTrack out;
  out.cal = calib_from_arg(calib, vp);
  TrackOptions o;
  o.javelin = javelin_from_arg(javelin);
  o.threshold_sigma = threshold_sigma;
  o.end_fraction = end_fraction;
  o.background_samples = background_samples;
  o.max_speed_mps = max_speed_mps;
  o.min_length_fraction = min_length_fraction;
  o.max_length_fraction = max_length_fraction;
  if (!overlay_path.is_none()) {
    std::string op;
    if (!as_path(overlay_path, op)) throw InvalidInput("overlay_path: need a path");
    o.overlay_path = op;
  }
  o.validate();
  {
    py::gil_scoped_release nogil;
    out.r = track_video(vp, out.cal, o);
  }
  return out;
}

void bind_track_result(py::module_& m) {
  using W = PyTrack;
  py::class_<W> c(m, "TrackResult",
                  "The tracker's result (tracker.hpp) as data: per-frame numpy columns, status,\n"
                  "message, csv() (what jav_track --out writes), brief_report(); to_dict() and\n"
                  "r['key'] give the dict track_video() returned before (no ==: its arrays).");
  c.def_property_readonly(
       "status", [](const W& w) { return std::string(to_string(w.r.status)); },
       "'ok', 'partial' or 'not_found'")
      .def_property_readonly(
          "message", [](const W& w) { return w.r.message; }, "the result in one line")
      .def_property_readonly(
          "warnings", [](const W& w) { return w.r.warnings; },
          "e.g. container rate != capture rate")
      .def_property_readonly(
          "n_frames", [](const W& w) { return w.r.frames.size(); }, "decoded frames")
      .def_property_readonly(
          "n_found", [](const W& w) { return w.r.n_found; }, "frames where the javelin was found")
      .def_property_readonly(
          "container_fps", [](const W& w) { return w.r.container_fps; },
          "playback rate stored in the video file [1/s]")
      .def_property_readonly(
          "width_px", [](const W& w) { return w.r.width_px; }, "image width [px]")
      .def_property_readonly(
          "height_px", [](const W& w) { return w.r.height_px; }, "image height [px]")
      .def_property_readonly(
          "noise_sigma", [](const W& w) { return w.r.noise_sigma; },
          "robust noise level of the background difference [grey levels]")
      .def_property_readonly(
          "calibration", [](const W& w) { return calib_dict(w.cal); },
          "the calibration used, as read_calibration() gives it (dict)")
      .def(
          "csv", [](const W& w) { return w.r.csv(); },
          "CSV frame,t_s,x_m,y_m,phi_deg,... of the found frames: what jav_track --out writes")
      .def(
          "brief_report", [](const W& w) { return w.r.brief_report(); },
          "readable summary of the tracking")
      .def(
          "table", [](const W& w) { return frame_table(w.r); },
          "Per-frame columns {frame (int64), found, partial, inconsistent (bool), t_s [s], x_m,\n"
          "y_m [m], phi_deg [deg], u_px, v_px, tip_u_px, tip_v_px [px], length_m [m], quality,\n"
          "sigma_along_m, sigma_cross_m [m], sigma_phi_deg [deg]}: NaN where not found.")
      .def(
          "to_dataframe",
          [](const W& w) {
            return to_dataframe(frame_table(w.r), "TrackResult.to_dataframe()", "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).")
      .def("__repr__", [](const W& w) { return "TrackResult(" + w.r.message + ")"; });
  for (const char* name : {"frame", "found", "partial", "inconsistent", "t_s", "x_m", "y_m",
                           "phi_deg", "u_px", "v_px", "tip_u_px", "tip_v_px", "length_m", "quality",
                           "sigma_along_m", "sigma_cross_m", "sigma_phi_deg"})
    c.def_property_readonly(
        name, [name](const W& w) { return dict_item(frame_table(w.r), name); },
        (std::string("the per-frame column ") + name + " of table()").c_str());
  def_dict_view(c, &track_dict, "The dict track_video() returned before (same keys and values).",
                /*with_eq=*/false);
}

}  // namespace

void bind_track(py::module_& m) {
  bind_track_result(m);
  m.def("track_video", &run_track, py::arg("video"), py::arg("calib") = py::none(), py::kw_only(),
        py::arg("javelin") = py::none(), py::arg("threshold_sigma") = 5.0,
        py::arg("end_fraction") = 0.3, py::arg("background_samples") = 41,
        py::arg("max_speed_mps") = 60.0, py::arg("min_length_fraction") = 0.45,
        py::arg("max_length_fraction") = 2.5, py::arg("overlay_path") = py::none(),
        "Track the javelin in every frame of a video (the engine of jav_track).\n\n"
        "video: path; calib: calibration JSON (None = <stem>.calib.json beside the video);\n"
        "javelin: None, Javelin or JSON path (length_m, com_from_tip_m used); threshold_sigma:\n"
        "detection threshold in robust noise sigmas; end_fraction, background_samples,\n"
        "max_speed_mps [m/s], min/max_length_fraction: tracker options (tracker.hpp);\n"
        "overlay_path: also write a checking video.\n"
        "Returns a TrackResult: status ('ok'|'partial'|'not_found'), per-frame numpy columns\n"
        "(table(); also attributes) frame (int64), found, partial, inconsistent (bool;\n"
        "inconsistent: off the track's own smooth motion, kept as measured and flagged), t_s [s],\n"
        "x_m, y_m [m] (CoM, world), phi_deg [deg], u_px, v_px, tip_u_px, tip_v_px [px], length_m\n"
        "[m], quality (0 = not found; then NaN values), sigma_along_m, sigma_cross_m [m],\n"
        "sigma_phi_deg [deg] (1-sigma per frame), plus n_found, csv() (what jav_track --out\n"
        "writes), calibration, warnings. Releases the GIL.");
  m.def(
      "read_calibration",
      [](const py::object& path) {
        std::string p;
        if (!as_path(path, p)) throw InvalidInput("path: need a calibration JSON path");
        return calib_dict(read_calibration_json(p));
      },
      py::arg("path"),
      "Read and check a camera calibration JSON: dict with camera, fps [1/s], t0_s [s],\n"
      "width_px, height_px [px], n_points, reprojection_rms_px [px], homography (3, 3)\n"
      "(world m -> ideal pixel), lens_distortion (bool; with it camera_matrix (3, 3) [px] and\n"
      "dist_coeffs (5,) k1, k2, p1, p2, k3). Raises DataError naming the file and field.");
}

}  // namespace turbojav::py_bindings
