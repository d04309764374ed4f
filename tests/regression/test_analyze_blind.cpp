// The blind closed loop on synthetic campaigns with an undeclared effect (and none).
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <tuple>

#include "catch.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/fit_campaign.hpp"
#include "turbojav/io.hpp"
#include "turbojav/synth.hpp"

using namespace turbojav;
using json = nlohmann::json;

namespace {

constexpr double kParamRelTol = 0.15;  // recovery target of the issue: 15 %
// "Clearly below the baseline": the trajectory RMSE from the release-camera estimates falls by at
// least 10 % (effects near the detection limit leave the baseline close to the noise floor), and the
// selected model explains the tracks to within 10 % of the camera noise.
constexpr double kErrorDrop = 0.9;
constexpr double kNoiseLevel = 1.1;

std::string make_campaign(const std::string& name, std::uint64_t seed,
                          const std::vector<EffectSpec>& effects, int throws = 20) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("turbojav_blind_" + name)).string();
  SynthOptions o;
  o.n_throws = throws;
  o.seed = seed;
  o.effects = effects;
  o.truth_path = dir + ".truth.json";  // outside the campaign folder: the analysis cannot see it
  make_synthetic_campaign(o, dir, true);
  return dir;
}

// A field-camera fault on a campaign's flight tracks, exactly what the faults mean: the file's
// times are time_scale x the true ones plus offset_s, its x and y pos_scale x the true ones.
void field_camera_fault(const std::string& dir, double time_scale, double pos_scale,
                        double offset_s) {
  const Campaign c = read_campaign(dir);
  for (const Throw& t : c.throws) {
    Track f = t.flight_track;
    for (size_t k = 0; k < f.size(); ++k) {
      f.t_s[k] = time_scale * f.t_s[k] + offset_s;
      f.x_m[k] *= pos_scale;
      f.y_m[k] *= pos_scale;
    }
    write_file_atomic(campaign_track_path(dir, "flight", t.id), track_csv(f));
  }
}

// A release-camera fault on a campaign's release tracks: the file's times time_scale x the true
// ones, its x and y pos_scale x the true ones (about the track's origin below the release).
void release_camera_fault(const std::string& dir, double time_scale, double pos_scale) {
  const Campaign c = read_campaign(dir);
  for (const Throw& t : c.throws) {
    Track r = t.release_track;
    for (size_t k = 0; k < r.size(); ++k) {
      r.t_s[k] *= time_scale;
      r.x_m[k] *= pos_scale;
      r.y_m[k] *= pos_scale;
    }
    write_file_atomic(campaign_track_path(dir, "release", t.id), track_csv(r));
  }
}

const json* selected_term(const json& j, const std::string& effect) {
  for (auto& e : j["selected"])
    if (e["effect"] == effect) return &e;
  return nullptr;
}

void require_checks_ok(const json& j) {
  for (auto& c : j["data_checks"]) {
    INFO(c.dump());
    if (c["points_to"].empty()) continue;  // the noise checks: a noisier camera is not a fault
    REQUIRE(c["verdict"] == "ok");
  }
}

json analyze_json(const std::string& dir) {
  AnalyzeOptions o;
  o.verbose = false;
  return json::parse(analyze_campaign(dir, o).json);
}

void check_selected(const json& j, const std::string& effect, const std::string& param,
                    double truth) {
  INFO(j["explanation"].get<std::string>());
  REQUIRE(j["selected"].size() >= 1);
  REQUIRE(j["selected"][0]["effect"] == effect);
  const double v = j["selected"][0]["params"][param];
  INFO("recovered " << param << " = " << v << ", truth " << truth);
  if (std::fabs(truth) > 1e-9) REQUIRE_THAT(v, WithinRel(truth, kParamRelTol));
  REQUIRE(j["final"]["trajectory_rmse_m"].get<double>() <
          kErrorDrop * j["baseline"]["trajectory_rmse_m"].get<double>());
  REQUIRE(j["final_fit"]["rms_normalised"].get<double>() < kNoiseLevel);
}

}  // namespace

TEST_CASE("analyze: a null campaign selects nothing", "[regression]") {
  const json j = analyze_json(make_campaign("null", 11, {}));
  INFO(j["explanation"].get<std::string>());
  REQUIRE(j["selected"].empty());
  REQUIRE(j["explanation"].get<std::string>().find("Nothing is missing") != std::string::npos);
  REQUIRE(j["final_fit"]["rms_normalised"].get<double>() < kNoiseLevel);  // the words' condition
  require_checks_ok(j);
}

