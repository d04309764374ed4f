// Synthetic campaigns: tunnel data, release draws, simulated flights with effects, noise.
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/synth.hpp"

namespace turbojav {
namespace fs = std::filesystem;

double SynthRng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double m = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * m;
  has_spare_ = true;
  return u * m;
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  auto mix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  return mix(mix(seed) ^ (stream * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
}

void ReleaseRanges::validate() const {
  auto pair = [](double lo, double hi, const char* name) {
    detail::require(std::isfinite(lo) && std::isfinite(hi) && lo <= hi,
                    std::string("ReleaseRanges::") + name + "_max", hi,
                    ">= the _min value " + format_double(lo));
  };
  pair(V0_mps_min, V0_mps_max, "V0_mps");
  pair(theta0_deg_min, theta0_deg_max, "theta0_deg");
  pair(alpha0_deg_min, alpha0_deg_max, "alpha0_deg");
  pair(phidot0_rad_s_min, phidot0_rad_s_max, "phidot0_rad_s");
  pair(y0_m_min, y0_m_max, "y0_m");
  detail::require(V0_mps_min > 0.0, "ReleaseRanges::V0_mps_min", V0_mps_min, "> 0");
  detail::require(V0_mps_max <= 60.0, "ReleaseRanges::V0_mps_max", V0_mps_max, "<= 60");
  detail::require(theta0_deg_min > -89.9 && theta0_deg_max < 89.9, "ReleaseRanges::theta0_deg_max",
                  theta0_deg_max, "within (-89.9, 89.9) with its min");
  detail::require(alpha0_deg_min >= -180.0 && alpha0_deg_max <= 180.0,
                  "ReleaseRanges::alpha0_deg_max", alpha0_deg_max,
                  "within [-180, 180] with its min");
  detail::require(std::fabs(phidot0_rad_s_min) <= 100.0 && std::fabs(phidot0_rad_s_max) <= 100.0,
                  "ReleaseRanges::phidot0_rad_s_max", phidot0_rad_s_max, "|phidot0| <= 100");
  detail::require(y0_m_min > 0.0 && y0_m_max <= 100.0, "ReleaseRanges::y0_m_min", y0_m_min,
                  "0 < y0 <= 100 with its max");
}

Release ReleaseRanges::draw(SynthRng& rng) const {
  const double V0 = rng.uniform(V0_mps_min, V0_mps_max);
  const double th = rng.uniform(theta0_deg_min, theta0_deg_max);
  const double al = rng.uniform(alpha0_deg_min, alpha0_deg_max);
  const double pd = rng.uniform(phidot0_rad_s_min, phidot0_rad_s_max);
  const double y0 = rng.uniform(y0_m_min, y0_m_max);
  return Release::from_degrees(V0, th, al, pd, y0);
}

void AnalyticAero::validate() const {
  const double v[] = {cn_linear, cn_crossflow, ca0, ca2, x_linear, x_crossflow};
  const char* n[] = {"cn_linear", "cn_crossflow", "ca0", "ca2", "x_linear", "x_crossflow"};
  for (int i = 0; i < 6; ++i)
    detail::require(std::isfinite(v[i]), std::string("AnalyticAero::") + n[i], v[i],
                    "a finite number");
  detail::require(cn_linear > 0.0, "AnalyticAero::cn_linear", cn_linear, "> 0");
  detail::require(cn_crossflow >= 0.0, "AnalyticAero::cn_crossflow", cn_crossflow, ">= 0");
  detail::require(ca0 > 0.0, "AnalyticAero::ca0", ca0, "> 0");
}

AeroCoefficients AnalyticAero::eval(double alpha_rad) const {
  const double a = wrap_pi(alpha_rad);
  const double sa = std::sin(a), ca = std::cos(a);
  const double cn_lin = cn_linear * sa * std::fabs(ca);  // sin(2a) / 2 for |a| <= 90 deg
  const double cn_cf = cn_crossflow * sa * std::fabs(sa);
  const double cn = cn_lin + cn_cf;
  const double cax = (ca0 + ca2 * sa * sa) * ca;
  AeroCoefficients c;
  c.cd = cax * ca + cn * sa;
  c.cl = cn * ca - cax * sa;
  c.cm = -(x_linear * cn_lin + x_crossflow * cn_cf);
  return c;
}

void TruthReynolds::validate() const {
  using detail::require;
  switch (kind) {
    case Kind::kTable:
    case Kind::kNone:
      return;
    case Kind::kPower:
      require(std::isfinite(exponent) && std::fabs(exponent) <= 1.0, "TruthReynolds exponent",
              exponent, "|exponent| <= 1");
      require(std::isfinite(re_ref) && re_ref > 0.0, "TruthReynolds re_ref", re_ref, "> 0");
      return;
    case Kind::kCrisis:
      require(std::isfinite(re_crit) && re_crit > 0.0, "TruthReynolds re_crit", re_crit, "> 0");
      require(std::isfinite(drop) && drop >= 0.0 && drop < 1.0, "TruthReynolds drop", drop,
              "0 <= drop < 1");
      require(std::isfinite(width) && width > 0.0, "TruthReynolds width", width, "> 0 (in ln Re)");
      return;
  }
}

AeroCoefficients TruthReynolds::factors(double re) const {
  AeroCoefficients f{1.0, 1.0, 1.0};
  if (kind == Kind::kPower) {
    const double k = std::pow(re / re_ref, exponent);
    f = {k, k, k};
  } else if (kind == Kind::kCrisis) {
    f.cd = 1.0 - drop / (1.0 + std::exp(-std::log(re / re_crit) / width));
  }
  return f;
}

std::string TruthReynolds::to_string() const {
  switch (kind) {
    case Kind::kTable:
      return "table";
    case Kind::kNone:
      return "none";
    case Kind::kPower:
      return "power:" + format_double(exponent) + "," + format_double(re_ref);
    case Kind::kCrisis:
      return "crisis:" + format_double(re_crit) + "," + format_double(drop) + "," +
             format_double(width);
  }
  return "table";
}

TruthReynolds parse_truth_reynolds(const std::string& text) {
  const std::string accepted =
      "need 'table', 'none', 'power:EXPONENT[,RE_REF]' or 'crisis:RE_CRIT,DROP,WIDTH'";
  TruthReynolds r;
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  std::vector<double> v;
  if (colon != std::string::npos) {
    std::stringstream ss(text.substr(colon + 1));
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(x))
        throw InvalidInput("truth Reynolds '" + text + "': '" + item +
                           "' is not a finite number; " + accepted);
      v.push_back(x);
    }
  }
  if (kind == "table" && colon == std::string::npos) {
    r.kind = TruthReynolds::Kind::kTable;
  } else if (kind == "none" && colon == std::string::npos) {
    r.kind = TruthReynolds::Kind::kNone;
  } else if (kind == "power" && (v.size() == 1 || v.size() == 2)) {
    r.kind = TruthReynolds::Kind::kPower;
    r.exponent = v[0];
    if (v.size() == 2) r.re_ref = v[1];
  } else if (kind == "crisis" && v.size() == 3) {
    r.kind = TruthReynolds::Kind::kCrisis;
    r.re_crit = v[0];
    r.drop = v[1];
    r.width = v[2];
  } else {
    throw InvalidInput("truth Reynolds '" + text + "': " + accepted);
  }
  try {
    r.validate();
  } catch (const InvalidInput& e) {
    throw InvalidInput("truth Reynolds '" + text + "': " + e.what());
  }
  return r;
}

