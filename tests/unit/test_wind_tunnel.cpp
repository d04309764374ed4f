// Wind-tunnel reduction: eq. (1) and gas relations by hand, recovery of known coefficients,
// Re slopes and balance offsets from synthetic tunnel data, interval coverage, bad input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

#include "catch.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/wind_tunnel.hpp"

using namespace turbojav;

namespace {

// Values computed independently (Python, same constants; textbook air at 20 C, 1 atm:
// rho 1.204 kg/m^3, mu 1.81e-5 Pa s).
constexpr double kRho20 = 1.2041183163746156;    // kg/m^3 at 20 C, 101325 Pa
constexpr double kMu20 = 1.813322120356043e-05;  // Pa s
constexpr double kRe16 = 739474.8798693786;      // U = 16 m/s, l = 0.696 m
constexpr double kHandTol = 1e-12;               // relative: same formulas, round-off only

// A known "true" table: smooth, Cd even, Cl/Cm odd, with Re slopes.
AeroCoefficients truth(double a_deg) {
  const double a = deg_to_rad(a_deg);
  return {0.85 + 8.0 * std::sin(a) * std::sin(a), 7.5 * std::sin(a) * std::cos(a) * (1.0 - 0.3 * a),
          -3.6 * std::sin(a) * std::cos(a) * (1.0 - 0.25 * a)};
}
AeroCoefficients truth_slope(double a_deg) {
  const double a = deg_to_rad(a_deg);
  return {-0.05 - 0.3 * a, 0.15 * std::sin(2.0 * a), -0.08 * std::sin(2.0 * a)};
}

struct SynthSpec {
  double re_ref = 8e5;
  bool slopes = true;
  double offset_force_sd_N = 2e-3;  // run-wise balance offsets
  double offset_moment_sd_Nm = 2e-4;
  double rel_noise = 0.005;  // the reduction's nominal noise model
  double floor_force_N = 1e-3, floor_moment_Nm = 1e-4;
  bool negative_even_runs = false;  // runs 2 and 4 at alpha = 0..-50 deg
};

// Four runs at different air, U = 12..24 m/s, alpha = 0..50 deg: the campaign's layout.
WindTunnelData synth(unsigned seed, const SynthSpec& sp,
                     std::vector<std::array<double, 3>>* offsets = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const JavelinModel jav;
  const double T[4] = {18.0, 21.0, 23.5, 25.0}, p[4] = {101300, 101650, 101700, 100900};
  WindTunnelData d;
  for (int r = 0; r < 4; ++r) {
    const Air air = make_air(T[r], p[r]);
    const std::array<double, 3> off = {sp.offset_force_sd_N * n01(rng),
                                       sp.offset_force_sd_N * n01(rng),
                                       sp.offset_moment_sd_Nm * n01(rng)};
    if (offsets) offsets->push_back(off);
    for (double U = 12; U <= 24; U += 2)
      for (double a = 0; a <= 50; a += 5) {
        AeroCoefficients c = truth(a);
        if (sp.slopes) {
          const double l = std::log(reynolds(air, U, jav.length_m) / sp.re_ref);
          const AeroCoefficients s = truth_slope(a);
          c.cd += s.cd * l;
          c.cl += s.cl * l;
          c.cm += s.cm * l;
        }
        const bool neg = sp.negative_even_runs && r % 2 == 1 && a > 0;
        if (neg) c.cl = -c.cl, c.cm = -c.cm;  // Cl, Cm odd in alpha
        const TunnelLoads f = tunnel_loads(c, air, U, jav);
        auto noisy = [&](double v, double floor, double o) {
          return v + o + std::max(sp.rel_noise * std::fabs(v), floor) * n01(rng);
        };
        WindTunnelSample s;
        s.run = r + 1;
        s.temperature_C = T[r];
        s.pressure_Pa = p[r];
        s.U_mps = U;
        s.alpha_deg = neg ? -a : a;
        s.drag_N = noisy(f.drag_N, sp.floor_force_N, off[0]);
        s.lift_N = noisy(f.lift_N, sp.floor_force_N, off[1]);
        s.moment_Nm = noisy(f.moment_Nm, sp.floor_moment_Nm, off[2]);
        d.samples.push_back(s);
      }
  }
  return d;
}

double pick(const AeroCoefficients& c, int k) { return k == 0 ? c.cd : (k == 1 ? c.cl : c.cm); }

void write_text(const std::string& path, const std::string& s) { std::ofstream(path) << s; }

const char* kHeader = "run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm\n";

}  // namespace

