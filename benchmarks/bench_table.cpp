// turbojav_bench_table: the engine's numbers of the README performance table, as one JSON
// object on stdout (benchmarks/run.sh and compare_scipy.py read it).
//
//   turbojav_bench_table [--quick] [--no-map] [--data DIR]
//   turbojav_bench_table --map-accuracy     (the sweep integrator's error over Fig. 4 maps)
//
// One trajectory (Fig. 3 release, k = 0.9, bundled aero table with its Re slopes): median wall
// time, steps, RHS evaluations and distance error against a CVODE rtol = atol = 1e-12 reference
// for each method and rtol; the cost of one RHS evaluation; the Fig. 4 map (81 x 81 at theta0
// 40 deg, V0 16 m/s, y0 2 m) on 1 and 2 threads.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/stats.hpp"
#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
using turbojav::detail::median;  // src/common/stats.hpp

const char* bench_name(Method m) {
  return m == Method::kDopri5 ? "dopri5" : (m == Method::kBDF ? "cvode_bdf" : "cvode_adams");
}

// Median seconds per call of fn over `batches` batches of `reps` calls, and the minimum.
template <class F>
std::pair<double, double> time_per_call(F&& fn, int reps, int batches) {
  std::vector<double> v;
  for (int b = 0; b < batches; ++b) {
    const auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) fn();
    v.push_back(seconds_since(t0) / reps);
  }
  return {median(v), *std::min_element(v.begin(), v.end())};
}

