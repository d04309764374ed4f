// jav_sim synth: a synthetic campaign folder with known truth.
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "flag_value.hpp"
#include "turbojav/io.hpp"
#include "turbojav/synth.hpp"

namespace turbojav::cli {
namespace {

/// --effect may repeat, which ArgParser does not support: take those out of argv first.
std::vector<std::string> take_repeated(int& argc, char** argv, const std::string& name,
                                       std::vector<char*>& rest) {
  std::vector<std::string> vals;
  const std::string flag = "--" + name;
  rest.clear();
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == flag) {
      if (i + 1 >= argc) throw UsageError("option " + flag + " needs a value (NAME=P1[,P2])");
      vals.push_back(argv[++i]);
    } else if (a.rfind(flag + "=", 0) == 0) {
      vals.push_back(a.substr(flag.size() + 1));
    } else {
      rest.push_back(argv[i]);
    }
  }
  argc = static_cast<int>(rest.size());
  return vals;
}

void range(const ArgParser& p, const std::string& name, double& lo, double& hi) {
  if (!p.given(name)) return;
  const auto v = p.numbers(name);
  if (v.size() != 2 || !(v[0] <= v[1]))
    throw UsageError("--" + name + " = " + p.get(name) + ", need MIN,MAX with MIN <= MAX");
  lo = v[0];
  hi = v[1];
}

std::vector<Release> read_releases(const std::string& path) {
  const CsvTable t =
      read_csv(path, {"V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m"});
  std::vector<Release> out;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const auto& r = t.rows[i];
    Release rel = Release::from_degrees(r[t.column("V0_mps")], r[t.column("theta0_deg")],
                                        r[t.column("alpha0_deg")], r[t.column("phidot0_rad_s")],
                                        r[t.column("y0_m")]);
    try {
      rel.validate();
    } catch (const InvalidInput& e) {
      throw DataError(path, t.lines[i], e.what());
    }
    out.push_back(rel);
  }
  return out;
}

// OUT_DIR, throws, seed, effects, releases and the cameras' and tape's noise.
void declare_throw_options(ArgParser& p, const SynthOptions& d) {
  auto num = [](double v) { return format_double(v); };
  p.positional("OUT_DIR", "folder to create (must not exist or be empty, unless --force)");
  p.option("throws", "N", "number of throws", std::to_string(d.n_throws))
      .option("seed", "N", "master random seed (whole number >= 0)", "1")
      .option("effect", "NAME=P1[,P2]",
              "in-flight effect, repeatable (e.g. pitch_damping_quadratic=0.9, wind=-2)")
      .option("releases", "FILE",
              "explicit releases V0_mps,theta0_deg,alpha0_deg,phidot0_rad_s,y0_m\n"
              "                            (one throw per row) instead of draws")
      .option("range-V0-mps", "MIN,MAX", "release speed range",
              num(d.ranges.V0_mps_min) + "," + num(d.ranges.V0_mps_max))
      .option("range-theta0-deg", "MIN,MAX", "flight-path angle range",
              num(d.ranges.theta0_deg_min) + "," + num(d.ranges.theta0_deg_max))
      .option("range-alpha0-deg", "MIN,MAX", "angle-of-attack range",
              num(d.ranges.alpha0_deg_min) + "," + num(d.ranges.alpha0_deg_max))
      .option("range-phidot0-rad-s", "MIN,MAX", "pitch-rate range",
              num(d.ranges.phidot0_rad_s_min) + "," + num(d.ranges.phidot0_rad_s_max))
      .option("range-y0-m", "MIN,MAX", "release-height range",
              num(d.ranges.y0_m_min) + "," + num(d.ranges.y0_m_max))
      .option("noise-release-pos-m", "M", "release camera position noise sd",
              num(d.release_pos_noise_m))
      .option("noise-release-phi-deg", "DEG", "release camera attitude noise sd",
              num(d.release_phi_noise_deg))
      .option("noise-field-pos-m", "M", "field camera position noise sd", num(d.field_pos_noise_m))
      .option("noise-field-phi-deg", "DEG", "field camera attitude noise sd",
              num(d.field_phi_noise_deg))
      .option("noise-release-pos", "M", "alias of --noise-release-pos-m")
      .option("noise-field-pos", "M", "alias of --noise-field-pos-m")
      .option("tape-noise-m", "M", "tape sd", num(d.tape_noise_m))
      .option("release-rate-hz", "HZ", "release camera frame rate", num(d.release_rate_hz))
      .option("release-duration-s", "S", "release track length", num(d.release_duration_s))
      .option("release-t0-s", "S", "time of the first release frame, [0, 1/rate)", "0")
      .option("field-rate-hz", "HZ", "field camera frame rate", num(d.field_rate_hz))
      .option("field-t0-s", "S", "time of the first field frame, [0, 1/rate)", "0");
}

