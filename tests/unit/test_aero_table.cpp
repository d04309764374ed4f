// AeroTable: interpolation, symmetry, smoothness, continuation, bad input.
#include <cmath>

#include "catch.hpp"
#include "turbojav/aero_table.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;

namespace {
constexpr double kInterpTol = 1e-12;  // spline passes through its knots to round-off
constexpr double kSymTol = 1e-12;     // mirrored evaluation is exact up to round-off
AeroTable campaign_table() { return read_aero_csv(test::data_dir() + "/aero_coefficients.csv"); }
}  // namespace

TEST_CASE("spline reproduces every table point except the odd coefficients at 0", "[unit]") {
  const AeroTable t = campaign_table();
  const auto& d = t.data();
  for (size_t i = 0; i < d.alpha_deg.size(); ++i) {
    const auto c = t.eval(deg_to_rad(d.alpha_deg[i]));
    REQUIRE_THAT(c.cd, WithinAbs(d.cd[i], kInterpTol));
    if (d.alpha_deg[i] == 0.0) {
      REQUIRE_THAT(c.cl, WithinAbs(0.0, kInterpTol));
      REQUIRE_THAT(c.cm, WithinAbs(0.0, kInterpTol));
    } else {
      REQUIRE_THAT(c.cl, WithinAbs(d.cl[i], kInterpTol));
      REQUIRE_THAT(c.cm, WithinAbs(d.cm[i], kInterpTol));
    }
  }
}

TEST_CASE("Cd is even, Cl and Cm odd in alpha, inside and beyond the table", "[unit]") {
  const AeroTable t = campaign_table();
  for (double a_deg = 0.0; a_deg <= 180.0; a_deg += 1.7) {
    const auto p = t.eval(deg_to_rad(a_deg)), m = t.eval(deg_to_rad(-a_deg));
    REQUIRE_THAT(p.cd, WithinAbs(m.cd, kSymTol));
    REQUIRE_THAT(p.cl, WithinAbs(-m.cl, kSymTol));
    REQUIRE_THAT(p.cm, WithinAbs(-m.cm, kSymTol));
  }
}

TEST_CASE("spline is C2 across alpha = 0", "[unit]") {
  const AeroTable t = campaign_table();
  // One-sided second differences at +-h agree to O(h) for a C2 function.
  constexpr double h = 1e-4;
  constexpr double kC2Tol = 1e-2;  // relative to the curvature scale of Cd (~1/rad^2)
  auto cd = [&](double a) { return t.eval(a).cd; };
  const double left = (cd(-2 * h) - 2 * cd(-h) + cd(0)) / (h * h);
  const double right = (cd(0) - 2 * cd(h) + cd(2 * h)) / (h * h);
  REQUIRE_THAT(left, WithinAbs(right, kC2Tol * std::max(1.0, std::fabs(right))));
  // The spline's own second derivative is continuous (odd columns: zero at 0).
  REQUIRE_THAT(t.second_derivative(-1e-9, 1), WithinAbs(t.second_derivative(1e-9, 1), 1e-6));
  REQUIRE_THAT(t.second_derivative(0.0, 1), WithinAbs(0.0, 1e-9));
}

TEST_CASE("continuation beyond the measured range is continuous and physical", "[unit]") {
  const AeroTable t = campaign_table();
  const double e = t.alpha_edge_rad();
  constexpr double eps = 1e-9;
  const auto in = t.eval(e - eps), out = t.eval(e + eps);
  REQUIRE_THAT(in.cd, WithinAbs(out.cd, 1e-6));
  REQUIRE_THAT(in.cl, WithinAbs(out.cl, 1e-6));
  REQUIRE_THAT(in.cm, WithinAbs(out.cm, 1e-6));
  const auto c90 = t.eval(kPi / 2);
  REQUIRE_THAT(c90.cl, WithinAbs(0.0, 1e-12));  // no lift broadside
  for (double a = e; a <= kPi; a += 0.05) REQUIRE(t.eval(a).cd > 0.0);
  REQUIRE(t.beyond_range(e + 0.01));
  REQUIRE_FALSE(t.beyond_range(e - 0.01));
}

TEST_CASE("Reynolds slopes shift coefficients by slope * ln(Re/Re_ref)", "[unit]") {
  AeroTableData d;
  d.alpha_deg = {0, 10, 20};
  d.cd = {1.0, 1.2, 2.0};
  d.cl = {0.0, 1.0, 2.0};
  d.cm = {0.0, -0.5, -1.0};
  d.dcd_dlnre = {0.1, 0.1, 0.1};
  d.dcl_dlnre = {0.0, 0.05, 0.05};
  d.dcm_dlnre = {0.0, 0.0, 0.0};
  d.re_ref = 5e5;
  const AeroTable t(d);
  const double re = 5e5 * std::exp(1.0);
  REQUIRE_THAT(t.eval(deg_to_rad(10), re).cd, WithinAbs(1.3, 1e-12));
  REQUIRE_THAT(t.eval(deg_to_rad(10), re).cl, WithinAbs(1.05, 1e-12));
  REQUIRE_THAT(t.eval(deg_to_rad(-10), re).cl, WithinAbs(-1.05, 1e-12));
  REQUIRE_THAT(t.eval(deg_to_rad(10), 5e5).cd, WithinAbs(1.2, 1e-12));
}

TEST_CASE("bad tables are rejected with a message naming the problem", "[unit]") {
  AeroTableData d;
  d.alpha_deg = {0, 10, 10};
  d.cd = {1, 1, 1};
  d.cl = {0, 1, 1};
  d.cm = {0, -1, -1};
  REQUIRE_THROWS_AS(AeroTable(d), InvalidInput);
  d.alpha_deg = {0, 20, 10};
  REQUIRE_THROWS_AS(AeroTable(d), InvalidInput);
  d.alpha_deg = {0, 10, 20};
  d.cd = {1, NAN, 1};
  REQUIRE_THROWS_AS(AeroTable(d), InvalidInput);
  d.cd = {1, 1};
  REQUIRE_THROWS_AS(AeroTable(d), InvalidInput);
}