TEST_CASE("gas relations and eq. (1) against hand-computed values", "[unit]") {
  const Air air = make_air(20.0, 101325.0);
  REQUIRE_THAT(air.rho_kgm3, WithinRel(kRho20, kHandTol));
  REQUIRE_THAT(air.mu_Pas, WithinRel(kMu20, kHandTol));
  const JavelinModel jav;
  REQUIRE_THAT(reynolds(air, 16.0, jav.length_m), WithinRel(kRe16, kHandTol));
  // q = 154.1271444959508 Pa at 16 m/s; D, L, M = 0.3 N, 0.25 N, -0.05 N m.
  const AeroCoefficients c = tunnel_coefficients({0.3, 0.25, -0.05}, air, 16.0, jav);
  REQUIRE_THAT(c.cd, WithinRel(1.7857292996523133, kHandTol));
  REQUIRE_THAT(c.cl, WithinRel(1.488107749710261, kHandTol));
  REQUIRE_THAT(c.cm, WithinRel(-0.42761716945697165, kHandTol));
  // tunnel_loads is the exact inverse.
  const TunnelLoads l = tunnel_loads(c, air, 16.0, jav);
  REQUIRE_THAT(l.drag_N, WithinRel(0.3, kHandTol));
  REQUIRE_THAT(l.lift_N, WithinRel(0.25, kHandTol));
  REQUIRE_THAT(l.moment_Nm, WithinRel(-0.05, kHandTol));
  REQUIRE_THROWS_AS(tunnel_loads(c, air, 0.0, jav), InvalidInput);
}

TEST_CASE("Student t quantiles match tables", "[unit]") {
  constexpr double kTableTol = 1e-8;  // tables give 9-10 digits
  REQUIRE_THAT(detail::student_t_quantile(0.975, 10), WithinAbs(2.228138852, kTableTol));
  REQUIRE_THAT(detail::student_t_quantile(0.975, 1), WithinAbs(12.70620474, 1e-7));
  REQUIRE_THAT(detail::student_t_quantile(0.95, 30), WithinAbs(1.697260887, kTableTol));
  REQUIRE_THAT(detail::student_t_quantile(0.975, 1e7), WithinAbs(1.959963985, 1e-6));
  REQUIRE_THAT(detail::student_t_quantile(0.025, 10), WithinAbs(-2.228138852, kTableTol));
}

TEST_CASE("synthetic tunnel data: coefficients, slopes and offsets recovered within their SE",
          "[unit]") {
  // A fixed seed; every estimate must lie within kSigmas of the truth (a 4-sigma event has
  // probability 6e-5 per estimate, so over ~75 estimates a correct reduction fails < 1 %).
  constexpr double kSigmas = 4.0;
  SynthSpec sp;
  std::vector<std::array<double, 3>> off;
  const WindTunnelData d = synth(12345u, sp, &off);
  const AeroReduction r = reduce_wind_tunnel(d);
  REQUIRE(r.alphas.size() == 11);
  REQUIRE(r.runs.size() == 4);
  // Noise level is the nominal one: sqrt(chi^2/dof) ~ 1 +- sqrt(2/dof) ~ 0.085.
  for (int k = 0; k < 3; ++k) REQUIRE_THAT(r.channel_noise_scale[k], WithinAbs(1.0, 0.3));
  for (const auto& s : r.alphas) {
    REQUIRE(s.n == 28);
    REQUIRE(s.slope_testable);
    // Intercepts are the coefficients at Re_ref; convert the truth to the reduction's Re_ref.
    const double l = std::log(r.re_ref / sp.re_ref);
    for (int k = 0; k < 3; ++k) {
      const double c_true = pick(truth(s.alpha_deg), k) + pick(truth_slope(s.alpha_deg), k) * l;
      INFO("alpha " << s.alpha_deg << " coefficient " << k);
      REQUIRE(std::fabs(s.intercept[k] - c_true) <= kSigmas * s.intercept_se[k]);
      REQUIRE(std::fabs(s.slope[k] - pick(truth_slope(s.alpha_deg), k)) <= kSigmas * s.slope_se[k]);
    }
  }
  for (size_t j = 0; j < 4; ++j)
    for (int k = 0; k < 3; ++k) {
      INFO("run " << j + 1 << " channel " << k);
      REQUIRE(std::fabs(r.runs[j].offset[k] - off[j][k]) <= kSigmas * r.runs[j].offset_se[k]);
    }
  // True slopes are large: the table carries them, and the checks pass on this shape.
  REQUIRE(r.slopes_in_table);
  REQUIRE(r.checks.cd_monotone);
  REQUIRE(r.checks.cm_negative);
  REQUIRE(r.warnings.empty());
}

