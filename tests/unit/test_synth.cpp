// Synthetic campaigns (synth.hpp): determinism, round trip through the reader, noise levels,
// effects in the flights only, tunnel readings from the table.
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "catch.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/synth.hpp"
#include "turbojav/wind_tunnel.hpp"

using namespace turbojav;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path dir;
  explicit TempDir(const std::string& tag) {
    dir = fs::temp_directory_path() /
          ("turbojav_test_synth_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

SynthOptions small(int n = 4, std::uint64_t seed = 11) {
  SynthOptions o;
  o.n_throws = n;
  o.seed = seed;
  return o;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string throw_file(int id) {
  char n[32];
  std::snprintf(n, sizeof n, "throw_%02d.csv", id);
  return n;
}

/// A track from CSV text (through a temporary file and the reader under test).
Track track_from_csv(const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / ("turbojav_synth_track_" + std::to_string(::getpid()) + ".csv");
  write_file_atomic(p.string(), text);
  Track t = read_track_csv(p.string());
  fs::remove(p);
  return t;
}

}  // namespace

TEST_CASE("synth: random numbers are reproducible and have the right moments", "[unit]") {
  SynthRng a(5), b(5), c(6);
  bool all_same_as_c = true;
  for (int i = 0; i < 10; ++i) {
    const double x = a.normal();
    CHECK(x == b.normal());
    all_same_as_c = all_same_as_c && x == c.normal();
  }
  CHECK_FALSE(all_same_as_c);
  // 200000 draws: mean sd 1/sqrt(n) = 0.0022, variance sd sqrt(2/n) = 0.0032; 5-sigma bands.
  SynthRng r(7);
  constexpr int n = 200000;
  double s = 0, s2 = 0, u = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.normal();
    s += z;
    s2 += z * z;
    u += r.uniform();
  }
  CHECK(std::fabs(s / n) < 0.011);
  CHECK(std::fabs(s2 / n - 1.0) < 0.016);
  CHECK(std::fabs(u / n - 0.5) < 5 * std::sqrt(1.0 / 12 / n));
  CHECK(derive_seed(1, 2) != derive_seed(1, 3));
  CHECK(derive_seed(1, 2) != derive_seed(2, 2));
}

TEST_CASE("synth: same seed gives identical files, another seed different ones", "[unit]") {
  const SynthCampaign a = generate_synthetic_campaign(small());
  const SynthCampaign b = generate_synthetic_campaign(small());
  const SynthCampaign c = generate_synthetic_campaign(small(4, 12));
  REQUIRE(a.files.size() == b.files.size());
  CHECK(a.files == b.files);
  CHECK(a.truth_json == b.truth_json);
  CHECK(a.files.at("throws.csv") != c.files.at("throws.csv"));
  CHECK(a.files.at("tracks/flight/throw_01.csv") != c.files.at("tracks/flight/throw_01.csv"));
  // Throw i does not depend on how many throws there are.
  const SynthCampaign more = generate_synthetic_campaign(small(6));
  for (int i = 1; i <= 4; ++i) {
    char n[32];
    std::snprintf(n, sizeof n, "throw_%02d.csv", i);
    CHECK(a.files.at(std::string("tracks/release/") + n) ==
          more.files.at(std::string("tracks/release/") + n));
    CHECK(a.files.at(std::string("tracks/flight/") + n) ==
          more.files.at(std::string("tracks/flight/") + n));
  }
}

TEST_CASE("synth: the CLI writes byte-identical folders for one seed", "[unit]") {
  TempDir t("cli");
  const std::string exe = TURBOJAV_JAV_SIM;
  const std::string a = (t.dir / "a").string(), b = (t.dir / "b").string();
  const std::string args =
      " --throws 3 --seed 5 --effect pitch_damping_quadratic=0.9 --effect wind=-1.5";
  REQUIRE(std::system((exe + " synth " + a + args + " > /dev/null").c_str()) == 0);
  REQUIRE(std::system((exe + " synth " + b + args + " > /dev/null").c_str()) == 0);
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    CHECK(slurp(e.path()) == slurp(fs::path(b) / rel));
    ++n;
  }
  CHECK(n == 3 + 3 + 4 + 1);  // 3 + 3 tracks, tunnel/throws/field/README, truth
  // A second write to the same folder needs --force; a bad effect is a usage error (2).
  CHECK(std::system((exe + " synth " + a + " --throws 2 2> /dev/null").c_str()) != 0);
  CHECK(WEXITSTATUS(std::system(
            (exe + " synth " + (t.dir / "c").string() + " --effect no_such_effect=1 2> /dev/null")
                .c_str())) == 2);
  CHECK_FALSE(fs::exists(t.dir / "c"));
}