AeroCoefficients TruthAero::eval(const AeroTable& table, double alpha_rad, double re) const {
  if (is_table()) return table.eval(alpha_rad, re);
  // An analytic truth, or a table whose own ln(Re) slopes are replaced: no slopes here.
  AeroCoefficients c = analytic ? analytic->eval(alpha_rad) : table.eval(alpha_rad, 0.0);
  const AeroCoefficients f = reynolds.factors(re);
  c.cd *= f.cd;
  c.cl *= f.cl;
  c.cm *= f.cm;
  return c;
}

void SynthOptions::validate() const {
  using detail::require;
  if (releases.empty())
    require(n_throws >= 1 && n_throws <= 999, "SynthOptions::n_throws", n_throws, "1 .. 999");
  else
    require(releases.size() <= 999, "SynthOptions::releases size",
            static_cast<double>(releases.size()), "<= 999");
  ranges.validate();
  for (size_t i = 0; i < releases.size(); ++i) {
    releases[i].validate();
    require(releases[i].x0_m == 0.0, "SynthOptions::releases[" + std::to_string(i) + "].x0_m",
            releases[i].x0_m, "0 (the campaign frame starts at the release)");
  }
  auto nonneg = [](double v, const char* f) {
    detail::require(std::isfinite(v) && v >= 0.0, std::string("SynthOptions::") + f, v, ">= 0");
  };
  auto pos = [](double v, const char* f) {
    detail::require(std::isfinite(v) && v > 0.0, std::string("SynthOptions::") + f, v, "> 0");
  };
  nonneg(release_pos_noise_m, "release_pos_noise_m");
  nonneg(release_phi_noise_deg, "release_phi_noise_deg");
  nonneg(field_pos_noise_m, "field_pos_noise_m");
  nonneg(field_phi_noise_deg, "field_phi_noise_deg");
  nonneg(tape_noise_m, "tape_noise_m");
  pos(release_rate_hz, "release_rate_hz");
  pos(release_duration_s, "release_duration_s");
  pos(field_rate_hz, "field_rate_hz");
  require(release_rate_hz <= 1e5, "SynthOptions::release_rate_hz", release_rate_hz, "<= 100000");
  require(field_rate_hz <= 1e4, "SynthOptions::field_rate_hz", field_rate_hz, "<= 10000");
  require(
      std::isfinite(release_t0_s) && release_t0_s >= 0.0 && release_t0_s < 1.0 / release_rate_hz,
      "SynthOptions::release_t0_s", release_t0_s, "0 <= t0 < 1 / release_rate_hz");
  require(std::isfinite(field_t0_s) && field_t0_s >= 0.0 && field_t0_s < 1.0 / field_rate_hz,
          "SynthOptions::field_t0_s", field_t0_s, "0 <= t0 < 1 / field_rate_hz");
  require(release_duration_s * release_rate_hz >= 7.0, "SynthOptions::release_duration_s",
          release_duration_s, ">= 7 frames of the release camera");
  (void)make_air(temperature_C, pressure_Pa);
  pos(g_mps2, "g_mps2");
  require(tunnel_runs >= 1 && tunnel_runs <= 100, "SynthOptions::tunnel_runs", tunnel_runs,
          "1 .. 100");
  require(!tunnel_speeds_mps.empty(), "SynthOptions::tunnel_speeds_mps size", 0, ">= 1");
  require(tunnel_alphas_deg.size() >= 2, "SynthOptions::tunnel_alphas_deg size",
          static_cast<double>(tunnel_alphas_deg.size()), ">= 2");
  for (size_t i = 0; i < tunnel_speeds_mps.size(); ++i)
    require(std::isfinite(tunnel_speeds_mps[i]) && tunnel_speeds_mps[i] > 0.0,
            "SynthOptions::tunnel_speeds_mps[" + std::to_string(i) + "]", tunnel_speeds_mps[i],
            "> 0");
  for (size_t i = 0; i < tunnel_alphas_deg.size(); ++i)
    require(std::isfinite(tunnel_alphas_deg[i]) && tunnel_alphas_deg[i] >= 0.0 &&
                tunnel_alphas_deg[i] < 89.0 &&
                (i == 0 || tunnel_alphas_deg[i] > tunnel_alphas_deg[i - 1]),
            "SynthOptions::tunnel_alphas_deg[" + std::to_string(i) + "]", tunnel_alphas_deg[i],
            "0 <= alpha < 89, increasing");
  nonneg(tunnel_rel_noise, "tunnel_rel_noise");
  nonneg(tunnel_force_floor_N, "tunnel_force_floor_N");
  nonneg(tunnel_moment_floor_Nm, "tunnel_moment_floor_Nm");
  nonneg(tunnel_offset_force_N, "tunnel_offset_force_N");
  nonneg(tunnel_offset_moment_Nm, "tunnel_offset_moment_Nm");
  nonneg(tunnel_temperature_spread_C, "tunnel_temperature_spread_C");
  nonneg(tunnel_pressure_spread_Pa, "tunnel_pressure_spread_Pa");
  (void)make_air(temperature_C - tunnel_temperature_spread_C,
                 pressure_Pa - tunnel_pressure_spread_Pa);
  (void)make_air(temperature_C + tunnel_temperature_spread_C,
                 pressure_Pa + tunnel_pressure_spread_Pa);
  require(max_redraws >= 0, "SynthOptions::max_redraws", max_redraws, ">= 0");
  if (truth_aero.analytic) truth_aero.analytic->validate();
  truth_aero.reynolds.validate();
  require(std::isfinite(truth_rtol) && truth_rtol >= 1e-13 && truth_rtol < 1e-2,
          "SynthOptions::truth_rtol", truth_rtol, "1e-13 <= rtol < 1e-2");
  require(std::isfinite(field_time_scale) && field_time_scale >= 0.5 && field_time_scale <= 2.0,
          "SynthOptions::field_time_scale", field_time_scale, "0.5 <= scale <= 2");
  require(std::isfinite(field_pos_scale) && field_pos_scale >= 0.5 && field_pos_scale <= 2.0,
          "SynthOptions::field_pos_scale", field_pos_scale, "0.5 <= scale <= 2");
  require(std::isfinite(field_time_offset_s) && std::fabs(field_time_offset_s) < 1.0,
          "SynthOptions::field_time_offset_s", field_time_offset_s, "|offset| < 1 s");
  (void)make_effects(effects);
}

