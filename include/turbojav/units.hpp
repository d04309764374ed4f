#pragma once
/// @file units.hpp
/// @brief Physical constants, angle conversions and the unit-suffix glossary.
///
/// Suffixes used throughout the API: _m metres, _s seconds, _mps m/s, _rad radians,
/// _rad_s rad/s, _deg degrees, _kg kilograms, _kgm2 kg m^2, _px pixels, _hz hertz,
/// _Pa pascal, _C degrees Celsius, _K kelvin. Inside the engine everything is SI and radians;
/// degrees appear only at I/O edges.
#include <cmath>

namespace turbojav {

inline constexpr double kPi = 3.14159265358979323846;
/// Standard gravity [m/s^2] (firm: results must match other implementations to the mm).
inline constexpr double kStandardGravity_mps2 = 9.80665;
/// Specific gas constant of dry air [J/(kg K)].
inline constexpr double kGasConstantAir = 287.05;
/// Sutherland's law: reference viscosity [Pa s] at kSutherlandT0_K, and Sutherland constant [K].
inline constexpr double kSutherlandMu0_Pas = 1.716e-5;
inline constexpr double kSutherlandT0_K = 273.15;
inline constexpr double kSutherlandS_K = 110.4;
inline constexpr double kCelsiusToKelvin = 273.15;

constexpr double deg_to_rad(double deg) { return deg * (kPi / 180.0); }
constexpr double rad_to_deg(double rad) { return rad * (180.0 / kPi); }

/// Wrap an angle to (-pi, pi].
inline double wrap_pi(double a_rad) {
  double w = std::remainder(a_rad, 2.0 * kPi);  // in [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

}  // namespace turbojav
