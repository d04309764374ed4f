#pragma once
/// @file state.hpp
/// @brief The pitch-plane state and the frame and sign conventions, stated once.
///
/// World frame W: x horizontal, downrange in the throwing direction [m]; y vertical up [m],
/// ground at y = 0. The body moves in the x-y plane.
///   phi    attitude of the body axis above the horizontal [rad], positive nose-up
///   theta  flight-path angle atan2(Vy, Vx) of the (air-relative) velocity [rad]
///   alpha  angle of attack phi - theta, wrapped to (-pi, pi] [rad]
/// Lift is perpendicular to the air-relative velocity, positive toward the side the nose is
/// pitched to; the pitching moment is about the centre of mass, positive nose-up.
/// In images the pixel row v_px points down.
#include <Eigen/Core>

namespace turbojav {

/// State (x, y, Vx, Vy, phi, phidot) in SI units and radians.
using State = Eigen::Matrix<double, 6, 1>;

/// Index of each state component.
enum StateIndex : int { kX = 0, kY = 1, kVx = 2, kVy = 3, kPhi = 4, kPhidot = 5 };

}  // namespace turbojav