TEST_CASE("synth: a written folder reads back with the truth consistent", "[unit]") {
  TempDir t("roundtrip");
  SynthOptions o = small(8, 3);
  o.effects.push_back({"pitch_damping_quadratic", {0.9}});
  const SynthCampaign s = make_synthetic_campaign(o, t.dir.string());
  const Campaign c = read_campaign(t.dir.string());
  REQUIRE(c.throws.size() == 8);
  CHECK(c.warnings.empty());
  CHECK_THAT(c.field_air.temperature_C, WithinAbs(o.temperature_C, 1e-12));
  CHECK_THAT(c.field_air.pressure_Pa, WithinAbs(o.pressure_Pa, 1e-9));
  const auto truth = nlohmann::json::parse(slurp(t.dir / "truth.json"));
  REQUIRE(truth["throws"].size() == 8);
  CHECK(truth["effects"][0]["effect"] == "pitch_damping_quadratic");
  CHECK(truth["effects"][0]["params"]["k"] == 0.9);
  for (size_t i = 0; i < 8; ++i) {
    const Throw& th = c.throws[i];
    const SynthThrowTruth& tt = s.throws[i];
    // Tape = simulated distance + N(0, 5 cm): within 5 sigma.
    CHECK(std::fabs(th.landing_distance_m - tt.distance_m) < 5 * o.tape_noise_m);
    CHECK(th.landing_distance_m == truth["throws"][i]["landing_distance_m"].get<double>());
    // Release camera: 0 .. 0.1 s at 1000 fps.
    CHECK(th.release_track.size() == 101);
    // Field camera: every 1/60 s frame before landing, and no frame after it.
    CHECK(th.flight_track.t_s.back() <= tt.flight_time_s);
    CHECK(th.flight_track.t_s.back() > tt.flight_time_s - 1.0 / 60.0);
    CHECK(static_cast<int>(th.flight_track.size()) == tt.n_flight_samples);
    // The last tracked x is near the landing point (within a frame of travel + noise).
    CHECK(std::fabs(th.flight_track.x_m.back() - tt.distance_m) < 0.5);
  }
  // Existing non-empty folder: refused unless overwrite.
  CHECK_THROWS_AS(make_synthetic_campaign(o, t.dir.string()), DataError);
  o.n_throws = 2;
  make_synthetic_campaign(o, t.dir.string(), true);
  CHECK(read_campaign(t.dir.string()).throws.size() == 2);
  CHECK_FALSE(fs::exists(t.dir / "tracks/flight/throw_03.csv"));
}

TEST_CASE("synth: camera noise has the requested level", "[unit]") {
  SynthOptions o = small(3, 9);
  SynthOptions exact = o;
  exact.release_pos_noise_m = exact.release_phi_noise_deg = 0;
  exact.field_pos_noise_m = exact.field_phi_noise_deg = 0;
  exact.tape_noise_m = 0;
  const SynthCampaign a = generate_synthetic_campaign(o), z = generate_synthetic_campaign(exact);
  // Noise-free: the tape equals the simulated distance.
  for (const auto& tt : z.throws) CHECK(tt.tape_m == tt.distance_m);
  TempDir ta("noise_a"), tz("noise_z");
  make_synthetic_campaign(o, ta.dir.string());
  make_synthetic_campaign(exact, tz.dir.string());
  const Campaign ca = read_campaign(ta.dir.string()), cz = read_campaign(tz.dir.string());
  double sx = 0, sphi = 0, fx = 0, fphi = 0;
  size_t nr = 0, nf = 0;
  for (size_t i = 0; i < ca.throws.size(); ++i) {
    const Track &ra = ca.throws[i].release_track, &rz = cz.throws[i].release_track;
    const Track &fa = ca.throws[i].flight_track, &fz = cz.throws[i].flight_track;
    REQUIRE(ra.size() == rz.size());
    REQUIRE(fa.size() == fz.size());
    for (size_t k = 0; k < ra.size(); ++k, ++nr) {
      CHECK(ra.t_s[k] == rz.t_s[k]);
      sx += std::pow(ra.x_m[k] - rz.x_m[k], 2) + std::pow(ra.y_m[k] - rz.y_m[k], 2);
      sphi += std::pow(ra.phi_rad[k] - rz.phi_rad[k], 2);
    }
    for (size_t k = 0; k < fa.size(); ++k, ++nf) {
      fx += std::pow(fa.x_m[k] - fz.x_m[k], 2) + std::pow(fa.y_m[k] - fz.y_m[k], 2);
      fphi += std::pow(fa.phi_rad[k] - fz.phi_rad[k], 2);
    }
  }
  // ~300 release and ~400 field samples: sample sd within 15 % (> 3 sigma of its spread).
  CHECK_THAT(std::sqrt(sx / (2 * nr)), WithinRel(o.release_pos_noise_m, 0.15));
  CHECK_THAT(std::sqrt(sphi / nr), WithinRel(deg_to_rad(o.release_phi_noise_deg), 0.15));
  CHECK_THAT(std::sqrt(fx / (2 * nf)), WithinRel(o.field_pos_noise_m, 0.15));
  CHECK_THAT(std::sqrt(fphi / nf), WithinRel(deg_to_rad(o.field_phi_noise_deg), 0.15));
}