Track synthetic_track(const FlightModel& model, const Environment& env, const Release& release,
                      double rate_hz, double t0_s, double t_end_s, double pos_sd_m,
                      double phi_sd_rad, SynthRng& rng, SimResult* result, const SimOptions& sim) {
  detail::require(std::isfinite(rate_hz) && rate_hz > 0.0, "synthetic_track rate_hz", rate_hz,
                  "> 0");
  detail::require(std::isfinite(t0_s) && t0_s >= 0.0, "synthetic_track t0_s", t0_s, ">= 0");
  detail::require(std::isfinite(t_end_s) && t_end_s >= t0_s, "synthetic_track t_end_s", t_end_s,
                  ">= t0_s");
  SimOptions so = sim;
  so.sample_times_s.clear();
  so.include_landing_sample = false;
  // Frame k at t0 + k / rate; the tolerance keeps a frame at exactly t_end_s.
  const double eps = 1e-9 / rate_hz;
  for (long k = 0;; ++k) {
    const double t = t0_s + static_cast<double>(k) / rate_hz;
    if (t > t_end_s + eps) break;
    so.sample_times_s.push_back(t);
  }
  so.t_max_s = t_end_s * (1.0 + 1e-9) + 1e-6;  // no need to integrate past the last frame
  const SimResult r = simulate(model, env, release, so);
  Track tr;
  tr.source = "synthetic";
  for (int i = 0; i < r.samples.rows(); ++i) {
    tr.t_s.push_back(r.samples(i, kColT));
    tr.x_m.push_back(r.samples(i, kColX) + pos_sd_m * rng.normal());
    tr.y_m.push_back(r.samples(i, kColY) + pos_sd_m * rng.normal());
    tr.phi_rad.push_back(r.samples(i, kColPhi) + phi_sd_rad * rng.normal());
  }
  if (result) *result = r;
  return tr;
}

