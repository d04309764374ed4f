#pragma once
/// @file effects.hpp
/// @brief Composable extra terms of the flight model (pitch damping, wind, coefficient
/// scales and offsets, a common aerodynamic scale, incidence drag), added without editing the
/// core equations.
///
/// A term can (1) add to the velocity of the air, (2) modify the aerodynamic coefficients
/// at the current flow state, (3) add forces and a moment. Adding a new term is a subclass of
/// Effect with those hooks, a parameter list, and one line in make_effect().
///
/// All effect plumbing lives here: the terms, make_effect(), EffectSpec (a term by name with
/// optional parameters), make_effects(), parse_effect_spec() ("NAME=P1[,P2]"),
/// model_with_effects(), read_model_effects_json(), release_model_effects() and
/// effects_description() (the last four compiled, in src/io/model_json.cpp). Include order stays acyclic: dynamics.hpp includes this header and
/// defines FlightModel after it, so FlightModel is only forward-declared here (at the
/// "Effect specs" section at the end) and model_with_effects() is declared, not defined inline.
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "turbojav/aero_table.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/javelin.hpp"
#include "turbojav/state.hpp"

namespace turbojav {

/// What aerodynamic terms see at one instant (air-relative quantities).
struct FlowState {
  double t_s = 0.0;
  double vax_mps = 0.0, vay_mps = 0.0;  ///< air-relative velocity of the CoM, W frame
  double V_mps = 0.0;                   ///< |air-relative velocity|
  double theta_rad = 0.0;               ///< air-relative flight-path angle
  double alpha_rad = 0.0;               ///< angle of attack phi - theta, wrapped
  double phidot_rad_s = 0.0;            ///< pitch rate
  double q_Pa = 0.0;                    ///< dynamic pressure 1/2 rho V^2
  double rho_kgm3 = 0.0;                ///< air density
  double re = 0.0;                      ///< Reynolds number rho V l / mu
};

/// Extra loads added by effects, W frame for forces, about the CoM for the moment.
struct ExtraLoads {
  double fx_N = 0.0, fy_N = 0.0, m_Nm = 0.0;
};

/// One extra term of the model. Immutable; parameters are changed by with_params().
class Effect {
 public:
  virtual ~Effect() = default;
  /// Canonical name used in JSON (e.g. "pitch_damping_quadratic").
  virtual std::string name() const = 0;
  /// Parameter names, e.g. {"k"}.
  virtual std::vector<std::string> param_names() const = 0;
  virtual std::vector<double> params() const = 0;
  /// The same term with other parameter values (size == param_names().size()).
  virtual std::shared_ptr<const Effect> with_params(const std::vector<double>& p) const = 0;
  /// Value of the parameters at which the term has no effect (the fit's starting point).
  virtual std::vector<double> neutral_params() const = 0;
  /// Add the velocity of the air [m/s] at time t and state s.
  virtual void add_wind(double /*t_s*/, const State& /*s*/, double& /*wx*/, double& /*wy*/) const {}
  /// Modify the coefficients at the flow state.
  virtual void modify_coefficients(const FlowState& /*f*/, AeroCoefficients& /*c*/) const {}
  /// Add forces and moment.
  virtual void add_loads(const FlowState& /*f*/, const JavelinModel& /*jav*/,
                         ExtraLoads& /*l*/) const {}
  /// Whether the term reads the position x, y (add_wind sees the whole state). The fit's
  /// variational Jacobian skips the position columns of df/dy when no term does; true unless a
  /// term says otherwise, so a new term is never differentiated wrongly.
  virtual bool depends_on_position() const { return true; }
};

using EffectPtr = std::shared_ptr<const Effect>;
using EffectList = std::vector<EffectPtr>;

namespace detail {
/// Helper base for terms with a fixed parameter list.
template <class Derived, int N>
class EffectN : public Effect {
 public:
  explicit EffectN(std::array<double, N> p) : p_(p) {
    for (int i = 0; i < N; ++i)
      require(std::isfinite(p_[i]), Derived::kName + std::string(".") + Derived::names()[i], p_[i],
              "a finite number");
  }
  std::string name() const override { return Derived::kName; }
  /// The library's terms read the velocity and the flow state only.
  bool depends_on_position() const override { return false; }
  std::vector<std::string> param_names() const override {
    auto n = Derived::names();
    return {n.begin(), n.end()};
  }
  std::vector<double> params() const override { return {p_.begin(), p_.end()}; }
  std::vector<double> neutral_params() const override {
    auto z = Derived::neutral();
    return {z.begin(), z.end()};
  }
  std::shared_ptr<const Effect> with_params(const std::vector<double>& p) const override {
    require(p.size() == N, Derived::kName + std::string(" parameter count"),
            static_cast<double>(p.size()), "== " + std::to_string(N));
    std::array<double, N> a;
    for (int i = 0; i < N; ++i) a[i] = p[i];
    return std::make_shared<Derived>(a);
  }