TEST_CASE("synth: every library effect enters the flights, none enters the tunnel", "[unit]") {
  const SynthCampaign null = generate_synthetic_campaign(small(3, 21));
  for (const std::string& name : effect_names()) {
    const EffectPtr e = make_effect(name);
    std::vector<double> p = e->neutral_params();
    SynthOptions o = small(3, 21);
    // A clearly non-neutral value of the single parameter.
    const double v = p[0] == 1.0                                   ? 1.2
                     : name == "pitch_damping_linear"              ? -20.0
                     : (name == "wind" || name == "wind_vertical") ? 3.0
                     : name == "pitch_damping_quadratic"           ? 0.9
                     : name == "drag_incidence"                    ? 2.0
                                                : 0.1;  // sin^2(alpha) is small: a larger dCd2
    o.effects.push_back({name, {v}});
    const SynthCampaign s = generate_synthetic_campaign(o);
    INFO(name << " = " << v);
    CHECK(s.files.at("wind_tunnel.csv") == null.files.at("wind_tunnel.csv"));
    double max_diff = 0;
    for (size_t i = 0; i < s.throws.size(); ++i) {
      CHECK(s.throws[i].release.V0_mps == null.throws[i].release.V0_mps);  // same draws
      // Same noise stream: the difference of the noisy tracks is that of the true flights.
      const Track a = track_from_csv(s.files.at("tracks/flight/" + throw_file(i + 1)));
      const Track b = track_from_csv(null.files.at("tracks/flight/" + throw_file(i + 1)));
      for (size_t k = 0; k < std::min(a.size(), b.size()); ++k)
        max_diff =
            std::max({max_diff, std::fabs(a.x_m[k] - b.x_m[k]), std::fabs(a.y_m[k] - b.y_m[k])});
    }
    CHECK(max_diff > 0.1);  // > 5 sigma of the field camera: the term changes the flights
    // Neutral parameters reproduce the null campaign's flights.
    SynthOptions on = small(3, 21);
    on.effects.push_back({name, p});
    const SynthCampaign sn = generate_synthetic_campaign(on);
    for (size_t i = 0; i < sn.throws.size(); ++i)
      CHECK_THAT(sn.throws[i].distance_m, WithinAbs(null.throws[i].distance_m, 1e-9));
  }
}

TEST_CASE("synth: noise-free tunnel readings give back the table's coefficients", "[unit]") {
  SynthOptions o = small(1, 4);
  o.tunnel_rel_noise = o.tunnel_force_floor_N = o.tunnel_moment_floor_Nm = 0;
  o.tunnel_offset_force_N = o.tunnel_offset_moment_Nm = 0;
  TempDir t("tunnel");
  make_synthetic_campaign(o, t.dir.string());
  const WindTunnelData d = read_wind_tunnel_csv((t.dir / "wind_tunnel.csv").string());
  REQUIRE(d.samples.size() == 4 * 7 * 11);
  const AeroTable aero = default_aero_table();
  const JavelinModel jav = default_javelin();
  for (const auto& s : d.samples) {
    const Air air = make_air(s.temperature_C, s.pressure_Pa);
    const AeroCoefficients c =
        tunnel_coefficients({s.drag_N, s.lift_N, s.moment_Nm}, air, s.U_mps, jav);
    const AeroCoefficients e =
        aero.eval(deg_to_rad(s.alpha_deg), reynolds(air, s.U_mps, jav.length_m));
    // Exact readings written with round-trip precision: only rounding in eq. (1) remains.
    CHECK_THAT(c.cd, WithinRel(e.cd, 1e-12) || WithinAbs(e.cd, 1e-14));
    CHECK_THAT(c.cl, WithinRel(e.cl, 1e-12) || WithinAbs(e.cl, 1e-14));
    CHECK_THAT(c.cm, WithinRel(e.cm, 1e-12) || WithinAbs(e.cm, 1e-14));
    CHECK(std::fabs(s.temperature_C - o.temperature_C) <= o.tunnel_temperature_spread_C);
  }
}