void apply_field_faults(const SynthOptions& o, Track& tr) {
  if (o.field_time_scale != 1.0 || o.field_time_offset_s != 0.0)
    for (double& t : tr.t_s) t = o.field_time_scale * t + o.field_time_offset_s;
  if (o.field_pos_scale != 1.0) {
    for (double& x : tr.x_m) x *= o.field_pos_scale;
    for (double& y : tr.y_m) y *= o.field_pos_scale;
  }
}

namespace {

/// The truth's coefficients in place of the table's (the first term of the truth model, so
/// the in-flight effects modify the truth's coefficients, as they modify the table's).
class TruthAeroTerm final : public Effect {
 public:
  TruthAeroTerm(TruthAero truth, AeroTable table)
      : truth_(std::move(truth)), table_(std::move(table)) {}
  std::string name() const override { return "truth_aero"; }
  std::vector<std::string> param_names() const override { return {}; }
  std::vector<double> params() const override { return {}; }
  std::vector<double> neutral_params() const override { return {}; }
  std::shared_ptr<const Effect> with_params(const std::vector<double>& p) const override {
    detail::require(p.empty(), "truth_aero parameter count", static_cast<double>(p.size()), "== 0");
    return std::make_shared<TruthAeroTerm>(*this);
  }
  bool depends_on_position() const override { return false; }
  void modify_coefficients(const FlowState& f, AeroCoefficients& c) const override {
    c = truth_.eval(table_, f.alpha_rad, f.re);
  }

 private:
  TruthAero truth_;
  AeroTable table_;
};

}  // namespace