// The first case: the field camera's real frame rate a few percent above the 60 its
// file assumes (file times run long): an instrument, with its rate, not a lift offset.
TEST_CASE("analyze: a fast field camera is named as an instrument with its frame rate",
          "[regression]") {
  constexpr double kTimeScale = 1.03;
  const std::string dir = make_campaign("fault_time", 21, {});
  field_camera_fault(dir, kTimeScale, 1.0, 0.0);
  const json j = analyze_json(dir);
  const std::string ex = j["explanation"];
  INFO(ex);
  REQUIRE(j["selected"].size() >= 1);
  REQUIRE(j["selected"][0]["effect"] == "field_time_scale");
  REQUIRE(j["selected"][0]["kind"] == "instrument");
  for (auto& e : j["selected"]) REQUIRE(e["kind"] == "instrument");  // no physics invented
  const double s = j["selected"][0]["params"]["scale"];
  REQUIRE_THAT(s - 1.0, WithinRel(kTimeScale - 1.0, kParamRelTol));
  REQUIRE(ex.find("frames/s") != std::string::npos);
  bool flagged = false;  // the data checks saw it before any modelling
  for (auto& c : j["data_checks"]) flagged = flagged || c["verdict"] != "ok";
  REQUIRE(flagged);
  REQUIRE(j["final_fit"]["rms_normalised"].get<double>() < kNoiseLevel);
}

// The second case: a field-camera scale ~1 % large on top of the paper's damping: the
// scale is named as an instrument and k is not biased by it.
TEST_CASE("analyze: a field-camera scale error is named as an instrument, k unbiased",
          "[regression]") {
  constexpr double kPosScale = 1.012, kTruthK = 0.9;
  const std::string dir = make_campaign("fault_pos", 22, {{"pitch_damping_quadratic", {kTruthK}}});
  field_camera_fault(dir, 1.0, kPosScale, 0.0);
  const json j = analyze_json(dir);
  INFO(j["explanation"].get<std::string>());
  const json* ps = selected_term(j, "field_pos_scale");
  const json* kq = selected_term(j, "pitch_damping_quadratic");
  REQUIRE(ps != nullptr);
  REQUIRE(kq != nullptr);
  REQUIRE((*ps)["kind"] == "instrument");
  REQUIRE((*kq)["kind"] == "physics");
  REQUIRE_THAT((*ps)["params"]["scale"].get<double>() - 1.0,
               WithinRel(kPosScale - 1.0, kParamRelTol));
  REQUIRE_THAT((*kq)["params"]["k"].get<double>(), WithinRel(kTruthK, kParamRelTol));
  REQUIRE(j["explanation"].get<std::string>().find("re-measure the field camera's markers") !=
          std::string::npos);
}

// A fault of the *release* camera (no field-camera term can fix it): the cameras disagree while
// the field track's free fall and the tape agree with the field camera. The release camera is
// named, its rate- and scale-sensitive estimates loosened, and the paper's damping still found.
TEST_CASE("analyze: a release-camera fault is named as the release camera's, k still found",
          "[regression]") {
  constexpr double kTruthK = 0.9;
  for (auto [name, ts, ps, words] :
       {std::tuple{"rel_time", 1.03, 1.0, "a frame-rate error"},
        std::tuple{"rel_pos", 1.0, 1.02, "re-measure its calibration markers"}}) {
    const std::string dir = make_campaign(name, 23, {{"pitch_damping_quadratic", {kTruthK}}});
    release_camera_fault(dir, ts, ps);
    const json j = analyze_json(dir);
    const std::string ex = j["explanation"];
    INFO(name << ": " << ex);
    REQUIRE(j["release_camera_suspect"] == true);
    REQUIRE(ex.find("the release camera is the likely culprit") != std::string::npos);
    REQUIRE(ex.find(words) != std::string::npos);
    const json* kq = selected_term(j, "pitch_damping_quadratic");
    REQUIRE(kq != nullptr);
    for (auto& e : j["selected"]) REQUIRE(e["kind"] == "physics");  // no field-camera term
    REQUIRE_THAT((*kq)["params"]["k"].get<double>(), WithinRel(kTruthK, kParamRelTol));
    REQUIRE(j["final_fit"]["rms_normalised"].get<double>() < kNoiseLevel);
  }
}

// The measured campaign: the same finding as before the instrument terms, and its data are
// consistent (every data check ok).
TEST_CASE("analyze: the bundled campaign gives k = 0.90 with every data check ok", "[regression]") {
  constexpr double kPaperK = 0.9, kKTol = 0.01;  // k = 0.8996 +- 0.0047 (README)
  const json j = analyze_json(test::data_dir() + "/campaign");
  INFO(j["explanation"].get<std::string>());
  REQUIRE(j["selected"].size() == 1);
  REQUIRE(j["selected"][0]["effect"] == "pitch_damping_quadratic");
  REQUIRE_THAT(j["selected"][0]["params"]["k"].get<double>(), WithinAbs(kPaperK, kKTol));
  require_checks_ok(j);
  REQUIRE(j["explanation"].get<std::string>().find("k = 0.899") !=
          std::string::npos);  // digits, not 0.9
}