// Largest distance error of each candidate sweep integrator over the Fig. 4 maps
// (alpha0 -20..20 deg x phidot0 -10..10 rad/s, theta0 30/40/50 deg, V0 12/16/20 m/s, y0 2 m)
// against Dopri5 at 1e-12 (itself checked against CVODE at 1e-12 on every 10th point), and the
// time per trajectory of each.
nlohmann::json map_accuracy_json(const FlightModel& m, const Environment& env, int grid) {
  struct Candidate {
    Method method;
    double rtol;
    double max_err = 0, sum_err = 0, seconds = 0;
    long n = 0, rhs = 0;
  };
  std::vector<Candidate> cands = {{Method::kAdams, 1e-7},
                                  {Method::kAdams, 1e-9},
                                  {Method::kDopri5, 1e-8},
                                  {Method::kDopri5, 1e-9},
                                  {Method::kDopri5, 1e-10}};
  Simulator sim;
  SimOptions ref, check;
  ref.rtol = ref.atol = 1e-12;
  ref.method = Method::kDopri5;
  check.rtol = check.atol = 1e-12;
  double ref_vs_cvode = 0.0;
  long k = 0;
  for (double V0 : {12.0, 16.0, 20.0})
    for (double th : {30.0, 40.0, 50.0})
      for (int i = 0; i < grid; ++i)
        for (int j = 0; j < grid; ++j, ++k) {
          const double a = -20.0 + 40.0 * i / (grid - 1), q = -10.0 + 20.0 * j / (grid - 1);
          const Release r = Release::from_degrees(V0, th, a, q, 2.0);
          const double d_ref = sim.run(m, env, r, ref).distance_m;
          if (k % 10 == 0)
            ref_vs_cvode =
                std::max(ref_vs_cvode, std::fabs(sim.run(m, env, r, check).distance_m - d_ref));
          for (auto& c : cands) {
            SimOptions o;
            o.rtol = o.atol = c.rtol;
            o.method = c.method;
            const auto t0 = Clock::now();
            const SimResult s = sim.run(m, env, r, o);
            c.seconds += seconds_since(t0);
            const double e = std::fabs(s.distance_m - d_ref);
            c.max_err = std::max(c.max_err, e);
            c.sum_err += e;
            c.rhs += s.n_rhs;
            ++c.n;
          }
        }
  nlohmann::json out;
  out["grid"] = grid;
  out["trajectories"] = k;
  out["reference"] = {
      {"method", "dopri5"}, {"rtol", 1e-12}, {"max_diff_to_cvode_1e-12_m", ref_vs_cvode}};
  std::vector<nlohmann::json> rows;
  for (auto& c : cands)
    rows.push_back({{"method", bench_name(c.method)},
                    {"rtol", c.rtol},
                    {"max_error_m", c.max_err},
                    {"mean_error_m", c.sum_err / c.n},
                    {"mean_time_s", c.seconds / c.n},
                    {"rhs_per_trajectory", static_cast<double>(c.rhs) / c.n}});
  out["candidates"] = rows;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, map = true;
  std::string data = TURBOJAV_BENCH_DATA_DIR;
  // --profile adams|dopri5 RTOL N: only N Fig. 3 trajectories (for callgrind / perf).
  std::string prof_method;
  double prof_tol = 1e-9;
  int prof_n = 0;
  bool map_accuracy = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--map-accuracy"))
      map_accuracy = true;
    else if (!std::strcmp(argv[i], "--profile") && i + 3 < argc) {
      prof_method = argv[++i];
      prof_tol = std::atof(argv[++i]);
      prof_n = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--no-map"))
      map = false;
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc)
      data = argv[++i];
    else {
      std::cerr
          << "usage: turbojav_bench_table [--quick] [--no-map] [--map-accuracy] [--data DIR]\n";
      return 2;
    }
  }
  try {
    FlightModel m;
    m.aero = read_aero_csv(data + "/aero_coefficients.csv");
    m.javelin = read_javelin_json(data + "/javelin.json");
    m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
    const Environment env;
    const Release rel = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
    if (prof_n > 0) {
      SimOptions o;
      o.rtol = o.atol = prof_tol;
      o.method = prof_method == "dopri5" ? Method::kDopri5 : Method::kAdams;
      Simulator sim;
      SimResult r;
      for (int i = 0; i < prof_n; ++i) r = sim.run(m, env, rel, o);
      std::printf("{\"distance_m\": %.17g, \"n_rhs\": %ld, \"n_steps\": %ld}\n", r.distance_m,
                  r.n_rhs, r.n_steps);
      return 0;
    }
    if (map_accuracy) {
      std::cout << map_accuracy_json(m, env, quick ? 11 : 41).dump(1) << "\n";
      return 0;
    }
    nlohmann::json out;
    out["release"] = {{"V0_mps", 14.4},         {"theta0_deg", 37.2}, {"alpha0_deg", 13.8},
                      {"phidot0_rad_s", -5.35}, {"y0_m", 2.21},       {"k", 0.9}};

    SimOptions ref;
    ref.rtol = ref.atol = 1e-12;
    Simulator sim;
    const SimResult r_ref = sim.run(m, env, rel, ref);
    out["reference"] = {{"method", "cvode_adams"},
                        {"rtol", 1e-12},
                        {"distance_m", r_ref.distance_m},
                        {"flight_time_s", r_ref.flight_time_s},
                        {"n_rhs", r_ref.n_rhs}};
    {
      SimOptions d = ref;
      d.method = Method::kDopri5;
      const SimResult r = sim.run(m, env, rel, d);
      out["reference_check"] = {{"method", "dopri5"},
                                {"rtol", 1e-12},
                                {"distance_m", r.distance_m},
                                {"diff_m", r.distance_m - r_ref.distance_m}};
    }

    // RHS cost on the states of the reference trajectory (100 Hz samples).
    {
      SimOptions o;
      o.rate_hz = 100.0;
      const SimResult s = sim.run(m, env, rel, o);
      std::vector<State> states;
      for (Eigen::Index i = 0; i < s.samples.rows(); ++i) {
        State q;
        for (int k = 0; k < 6; ++k) q[k] = s.samples(i, 1 + k);
        states.push_back(q);
      }
      double sink = 0.0;
      const int n = static_cast<int>(states.size());
      auto [med, mn] = time_per_call(
          [&] {
            for (int i = 0; i < n; ++i) sink += state_derivative(m, env, 0.0, states[i])[kPhidot];
          },
          quick ? 200 : 2000, 15);
      out["rhs_cost_s"] = med / n;
      out["rhs_cost_min_s"] = mn / n;
      if (sink == 12345.0) std::cerr << "";
    }

    std::vector<nlohmann::json> rows;
    const std::vector<double> tols = {1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
    for (Method meth : {Method::kAdams, Method::kDopri5}) {
      for (double tol : tols) {
        SimOptions o;
        o.rtol = o.atol = tol;
        o.method = meth;
        const SimResult r = sim.run(m, env, rel, o);
        const int reps =
            quick ? 20 : std::max(20, static_cast<int>(0.05 / std::max(1e-6, 2e-7 * r.n_rhs)));
        auto [med, mn] =
            time_per_call([&] { (void)sim.run(m, env, rel, o); }, reps, quick ? 5 : 15);
        rows.push_back({{"method", bench_name(meth)},
                        {"rtol", tol},
                        {"median_s", med},
                        {"min_s", mn},
                        {"n_steps", r.n_steps},
                        {"n_rhs", r.n_rhs},
                        {"distance_m", r.distance_m},
                        {"distance_error_m", r.distance_m - r_ref.distance_m}});
      }
    }
    out["trajectory"] = rows;

    if (map) {
      // Fig. 4 map (k = 0.9) with the jav_sim map default and CVODE.
      const int grid = quick ? 21 : 81;
      std::vector<nlohmann::json> mrows;
      for (Method meth : {Method::kAdams, Method::kDopri5}) {
        for (int threads : {1, 2}) {
          MapOptions mo;
          mo.grid = grid;
          mo.n_threads = threads;
          mo.sim.method = meth;
          // the sweep default (Dopri5 1e-9) against CVODE at the map's earlier default 1e-7
          mo.sim.rtol = mo.sim.atol = meth == Method::kDopri5 ? 1e-9 : 1e-7;
          std::vector<double> times;
          DistanceMap dm;
          for (int rep = 0; rep < (quick ? 1 : 3); ++rep) {
            const auto t0 = Clock::now();
            dm = distance_map(m, env, 16.0, 2.0, {40.0}, mo);
            times.push_back(seconds_since(t0));
          }
          // RHS evaluations per trajectory: every 7th point of the grid.
          long nrhs = 0, npts = 0;
          const int n = grid * grid;
          for (int k = 0; k < n; k += 7) {
            const int i = k / grid, j = k % grid;
            const Release rr =
                Release::from_degrees(16.0, 40.0, dm.alpha0_deg[i], dm.phidot0_rad_s[j], 2.0);
            nrhs += sim.run(m, env, rr, mo.sim).n_rhs;
            ++npts;
          }
          const double t = median(times);
          mrows.push_back({{"method", bench_name(meth)},
                           {"rtol", mo.sim.rtol},
                           {"threads", threads},
                           {"grid", grid},
                           {"trajectories", n},
                           {"median_s", t},
                           {"trajectories_per_s_per_core", n / t / threads},
                           {"rhs_per_trajectory", static_cast<double>(nrhs) / npts}});
        }
      }
      out["map"] = mrows;
    }
    std::cout << out.dump(1) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
