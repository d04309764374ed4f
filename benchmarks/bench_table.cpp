// turbojav_bench_table: the engine's numbers of the README performance table, as one JSON
// object on stdout (benchmarks/run.sh and compare_scipy.py read it).
//
//   turbojav_bench_table [--quick] [--no-map] [--data DIR]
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

#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const char* method_name(Method m) {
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

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, map = true;
  std::string data = TURBOJAV_BENCH_DATA_DIR;
  // --profile adams|dopri5 RTOL N: only N Fig. 3 trajectories (for callgrind / perf).
  std::string prof_method;
  double prof_tol = 1e-9;
  int prof_n = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--profile") && i + 3 < argc) {
      prof_method = argv[++i];
      prof_tol = std::atof(argv[++i]);
      prof_n = std::atoi(argv[++i]);
    }
    else if (!std::strcmp(argv[i], "--no-map")) map = false;
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else {
      std::cerr << "usage: turbojav_bench_table [--quick] [--no-map] [--data DIR]\n";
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
    nlohmann::json out;
    out["release"] = {{"V0_mps", 14.4}, {"theta0_deg", 37.2}, {"alpha0_deg", 13.8},
                      {"phidot0_rad_s", -5.35}, {"y0_m", 2.21}, {"k", 0.9}};

    SimOptions ref;
    ref.rtol = ref.atol = 1e-12;
    Simulator sim;
    const SimResult r_ref = sim.run(m, env, rel, ref);
    out["reference"] = {{"method", "cvode_adams"}, {"rtol", 1e-12}, {"distance_m", r_ref.distance_m},
                        {"flight_time_s", r_ref.flight_time_s}, {"n_rhs", r_ref.n_rhs}};
    {
      SimOptions d = ref;
      d.method = Method::kDopri5;
      const SimResult r = sim.run(m, env, rel, d);
      out["reference_check"] = {{"method", "dopri5"}, {"rtol", 1e-12}, {"distance_m", r.distance_m},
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
        const int reps = quick ? 20 : std::max(20, static_cast<int>(0.05 / std::max(1e-6, 2e-7 * r.n_rhs)));
        auto [med, mn] = time_per_call([&] { (void)sim.run(m, env, rel, o); }, reps, quick ? 5 : 15);
        rows.push_back({{"method", method_name(meth)}, {"rtol", tol}, {"median_s", med}, {"min_s", mn},
                        {"n_steps", r.n_steps}, {"n_rhs", r.n_rhs}, {"distance_m", r.distance_m},
                        {"distance_error_m", r.distance_m - r_ref.distance_m}});
      }
    }
    out["trajectory"] = rows;

    if (map) {
      // Fig. 4 map, the jav_sim map defaults (k = 0.9, rtol = atol = 1e-7 CVODE Adams).
      const int grid = quick ? 21 : 81;
      std::vector<nlohmann::json> mrows;
      for (Method meth : {Method::kAdams, Method::kDopri5}) {
        for (int threads : {1, 2}) {
          MapOptions mo;
          mo.grid = grid;
          mo.n_threads = threads;
          mo.sim.method = meth;
          if (meth == Method::kDopri5) mo.sim.rtol = mo.sim.atol = 1e-8;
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
            const Release rr = Release::from_degrees(16.0, 40.0, dm.alpha0_deg[i], dm.phidot0_rad_s[j], 2.0);
            nrhs += sim.run(m, env, rr, mo.sim).n_rhs;
            ++npts;
          }
          const double t = median(times);
          mrows.push_back({{"method", method_name(meth)}, {"rtol", mo.sim.rtol}, {"threads", threads},
                           {"grid", grid}, {"trajectories", n}, {"median_s", t},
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
