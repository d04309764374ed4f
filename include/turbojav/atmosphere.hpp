#pragma once
/// @file atmosphere.hpp
/// @brief Air density (ideal gas) and dynamic viscosity (Sutherland) from temperature and pressure.
#include <cmath>

#include "turbojav/errors.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

/// Still air state used by the aerodynamics.
struct Air {
  double temperature_C = 20.0;    ///< air temperature [C]
  double pressure_Pa = 101325.0;  ///< static pressure [Pa]
  double rho_kgm3 = 0.0;          ///< density [kg/m^3], derived
  double mu_Pas = 0.0;            ///< dynamic viscosity [Pa s], derived
};

/// @brief rho = p / (R T), mu = mu0 (T/T0)^{3/2} (T0 + S) / (T + S).
/// @param temperature_C air temperature [C], > -273.15
/// @param pressure_Pa static pressure [Pa], > 0
/// @throws InvalidInput on non-physical input
inline Air make_air(double temperature_C = 20.0, double pressure_Pa = 101325.0) {
  detail::require(std::isfinite(temperature_C) && temperature_C > -100.0 && temperature_C < 100.0,
                  "temperature_C", temperature_C, "-100 < temperature_C < 100");
  detail::require(std::isfinite(pressure_Pa) && pressure_Pa > 1000.0 && pressure_Pa < 2.0e5,
                  "pressure_Pa", pressure_Pa, "1000 < pressure_Pa < 200000");
  const double T_K = temperature_C + kCelsiusToKelvin;
  Air a;
  a.temperature_C = temperature_C;
  a.pressure_Pa = pressure_Pa;
  a.rho_kgm3 = pressure_Pa / (kGasConstantAir * T_K);
  a.mu_Pas = kSutherlandMu0_Pas * std::pow(T_K / kSutherlandT0_K, 1.5) *
             (kSutherlandT0_K + kSutherlandS_K) / (T_K + kSutherlandS_K);
  return a;
}

/// Reynolds number Re = rho V l / mu.
inline double reynolds(const Air& air, double speed_mps, double length_m) {
  return air.rho_kgm3 * speed_mps * length_m / air.mu_Pas;
}

}  // namespace turbojav