TEST_CASE("synth: release estimates of a synthetic campaign agree with its truth", "[unit]") {
  SynthOptions o = small(10, 8);
  o.effects.push_back({"pitch_damping_quadratic", {0.9}});
  const SynthCampaign s = generate_synthetic_campaign(o);
  TempDir t("release");
  make_synthetic_campaign(o, t.dir.string());
  const Campaign c = read_campaign(t.dir.string());
  FlightModel nominal;
  nominal.javelin = default_javelin();
  nominal.aero = default_aero_table();
  Environment env;
  env.air = c.field_air;
  int outside = 0;
  for (size_t i = 0; i < c.throws.size(); ++i) {
    const ReleaseEstimate e = estimate_release(c.throws[i].release_track, nominal, env);
    const Release& r = s.throws[i].release;
    // 4-sigma agreement of every estimate; count the exceptions (expected ~0 of 50).
    outside += std::fabs(e.release.V0_mps - r.V0_mps) > 4 * e.V0_mps_std;
    outside += std::fabs(e.release.theta0_rad - r.theta0_rad) > 4 * e.theta0_rad_std;
    outside += std::fabs(e.release.alpha0_rad() - r.alpha0_rad()) > 4 * e.alpha0_rad_std;
    outside += std::fabs(e.release.phidot0_rad_s - r.phidot0_rad_s) > 4 * e.phidot0_rad_s_std;
    outside += std::fabs(e.release.y0_m - r.y0_m) > 4 * e.y0_m_std;
  }
  CHECK(outside == 0);
}