FlightModel synth_truth_model(const SynthOptions& o) {
  FlightModel model;
  model.javelin = o.javelin ? *o.javelin : default_javelin();
  model.javelin.validate();
  model.aero = o.aero ? *o.aero : default_aero_table();
  if (!o.truth_aero.is_table())
    model.effects.push_back(std::make_shared<TruthAeroTerm>(o.truth_aero, model.aero));
  for (const auto& e : make_effects(o.effects)) model.effects.push_back(e);
  return model;
}

namespace {

constexpr std::uint64_t kStreamReleases = 1, kStreamTunnel = 2, kStreamThrowBase = 1000;
constexpr double kFlightHorizon_s = 60.0;  // field camera frames are requested up to this time

std::string wind_tunnel_text(const SynthOptions& o, const AeroTable& aero, const JavelinModel& jav,
                             std::vector<SynthTunnelRun>& runs) {
  SynthRng rng(derive_seed(o.seed, kStreamTunnel));
  std::ostringstream os;
  os << "run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm\n";
  for (int r = 1; r <= o.tunnel_runs; ++r) {
    SynthTunnelRun run;
    run.run = r;
    run.temperature_C = o.temperature_C +
                        rng.uniform(-o.tunnel_temperature_spread_C, o.tunnel_temperature_spread_C);
    run.pressure_Pa =
        o.pressure_Pa + rng.uniform(-o.tunnel_pressure_spread_Pa, o.tunnel_pressure_spread_Pa);
    run.offset_drag_N = o.tunnel_offset_force_N * rng.normal();
    run.offset_lift_N = o.tunnel_offset_force_N * rng.normal();
    run.offset_moment_Nm = o.tunnel_offset_moment_Nm * rng.normal();
    const Air air = make_air(run.temperature_C, run.pressure_Pa);
    for (double U : o.tunnel_speeds_mps)
      for (double a : o.tunnel_alphas_deg) {
        const double q = 0.5 * air.rho_kgm3 * U * U;
        const AeroCoefficients c =
            o.truth_aero.eval(aero, deg_to_rad(a), reynolds(air, U, jav.length_m));
        // Eq. (1) forwards, plus the run's offset and the balance noise.
        const double D = q * jav.area_m2 * c.cd + run.offset_drag_N;
        const double L = q * jav.area_m2 * c.cl + run.offset_lift_N;
        const double M = q * jav.area_m2 * jav.length_m * c.cm + run.offset_moment_Nm;
        const double eD = std::max(o.tunnel_rel_noise * std::fabs(D), o.tunnel_force_floor_N);
        const double eL = std::max(o.tunnel_rel_noise * std::fabs(L), o.tunnel_force_floor_N);
        const double eM = std::max(o.tunnel_rel_noise * std::fabs(M), o.tunnel_moment_floor_Nm);
        const double Dm = D + eD * rng.normal(), Lm = L + eL * rng.normal(),
                     Mm = M + eM * rng.normal();
        os << r << ',' << format_double(run.temperature_C) << ',' << format_double(run.pressure_Pa)
           << ',' << format_double(U) << ',' << format_double(a) << ',' << format_double(Dm) << ','
           << format_double(Lm) << ',' << format_double(Mm) << '\n';
      }
    runs.push_back(run);
  }
  return os.str();
}

std::string throw_name(int id) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "throw_%02d.csv", id);
  return buf;
}

nlohmann::json release_json(const Release& r) {
  nlohmann::json j;
  j["V0_mps"] = r.V0_mps;
  j["theta0_deg"] = rad_to_deg(r.theta0_rad);
  j["phi0_deg"] = rad_to_deg(r.phi0_rad);
  j["alpha0_deg"] = rad_to_deg(r.alpha0_rad());
  j["phidot0_rad_s"] = r.phidot0_rad_s;
  j["y0_m"] = r.y0_m;
  return j;
}

}  // namespace