// The truth's model form and integrator, and the field camera's faults.
void declare_truth_options(ArgParser& p) {
  p.option("aero", "FILE", "coefficient table of the truth (tunnel and flights)",
           "data/aero_coefficients.csv")
      .option(
          "truth-aero", "FILE|analytic",
          "model form of the truth (tunnel and flights): a table FILE (as --aero,\n"
          "                            e.g. finer than the tunnel's angles) or 'analytic': a\n"
          "                            slender-body normal + cross-flow model evaluated exactly\n"
          "                            (no spline), near the bundled table in size",
          "the --aero table")
      .option("truth-re", "SPEC",
              "Reynolds behaviour of the truth: table (its ln Re slopes), none,\n"
              "                            power:N[,RE_REF] (every coefficient x (Re/RE_REF)^N, "
              "RE_REF\n"
              "                            8e5), crisis:RE_CRIT,DROP,WIDTH (Cd x (1 - DROP "
              "logistic of\n"
              "                            ln(Re/RE_CRIT)/WIDTH))",
              "table")
      .option("truth-method", "NAME", "integrator of the truth flights: adams, bdf, dopri5",
              "adams")
      .option("truth-rtol", "R", "rtol = atol of the truth flights, 1e-13 .. 1e-2", "1e-09")
      .option("field-time-scale", "S",
              "field-camera fault: written times = S x true times (frame rate off), 0.5 .. 2", "1")
      .option("field-pos-scale", "S",
              "field-camera fault: written x, y = S x true, about the release point\n"
              "                            on the ground (calibration off), 0.5 .. 2",
              "1")
      .option("field-time-offset", "S",
              "field-camera fault: written t = true t + S [s] (synchronisation to the\n"
              "                            release instant off), |S| < 1",
              "0");
}

// The javelin, the field air and the wind tunnel; --truth, --force, --json.
void declare_tunnel_options(ArgParser& p, const SynthOptions& d) {
  auto num = [](double v) { return format_double(v); };
  p.option("javelin", "FILE", "javelin properties JSON", "data/javelin.json (Table 1)")
      .option("temperature", "C", "field air temperature [C]", num(d.temperature_C))
      .option("pressure", "PA", "field air pressure [Pa]", num(d.pressure_Pa))
      .option("tunnel-noise", "SCALE",
              "multiplier on every tunnel noise and offset level (0 = exact)", "1")
      .option("tunnel-rel-noise", "FRAC", "balance noise, fraction of reading",
              num(d.tunnel_rel_noise))
      .option("tunnel-force-floor-N", "N", "balance noise floor, forces",
              num(d.tunnel_force_floor_N))
      .option("tunnel-moment-floor-Nm", "NM", "balance noise floor, moment",
              num(d.tunnel_moment_floor_Nm))
      .option("tunnel-offset-force-N", "N", "sd of a run's force offsets",
              num(d.tunnel_offset_force_N))
      .option("tunnel-offset-moment-Nm", "NM", "sd of a run's moment offset",
              num(d.tunnel_offset_moment_Nm))
      .option("tunnel-runs", "N", "tunnel runs", std::to_string(d.tunnel_runs))
      .option("tunnel-speeds-mps", "LIST", "tunnel speeds", "12,14,...,24")
      .option("tunnel-alphas-deg", "LIST", "tunnel angles of attack (>= 0)", "0,5,...,50")
      .option("tunnel-temperature-spread-C", "C", "run air T = field T + U(-spread, spread)",
              num(d.tunnel_temperature_spread_C))
      .option("tunnel-pressure-spread-Pa", "PA", "run air p = field p + U(-spread, spread)",
              num(d.tunnel_pressure_spread_Pa))
      .option("truth", "FILE", "write the truth here instead of OUT_DIR/truth.json")
      .flag("force", "replace an existing OUT_DIR")
      .flag("json", "print a summary (folder, truth file, per-throw truth) as JSON on stdout");
}

