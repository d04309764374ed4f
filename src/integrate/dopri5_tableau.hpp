#pragma once
// The DOPRI5 coefficients, its 4th-order continuous extension and the constants of its PI
// step-size control (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5 and II.6). Private to
// turbojav_sim; shared by the flight stepper (dopri5_stepper.cpp) and the variational
// integrator of the fit's Jacobians (variational_dopri5.cpp), so both take the same steps.
#include <limits>

namespace turbojav::detail::dopri5 {

constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                 d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                 d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
// Step-size control of DOPRI5: safety 0.9, factor limits [0.2, 10], PI with beta = 0.04.
constexpr double kSafe = 0.9, kFacMin = 0.2, kFacMax = 10.0, kBeta = 0.04;
constexpr double kExpo = 0.2 - kBeta * 0.75;
constexpr int kMaxNonFinite = 30;  // consecutive step cuts on a non-finite derivative
constexpr double kEps = std::numeric_limits<double>::epsilon();

}  // namespace turbojav::detail::dopri5
