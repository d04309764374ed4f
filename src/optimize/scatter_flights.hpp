#pragma once
// Flights of scattered releases on worker threads, shared by dispersion() and the robust aim:
// per worker a Simulator and a copy of the model whose last effect is the drawn wind.
#include <array>
#include <memory>
#include <vector>

#include "turbojav/dispersion.hpp"

namespace turbojav::detail {

/// One draw: V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m], wind [m/s].
using ScatterDraw = std::array<double, kNumScatterInputs>;

class ScatterFlights {
 public:
  /// @throws InvalidInput for bad sim options or n_threads < 1
  ScatterFlights(const FlightModel& model, const Environment& env, const ReleaseScatter& scatter,
                 const SimOptions& sim, int n_threads);
  ~ScatterFlights();
  ScatterFlights(const ScatterFlights&) = delete;
  ScatterFlights& operator=(const ScatterFlights&) = delete;
  /// The draw of the standard normal z about aim: release = aim + L z[0..4], wind = mean + sd z[5].
  ScatterDraw draw(const std::array<double, 5>& aim,
                   const std::array<double, kNumScatterInputs>& z) const;
  /// Whether input k moves with its z (a non-zero column of L, or wind_sd > 0).
  bool active(int k) const;
  /// Fly every draw (results by index: independent of the thread count). beyond_s may be null.
  void fly(const std::vector<ScatterDraw>& draws, std::vector<double>& distance_m,
           std::vector<double>* beyond_s);
  long n_flights() const { return n_flights_; }

 private:
  struct Worker;
  const Environment& env_;
  ReleaseScatter scatter_;
  Eigen::Matrix<double, 5, 5> L_;
  SimOptions sim_;
  bool wind_effect_ = false;
  std::vector<std::unique_ptr<Worker>> workers_;
  long n_flights_ = 0;
};

}  // namespace turbojav::detail