namespace {

// One throw of the synthetic campaign: a release (drawn, redrawn until the flight is usable, or
// given), its noisy release and field tracks, and its truth. draws: the campaign's release stream.
SynthThrowTruth fly_synthetic_throw(int id, const SynthOptions& o, const FlightModel& model,
                                    const Environment& env, const SimOptions& sim, SynthRng& draws,
                                    Track& rel_track, Track& fld_track) {
  const double sphi_rel = deg_to_rad(o.release_phi_noise_deg),
               sphi_fld = deg_to_rad(o.field_phi_noise_deg);
  SynthThrowTruth tt;
  tt.id = id;
  SimResult flight;
  for (int attempt = 0;; ++attempt) {
    const Release rel = o.releases.empty() ? o.ranges.draw(draws) : o.releases[id - 1];
    SynthRng noise(derive_seed(o.seed, kStreamThrowBase + static_cast<std::uint64_t>(id)));
    fld_track = synthetic_track(model, env, rel, o.field_rate_hz, o.field_t0_s, kFlightHorizon_s,
                                o.field_pos_noise_m, sphi_fld, noise, &flight, sim);
    const bool ok = flight.status == SimStatus::kLanded &&
                    flight.flight_time_s > o.release_duration_s && fld_track.size() >= 5;
    if (ok) {
      rel_track =
          synthetic_track(model, env, rel, o.release_rate_hz, o.release_t0_s, o.release_duration_s,
                          o.release_pos_noise_m, sphi_rel, noise, nullptr, sim);
      apply_field_faults(o, fld_track);
      tt.release = rel;
      tt.tape_m = flight.distance_m + o.tape_noise_m * noise.normal();
      tt.redraws = attempt;
      break;
    }
    if (!o.releases.empty() || attempt >= o.max_redraws)
      throw DataError("synthetic throw " + std::to_string(id), 0,
                      "the release does not give a usable flight (" + flight.brief_report() +
                          "); need a landing after the release window and >= 5 field frames");
  }
  if (!(tt.tape_m > 0.0))
    throw DataError("synthetic throw " + std::to_string(id), 0,
                    "tape distance " + format_double(tt.tape_m) + " m is not positive");
  tt.distance_m = flight.distance_m;
  tt.flight_time_s = flight.flight_time_s;
  tt.apex_m = flight.apex_m;
  tt.n_release_samples = static_cast<int>(rel_track.size());
  tt.n_flight_samples = static_cast<int>(fld_track.size());
  return tt;
}

// README.md of the generated folder.
std::string synth_readme(const SynthOptions& o, int n) {
  return "# Synthetic turbo-jav campaign\n\n"
         "Generated by `jav_sim synth` (turbojav, seed " +
         std::to_string(o.seed) + ", " + std::to_string(n) +
         " throws). Same folder format as `data/campaign/` (see its README):\n"
         "`wind_tunnel.csv`, `throws.csv`, `field_conditions.json`, `tracks/release/throw_NN.csv`\n"
         "(" +
         format_double(o.release_rate_hz) + " frames/s), `tracks/flight/throw_NN.csv` (" +
         format_double(o.field_rate_hz) +
         " frames/s).\n\n"
         "The generating truth is in a separate file (`truth.json` unless moved with `--truth`);\n"
         "no analysis reads it.\n";
}

// truth.json "effects": the generating terms with their parameters.
nlohmann::json truth_effects_json(const SynthOptions& o) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& e : make_effects(o.effects)) {
    nlohmann::json je, jp;
    const auto names = e->param_names();
    const auto vals = e->params();
    for (size_t i = 0; i < names.size(); ++i) jp[names[i]] = vals[i];
    je["effect"] = e->name();
    je["params"] = jp;
    out.push_back(je);
  }
  return out;
}