std::string synth_epilog() {
  return "Effects: " +
         [] {
           std::string s;
           for (const auto& n : effect_names()) s += (s.empty() ? "" : ", ") + n;
           return s;
         }() +
         ".\nTruth-only effects (not among the analysis' candidates): " +
         [] {
           std::string s;
           for (const auto& n : truth_effect_names()) s += (s.empty() ? "" : ", ") + n;
           return s;
         }() +
         "\n  (cm_band=dCm,alpha_peak_deg,half_width_deg: dCm sign(a) cos^2(pi/2 (|a| - "
         "peak)/half_width)\n"
         "   inside the band, likewise cl_band, cd_band (even); "
         "wind_profile=wind_ref_mps,y_ref_m,exponent:\n"
         "   w(y) = wind_ref (y / y_ref)^exponent).\n"
         "The faults and the model form are recorded in the truth file (keys instrument, "
         "truth_aero,\n"
         "truth_integrator), never in the campaign folder.\n"
         "Example:\n  jav_sim synth /tmp/syn --throws 35 --seed 7 --effect "
         "pitch_damping_quadratic=0.9\n"
         "  jav_sim synth /tmp/syn2 --truth-aero analytic --tunnel-alphas-deg "
         "0,4,8,12,16,20,24,28,32,36,40,44,48\n"
         "                --truth-re power:-0.03 --field-time-scale 1.03";
}

// The SynthOptions of the parsed command line (repeated --effect taken out before).
SynthOptions synth_options(const ArgParser& p, const std::vector<std::string>& effects) {
  SynthOptions o;
  const long n = p.integer("throws");
  if (n < 1 || n > 999) throw UsageError("--throws = " + p.get("throws") + ", need 1 .. 999");
  o.n_throws = static_cast<int>(n);
  const long seed = p.integer("seed");
  if (seed < 0) throw UsageError("--seed = " + p.get("seed") + ", need a whole number >= 0");
  o.seed = static_cast<std::uint64_t>(seed);
  for (const auto& e : effects) {
    try {
      o.effects.push_back(parse_effect_spec(e));
    } catch (const InvalidInput& err) {
      throw UsageError(std::string("--effect: ") + err.what());
    }
  }
  if (p.given("releases")) o.releases = read_releases(p.get("releases"));
  range(p, "range-V0-mps", o.ranges.V0_mps_min, o.ranges.V0_mps_max);
  range(p, "range-theta0-deg", o.ranges.theta0_deg_min, o.ranges.theta0_deg_max);
  range(p, "range-alpha0-deg", o.ranges.alpha0_deg_min, o.ranges.alpha0_deg_max);
  range(p, "range-phidot0-rad-s", o.ranges.phidot0_rad_s_min, o.ranges.phidot0_rad_s_max);
  range(p, "range-y0-m", o.ranges.y0_m_min, o.ranges.y0_m_max);
  o.release_pos_noise_m =
      p.number(p.given("noise-release-pos") ? "noise-release-pos" : "noise-release-pos-m");
  o.release_phi_noise_deg = p.number("noise-release-phi-deg");
  o.field_pos_noise_m =
      p.number(p.given("noise-field-pos") ? "noise-field-pos" : "noise-field-pos-m");
  o.field_phi_noise_deg = p.number("noise-field-phi-deg");
  o.tape_noise_m = p.number("tape-noise-m");
  o.release_rate_hz = p.number("release-rate-hz");
  o.release_duration_s = p.number("release-duration-s");
  o.release_t0_s = p.number("release-t0-s");
  o.field_rate_hz = p.number("field-rate-hz");
  o.field_t0_s = p.number("field-t0-s");
  if (p.given("aero") && p.given("truth-aero"))
    throw UsageError("--aero and --truth-aero both give the truth's table: use one");
  if (p.given("aero")) {
    o.aero = read_aero_csv(p.get("aero"));
    o.aero_source = p.get("aero");
  }
  if (p.given("truth-aero")) {
    const std::string ta = p.get("truth-aero");
    if (ta.empty()) throw UsageError("--truth-aero needs a table FILE or 'analytic'");
    if (ta == "analytic") {
      o.truth_aero.analytic = AnalyticAero{};
    } else {
      o.aero = read_aero_csv(ta);
      o.aero_source = ta;
    }
  }
  o.truth_aero.reynolds = flag_value(p, "truth-re", parse_truth_reynolds);
  o.truth_method = flag_value(p, "truth-method", method_from_name);
  o.truth_rtol = p.number("truth-rtol");
  o.field_time_scale = p.number("field-time-scale");
  o.field_pos_scale = p.number("field-pos-scale");
  o.field_time_offset_s = p.number("field-time-offset");
  if (p.given("javelin")) o.javelin = read_javelin_json(p.get("javelin"));
  o.temperature_C = p.number("temperature");
  o.pressure_Pa = p.number("pressure");
  const double ts = p.number("tunnel-noise");
  if (!(ts >= 0)) throw UsageError("--tunnel-noise = " + p.get("tunnel-noise") + ", need >= 0");
  o.tunnel_rel_noise = ts * p.number("tunnel-rel-noise");
  o.tunnel_force_floor_N = ts * p.number("tunnel-force-floor-N");
  o.tunnel_moment_floor_Nm = ts * p.number("tunnel-moment-floor-Nm");
  o.tunnel_offset_force_N = ts * p.number("tunnel-offset-force-N");
  o.tunnel_offset_moment_Nm = ts * p.number("tunnel-offset-moment-Nm");
  const long runs = p.integer("tunnel-runs");
  if (runs < 1 || runs > 100)
    throw UsageError("--tunnel-runs = " + p.get("tunnel-runs") + ", need 1 .. 100");
  o.tunnel_runs = static_cast<int>(runs);
  if (p.given("tunnel-speeds-mps")) o.tunnel_speeds_mps = p.numbers("tunnel-speeds-mps");
  if (p.given("tunnel-alphas-deg")) o.tunnel_alphas_deg = p.numbers("tunnel-alphas-deg");
  o.tunnel_temperature_spread_C = p.number("tunnel-temperature-spread-C");
  o.tunnel_pressure_spread_Pa = p.number("tunnel-pressure-spread-Pa");
  if (p.given("truth")) o.truth_path = p.get("truth");
  try {
    o.validate();
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }

  return o;
}

