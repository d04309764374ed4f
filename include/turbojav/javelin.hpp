#pragma once
/// @file javelin.hpp
/// @brief JavelinModel: the immutable mass, geometry and inertia of the implement (Table 1).
#include <cmath>
#include <string>

#include "turbojav/errors.hpp"

namespace turbojav {

/// Mass and geometry of a turbo-jav. Defaults are Table 1 of the paper.
struct JavelinModel {
  double length_m = 0.696;        ///< overall length l, also the reference length [m]
  double mass_kg = 0.307;         ///< mass m [kg]
  double diameter_m = 0.0372;     ///< body diameter d [m]
  double area_m2 = 1.09e-3;       ///< reference cross-section S [m^2]
  double com_from_tip_m = 0.376;  ///< centre of mass measured from the tip along the axis [m]
  double inertia_kgm2 = 1.34e-2;  ///< pitch moment of inertia about the centre of mass [kg m^2]

  /// Lateral reference area of the damping term, S' = d l [m^2] (paper eq. 6).
  double side_area_m2() const { return diameter_m * length_m; }

  /// @throws InvalidInput naming the first field that is non-finite or out of range.
  void validate() const {
    auto pos = [](double v, const char* f) {
      detail::require(std::isfinite(v) && v > 0.0, std::string("JavelinModel::") + f, v, "> 0");
    };
    pos(length_m, "length_m");
    pos(mass_kg, "mass_kg");
    pos(diameter_m, "diameter_m");
    pos(area_m2, "area_m2");
    pos(inertia_kgm2, "inertia_kgm2");
    detail::require(
        std::isfinite(com_from_tip_m) && com_from_tip_m > 0.0 && com_from_tip_m < length_m,
        "JavelinModel::com_from_tip_m", com_from_tip_m, "0 < com_from_tip_m < length_m");
  }
};

}  // namespace turbojav
