// Release scatter as text: the JSON of `jav_sim dispersion` and `jav_sim optimize --robust`
// (Python's to_dict()), the samples CSV, and the covariance CSV reader.
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "io/csv_cells.hpp"
#include "optimize/aim_json.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

namespace turbojav {
namespace {

constexpr const char* kReleaseKey[5] = {"V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s",
                                        "y0_m"};

nlohmann::json aim_json(const ReleaseAim& a) {
  const auto v = a.as_array();
  nlohmann::json j;
  for (int k = 0; k < 5; ++k) j[kReleaseKey[k]] = v[k];
  return j;
}

nlohmann::json scatter_json(const ReleaseScatter& s) {
  nlohmann::json j;
  const auto C = s.release_covariance();
  for (int k = 0; k < 5; ++k) j["sd"][kReleaseKey[k]] = std::sqrt(C(k, k));
  if (s.covariance) {
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < 5; ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (int k = 0; k < 5; ++k) row.push_back(C(i, k));
      m.push_back(row);
    }
    j["covariance"] = m;
  } else {
    j["covariance"] = nullptr;
  }
  j["wind_mps"] = s.wind_mps;
  j["wind_sd_mps"] = s.wind_sd_mps;
  return j;
}

}  // namespace

std::string dispersion_result_json(const DispersionResult& r,
                                   const std::string& model_description) {
  nlohmann::json j;
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["aim"] = aim_json(r.aim);
  j["scatter"] = scatter_json(r.scatter);
  const DistanceStats& d = r.distance;
  j["distance_m"] = {{"mean", d.mean_m}, {"std", d.std_m}, {"p05", d.p05_m}, {"p10", d.p10_m},
                     {"p50", d.p50_m},   {"p90", d.p90_m}, {"p95", d.p95_m}};
  j["marks"] = nlohmann::json::array();
  for (size_t i = 0; i < r.marks_m.size(); ++i)
    j["marks"].push_back({{"mark_m", r.marks_m[i]}, {"probability", r.mark_probability[i]}});
  j["fraction_beyond_alpha_range"] = r.fraction_beyond_alpha_range;
  if (r.sobol) {
    const SobolIndices& s = *r.sobol;
    nlohmann::json so;
    for (int k = 0; k < kNumScatterInputs; ++k) {
      const char* n = scatter_input_names()[k];
      so["first"][n] = s.first[k];
      so["total"][n] = s.total[k];
      so["first_conf"][n] = s.first_conf[k];
      so["total_conf"][n] = s.total_conf[k];
      so["active"][n] = s.active[k];
    }
    so["variance_m2"] = s.variance_m2;
    so["conf_level"] = s.conf_level;
    so["n_bootstrap"] = s.n_bootstrap;
    j["sobol"] = so;
  } else {
    j["sobol"] = nullptr;
  }
  j["n_samples"] = r.n_samples;
  j["n_flights"] = r.n_flights;
  j["seed"] = r.seed;
  j["model"] = model_description;
  return j.dump(2);
}

std::string dispersion_samples_csv(const DispersionResult& r) {
  std::ostringstream os;
  os << "V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m,wind_mps,distance_m,time_beyond_table_s\n";
  for (size_t i = 0; i < r.inputs.size(); ++i) {
    for (double v : r.inputs[i]) os << format_double(v) << ",";
    os << format_double(r.distance_m[i]) << "," << format_double(r.time_beyond_table_s[i]) << "\n";
  }
  return os.str();
}

std::string robust_result_json(const RobustResult& r, const std::string& model_description) {
  nlohmann::json j;
  detail::aim_json(j, r);
  j["stat"] = robust_stat_name(r.stat);
  j["stat_distance_m"] = r.stat_distance_m;
  j["gain_m"] = r.gain_m;
  j["nominal"] = {
      {"theta0_deg", r.nominal.theta0_deg},           {"alpha0_deg", r.nominal.alpha0_deg},
      {"phidot0_rad_s", r.nominal.phidot0_rad_s},     {"distance_m", r.nominal.distance_m},
      {"stat_distance_m", r.nominal_stat_distance_m}, {"starts_agree", r.nominal.starts_agree}};
  j["searched"] = {
      {"theta0_deg", r.searched[0]},    {"alpha0_deg", r.searched[1]},
      {"phidot0_rad_s", r.searched[2]}, {"stat_distance_m", r.searched_stat_distance_m},
      {"gain_m", r.searched_gain_m},    {"gain_se_m", r.searched_gain_se_m},
      {"significant", r.significant}};
  j["moves"] = {{"theta0_deg", r.move[0]},
                {"alpha0_deg", r.move[1]},
                {"phidot0_rad_s", r.move[2]},
                {"why", {{"theta0", r.why[0]}, {"alpha0", r.why[1]}, {"phidot0", r.why[2]}}}};
  j["check"] = {{"n_samples", r.n_check},
                {"seed", r.check_seed},
                {"stat_distance_m", r.check_stat_distance_m},
                {"nominal_stat_distance_m", r.check_nominal_stat_distance_m},
                {"searched_stat_distance_m", r.check_searched_stat_distance_m},
                {"holds", r.check_holds}};
  j["n_samples"] = r.n_samples;
  j["seed"] = r.seed;
  j["n_evals"] = r.n_evals;
  j["n_flights"] = r.n_flights;
  j["model"] = model_description;
  return j.dump(2);
}

Eigen::Matrix<double, 5, 5> read_covariance_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "cannot open file for reading");
  Eigen::Matrix<double, 5, 5> C;
  std::string line;
  long ln = 0;
  int row = -1;  // -1: header expected
  while (std::getline(in, line)) {
    ++ln;
    const std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto cells = detail::split_csv_line(t);
    if (row == -1) {
      bool ok = cells.size() == 5;
      for (size_t k = 0; ok && k < 5; ++k) ok = cells[k] == kReleaseKey[k];
      if (!ok)
        throw DataError(path, ln, "header must be V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m");
      row = 0;
      continue;
    }
    if (row >= 5) throw DataError(path, ln, "more than five rows (the matrix is 5 x 5)");
    if (cells.size() != 5)
      throw DataError(path, ln,
                      "row " + std::string(kReleaseKey[row]) + " has " +
                          std::to_string(cells.size()) + " cells, need 5");
    for (int k = 0; k < 5; ++k)
      if (!detail::parse_finite_double(cells[static_cast<size_t>(k)], C(row, k)))
        throw DataError(path, ln,
                        std::string("row ") + kReleaseKey[row] + ", column " + kReleaseKey[k] +
                            ": '" + cells[static_cast<size_t>(k)] + "' is not a finite number");
    ++row;
  }
  if (row < 5)
    throw DataError(path, ln,
                    "need a header and five rows, found " + std::to_string(std::max(row, 0)));
  return C;
}

}  // namespace turbojav