TEST_CASE("samples at negative alpha are folded by symmetry, offsets keep their sign", "[unit]") {
  constexpr double kSigmas = 4.0;
  SynthSpec sp;
  sp.negative_even_runs = true;
  std::vector<std::array<double, 3>> off;
  const AeroReduction r = reduce_wind_tunnel(synth(2024u, sp, &off));
  REQUIRE(r.alphas.size() == 11);  // 0..50 after folding
  const double l = std::log(r.re_ref / sp.re_ref);
  for (const auto& s : r.alphas) {
    REQUIRE(s.n == 28);
    for (int k = 0; k < 3; ++k) {
      INFO("alpha " << s.alpha_deg << " coefficient " << k);
      const double c_true = pick(truth(s.alpha_deg), k) + pick(truth_slope(s.alpha_deg), k) * l;
      REQUIRE(std::fabs(s.intercept[k] - c_true) <= kSigmas * s.intercept_se[k]);
    }
  }
  for (size_t j = 0; j < 4; ++j)
    for (int k = 0; k < 3; ++k)
      REQUIRE(std::fabs(r.runs[j].offset[k] - off[j][k]) <= kSigmas * r.runs[j].offset_se[k]);
  REQUIRE(r.warnings.size() == 1);  // the folding note
}

TEST_CASE("plain means recover known coefficients within the standard error of the mean",
          "[unit]") {
  constexpr double kSigmas = 4.0;
  SynthSpec sp;
  sp.slopes = false;
  sp.offset_force_sd_N = sp.offset_moment_sd_Nm = 0.0;
  const AeroReduction r = reduce_wind_tunnel(synth(777u, sp));
  for (const auto& s : r.alphas)
    for (int k = 0; k < 3; ++k) {
      INFO("alpha " << s.alpha_deg << " coefficient " << k);
      const double se = s.std[k] / std::sqrt(static_cast<double>(s.n));
      REQUIRE(std::fabs(s.mean[k] - pick(truth(s.alpha_deg), k)) <= kSigmas * se);
    }
  // The written table reads back with the same numbers.
  const std::string path = "test_wt_table.csv";
  write_text(path, reduction_csv(r));
  const AeroTable t = read_aero_csv(path);
  for (size_t i = 0; i < r.alphas.size(); ++i)
    REQUIRE_THAT(t.data().cd[i], WithinRel(r.alphas[i].mean[0], 1e-15));
  std::remove(path.c_str());
}

TEST_CASE("95 % slope intervals cover the true slope about 95 % of the time", "[unit]") {
  // 30 replicates x 33 intervals = 990: binomial sd of the coverage 0.007; accept +-0.035
  // (5 sd). An interval that ignores the run offsets or mis-scales the noise fails this.
  constexpr int kReplicates = 30;
  constexpr double kCoverageTol = 0.035;
  SynthSpec sp;
  int covered = 0, total = 0;
  for (int rep = 0; rep < kReplicates; ++rep) {
    const AeroReduction r = reduce_wind_tunnel(synth(1000u + rep, sp));
    for (const auto& s : r.alphas)
      for (int k = 0; k < 3; ++k) {
        const double truth_k = pick(truth_slope(s.alpha_deg), k);
        covered += (s.slope_lo[k] <= truth_k && truth_k <= s.slope_hi[k]) ? 1 : 0;
        ++total;
      }
  }
  const double coverage = static_cast<double>(covered) / total;
  INFO("coverage " << coverage);
  REQUIRE_THAT(coverage, WithinAbs(0.95, kCoverageTol));
}