TEST_CASE("analyze: finds undeclared quadratic pitch damping", "[regression]") {
  check_selected(analyze_json(make_campaign("kq", 12, {{"pitch_damping_quadratic", {0.6}}})),
                 "pitch_damping_quadratic", "k", 0.6);
}

TEST_CASE("analyze: finds an undeclared head wind", "[regression]") {
  check_selected(analyze_json(make_campaign("wind", 13, {{"wind", {-2.5}}})), "wind", "wind_x_mps",
                 -2.5);
}

TEST_CASE("analyze: every library effect, blind, several sizes and seeds", "[regression][.slow]") {
  struct Case {
    std::string effect, param;
    double value;
  };
  const std::vector<Case> cases = {
      {"pitch_damping_quadratic", "k", 0.9}, {"pitch_damping_quadratic", "k", 0.3},
      {"pitch_damping_linear", "Cmq", -15},  {"pitch_damping_linear", "Cmq", -5},
      {"wind", "wind_x_mps", 3.0},           {"wind", "wind_x_mps", -1.5},
      {"wind_vertical", "wind_y_mps", 1.0},  {"drag_scale", "scale", 1.12},
      {"lift_scale", "scale", 0.8},          {"moment_scale", "scale", 1.2},
      {"drag_offset", "dCd", 0.12},          {"lift_offset", "dCl", 0.15},
      {"moment_offset", "dCm", 0.08},        {"aero_scale", "scale", 0.85},
      {"drag_incidence", "dCd2", 3.0}};  // 1.5 at 30 throws: found, but RMSE only -6 % (< 10 %)
  std::uint64_t seed = 200;
  for (const auto& c : cases) {
    SECTION(c.effect + "=" + std::to_string(c.value)) {
      check_selected(
          analyze_json(make_campaign("lib_" + c.effect, ++seed, {{c.effect, {c.value}}}, 30)),
          c.effect, c.param, c.value);
    }
    ++seed;
  }
}

TEST_CASE("fit: k recovered within its stated uncertainty, errors fall", "[regression]") {
  constexpr double kSigmas = 3.0;  // |k - truth| <= 3 k_std
  const std::string dir = make_campaign("fitk", 14, {{"pitch_damping_quadratic", {0.9}}});
  FitCampaignOptions o;
  const json j = json::parse(fit_campaign_json(fit_campaign(dir, o)));
  const double k = j["k"], s = j["k_std"];
  INFO("k = " << k << " +- " << s);
  REQUIRE(s > 0.0);
  REQUIRE(std::fabs(k - 0.9) <= kSigmas * s);
  REQUIRE(j["final"]["trajectory_rmse_m"].get<double>() <
          j["baseline"]["trajectory_rmse_m"].get<double>());
  REQUIRE(j["final"]["distance_error_pct"]["median"].get<double>() <
          j["baseline"]["distance_error_pct"]["median"].get<double>());
}

// Honest uncertainties (issue #14, section 7): over 20 seeds per case, the rms of
// (estimate - truth) / reported std of the selected parameter lies in [0.7, 1.4].
TEST_CASE("analyze: reported uncertainties are honest over 20 seeds", "[regression][.slow]") {
  constexpr int kSeeds = 20;
  constexpr double kPullLo = 0.7, kPullHi = 1.4;
  struct Case {
    std::string effect, param;
    double value;
    double pos_scale;
  };
  const std::vector<Case> cases = {{"pitch_damping_quadratic", "k", 0.9, 1.0},
                                   {"wind", "wind_x_mps", -2.0, 1.0},
                                   {"field_pos_scale", "scale", 1.012, 1.012}};
  for (const auto& c : cases) {
    SECTION(c.effect) {
      double sum = 0;
      int n = 0;
      for (int seed = 0; seed < kSeeds; ++seed) {
        std::vector<EffectSpec> truth;
        if (!is_instrument_name(c.effect)) truth.push_back({c.effect, {c.value}});
        const std::string dir = make_campaign("pull_" + c.effect, 5000 + seed, truth);
        if (c.pos_scale != 1.0) field_camera_fault(dir, 1.0, c.pos_scale, 0.0);
        const json j = analyze_json(dir);
        const json* e = selected_term(j, c.effect);
        INFO("seed " << seed << ": " << j["explanation"].get<std::string>());
        REQUIRE(e != nullptr);
        const double v = (*e)["params"][c.param], sd = (*e)["params_std"][c.param];
        REQUIRE(sd > 0);
        sum += (v - c.value) * (v - c.value) / (sd * sd);
        ++n;
        WARN(c.effect << " seed " << seed << ": " << v << " +- " << sd << ", pull "
                      << (v - c.value) / sd);
      }
      const double rms = std::sqrt(sum / n);
      WARN(c.effect << ": rms pull over " << n << " seeds = " << rms);
      REQUIRE(rms >= kPullLo);
      REQUIRE(rms <= kPullHi);
    }
  }
}