// truth.json: the options' sections -- air, g, noise, cameras and, only when used (so a
// campaign without them has the same truth file as before), instrument, truth_aero,
// truth_integrator; release_ranges when the releases were drawn.
void truth_options_json(const SynthOptions& o, nlohmann::json& t) {
  t["field_air"] = {{"temperature_C", o.temperature_C}, {"pressure_Pa", o.pressure_Pa}};
  t["g_mps2"] = o.g_mps2;
  t["noise"] = {{"release_pos_m", o.release_pos_noise_m},
                {"release_phi_deg", o.release_phi_noise_deg},
                {"field_pos_m", o.field_pos_noise_m},
                {"field_phi_deg", o.field_phi_noise_deg},
                {"tape_m", o.tape_noise_m},
                {"tunnel_rel", o.tunnel_rel_noise},
                {"tunnel_force_floor_N", o.tunnel_force_floor_N},
                {"tunnel_moment_floor_Nm", o.tunnel_moment_floor_Nm},
                {"tunnel_offset_force_N", o.tunnel_offset_force_N},
                {"tunnel_offset_moment_Nm", o.tunnel_offset_moment_Nm}};
  t["cameras"] = {{"release_rate_hz", o.release_rate_hz},
                  {"release_t0_s", o.release_t0_s},
                  {"release_duration_s", o.release_duration_s},
                  {"field_rate_hz", o.field_rate_hz},
                  {"field_t0_s", o.field_t0_s}};
  if (o.field_time_scale != 1.0 || o.field_pos_scale != 1.0 || o.field_time_offset_s != 0.0)
    t["instrument"] = {{"field_time_scale", o.field_time_scale},
                       {"field_pos_scale", o.field_pos_scale},
                       {"field_time_offset_s", o.field_time_offset_s}};
  if (!o.truth_aero.is_table()) {
    nlohmann::json jt;
    if (o.truth_aero.analytic) {
      const AnalyticAero& an = *o.truth_aero.analytic;
      jt["kind"] = "analytic";
      jt["cn_linear"] = an.cn_linear;
      jt["cn_crossflow"] = an.cn_crossflow;
      jt["ca0"] = an.ca0;
      jt["ca2"] = an.ca2;
      jt["x_linear"] = an.x_linear;
      jt["x_crossflow"] = an.x_crossflow;
    } else {
      jt["kind"] = "table";
    }
    jt["reynolds"] = o.truth_aero.reynolds.to_string();
    t["truth_aero"] = jt;
  }
  if (o.truth_method != Method::kAdams || o.truth_rtol != 1e-9)
    t["truth_integrator"] = {{"method", method_name(o.truth_method)}, {"rtol", o.truth_rtol}};
  if (o.releases.empty())
    t["release_ranges"] = {
        {"V0_mps", {o.ranges.V0_mps_min, o.ranges.V0_mps_max}},
        {"theta0_deg", {o.ranges.theta0_deg_min, o.ranges.theta0_deg_max}},
        {"alpha0_deg", {o.ranges.alpha0_deg_min, o.ranges.alpha0_deg_max}},
        {"phidot0_rad_s", {o.ranges.phidot0_rad_s_min, o.ranges.phidot0_rad_s_max}},
        {"y0_m", {o.ranges.y0_m_min, o.ranges.y0_m_max}}};
}

// truth.json "aero_table": the model's table (with its Re slopes when it has them).
nlohmann::json truth_aero_table_json(const SynthOptions& o, const FlightModel& model) {
  const AeroTableData& ad = model.aero.data();
  nlohmann::json ja;
  ja["source"] =
      o.aero_source.empty() ? (o.aero ? "in memory" : "default_aero_table()") : o.aero_source;
  ja["alpha_deg"] = ad.alpha_deg;
  ja["Cd"] = ad.cd;
  ja["Cl"] = ad.cl;
  ja["Cm"] = ad.cm;
  if (model.aero.has_reynolds()) {
    ja["dCd_dlnRe"] = ad.dcd_dlnre;
    ja["dCl_dlnRe"] = ad.dcl_dlnre;
    ja["dCm_dlnRe"] = ad.dcm_dlnre;
    ja["Re_ref"] = ad.re_ref;
  }
  return ja;
}

// truth.json "tunnel_runs" and "throws": what was generated, run by run and throw by throw.
void truth_generated_json(const SynthCampaign& out, nlohmann::json& t) {
  t["tunnel_runs"] = nlohmann::json::array();
  for (const auto& r : out.tunnel_runs)
    t["tunnel_runs"].push_back({{"run", r.run},
                                {"temperature_C", r.temperature_C},
                                {"pressure_Pa", r.pressure_Pa},
                                {"offset_drag_N", r.offset_drag_N},
                                {"offset_lift_N", r.offset_lift_N},
                                {"offset_moment_Nm", r.offset_moment_Nm}});
  t["throws"] = nlohmann::json::array();
  for (const auto& tt : out.throws) {
    nlohmann::json j = release_json(tt.release);
    j["throw_id"] = tt.id;
    j["distance_m"] = tt.distance_m;
    j["landing_distance_m"] = tt.tape_m;
    j["flight_time_s"] = tt.flight_time_s;
    j["apex_m"] = tt.apex_m;
    j["n_release_samples"] = tt.n_release_samples;
    j["n_flight_samples"] = tt.n_flight_samples;
    j["redraws"] = tt.redraws;
    t["throws"].push_back(j);
  }
}