int run_synth(int argc_in, char** argv) {
  int argc = argc_in;
  std::vector<char*> rest;
  const std::vector<std::string> effects = take_repeated(argc, argv, "effect", rest);
  const SynthOptions d;
  ArgParser p(
      "jav_sim synth",
      "Write a synthetic campaign folder in the format of data/campaign/ (wind_tunnel.csv,\n"
      "throws.csv, field_conditions.json, tracks/release/, tracks/flight/) from a known\n"
      "truth: tunnel readings from a coefficient table with balance noise and run offsets,\n"
      "release conditions drawn uniformly from ranges, flights simulated with the chosen\n"
      "in-flight effects (none: simulation A), camera and tape noise. The truth goes to\n"
      "OUT_DIR/truth.json (or --truth FILE); no analysis reads it. Same seed and options:\n"
      "byte-identical files.");
  declare_throw_options(p, d);
  declare_truth_options(p);
  declare_tunnel_options(p, d);
  p.epilog(synth_epilog());
  if (!p.parse(argc, rest.data(), 1)) return 0;
  const SynthOptions o = synth_options(p, effects);

  const std::string out = p.arg(0);
  const SynthCampaign c = make_synthetic_campaign(o, out, p.flag_set("force"));
  const std::string truth = o.truth_path.empty() ? out + "/truth.json" : o.truth_path;
  if (p.flag_set("json")) {
    nlohmann::json j;
    j["out_dir"] = out;
    j["truth"] = truth;
    j["n_throws"] = c.throws.size();
    j["truth_content"] = nlohmann::json::parse(c.truth_json);
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "wrote " << out << " (" << c.throws.size() << " throws, seed " << o.seed
              << "), truth in " << truth << "\n";
  }
  return 0;
}

const Register reg_synth("synth",
                         "write a synthetic campaign folder with known truth (tests, planning)",
                         run_synth);

}  // namespace
}  // namespace turbojav::cli
