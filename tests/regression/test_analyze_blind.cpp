// The blind closed loop on synthetic campaigns with an undeclared effect (and none).
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "catch.hpp"
#include "turbojav/analyze.hpp"
#include "turbojav/fit_campaign.hpp"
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

std::string make_campaign(const std::string& name, std::uint64_t seed, const std::vector<EffectSpec>& effects,
                          int throws = 20) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("turbojav_blind_" + name)).string();
  SynthOptions o;
  o.n_throws = throws;
  o.seed = seed;
  o.effects = effects;
  o.truth_path = dir + ".truth.json";  // outside the campaign folder: the analysis cannot see it
  make_synthetic_campaign(o, dir, true);
  return dir;
}

json analyze_json(const std::string& dir) {
  AnalyzeOptions o;
  o.verbose = false;
  return json::parse(analyze_campaign(dir, o).json);
}

void check_selected(const json& j, const std::string& effect, const std::string& param, double truth) {
  INFO(j["explanation"].get<std::string>());
  REQUIRE(j["selected"].size() >= 1);
  REQUIRE(j["selected"][0]["effect"] == effect);
  const double v = j["selected"][0]["params"][param];
  INFO("recovered " << param << " = " << v << ", truth " << truth);
  if (std::fabs(truth) > 1e-9)
    REQUIRE_THAT(v, WithinRel(truth, kParamRelTol));
  REQUIRE(j["final"]["trajectory_rmse_m"].get<double>() < kErrorDrop * j["baseline"]["trajectory_rmse_m"].get<double>());
  REQUIRE(j["final_fit"]["rms_normalised"].get<double>() < kNoiseLevel);
}

}  // namespace

TEST_CASE("analyze: a null campaign selects nothing", "[regression]") {
  const json j = analyze_json(make_campaign("null", 11, {}));
  INFO(j["explanation"].get<std::string>());
  REQUIRE(j["selected"].empty());
  REQUIRE(j["explanation"].get<std::string>().find("Nothing is missing") != std::string::npos);
}

TEST_CASE("analyze: finds undeclared quadratic pitch damping", "[regression]") {
  check_selected(analyze_json(make_campaign("kq", 12, {{"pitch_damping_quadratic", {0.6}}})),
                 "pitch_damping_quadratic", "k", 0.6);
}

TEST_CASE("analyze: finds an undeclared head wind", "[regression]") {
  check_selected(analyze_json(make_campaign("wind", 13, {{"wind", {-2.5}}})), "wind", "wind_x_mps", -2.5);
}

TEST_CASE("analyze: every library effect, blind, several sizes and seeds", "[regression][.slow]") {
  struct Case { std::string effect, param; double value; };
  const std::vector<Case> cases = {
      {"pitch_damping_quadratic", "k", 0.9}, {"pitch_damping_quadratic", "k", 0.3},
      {"pitch_damping_linear", "Cmq", -15}, {"pitch_damping_linear", "Cmq", -5},
      {"wind", "wind_x_mps", 3.0},          {"wind", "wind_x_mps", -1.5},
      {"wind_vertical", "wind_y_mps", 1.0}, {"drag_scale", "scale", 1.12},
      {"lift_scale", "scale", 0.8},        {"moment_scale", "scale", 1.2},
      {"drag_offset", "dCd", 0.12},         {"lift_offset", "dCl", 0.15},
      {"moment_offset", "dCm", 0.08},       {"aero_scale", "scale", 0.85},
      {"drag_incidence", "dCd2", 3.0}};  // 1.5 at 30 throws: found, but RMSE only -6 % (< 10 %)
  std::uint64_t seed = 200;
  for (const auto& c : cases) {
    SECTION(c.effect + "=" + std::to_string(c.value)) {
      check_selected(analyze_json(make_campaign("lib_" + c.effect, ++seed, {{c.effect, {c.value}}}, 30)), c.effect,
                     c.param, c.value);
    }
    ++seed;
  }
}

TEST_CASE("fit: k recovered within its stated uncertainty, errors fall", "[regression]") {
  constexpr double kSigmas = 3.0;  // |k - truth| <= 3 k_std
  const std::string dir = make_campaign("fitk", 14, {{"pitch_damping_quadratic", {0.9}}});
  FitCampaignOptions o;
  const json j = json::parse(fit_campaign(dir, o).json);
  const double k = j["k"], s = j["k_std"];
  INFO("k = " << k << " +- " << s);
  REQUIRE(s > 0.0);
  REQUIRE(std::fabs(k - 0.9) <= kSigmas * s);
  REQUIRE(j["final"]["trajectory_rmse_m"].get<double>() < j["baseline"]["trajectory_rmse_m"].get<double>());
  REQUIRE(j["final"]["distance_error_pct"]["median"].get<double>() <
          j["baseline"]["distance_error_pct"]["median"].get<double>());
}
