// Failure modes: each is reported with its cause, and a caller can tell a partial result from a
// full one (library status fields; CLI exit codes 0 ok, 1 runtime error, 2 usage, 3 partial).
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "catch.hpp"
#include "temp_dir.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;
namespace fs = std::filesystem;

namespace {

struct TempDir : test::TempDir {
  TempDir() : test::TempDir("turbojav_fail") {}
};
using test::slurp;

/// Run a shell command with stdout and stderr captured; returns the exit code.
int run(const std::string& cmd, const TempDir& dir, std::string* out = nullptr,
        std::string* err = nullptr) {
  const std::string o = dir / "stdout.txt", e = dir / "stderr.txt";
  const int st = std::system((cmd + " > " + o + " 2> " + e).c_str());
  if (out) *out = slurp(o);
  if (err) *err = slurp(e);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

FlightModel bundled_model(double k) {
  FlightModel m;
  m.aero = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  if (k > 0) m.effects.push_back(make_effect("pitch_damping_quadratic", {k}));
  return m;
}

const std::string kJavSim = TURBOJAV_JAV_SIM;

}  // namespace

TEST_CASE("CVODE giving up is a SolverError with its cause, flag and time", "[unit]") {
  const FlightModel m = bundled_model(0.9);
  SimOptions o;
  o.max_steps = 5;
  const Release r = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  try {
    simulate(m, Environment{}, r, o);
    FAIL("simulate() returned although CVODE had only 5 steps");
  } catch (const SolverError& e) {
    const std::string msg = e.what();
    CAPTURE(msg);
    CHECK(e.flag() == -1);  // CV_TOO_MUCH_WORK
    CHECK(e.t_s() > 0.0);
    CHECK(e.t_s() < 1.0);  // far before the ~1.6 s landing
    CHECK(msg.find("CV_TOO_MUCH_WORK") != std::string::npos);
    CHECK(msg.find("max_steps") != std::string::npos);
  }
  // An impossible tolerance request never gets that far: InvalidInput naming the field.
  o = SimOptions{};
  o.rtol = 0.0;
  REQUIRE_THROWS_WITH(simulate(m, Environment{}, r, o), Catch::Contains("SimOptions::rtol"));
}

TEST_CASE("a flight leaving the measured alpha range is counted in time_beyond_table_s", "[unit]") {
  const FlightModel m = bundled_model(0.9);
  const double edge = m.aero.alpha_edge_rad();
  REQUIRE(edge > 0.0);
  // Inside the table all flight: zero time beyond it.
  const SimResult in = simulate(m, Environment{}, Release::from_degrees(16, 42, -0.5, -0.46, 2.0));
  REQUIRE(std::max(std::fabs(in.alpha_min_rad), std::fabs(in.alpha_max_rad)) < edge);
  REQUIRE(in.time_beyond_table_s == 0.0);
  REQUIRE(in.brief_report().find("beyond the measured alpha range") == std::string::npos);
  // Released 30 deg beyond the last tabulated alpha: some time is spent there, reported.
  const double alpha0_deg = rad_to_deg(edge) + 30.0;
  const SimResult out =
      simulate(m, Environment{}, Release::from_degrees(16, 42, alpha0_deg, 0, 2.0));
  REQUIRE(out.status == SimStatus::kLanded);
  REQUIRE(out.alpha_max_rad > edge);
  CHECK(out.time_beyond_table_s > 0.0);
  CHECK(out.time_beyond_table_s < out.flight_time_s);
  CHECK(out.brief_report().find("beyond the measured alpha range") != std::string::npos);
  // The CLI reports the same number in its JSON.
  TempDir d;
  std::string json;
  REQUIRE(run(kJavSim + " simulate --V0 16 --theta0 42 --alpha0 " + std::to_string(alpha0_deg) +
                  " --phidot0 0 --y0 2 --json",
              d, &json) == 0);
  const auto j = nlohmann::json::parse(json);
  CHECK_THAT(j["time_beyond_table_s"].get<double>(), WithinRel(out.time_beyond_table_s, 1e-3));
}

TEST_CASE("an optimisation whose flights cannot land is aborted with the cause", "[unit]") {
  const FlightModel m = bundled_model(0.9);
  OptimizeOptions t;
  t.sim.t_max_s = 0.2;  // every flight still airborne at the time limit
  REQUIRE_THROWS_AS(optimize_release(m, Environment{}, 16.0, 2.0, {}, {}, t), SolverError);
  REQUIRE_THROWS_WITH(optimize_release(m, Environment{}, 16.0, 2.0, {}, {}, t),
                      Catch::Contains("did not land"));
}

TEST_CASE("a campaign track with a gap: error naming file and gap, or skipped with a warning",
          "[unit]") {
  TempDir d;
  const fs::path camp = d.path / "campaign";
  fs::copy(test::data_dir() + "/campaign", camp, fs::copy_options::recursive);
  // Keep throws 1..3 (a small campaign keeps the CLI run below short).
  write_file_atomic((camp / "throws.csv").string(),
                    "throw_id,landing_distance_m\n1,26.57\n2,22.84\n3,23.15\n");
  for (const char* cam : {"release", "flight"})
    for (const auto& e : fs::directory_iterator(camp / "tracks" / cam)) {
      const std::string n = e.path().filename().string();
      if (n != "throw_01.csv" && n != "throw_02.csv" && n != "throw_03.csv") fs::remove(e.path());
    }
  REQUIRE(read_campaign(camp.string(), false).throws.size() == 3);
  // Drop 10 consecutive samples (a 11-step hole) from one flight track.
  const fs::path victim = camp / "tracks" / "flight" / "throw_03.csv";
  std::istringstream in(slurp(victim.string()));
  std::string line, kept;
  for (int i = 0; std::getline(in, line); ++i)
    if (i < 40 || i >= 50) kept += line + "\n";
  write_file_atomic(victim.string(), kept);
  try {
    read_campaign(camp.string(), false);
    FAIL("a gap of 10 frames was accepted");
  } catch (const DataError& e) {
    const std::string msg = e.what();
    CAPTURE(msg);
    CHECK(msg.find("throw_03.csv") != std::string::npos);
    CHECK(msg.find("gap") != std::string::npos);
  }
  const Campaign c = read_campaign(camp.string(), true);
  CHECK(c.throws.size() == 2);
  bool warned = false;
  for (const auto& w : c.warnings)
    warned = warned || (w.find("throw_03.csv") != std::string::npos &&
                        w.find("skipped") != std::string::npos);
  CHECK(warned);
  for (const auto& t : c.throws) CHECK(t.id != 3);
  // The CLI: an error (exit 1) naming the file, or with --skip-bad a partial result (exit 3)
  // whose JSON lists the skipped throw.
  std::string out, err;
  CHECK(run(kJavSim + " release " + camp.string() + " --json", d, &out, &err) == 1);
  CHECK(err.find("throw_03.csv") != std::string::npos);
  REQUIRE(run(kJavSim + " release " + camp.string() + " --skip-bad --json", d, &out, &err) == 3);
  const auto j = nlohmann::json::parse(out);
  CHECK(j["throws"].size() == 2);
  bool listed = false;
  for (const auto& w : j["warnings"])
    listed = listed || w.get<std::string>().find("throw_03.csv") != std::string::npos;
  CHECK(listed);
}

TEST_CASE("a release track with outlier samples: ignored and counted in the CLI's JSON", "[unit]") {
  TempDir d;
  // A clean synthetic release track (the Fig. 3 throw, 500 Hz, 0.1 s), then 2 glitches.
  const Release truth = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  SimOptions so;
  so.rate_hz = 500.0;
  so.t_max_s = 0.1;
  so.include_landing_sample = false;
  FlightModel m;
  m.javelin = default_javelin();
  m.aero = default_aero_table();
  const SimResult s = simulate(m, Environment{}, truth, so);
  REQUIRE(s.samples.rows() >= 50);
  std::ostringstream csv;
  csv << "t_s,x_m,y_m,phi_deg\n";
  std::mt19937_64 rng(11);
  std::normal_distribution<double> pos(0.0, 0.002), ang(0.0, 0.3);  // campaign noise: 2 mm, 0.3 deg
  for (int i = 0; i < s.samples.rows(); ++i) {
    const double glitch = (i == 17 || i == 33) ? 0.10 : 0.0;  // two 10 cm tracking glitches
    csv << format_double(s.samples(i, kColT)) << ","
        << format_double(s.samples(i, kColX) + pos(rng) + glitch) << ","
        << format_double(s.samples(i, kColY) + pos(rng)) << ","
        << format_double(rad_to_deg(s.samples(i, kColPhi)) + ang(rng)) << "\n";
  }
  write_file_atomic(d / "track.csv", csv.str());
  std::string out, err;
  const int code = run(kJavSim + " release " + (d / "track.csv") + " --json", d, &out, &err);
  CAPTURE(err);
  REQUIRE(code == 0);
  const auto j = nlohmann::json::parse(out);
  CHECK(j["n_outliers"].get<int>() == 2);
  CHECK(j["message"].get<std::string>().find("outlier") != std::string::npos);
  CHECK_THAT(j["V0_mps"].get<double>(), WithinAbs(truth.V0_mps, 0.1));
  // A track with non-increasing time is rejected with file and line.
  write_file_atomic(d / "bad.csv",
                    "t_s,x_m,y_m,phi_deg\n0,0,2,30\n0.002,0.02,2,30\n0.001,0.04,2,30\n"
                    "0.003,0.06,2,30\n0.004,0.08,2,30\n0.005,0.1,2,30\n");
  REQUIRE(run(kJavSim + " release " + (d / "bad.csv"), d, &out, &err) == 1);
  CHECK(err.find("bad.csv") != std::string::npos);
  CHECK(err.find("error:") == 0);
}

#if defined(TURBOJAV_JAV_TRACK) && defined(TURBOJAV_JAV_RENDER)
TEST_CASE("a video where the javelin leaves the frame: partial result, exit 3, frames listed",
          "[unit]") {
  TempDir d;
  const std::string clip = d / "leaves.mp4";
  // Release camera, half resolution, 200 frames at 500 fps = 0.4 s: the javelin crosses the
  // 2.7 m wide field of view in about 0.2 s and leaves it.
  REQUIRE(run(std::string(TURBOJAV_JAV_RENDER) + " " + clip +
                  " --camera release --scale 0.5 --frames 200",
              d) == 0);
  std::string out, err;
  const int code =
      run(std::string(TURBOJAV_JAV_TRACK) + " " + clip + " --json --out " + (d / "t.csv"), d, &out,
          &err);
  CAPTURE(err);
  REQUIRE(code == 3);
  const auto j = nlohmann::json::parse(out);
  CHECK(j["status"] == "partial");
  CHECK_FALSE(j["message"].get<std::string>().empty());
  CHECK(j["missing_frames"].size() + j["partial_frames"].size() > 0);
  CHECK(j["n_found"].get<long>() > 0);
  CHECK(j["n_found"].get<long>() < j["n_frames"].get<long>());
  CHECK(fs::exists(d / "t.csv"));
  // Not a video at all: a runtime error naming the file.
  write_file_atomic(d / "junk.mp4", "this is not an mp4 file\n");
  write_file_atomic(d / "junk.calib.json", slurp(d / "leaves.calib.json"));
  CHECK(run(std::string(TURBOJAV_JAV_TRACK) + " " + (d / "junk.mp4"), d, &out, &err) == 1);
  CHECK(err.find("junk.mp4") != std::string::npos);
}
#endif