// truth.json: the generating options, model, tunnel runs and per-throw truth (no analysis
// reads it).
nlohmann::json synth_truth_json(const SynthOptions& o, const FlightModel& model,
                                const SynthCampaign& out, int n) {
  nlohmann::json t;
  t["generator"] = "jav_sim synth (turbojav)";
  t["seed"] = o.seed;
  t["n_throws"] = n;
  t["effects"] = truth_effects_json(o);
  truth_options_json(o, t);
  t["aero_table"] = truth_aero_table_json(o, model);
  const JavelinModel& jv = model.javelin;
  t["javelin"] = {{"length_m", jv.length_m},
                  {"mass_kg", jv.mass_kg},
                  {"diameter_m", jv.diameter_m},
                  {"area_m2", jv.area_m2},
                  {"com_from_tip_m", jv.com_from_tip_m},
                  {"inertia_kgm2", jv.inertia_kgm2}};
  truth_generated_json(out, t);
  return t;
}

}  // namespace

SynthCampaign generate_synthetic_campaign(const SynthOptions& o) {
  o.validate();
  const FlightModel model = synth_truth_model(o);
  SimOptions sim;
  sim.method = o.truth_method;
  sim.rtol = sim.atol = o.truth_rtol;
  Environment env;
  env.air = make_air(o.temperature_C, o.pressure_Pa);
  env.g_mps2 = o.g_mps2;

  SynthCampaign out;
  out.files["wind_tunnel.csv"] = wind_tunnel_text(o, model.aero, model.javelin, out.tunnel_runs);

  const int n = o.releases.empty() ? o.n_throws : static_cast<int>(o.releases.size());
  SynthRng draws(derive_seed(o.seed, kStreamReleases));
  std::ostringstream throws_csv;
  throws_csv << "throw_id,landing_distance_m\n";
  for (int id = 1; id <= n; ++id) {
    Track rel_track, fld_track;
    const SynthThrowTruth tt =
        fly_synthetic_throw(id, o, model, env, sim, draws, rel_track, fld_track);
    out.files["tracks/release/" + throw_name(id)] = track_csv(rel_track);
    out.files["tracks/flight/" + throw_name(id)] = track_csv(fld_track);
    throws_csv << id << ',' << format_double(tt.tape_m) << '\n';
    out.throws.push_back(tt);
  }
  out.files["throws.csv"] = throws_csv.str();
  {
    nlohmann::json fc;
    fc["temperature_C"] = o.temperature_C;
    fc["pressure_Pa"] = o.pressure_Pa;
    out.files["field_conditions.json"] = fc.dump(1) + "\n";
  }
  out.files["README.md"] = synth_readme(o, n);
  out.truth_json = synth_truth_json(o, model, out, n).dump(1) + "\n";
  return out;
}

SynthCampaign make_synthetic_campaign(const SynthOptions& o, const std::string& out_dir,
                                      bool overwrite) {
  detail::require(!out_dir.empty(), "make_synthetic_campaign out_dir (length)", 0, "a folder name");
  SynthCampaign c = generate_synthetic_campaign(o);
  std::error_code ec;
  const fs::path dir = fs::path(out_dir).lexically_normal();
  const fs::path target = dir.filename().empty() ? dir.parent_path() : dir;
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec))
      throw DataError(target.string(), 0, "exists and is not a folder");
    if (!fs::is_empty(target, ec) && !overwrite)
      throw DataError(target.string(), 0,
                      "folder exists and is not empty (use --force to replace it)");
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  const std::string tag = std::to_string(::getpid());
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp-" + tag);
  fs::remove_all(tmp, ec);
  try {
    fs::create_directories(tmp / "tracks" / "release");
    fs::create_directories(tmp / "tracks" / "flight");
    for (const auto& [rel, content] : c.files) write_file_atomic((tmp / rel).string(), content);
    if (o.truth_path.empty()) write_file_atomic((tmp / "truth.json").string(), c.truth_json);
    if (fs::exists(target, ec)) {
      const fs::path old = parent / ("." + target.filename().string() + ".old-" + tag);
      fs::rename(target, old);
      fs::rename(tmp, target);
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, target);
    }
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    throw DataError(target.string(), 0,
                    std::string("cannot write the campaign folder: ") + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  if (!o.truth_path.empty()) write_file_atomic(o.truth_path, c.truth_json);
  return c;
}

}  // namespace turbojav