TEST_CASE("synth: bad options are rejected naming the field", "[unit]") {
  auto msg = [](const SynthOptions& o) {
    try {
      generate_synthetic_campaign(o);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SynthOptions o = small();
  o.n_throws = 0;
  CHECK(msg(o).find("n_throws") != std::string::npos);
  o = small();
  o.ranges.V0_mps_min = 30;  // above max
  CHECK(msg(o).find("V0_mps") != std::string::npos);
  o = small();
  o.release_pos_noise_m = -1;
  CHECK(msg(o).find("release_pos_noise_m") != std::string::npos);
  o = small();
  o.effects.push_back({"no_such_term", {1}});
  CHECK(msg(o).find("unknown effect") != std::string::npos);
  o = small();
  o.effects.push_back({"wind", {1, 2}});
  CHECK(msg(o).find("parameter count") != std::string::npos);
  CHECK_THROWS_AS(parse_effect_spec("wind=abc"), InvalidInput);
  CHECK(parse_effect_spec("wind=-2.5").initial == std::vector<double>{-2.5});
  CHECK(parse_effect_spec("drag_scale").initial.empty());
}

// ---- Blind trials that are not the model against itself (#14 section 8) ----

namespace {

/// Written tracks of one camera folder of a generated campaign.
std::vector<Track> camera_tracks(const SynthCampaign& c, const std::string& camera) {
  std::vector<Track> out;
  for (size_t i = 1; i <= c.throws.size(); ++i)
    out.push_back(
        track_from_csv(c.files.at("tracks/" + camera + "/" + throw_file(static_cast<int>(i)))));
  return out;
}

/// Largest |x_a - x_b| over flight-track positions of two campaigns with the same draws.
double max_flight_difference_m(const SynthCampaign& a, const SynthCampaign& b) {
  double d = 0;
  const auto ta = camera_tracks(a, "flight"), tb = camera_tracks(b, "flight");
  for (size_t i = 0; i < ta.size(); ++i)
    for (size_t k = 0; k < std::min(ta[i].size(), tb[i].size()); ++k)
      d = std::max(
          {d, std::fabs(ta[i].x_m[k] - tb[i].x_m[k]), std::fabs(ta[i].y_m[k] - tb[i].y_m[k])});
  return d;
}

}  // namespace

TEST_CASE("synth: field-camera faults transform the written field track exactly", "[unit]") {
  // Written values round-trip (format_double), so the transforms hold to rounding; 1e-12 is
  // 4 orders above the double rounding of a product and far below any fault size.
  constexpr double kRel = 1e-12, kAbs = 1e-12;
  const SynthOptions o = small(4, 31);
  const SynthCampaign null = generate_synthetic_campaign(o);
  CHECK(nlohmann::json::parse(null.truth_json).count("instrument") == 0);
  const auto ref = camera_tracks(null, "flight");
  auto unchanged_elsewhere = [&](const SynthCampaign& f) {
    // Tape, release camera and tunnel are not the field camera.
    CHECK(f.files.at("throws.csv") == null.files.at("throws.csv"));
    CHECK(f.files.at("wind_tunnel.csv") == null.files.at("wind_tunnel.csv"));
    for (size_t i = 1; i <= null.throws.size(); ++i)
      CHECK(f.files.at("tracks/release/" + throw_file(static_cast<int>(i))) ==
            null.files.at("tracks/release/" + throw_file(static_cast<int>(i))));
  };
  SECTION("time scale") {
    SynthOptions s = o;
    s.field_time_scale = 1.03;
    const SynthCampaign f = generate_synthetic_campaign(s);
    unchanged_elsewhere(f);
    const auto tr = camera_tracks(f, "flight");
    for (size_t i = 0; i < tr.size(); ++i) {
      REQUIRE(tr[i].size() == ref[i].size());  // the same frames, written at other times
      for (size_t k = 0; k < tr[i].size(); ++k) {
        CHECK_THAT(tr[i].t_s[k],
                   WithinRel(1.03 * ref[i].t_s[k], kRel) || WithinAbs(1.03 * ref[i].t_s[k], kAbs));
        CHECK(tr[i].x_m[k] == ref[i].x_m[k]);
        CHECK(tr[i].y_m[k] == ref[i].y_m[k]);
        CHECK(tr[i].phi_rad[k] == ref[i].phi_rad[k]);
      }
    }
    const auto t = nlohmann::json::parse(f.truth_json);
    CHECK(t["instrument"]["field_time_scale"] == 1.03);
    CHECK(t["instrument"]["field_pos_scale"] == 1.0);
    CHECK(t["instrument"]["field_time_offset_s"] == 0.0);
  }
  SECTION("position scale, about the release point on the ground") {
    SynthOptions s = o;
    s.field_pos_scale = 1.012;
    const SynthCampaign f = generate_synthetic_campaign(s);
    unchanged_elsewhere(f);
    const auto tr = camera_tracks(f, "flight");
    for (size_t i = 0; i < tr.size(); ++i) {
      REQUIRE(tr[i].size() == ref[i].size());
      for (size_t k = 0; k < tr[i].size(); ++k) {
        CHECK(tr[i].t_s[k] == ref[i].t_s[k]);
        CHECK_THAT(tr[i].x_m[k], WithinRel(1.012 * ref[i].x_m[k], kRel) ||
                                     WithinAbs(1.012 * ref[i].x_m[k], kAbs));
        CHECK_THAT(tr[i].y_m[k], WithinRel(1.012 * ref[i].y_m[k], kRel) ||
                                     WithinAbs(1.012 * ref[i].y_m[k], kAbs));
        CHECK_THAT(tr[i].phi_rad[k], WithinAbs(ref[i].phi_rad[k], 1e-15));  // angles keep
      }
    }
    CHECK(nlohmann::json::parse(f.truth_json)["instrument"]["field_pos_scale"] == 1.012);
  }
  SECTION("time offset, and all three at once") {
    SynthOptions s = o;
    s.field_time_offset_s = -0.01;
    const auto tr = camera_tracks(generate_synthetic_campaign(s), "flight");
    s.field_time_scale = 0.99;
    s.field_pos_scale = 1.005;
    s.field_time_offset_s = 0.02;
    const auto all = camera_tracks(generate_synthetic_campaign(s), "flight");
    for (size_t i = 0; i < tr.size(); ++i) {
      REQUIRE(tr[i].size() == ref[i].size());
      REQUIRE(all[i].size() == ref[i].size());
      for (size_t k = 0; k < tr[i].size(); ++k) {
        CHECK_THAT(tr[i].t_s[k] - ref[i].t_s[k], WithinAbs(-0.01, kAbs));
        CHECK(tr[i].x_m[k] == ref[i].x_m[k]);
        CHECK_THAT(all[i].t_s[k], WithinAbs(0.99 * ref[i].t_s[k] + 0.02, kAbs));
        CHECK_THAT(all[i].y_m[k], WithinRel(1.005 * ref[i].y_m[k], kRel) ||
                                      WithinAbs(1.005 * ref[i].y_m[k], kAbs));
      }
    }
  }
}

TEST_CASE("effects: truth-only bands are odd or even, zero at 0 and outside the band", "[unit]") {
  constexpr double kTol = 1e-15;
  // Truth-only: make_effect() knows them, the analysis' candidate library does not.
  const auto lib = effect_names(), truth = truth_effect_names();
  for (const auto& n : truth) {
    CHECK(std::find(lib.begin(), lib.end(), n) == lib.end());
    CHECK(make_effect(n)->name() == n);
  }
  CHECK(truth.size() == 4);
  const MomentBand cm({0.2, 12.0, 8.0});
  const LiftBand cl({-0.3, 12.0, 8.0});
  const DragBand cd({0.25, 12.0, 8.0});
  for (double a_deg = 0.0; a_deg <= 90.0; a_deg += 0.25) {
    const double a = deg_to_rad(a_deg);
    INFO("alpha = " << a_deg << " deg");
    CHECK_THAT(cm.delta(-a), WithinAbs(-cm.delta(a), kTol));  // odd
    CHECK_THAT(cl.delta(-a), WithinAbs(-cl.delta(a), kTol));
    CHECK_THAT(cd.delta(-a), WithinAbs(cd.delta(a), kTol));  // even
    if (a_deg <= 4.0 || a_deg >= 20.0) {                     // outside (4, 20) deg: exactly 0
      CHECK(cm.delta(a) == 0.0);
      CHECK(cl.delta(a) == 0.0);
      CHECK(cd.delta(a) == 0.0);
    } else {
      CHECK(cm.delta(a) > 0.0);
      CHECK(cl.delta(a) < 0.0);
      CHECK(cd.delta(a) > 0.0);
    }
  }
  CHECK_THAT(cm.delta(deg_to_rad(12.0)), WithinAbs(0.2, kTol));  // the peak
  CHECK_THAT(cm.delta(deg_to_rad(-12.0)), WithinAbs(-0.2, kTol));
  CHECK_THAT(cm.delta(deg_to_rad(8.0)), WithinAbs(0.1, 1e-12));  // cos^2(pi/4) = 1/2
  // Through the hook, on a copy of the coefficients.
  FlowState f;
  f.alpha_rad = deg_to_rad(-12.0);
  AeroCoefficients c{1.0, -2.0, 0.5};
  cm.modify_coefficients(f, c);
  CHECK_THAT(c.cm, WithinAbs(0.3, 1e-15));
  CHECK(c.cd == 1.0);
  CHECK(c.cl == -2.0);
  // A band reaching below alpha = 0 is refused (it would not be zero there).
  CHECK_THROWS_WITH(make_effect("cm_band", {0.2, 5.0, 8.0}), Catch::Contains("alpha_peak_deg"));
  CHECK_THROWS_WITH(make_effect("cm_band", {0.2, 10.0, 0.0}), Catch::Contains("half_width_deg"));
  CHECK_THROWS_AS(make_effect("cm_band", {0.2}), InvalidInput);
  // Wind profile: w(y_ref) = wind_ref, 0 on the ground, a power law between.
  const WindProfile w({-3.0, 2.0, 0.25});
  CHECK(w.depends_on_position());
  CHECK_THAT(w.wind_at(2.0), WithinAbs(-3.0, kTol));
  CHECK(w.wind_at(0.0) == 0.0);
  CHECK_THAT(w.wind_at(32.0), WithinRel(-6.0, 1e-14));  // (32/2)^0.25 = 2
  CHECK_THROWS_WITH(make_effect("wind_profile", {1.0, 0.0, 0.2}), Catch::Contains("y_ref_m"));
  CHECK_THROWS_WITH(make_effect("wind_profile", {1.0, 2.0, 1.5}), Catch::Contains("exponent"));
  CHECK(parse_effect_spec("cm_band=0.2,10,10").initial == std::vector<double>{0.2, 10, 10});
}

TEST_CASE("synth: truth-only terms change the flights, not the tunnel", "[unit]") {
  const SynthCampaign null = generate_synthetic_campaign(small(3, 21));
  // Bands where these three throws fly (most of their time below 16 deg), sizes of the
  // coefficient there (Cm(8 deg) = -0.70, Cl = 1.49, Cd = 1.11).
  const std::vector<EffectSpec> cases = {{"cm_band", {0.3, 8, 8}},
                                         {"cl_band", {-1.0, 8, 8}},
                                         {"cd_band", {1.0, 8, 8}},
                                         {"wind_profile", {-3, 2, 0.3}}};
  for (const auto& e : cases) {
    INFO(e.name);
    SynthOptions o = small(3, 21);
    o.effects.push_back(e);
    const SynthCampaign s = generate_synthetic_campaign(o);
    CHECK(s.files.at("wind_tunnel.csv") == null.files.at("wind_tunnel.csv"));
    // Same noise streams, so the difference is that of the true flights: > 2.5 sigma of the
    // field camera, 1e4 x the integration error.
    CHECK(max_flight_difference_m(s, null) > 0.05);
    const auto t = nlohmann::json::parse(s.truth_json);
    CHECK(t["effects"][0]["effect"] == e.name);
  }
}

TEST_CASE("synth: the analytic truth is odd/even and near the bundled table in size", "[unit]") {
  const AnalyticAero an;
  const AeroTable table = default_aero_table();
  for (double a_deg = 0.0; a_deg <= 180.0; a_deg += 1.0) {
    const AeroCoefficients p = an.eval(deg_to_rad(a_deg)), m = an.eval(deg_to_rad(-a_deg));
    INFO("alpha = " << a_deg << " deg");
    CHECK_THAT(m.cd, WithinAbs(p.cd, 1e-14));
    CHECK_THAT(m.cl, WithinAbs(-p.cl, 1e-14));
    CHECK_THAT(m.cm, WithinAbs(-p.cm, 1e-14));
    CHECK(p.cd > 0.0);  // drag positive at every incidence, tail first too
    if (a_deg > 0.0 && a_deg < 180.0) CHECK(p.cm < 0.0);  // restoring toward alpha = 0
  }
  // Within the table's measured range: the same size (Cd, Cl within 0.15, Cm within 0.55, the
  // least-squares misfit stated in synth.hpp), not the same function.
  double max_dcm = 0;
  for (double a_deg = 0.0; a_deg <= 50.0; a_deg += 5.0) {
    const AeroCoefficients p = an.eval(deg_to_rad(a_deg)), t = table.eval(deg_to_rad(a_deg));
    CHECK(std::fabs(p.cd - t.cd) < 0.15);
    CHECK(std::fabs(p.cl - t.cl) < 0.15);
    CHECK(std::fabs(p.cm - t.cm) < 0.55);
    max_dcm = std::max(max_dcm, std::fabs(p.cm - t.cm));
  }
  CHECK(max_dcm > 0.1);  // another functional form
  AnalyticAero bad;
  bad.ca0 = -1;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("ca0"));
}

TEST_CASE("synth: Reynolds forms of the truth parse, print and scale as stated", "[unit]") {
  for (const std::string s : {"table", "none", "power:-0.05,800000", "crisis:700000,0.3,0.2"})
    CHECK(parse_truth_reynolds(s).to_string() == s);
  CHECK(parse_truth_reynolds("power:0.1").re_ref == 8e5);
  const TruthReynolds p = parse_truth_reynolds("power:-0.05,800000");
  CHECK_THAT(p.factors(1.6e6).cl, WithinRel(std::pow(2.0, -0.05), 1e-14));
  const TruthReynolds c = parse_truth_reynolds("crisis:700000,0.3,0.2");
  CHECK_THAT(c.factors(7e5).cd, WithinRel(0.85, 1e-14));  // half the drop at the centre
  CHECK(c.factors(7e5).cm == 1.0);
  CHECK(c.factors(7e7).cd < 0.7 + 1e-9);
  for (const std::string s : {"", "power", "power:", "power:x", "power:2", "crisis:1,2",
                              "crisis:7e5,1.5,0.2", "table:1", "bogus"})
    CHECK_THROWS_AS(parse_truth_reynolds(s), InvalidInput);
}

TEST_CASE(
    "synth: model-form options change the flights and the tunnel; tunnel reads back the truth",
    "[unit]") {
  SynthOptions base = small(3, 41);
  const SynthCampaign null = generate_synthetic_campaign(base);
  SynthOptions o = base;
  o.truth_aero.analytic = AnalyticAero{};
  o.truth_aero.reynolds = parse_truth_reynolds("power:-0.05");
  o.tunnel_alphas_deg = {0, 3, 7, 12, 18, 24, 31, 38, 46};  // not the table's 5-deg knots
  const SynthCampaign s = generate_synthetic_campaign(o);
  CHECK(s.files.at("wind_tunnel.csv") != null.files.at("wind_tunnel.csv"));
  // Near the table by design (synth.hpp), so a smaller but clear change of the true flights:
  // > 1 sigma of the field camera, 1e4 x the integration error.
  CHECK(max_flight_difference_m(s, null) > 0.02);
  const auto t = nlohmann::json::parse(s.truth_json);
  CHECK(t["truth_aero"]["kind"] == "analytic");
  CHECK(t["truth_aero"]["reynolds"] == "power:-0.05,800000");
  CHECK(t.count("truth_integrator") == 0);
  // Determinism with every new option on.
  SynthOptions all = o;
  all.truth_method = Method::kDopri5;
  all.truth_rtol = 1e-11;
  all.field_time_scale = 1.01;
  all.effects.push_back({"cm_band", {0.2, 10, 10}});
  const SynthCampaign a1 = generate_synthetic_campaign(all), a2 = generate_synthetic_campaign(all);
  CHECK(a1.files == a2.files);
  CHECK(a1.truth_json == a2.truth_json);
  // Noise-free tunnel readings reduce back to the truth at the tunnel's own angles (eq. 1
  // inverted; only rounding remains).
  SynthOptions q = o;
  q.tunnel_rel_noise = q.tunnel_force_floor_N = q.tunnel_moment_floor_Nm = 0;
  q.tunnel_offset_force_N = q.tunnel_offset_moment_Nm = 0;
  TempDir dir("truth_tunnel");
  make_synthetic_campaign(q, dir.dir.string());
  const WindTunnelData d = read_wind_tunnel_csv((dir.dir / "wind_tunnel.csv").string());
  REQUIRE(d.samples.size() == 4 * 7 * 9);
  const JavelinModel jav = default_javelin();
  const AeroTable table = default_aero_table();
  for (const auto& smp : d.samples) {
    const Air air = make_air(smp.temperature_C, smp.pressure_Pa);
    const AeroCoefficients c =
        tunnel_coefficients({smp.drag_N, smp.lift_N, smp.moment_Nm}, air, smp.U_mps, jav);
    const double re = reynolds(air, smp.U_mps, jav.length_m);
    const AeroCoefficients e = AnalyticAero{}.eval(deg_to_rad(smp.alpha_deg));
    const double k = std::pow(re / 8e5, -0.05);
    CHECK_THAT(c.cd, WithinRel(k * e.cd, 1e-12) || WithinAbs(k * e.cd, 1e-14));
    CHECK_THAT(c.cl, WithinRel(k * e.cl, 1e-12) || WithinAbs(k * e.cl, 1e-14));
    CHECK_THAT(c.cm, WithinRel(k * e.cm, 1e-12) || WithinAbs(k * e.cm, 1e-14));
  }
  // Another Reynolds form on the bundled table alone also changes both.
  SynthOptions r = base;
  r.truth_aero.reynolds = parse_truth_reynolds("crisis:600000,0.2,0.3");
  const SynthCampaign sr = generate_synthetic_campaign(r);
  CHECK(sr.files.at("wind_tunnel.csv") != null.files.at("wind_tunnel.csv"));
  CHECK(max_flight_difference_m(sr, null) > 0.1);
  // Another integrator for the truth: the same flights to well within the camera noise
  // (both accurate: CVODE Adams 1e-9 vs Dopri5 1e-11), but not the same bits.
  SynthOptions m = base;
  m.truth_method = Method::kDopri5;
  m.truth_rtol = 1e-11;
  const SynthCampaign sm = generate_synthetic_campaign(m);
  for (size_t i = 0; i < sm.throws.size(); ++i)
    CHECK_THAT(sm.throws[i].distance_m, WithinAbs(null.throws[i].distance_m, 1e-4));
  CHECK(nlohmann::json::parse(sm.truth_json)["truth_integrator"]["method"] == "dopri5");
}

TEST_CASE("synth: new options are validated and shown in the CLI help", "[unit]") {
  auto msg = [](const SynthOptions& o) {
    try {
      generate_synthetic_campaign(o);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SynthOptions o = small();
  o.field_time_scale = 0.0;
  CHECK(msg(o).find("field_time_scale") != std::string::npos);
  o = small();
  o.field_pos_scale = std::nan("");
  CHECK(msg(o).find("field_pos_scale") != std::string::npos);
  o = small();
  o.field_time_offset_s = 2.0;
  CHECK(msg(o).find("field_time_offset_s") != std::string::npos);
  o = small();
  o.truth_rtol = 0.1;
  CHECK(msg(o).find("truth_rtol") != std::string::npos);
  const std::string exe = TURBOJAV_JAV_SIM;
  TempDir t("cli_new");
  const fs::path help = t.dir.string() + "_help.txt";
  REQUIRE(std::system((exe + " synth --help > " + help.string()).c_str()) == 0);
  const std::string h = slurp(help);
  fs::remove(help);
  for (const char* flag : {"--truth-aero", "--truth-re", "--truth-method", "--truth-rtol",
                           "--field-time-scale", "--field-pos-scale", "--field-time-offset",
                           "--tunnel-alphas-deg", "cm_band", "wind_profile"})
    CHECK(h.find(flag) != std::string::npos);
  const std::string out = (t.dir / "c").string();
  for (const std::string bad :
       {" --field-time-scale 0", " --field-pos-scale abc", " --field-time-offset 5",
        " --truth-re power:x", " --truth-method euler", " --truth-aero analytic --aero x.csv",
        " --effect cm_band=0.2,5,10", " --truth-rtol 1"}) {
    INFO(bad);
    CHECK(WEXITSTATUS(std::system((exe + " synth " + out + bad + " 2> /dev/null").c_str())) == 2);
  }
  CHECK_FALSE(fs::exists(out));
}