 protected:
  std::array<double, N> p_;
};
}  // namespace detail

/// Paper eq. (6): M += -1/2 k sign(phidot) rho l^3 S' phidot^2, S' = d l.
class PitchDampingQuadratic : public detail::EffectN<PitchDampingQuadratic, 1> {
 public:
  static constexpr const char* kName = "pitch_damping_quadratic";
  static std::array<const char*, 1> names() { return {"k"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void add_loads(const FlowState& f, const JavelinModel& j, ExtraLoads& l) const override {
    const double w = f.phidot_rad_s, L = j.length_m;
    l.m_Nm += -0.5 * p_[0] * f.rho_kgm3 * L * L * L * j.side_area_m2() * w * std::fabs(w);
  }
};

/// Aerodynamic damping derivative: M += q S l Cmq (phidot l / (2 V)).
class PitchDampingLinear : public detail::EffectN<PitchDampingLinear, 1> {
 public:
  static constexpr const char* kName = "pitch_damping_linear";
  static std::array<const char*, 1> names() { return {"Cmq"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void add_loads(const FlowState& f, const JavelinModel& j, ExtraLoads& l) const override {
    if (f.V_mps <= 1e-9) return;  // q S l / V -> 0 as V -> 0
    l.m_Nm +=
        f.q_Pa * j.area_m2 * j.length_m * p_[0] * (f.phidot_rad_s * j.length_m / (2.0 * f.V_mps));
  }
};

/// Steady horizontal wind, positive toward +x (a tail wind); enters every aerodynamic term
/// through the air-relative velocity.
class Wind : public detail::EffectN<Wind, 1> {
 public:
  static constexpr const char* kName = "wind";
  static std::array<const char*, 1> names() { return {"wind_x_mps"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void add_wind(double, const State&, double& wx, double&) const override { wx += p_[0]; }
};

/// Steady vertical air motion (thermal, down-draught), positive up.
class WindVertical : public detail::EffectN<WindVertical, 1> {
 public:
  static constexpr const char* kName = "wind_vertical";
  static std::array<const char*, 1> names() { return {"wind_y_mps"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void add_wind(double, const State&, double&, double& wy) const override { wy += p_[0]; }
};

/// Multiplier on one coefficient (0 Cd, 1 Cl, 2 Cm).
template <int Which>
class CoefficientScale : public detail::EffectN<CoefficientScale<Which>, 1> {
 public:
  static constexpr const char* kName =
      Which == 0 ? "drag_scale" : (Which == 1 ? "lift_scale" : "moment_scale");
  static std::array<const char*, 1> names() { return {"scale"}; }
  static std::array<double, 1> neutral() { return {1.0}; }
  using detail::EffectN<CoefficientScale<Which>, 1>::EffectN;
  void modify_coefficients(const FlowState&, AeroCoefficients& c) const override {
    (Which == 0 ? c.cd : (Which == 1 ? c.cl : c.cm)) *= this->p_[0];
  }
};
using DragScale = CoefficientScale<0>;
using LiftScale = CoefficientScale<1>;
using MomentScale = CoefficientScale<2>;

/// Additive offset on one coefficient, odd coefficients keep their sign convention
/// (a trim offset: e.g. a bent fin). 0 Cd (dCd), 1 Cl (dCl), 2 Cm (dCm).
template <int Which>
class CoefficientOffset : public detail::EffectN<CoefficientOffset<Which>, 1> {
 public:
  static constexpr const char* kName =
      Which == 0 ? "drag_offset" : (Which == 1 ? "lift_offset" : "moment_offset");
  static std::array<const char*, 1> names() {
    return {Which == 0 ? "dCd" : (Which == 1 ? "dCl" : "dCm")};
  }
  static std::array<double, 1> neutral() { return {0.0}; }
  using detail::EffectN<CoefficientOffset<Which>, 1>::EffectN;
  void modify_coefficients(const FlowState&, AeroCoefficients& c) const override {
    (Which == 0 ? c.cd : (Which == 1 ? c.cl : c.cm)) += this->p_[0];
  }
};
using DragOffset = CoefficientOffset<0>;
using LiftOffset = CoefficientOffset<1>;
using MomentOffset = CoefficientOffset<2>;

/// All three coefficients scaled alike: the loads of an air density (or an airspeed
/// calibration) off by a common factor, one parameter where three scales would need three.
class AeroScale : public detail::EffectN<AeroScale, 1> {
 public:
  static constexpr const char* kName = "aero_scale";
  static std::array<const char*, 1> names() { return {"scale"}; }
  static std::array<double, 1> neutral() { return {1.0}; }
  using EffectN::EffectN;
  void modify_coefficients(const FlowState&, AeroCoefficients& c) const override {
    c.cd *= p_[0];
    c.cl *= p_[0];
    c.cm *= p_[0];
  }
};

/// Drag that grows with incidence: Cd += dCd2 sin^2(alpha) (e.g. damaged or bent fins, a
/// rougher body in cross-flow), leaving the zero-incidence drag as measured.
class DragIncidence : public detail::EffectN<DragIncidence, 1> {
 public:
  static constexpr const char* kName = "drag_incidence";
  static std::array<const char*, 1> names() { return {"dCd2"}; }
  static std::array<double, 1> neutral() { return {0.0}; }
  using EffectN::EffectN;
  void modify_coefficients(const FlowState& f, AeroCoefficients& c) const override {
    const double s = std::sin(f.alpha_rad);
    c.cd += p_[0] * s * s;
  }
};

/// @brief A smooth correction dC(alpha) of one coefficient (0 Cd, 1 Cl, 2 Cm), given by its
/// values at knots over |alpha| (degrees, e.g. the flight table's own alpha rows), mirrored like
/// the table: Cd even, Cl and Cm odd (an odd correction is 0 at alpha = 0; a knot there carries
/// no parameter). Inside [-a_e, a_e] (a_e = last knot) it is the natural cubic spline through the
/// mirrored knot values, laid exactly as AeroTable lays its own, so with knots = the table's rows
///   table + correction = the table whose column C holds C_i + dC_i (exact, any alpha).
/// Beyond a_e (the explicit policy) the correction continues as AeroTable continues its own
/// values, by the cross-flow model anchored at the edge, which is linear in the edge values:
///   dCN_e = dCl_e cos a_e + dCd_e sin a_e,  dCA_e = dCd_e cos a_e - dCl_e sin a_e,
///   dCN(a) = dCN_e sin^2 a / sin^2 a_e,  dCA(a) = dCA_e cos a / cos a_e,
///   dCd = dCN sin|a| + dCA cos a,  dCl = sign(a) (dCN cos a - dCA sin|a|),
///   dCm = sign(a) dCm_e sin^2 a / sin^2 a_e,
/// so that identity holds beyond the edge too (a Cl correction then also moves Cd there, as the
/// corrected table's continuation does). It acts on the coefficients before any term that comes
/// after it in FlightModel::effects (put it first to match the corrected table under scales).
/// Not a candidate of the analysis library (effect_names()); make_effect() cannot build it by
/// name (it needs its knots): pass it to the fit as EffectSpec::prototype.
class CoefficientCorrection : public Effect {
 public:
  /// @param which      0 Cd (even), 1 Cl, 2 Cm (odd)
  /// @param knots_deg  strictly increasing, >= 0, last < 89, at least 2 (3 if odd without a 0
  ///                   knot)
  /// @param values     dC at the knots, one per parameter (see n_params()); empty = all zero
  /// @param fixed_tail the last fixed_tail knots are held at dC = 0 and carry no parameter (where
  ///                   the flights do not go the tunnel is kept); at least one knot stays free
  /// @throws InvalidInput naming the bad argument
  CoefficientCorrection(int which, std::vector<double> knots_deg, std::vector<double> values = {},
                        size_t fixed_tail = 0)
      : which_(which),
        knots_deg_(std::move(knots_deg)),
        values_(std::move(values)),
        fixed_tail_(fixed_tail) {
    detail::require(which_ >= 0 && which_ <= 2, "CoefficientCorrection coefficient", which_,
                    "0 (Cd), 1 (Cl) or 2 (Cm)");
    detail::require(knots_deg_.size() >= 2, "CoefficientCorrection knot count",
                    static_cast<double>(knots_deg_.size()), ">= 2");
    detail::require(fixed_tail_ + skip() < knots_deg_.size(), "CoefficientCorrection fixed_tail",
                    static_cast<double>(fixed_tail_),
                    "< " + std::to_string(knots_deg_.size() - skip()) + " (one free knot)");
    if (values_.empty()) values_.assign(n_params(), 0.0);
    detail::require(values_.size() == n_params(), name() + " parameter count",
                    static_cast<double>(values_.size()), "== " + std::to_string(n_params()));
    for (size_t i = 0; i < values_.size(); ++i)
      detail::require(std::isfinite(values_[i]), name() + "." + param_names()[i], values_[i],
                      "a finite number");
    AeroTableData d;
    d.alpha_deg = knots_deg_;  // AeroTable checks the knots (sorted, >= 0, < 89)
    d.cd.assign(knots_deg_.size(), 0.0);
    d.cl = d.cm = d.cd;
    std::vector<double>& col = which_ == 0 ? d.cd : (which_ == 1 ? d.cl : d.cm);
    for (size_t i = skip(), k = 0; k < values_.size(); ++i, ++k) col[i] = values_[k];
    spline_ = AeroTable(std::move(d));
    const double ae = spline_.alpha_edge_rad();
    se2_ = std::sin(ae) * std::sin(ae);
    se_ = std::sin(ae);
    ce_ = std::cos(ae);
  }

  /// "cd_correction", "cl_correction" or "cm_correction".
  std::string name() const override {
    return which_ == 0 ? "cd_correction" : (which_ == 1 ? "cl_correction" : "cm_correction");
  }
  /// "dCm_at_5_deg", ... one per knot that carries a parameter.
  std::vector<std::string> param_names() const override {
    const char* c = which_ == 0 ? "dCd" : (which_ == 1 ? "dCl" : "dCm");
    std::vector<std::string> n;
    for (size_t i = skip(); i < skip() + n_params(); ++i) {
      std::ostringstream os;
      os << c << "_at_" << knots_deg_[i] << "_deg";
      n.push_back(os.str());
    }
    return n;
  }
  std::vector<double> params() const override { return values_; }
  std::vector<double> neutral_params() const override {
    return std::vector<double>(n_params(), 0.0);
  }
  std::shared_ptr<const Effect> with_params(const std::vector<double>& p) const override {
    return std::make_shared<CoefficientCorrection>(which_, knots_deg_, p, fixed_tail_);
  }
  bool depends_on_position() const override { return false; }
  void modify_coefficients(const FlowState& f, AeroCoefficients& c) const override {
    const AeroCoefficients d = eval(f.alpha_rad);
    c.cd += d.cd;
    c.cl += d.cl;
    c.cm += d.cm;
  }

  /// The correction alone at alpha [rad] (any value, wrapped): spline inside, continuation beyond.
  AeroCoefficients eval(double alpha_rad) const {
    const double a = (alpha_rad > -kPi && alpha_rad <= kPi) ? alpha_rad : wrap_pi(alpha_rad);
    if (!spline_.beyond_range(a)) return spline_.eval(a);
    const double s = a < 0.0 ? -1.0 : 1.0, aa = std::fabs(a);
    const AeroCoefficients e = spline_.eval(spline_.alpha_edge_rad());
    const double sa = std::sin(aa), ca = std::cos(aa);
    const double cn = (e.cl * ce_ + e.cd * se_) * sa * sa / se2_;
    const double cax = (e.cd * ce_ - e.cl * se_) * ca / ce_;
    return {cn * sa + cax * ca, s * (cn * ca - cax * sa), s * e.cm * sa * sa / se2_};
  }

  int which() const { return which_; }
  const std::vector<double>& knots_deg() const { return knots_deg_; }
  /// Parameters: one per knot, less the alpha = 0 knot of an odd coefficient (dC(0) = 0 there)
  /// and the fixed tail.
  size_t n_params() const { return knots_deg_.size() - skip() - fixed_tail_; }
  /// Trailing knots held at dC = 0 (no parameter).
  size_t fixed_tail() const { return fixed_tail_; }
  /// Index of the first knot carrying a parameter (1 for an odd coefficient with a 0 knot).
  size_t skip() const { return which_ != 0 && knots_deg_.front() == 0.0 ? 1 : 0; }

 private:
  int which_;
  std::vector<double> knots_deg_, values_;
  size_t fixed_tail_ = 0;
  AeroTable spline_;  // the correction as a table with one non-zero column (same mirroring)
  double se_ = 0.0, ce_ = 1.0, se2_ = 1.0;
};

// ---- Truth-only terms: known to make_effect() (synthetic truths, `jav_sim synth --effect`),
// deliberately absent from effect_names(), the analysis' default candidate library, so a blind
// trial can put into a campaign a world the library does not contain. ----

/// @brief A change of one coefficient localised in |alpha| (0 Cd, 1 Cl, 2 Cm): with
/// u = (|alpha| - alpha_peak) / half_width,
///   dC(alpha) = A s(alpha) cos^2(pi/2 u) for |u| < 1, else 0,
/// s = sign(alpha) for the odd Cl and Cm (so dC(-alpha) = -dC(alpha)), s = 1 for the even Cd.
/// Parameters (A, alpha_peak_deg, half_width_deg), need half_width > 0 and
/// alpha_peak >= half_width, so the band is zero at alpha = 0 and beyond
/// alpha_peak + half_width, and dC is continuous with its first derivative everywhere.
/// Example: cm_band = (0.2, 10, 10) makes the restoring moment weaker (Cm less negative at
/// alpha > 0) by up to 0.2 at 10 deg, between 0 and 20 deg, and leaves it unchanged above.
template <int Which>
class CoefficientBand : public detail::EffectN<CoefficientBand<Which>, 3> {
 public:
  static constexpr const char* kName =
      Which == 0 ? "cd_band" : (Which == 1 ? "cl_band" : "cm_band");
  static std::array<const char*, 3> names() {
    return {Which == 0 ? "dCd" : (Which == 1 ? "dCl" : "dCm"), "alpha_peak_deg", "half_width_deg"};
  }
  static std::array<double, 3> neutral() { return {0.0, 10.0, 10.0}; }
  explicit CoefficientBand(std::array<double, 3> p)
      : detail::EffectN<CoefficientBand<Which>, 3>(p) {
    detail::require(p[2] > 0.0 && p[2] <= 90.0, std::string(kName) + ".half_width_deg", p[2],
                    "0 < half_width <= 90");
    detail::require(p[1] >= p[2] && p[1] + p[2] <= 180.0, std::string(kName) + ".alpha_peak_deg",
                    p[1], ">= half_width_deg (zero at alpha = 0) and peak + half_width <= 180");
  }
  /// dC at alpha [rad] (any value, wrapped to (-pi, pi]).
  double delta(double alpha_rad) const {
    const double a = wrap_pi(alpha_rad);
    const double u = (std::fabs(a) * (180.0 / kPi) - this->p_[1]) / this->p_[2];
    if (!(std::fabs(u) < 1.0)) return 0.0;
    const double c = std::cos(0.5 * kPi * u);
    const double s = Which == 0 ? 1.0 : (a < 0.0 ? -1.0 : 1.0);
    return this->p_[0] * s * c * c;
  }
  void modify_coefficients(const FlowState& f, AeroCoefficients& c) const override {
    (Which == 0 ? c.cd : (Which == 1 ? c.cl : c.cm)) += delta(f.alpha_rad);
  }
};
using DragBand = CoefficientBand<0>;
using LiftBand = CoefficientBand<1>;
using MomentBand = CoefficientBand<2>;

/// @brief Horizontal wind growing with height (power law, a sheared wind over the field):
///   w(y) = wind_ref_mps (max(y, 0) / y_ref_m)^exponent, positive toward +x (tail wind),
/// parameters (wind_ref_mps, y_ref_m > 0, exponent in [0, 1]; 1/7 is the classic open-field
/// boundary layer). It reads the height, so depends_on_position() is true.
class WindProfile : public detail::EffectN<WindProfile, 3> {
 public:
  static constexpr const char* kName = "wind_profile";
  static std::array<const char*, 3> names() { return {"wind_ref_mps", "y_ref_m", "exponent"}; }
  static std::array<double, 3> neutral() { return {0.0, 2.0, 0.2}; }
  explicit WindProfile(std::array<double, 3> p) : EffectN(p) {
    detail::require(p[1] > 0.0, "wind_profile.y_ref_m", p[1], "> 0");
    detail::require(p[2] >= 0.0 && p[2] <= 1.0, "wind_profile.exponent", p[2],
                    "0 <= exponent <= 1");
  }
  bool depends_on_position() const override { return true; }
  /// w(y) [m/s].
  double wind_at(double y_m) const {
    if (p_[2] == 0.0) return p_[0];
    return y_m > 0.0 ? p_[0] * std::pow(y_m / p_[1], p_[2]) : 0.0;
  }
  void add_wind(double, const State& s, double& wx, double&) const override {
    wx += wind_at(s[kY]);
  }
};

/// Canonical names of the truth-only terms (make_effect() knows them; effect_names() does not).
inline std::vector<std::string> truth_effect_names() {
  return {DragBand::kName, LiftBand::kName, MomentBand::kName, WindProfile::kName};
}

/// Canonical names of every library term (the analysis' default candidates).
inline std::vector<std::string> effect_names() {
  return {PitchDampingQuadratic::kName, PitchDampingLinear::kName, Wind::kName,
          WindVertical::kName,          DragScale::kName,          LiftScale::kName,
          MomentScale::kName,           DragOffset::kName,         LiftOffset::kName,
          MomentOffset::kName,          AeroScale::kName,          DragIncidence::kName};
}

/// @brief Build a term by canonical name; params empty gives its neutral parameters.
/// @throws InvalidInput for an unknown name or wrong parameter count
inline EffectPtr make_effect(const std::string& name, const std::vector<double>& params = {}) {
  auto build = [&](auto tag) -> EffectPtr {
    using T = decltype(tag);
    auto n = T::neutral();
    std::vector<double> p = params.empty() ? std::vector<double>(n.begin(), n.end()) : params;
    detail::require(p.size() == n.size(), name + " parameter count", static_cast<double>(p.size()),
                    "== " + std::to_string(n.size()));
    decltype(n) a;
    for (size_t i = 0; i < a.size(); ++i) a[i] = p[i];
    return std::make_shared<T>(a);
  };
  if (name == PitchDampingQuadratic::kName) return build(PitchDampingQuadratic({0}));
  if (name == PitchDampingLinear::kName) return build(PitchDampingLinear({0}));
  if (name == Wind::kName) return build(Wind({0}));
  if (name == WindVertical::kName) return build(WindVertical({0}));
  if (name == DragScale::kName) return build(DragScale({1}));
  if (name == LiftScale::kName) return build(LiftScale({1}));
  if (name == MomentScale::kName) return build(MomentScale({1}));
  if (name == DragOffset::kName) return build(DragOffset({0}));
  if (name == LiftOffset::kName) return build(LiftOffset({0}));
  if (name == MomentOffset::kName) return build(MomentOffset({0}));
  if (name == AeroScale::kName) return build(AeroScale({1}));
  if (name == DragIncidence::kName) return build(DragIncidence({0}));
  if (name == DragBand::kName) return build(DragBand({0, 10, 10}));
  if (name == LiftBand::kName) return build(LiftBand({0, 10, 10}));
  if (name == MomentBand::kName) return build(MomentBand({0, 10, 10}));
  if (name == WindProfile::kName) return build(WindProfile({0, 2, 0.2}));
  std::string known;
  for (auto& n : effect_names()) known += (known.empty() ? "" : ", ") + n;
  for (auto& n : truth_effect_names()) known += ", " + n + " (truth only)";
  throw InvalidInput("unknown effect '" + name + "', need one of: " + known);
}

// ---- Effect specs: terms by name, built into effect lists and models ----

/// A term by canonical name with parameter values (truth, fit start, command line).
struct EffectSpec {
  std::string name;             ///< canonical name (make_effect())
  std::vector<double> initial;  ///< start; empty = the effect's neutral parameters
  /// Optional: the term itself, for one make_effect() cannot build by name (a
  /// CoefficientCorrection with its knots); then `name` is ignored and the start is `initial`,
  /// or the prototype's own parameters when `initial` is empty.
  EffectPtr prototype = nullptr;
};

/// The term of a spec: prototype (with `initial`) or make_effect(name, initial).
/// @throws InvalidInput for an unknown name or a wrong parameter count
inline EffectPtr make_effect(const EffectSpec& spec) {
  if (!spec.prototype) return make_effect(spec.name, spec.initial);
  return spec.initial.empty() ? spec.prototype : spec.prototype->with_params(spec.initial);
}

/// Build the effect list of specs (make_effect of each). @throws InvalidInput
inline EffectList make_effects(const std::vector<EffectSpec>& specs) {
  EffectList out;
  for (const auto& s : specs) out.push_back(make_effect(s));
  return out;
}

/// Parse "NAME=P1[,P2...]" or "NAME" (neutral). @throws InvalidInput naming the text
inline EffectSpec parse_effect_spec(const std::string& text) {
  EffectSpec s;
  const auto eq = text.find('=');
  s.name = text.substr(0, eq);
  if (s.name.empty()) throw InvalidInput("effect '" + text + "': need NAME=P1[,P2...]");
  if (eq != std::string::npos) {
    std::stringstream ss(text.substr(eq + 1));
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v))
        throw InvalidInput("effect '" + text + "': parameter '" + item +
                           "' is not a finite number");
      s.initial.push_back(v);
    }
    if (s.initial.empty()) throw InvalidInput("effect '" + text + "': no parameter after '='");
  }
  (void)make_effect(s.name, s.initial);  // unknown name / wrong count -> InvalidInput
  return s;
}

struct FlightModel;  // dynamics.hpp (which includes this header)

/// @brief base model plus the given effects at the given parameters (flattened in effect order).
/// Defined in src/io/model_json.cpp (FlightModel is incomplete here).
/// @throws InvalidInput for an unknown effect or too few parameters
FlightModel model_with_effects(const FlightModel& base, const std::vector<EffectSpec>& effects,
                               const std::vector<double>& flat_params);

/// @brief The effect model chosen by `jav_sim analyze`: its JSON's `selected` list of
/// {"effect": name, "params": {name: value, ...} or [values]} built with make_effect().
/// Defined in src/io/model_json.cpp.
/// @throws DataError naming the file and the entry (unknown effect, missing parameter, ...)
EffectList read_model_effects_json(const std::string& path);

/// @brief The effects of the release commands (`jav_sim optimize`, `jav_sim map`; Python
/// optimize(), distance_map(), dispersion()): with model_json_path, the selected effects of that
/// analyze JSON (read_model_effects_json), whose pitch_damping_quadratic an explicit k (k_given)
/// replaces (k = 0 removes it); without, pitch_damping_quadratic(k) unless k = 0.
/// Defined in src/io/model_json.cpp. @param k >= 0 (callers check it, with their own words)
/// @throws DataError from read_model_effects_json
EffectList release_model_effects(const std::string& model_json_path, double k, bool k_given);

/// @brief The effects in words, as the "model" text of the CLI's and Python's JSON:
/// " none (simulation A)" or " name(p = v, ...)" per term (each with a leading space).
/// Defined in src/io/model_json.cpp.
std::string effects_description(const EffectList& effects);

}  // namespace turbojav