TEST_CASE("one speed per run: offsets not identifiable, reduced without them and warned",
          "[unit]") {
  // Each run at its own single speed: a run offset b_r / (q S) is then a constant per run and
  // cannot be told from the coefficients; the reduction must say so, not return nonsense.
  WindTunnelData d = synth(5u, SynthSpec{});
  WindTunnelData one;
  for (const auto& s : d.samples)
    if (s.U_mps == 12.0 + 2.0 * (s.run - 1)) one.samples.push_back(s);
  const AeroReduction r = reduce_wind_tunnel(one);
  REQUIRE(r.alphas.size() == 11);
  bool warned = false;
  for (const auto& w : r.warnings)
    warned = warned || w.find("not identifiable") != std::string::npos;
  REQUIRE(warned);
  for (const auto& ro : r.runs) REQUIRE(ro.offset[0] == 0.0);
  for (const auto& s : r.alphas) REQUIRE(s.n == 4);
}

TEST_CASE("table with slopes evaluates c(a) + slope ln(Re / Re_ref)", "[unit]") {
  const AeroReduction r = reduce_wind_tunnel(synth(4242u, SynthSpec{}));
  REQUIRE(r.slopes_in_table);
  const std::string path = "test_wt_slopes.csv";
  write_text(path, reduction_csv(r));
  const AeroTable t = read_aero_csv(path);
  std::remove(path.c_str());
  REQUIRE(t.has_reynolds());
  REQUIRE_THAT(t.data().re_ref, WithinRel(r.re_ref, 1e-15));
  const double a = deg_to_rad(20.0), re = 2.0 * r.re_ref;
  const auto c0 = t.eval(a, r.re_ref), c1 = t.eval(a, re);
  const AlphaStats& s20 = r.alphas[4];
  REQUIRE(s20.alpha_deg == 20.0);
  REQUIRE_THAT(c1.cd - c0.cd, WithinAbs(r.table.dcd_dlnre[4] * std::log(2.0), 1e-12));
  REQUIRE_THAT(c0.cd, WithinAbs(s20.mean[0], 1e-12));
}

TEST_CASE("Fig. 2 CSVs: coefficients vs Re per speed, mirrored points and spline", "[unit]") {
  const WindTunnelData d = synth(99u, SynthSpec{});
  const AeroReduction r = reduce_wind_tunnel(d);
  const std::string vs_re = coefficients_vs_re_csv(d, JavelinModel{}, {0, 10, 20, 30, 40});
  // Header + 5 angles x 7 speeds.
  REQUIRE(std::count(vs_re.begin(), vs_re.end(), '\n') == 1 + 5 * 7);
  REQUIRE_THROWS_WITH(coefficients_vs_re_csv(d, JavelinModel{}, {12.5}),
                      Catch::Contains("12.5 has no samples"));
  const std::string pts = coefficients_vs_alpha_points_csv(r);
  REQUIRE(std::count(pts.begin(), pts.end(), '\n') == 1 + 21);
  const std::string spl = coefficients_vs_alpha_spline_csv(r, 0.5);
  REQUIRE(std::count(spl.begin(), spl.end(), '\n') == 1 + 201);
}

TEST_CASE("bad tunnel input names file and line; the CLI writes nothing", "[unit]") {
  const std::string p = "test_bad_tunnel.csv";
  auto check = [&](const std::string& body, const std::string& what) {
    write_text(p, body);
    INFO(body);
    REQUIRE_THROWS_AS(read_wind_tunnel_csv(p), DataError);
    REQUIRE_THROWS_WITH(read_wind_tunnel_csv(p), Catch::Contains(what));
  };
  const std::string ok1 = "1,20,101325,12,0,0.08,0.0,0.0\n";
  check("run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N\n1,20,101325,12,0,0.1,0\n",
        "missing column 'moment_Nm'");
  check(std::string(kHeader) + ok1 + "1,20,101325,12,5,abc,0.1,0.0\n",
        p + ":3: field 'drag_N' = 'abc' is not a finite number");
  check(std::string(kHeader) + ok1 + "1,20,101325,0,5,0.1,0.1,0.0\n", p + ":3: U_mps = 0");
  check(std::string(kHeader) + ok1 + "1,20,101325,-12,5,0.1,0.1,0.0\n", p + ":3: U_mps = -12");
  check(std::string(kHeader) + ok1 + "2,,,12,5,0.1,0.1,0.0\n",
        p + ":3: run 2 has no temperature_C in any row");
  check(std::string(kHeader) + ok1 + "1,20,101325,12,0,0.09,0.0,0.0\n",
        p + ":3: duplicated row: run 1, U_mps 12, alpha_deg 0 already given at line 2");
  check(std::string(kHeader) + ok1 + "1,22,101325,14,0,0.1,0.0,0.0\n",
        p + ":3: run 1 has temperature_C = 22");
  check(std::string(kHeader), "no data rows");
  // A blank temperature in a run that states it elsewhere is filled, not an error.
  write_text(p, std::string(kHeader) + ok1 + "1,,,14,0,0.11,0.0,0.0\n");
  REQUIRE(read_wind_tunnel_csv(p).samples[1].temperature_C == 20.0);

  // CLI: exit 1, message with file:line, no output file.
  write_text(p, std::string(kHeader) + ok1 + "1,20,101325,12,5,abc,0.1,0.0\n");
  const std::string out = "test_bad_tunnel_out.csv";
  std::remove(out.c_str());
  const std::string cmd =
      std::string(TURBOJAV_JAV_SIM) + " aero " + p + " -o " + out + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(rc));
  REQUIRE(WEXITSTATUS(rc) == 1);
  REQUIRE_FALSE(std::ifstream(out).good());
  // A Fig. 2 angle with no samples: exit 1, neither the table nor the reduced folder written.
  write_text(p, wind_tunnel_csv(synth(3u, SynthSpec{})));
  const std::string dir = "test_bad_tunnel_reduced";
  const std::string cmd2 = std::string(TURBOJAV_JAV_SIM) + " aero " + p + " -o " + out +
                           " --reduced " + dir + " --re-alphas 0,12 2>/dev/null";
  const int rc2 = std::system(cmd2.c_str());
  REQUIRE(WIFEXITED(rc2));
  REQUIRE(WEXITSTATUS(rc2) == 1);
  REQUIRE_FALSE(std::ifstream(out).good());
  REQUIRE_FALSE(std::ifstream(dir + "/re_slopes.csv").good());
  std::remove(p.c_str());
}

TEST_CASE("bundled campaign: the default aero table is the reduction's output", "[regression]") {
  // Guards that data/aero_coefficients.csv was regenerated by `jav_sim aero` after any change
  // to the reduction (round trip through format_double is exact).
  const WindTunnelData d = read_wind_tunnel_csv(test::data_dir() + "/campaign/wind_tunnel.csv");
  const AeroReduction r =
      reduce_wind_tunnel(d, read_javelin_json(test::data_dir() + "/javelin.json"));
  const AeroTable t = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  REQUIRE(t.data().alpha_deg == r.table.alpha_deg);
  REQUIRE(t.data().cd == r.table.cd);
  REQUIRE(t.data().cl == r.table.cl);
  REQUIRE(t.data().cm == r.table.cm);
  REQUIRE(t.data().dcd_dlnre == r.table.dcd_dlnre);
  REQUIRE(t.data().dcl_dlnre == r.table.dcl_dlnre);
  REQUIRE(t.data().dcm_dlnre == r.table.dcm_dlnre);
  REQUIRE(t.data().re_ref == r.table.re_ref);
  // The paper's qualitative checks hold on the measured campaign.
  REQUIRE(r.checks.cd_monotone);
  REQUIRE(r.checks.cl_peak_near_40);
  REQUIRE(r.checks.cm_peak_near_40);
  REQUIRE(r.checks.cm_negative);
}
