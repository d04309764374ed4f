// CVODE adapter: the only translation unit that sees SUNDIALS.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>

#include "dopri5_stepper.hpp"
#include "serial_vector_ops.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav {

struct Simulator::Impl {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector dky = nullptr;
  void* mem = nullptr;
  SUNNonlinearSolver nls = nullptr;
  int mem_method = -1;

  // Per-run data seen by the callbacks.
  const FlightModel* model = nullptr;
  const Environment* env = nullptr;
  GroundContact ground = GroundContact::kCentreOfMass;
  std::exception_ptr error;
  bool landed = false;

  detail::Dopri5Stepper dopri;  // Method::kDopri5
  std::vector<double> rows;     // flattened samples, kept between runs

  Impl() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw SolverError("SUNContext_Create failed", -1, 0);
    y = N_VNew_Serial(6, ctx);
    dky = N_VNew_Serial(6, ctx);
    detail::use_fast_serial_ops(y);  // CVODE's vectors are clones of y
    detail::use_fast_serial_ops(dky);
  }
  ~Impl() {
    release_mem();
    N_VDestroy(y);
    N_VDestroy(dky);
    SUNContext_Free(&ctx);
  }
  void release_mem() {
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    mem = nullptr;
    nls = nullptr;
  }

  static int rhs(realtype t, N_Vector yv, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      const double* p = N_VGetArrayPointer(yv);
      State s;
      for (int i = 0; i < 6; ++i) s[i] = p[i];
      const State d = state_derivative(*self->model, *self->env, t, s);
      double* q = N_VGetArrayPointer(ydot);
      bool finite = true;
      for (int i = 0; i < 6; ++i) {
        q[i] = d[i];
        finite = finite && std::isfinite(d[i]);
      }
      return finite ? 0 : 1;  // recoverable: CVODE retries with a smaller step
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
  }

  static int roots(realtype, N_Vector yv, realtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    const double* p = N_VGetArrayPointer(yv);
    const double y_contact = self->ground == GroundContact::kTip
                                 ? p[kY] + self->model->javelin.com_from_tip_m * std::sin(p[kPhi])
                                 : p[kY];
    g[0] = self->landed ? 1.0 : y_contact;  // once landed, the ground root is switched off
    g[1] = p[kVy];                          // apex
    return 0;
  }

  void check(int flag, const char* what, double t) {
    if (flag < 0) {
      std::ostringstream os;
      os << "CVODE " << what << " failed: " << CVodeGetReturnFlagName(flag) << " at t = " << t
         << " s";
      throw SolverError(os.str(), flag, t);
    }
  }

  void setup(const SimOptions& o, const State& s0) {
    double* p = N_VGetArrayPointer(y);
    for (int i = 0; i < 6; ++i) p[i] = s0[i];
    const int lmm = o.method == Method::kBDF ? CV_BDF : CV_ADAMS;
    if (mem && mem_method == lmm) {
      check(CVodeReInit(mem, 0.0, y), "CVodeReInit", 0.0);
    } else {
      release_mem();
      mem = CVodeCreate(lmm, ctx);
      if (!mem) throw SolverError("CVodeCreate failed", -1, 0.0);
      mem_method = lmm;
      check(CVodeInit(mem, rhs, 0.0, y), "CVodeInit", 0.0);
      nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
      check(CVodeSetNonlinearSolver(mem, nls), "CVodeSetNonlinearSolver", 0.0);
      check(CVodeSetUserData(mem, this), "CVodeSetUserData", 0.0);
      check(CVodeRootInit(mem, 2, roots), "CVodeRootInit", 0.0);
      int dirs[2] = {-1, -1};
      check(CVodeSetRootDirection(mem, dirs), "CVodeSetRootDirection", 0.0);
      CVodeSetNoInactiveRootWarn(mem);
    }
    check(CVodeSStolerances(mem, o.rtol, o.atol), "CVodeSStolerances", 0.0);
    check(CVodeSetMaxNumSteps(mem, o.max_steps), "CVodeSetMaxNumSteps", 0.0);
    check(CVodeSetStopTime(mem, o.t_max_s), "CVodeSetStopTime", 0.0);
  }
};

namespace {

// The CVODE side of the simulator loop, with the interface of detail::Dopri5Stepper
// (W = Simulator::Impl, a template parameter so the private type is not named here).
template <class W>
class CvodeStepper {
 public:
  enum Flag { kStep = 0, kRoot = 1, kTstop = 2 };
  using Vec6 = detail::Dopri5Stepper::Vec6;
  CvodeStepper(W& w, double t_max, long max_steps) : w_(w), t_max_(t_max), max_steps_(max_steps) {}

  Flag step(double& t, Vec6& y) {
    const int flag = CVode(w_.mem, t_max_, w_.y, &t, CV_ONE_STEP);
    if (w_.error) std::rethrow_exception(w_.error);
    if (flag < 0) {
      std::ostringstream os;
      os << "CVODE failed: " << CVodeGetReturnFlagName(flag) << " at t = " << t << " s"
         << (flag == CV_TOO_MUCH_WORK ? " (max_steps reached; loosen rtol or raise max_steps)" : "")
         << (flag == CV_REPTD_RHSFUNC_ERR || flag == CV_RHSFUNC_FAIL
                 ? " (non-finite state derivative)"
                 : "");
      throw SolverError(os.str(), flag, t);
    }
    // CVODE's own mxstep counts the steps of one CVode call, always 1 in CV_ONE_STEP mode:
    // the flight's budget is enforced here.
    if (n_steps() > max_steps_) {
      std::ostringstream os;
      os << "CVODE failed: CV_TOO_MUCH_WORK at t = " << t << " s (max_steps = " << max_steps_
         << " reached; loosen rtol or raise max_steps)";
      throw SolverError(os.str(), CV_TOO_MUCH_WORK, t);
    }
    const double* p = N_VGetArrayPointer(w_.y);
    for (int i = 0; i < 6; ++i) y[i] = p[i];
    if (flag == CV_ROOT_RETURN) return kRoot;
    return flag == CV_TSTOP_RETURN ? kTstop : kStep;
  }
  void root_info(int found[2]) const { CVodeGetRootInfo(w_.mem, found); }
  bool dense(double ts, Vec6& y) const {
    if (CVodeGetDky(w_.mem, ts, 0, w_.dky) < 0) return false;
    const double* p = N_VGetArrayPointer(w_.dky);
    for (int i = 0; i < 6; ++i) y[i] = p[i];
    return true;
  }
  void set_landed(bool landed) { w_.landed = landed; }
  long n_steps() const {
    long n = 0;
    CVodeGetNumSteps(w_.mem, &n);
    return n;
  }
  long n_rhs() const {
    long n = 0;
    CVodeGetNumRhsEvals(w_.mem, &n);
    return n;
  }

 private:
  W& w_;
  double t_max_;
  long max_steps_;
};

// Dense output of the Dopri5 stepper always succeeds inside its step.
struct Dopri5Adaptor {
  detail::Dopri5Stepper& s;
  using Flag = detail::Dopri5Stepper::Flag;
  using Vec6 = detail::Dopri5Stepper::Vec6;
  static constexpr Flag kRoot = detail::Dopri5Stepper::kRoot;
  static constexpr Flag kTstop = detail::Dopri5Stepper::kTstop;
  Flag step(double& t, detail::Dopri5Stepper::Vec6& y) { return s.step(t, y); }
  void root_info(int found[2]) const { s.root_info(found); }
  bool dense(double ts, detail::Dopri5Stepper::Vec6& y) const {
    s.dense(ts, y);
    return true;
  }
  void set_landed(bool landed) { s.set_landed(landed); }
  long n_steps() const { return s.n_steps(); }
  long n_rhs() const { return s.n_rhs(); }
};

// The flight loop shared by both integrators: samples by dense output, landing and apex
// roots, alpha / phidot extremes and time beyond the table over the steps.
template <class Stepper>
SimResult run_flight(Stepper& st, const FlightModel& model, const Environment& env,
                     const Release& release, const SimOptions& o, const State& s0,
                     std::vector<double>& rows) {
  SimResult r;
  rows.clear();
  const double edge = model.aero.alpha_edge_rad();
  const bool table = !model.aero_off && edge > 0.0;

  auto alpha_of = [&](double t, const State& s) { return flow_state(model, env, t, s).alpha_rad; };
  auto push = [&](double t, const State& s) {
    rows.insert(rows.end(), {t, s[0], s[1], s[2], s[3], s[4], s[5], alpha_of(t, s)});
  };
  // Sample schedule: explicit times, or k / rate_hz, generated lazily.
  const bool explicit_times = !o.sample_times_s.empty();
  size_t next_k = 0;
  auto next_sample = [&]() -> double {
    if (explicit_times)
      return next_k < o.sample_times_s.size() ? o.sample_times_s[next_k]
                                              : std::numeric_limits<double>::infinity();
    if (o.rate_hz > 0.0) return static_cast<double>(next_k) / o.rate_hz;
    return std::numeric_limits<double>::infinity();
  };
  const double last_wanted = explicit_times ? o.sample_times_s.back() : 0.0;

  State s = s0;
  double alpha0 = alpha_of(0.0, s0);
  r.alpha_min_rad = r.alpha_max_rad = alpha0;
  r.phidot_min_rad_s = r.phidot_max_rad_s = s0[kPhidot];
  r.apex_m = s0[kY];
  double t = 0.0, t_prev = 0.0;
  bool beyond_prev = table && std::fabs(alpha0) > edge;
  bool landed = false;

  // Samples at t = 0 exactly come from the initial state.
  while (next_sample() <= 0.0) {
    push(0.0, s0);
    ++next_k;
  }

  typename Stepper::Vec6 yv;
  bool done = false;
  while (!done) {
    const auto flag = st.step(t, yv);
    // Emit the samples that fall in (t_prev, t] by the integrator's dense output.
    for (double ts = next_sample(); ts <= t; ts = next_sample()) {
      typename Stepper::Vec6 p;
      if (!st.dense(ts, p)) break;
      State q;
      for (int i = 0; i < 6; ++i) q[i] = p[i];
      if (!q.allFinite()) throw SolverError("non-finite state at t = " + std::to_string(ts), 0, ts);
      push(ts, q);
      ++next_k;
    }
    for (int i = 0; i < 6; ++i) s[i] = yv[i];
    if (!s.allFinite())
      throw SolverError("non-finite state at t = " + std::to_string(t) + " s", 0, t);
    if (!landed) {
      const double a = alpha_of(t, s);
      r.alpha_min_rad = std::min(r.alpha_min_rad, a);
      r.alpha_max_rad = std::max(r.alpha_max_rad, a);
      r.phidot_min_rad_s = std::min(r.phidot_min_rad_s, s[kPhidot]);
      r.phidot_max_rad_s = std::max(r.phidot_max_rad_s, s[kPhidot]);
      const bool beyond = table && std::fabs(a) > edge;
      if (beyond || beyond_prev)
        r.time_beyond_table_s += (t - t_prev) * (beyond && beyond_prev ? 1.0 : 0.5);
      beyond_prev = beyond;
    }
    t_prev = t;
    if (flag == Stepper::kRoot) {
      int found[2] = {0, 0};
      st.root_info(found);
      if (found[1] && !landed) r.apex_m = std::max(r.apex_m, s[kY]);
      if (found[0] && !landed) {
        landed = true;
        st.set_landed(true);
        r.status = SimStatus::kLanded;
        r.distance_m = s[kX] - release.x0_m;
        r.flight_time_s = t;
        r.landing_state = s;
        if (!(o.continue_past_ground && explicit_times && next_sample() <= last_wanted))
          done = true;
      }
    }
    if (landed && o.continue_past_ground && next_sample() > last_wanted) done = true;
    if (flag == Stepper::kTstop || t >= o.t_max_s) {
      if (!landed) {
        r.status = SimStatus::kTimeLimit;
        r.message = "still airborne at t_max_s = " + std::to_string(o.t_max_s) + " s";
        r.distance_m = std::numeric_limits<double>::quiet_NaN();
        r.flight_time_s = t;
        r.landing_state = s;
      }
      done = true;
    }
  }
  if (o.include_landing_sample && landed && !o.continue_past_ground &&
      (rows.empty() || rows[rows.size() - 8] < r.flight_time_s))
    push(r.flight_time_s, r.landing_state);
  r.n_steps = st.n_steps();
  r.n_rhs = st.n_rhs();
  const long n = static_cast<long>(rows.size() / 8);
  r.samples.resize(n, kNumCols);
  std::copy(rows.begin(), rows.end(), r.samples.data());
  if (r.status == SimStatus::kLanded) r.message = "landed";
  return r;
}

}  // namespace

Simulator::Simulator() : impl_(std::make_unique<Impl>()) {}
Simulator::~Simulator() = default;

SimResult Simulator::run(const FlightModel& model, const Environment& env, const Release& release,
                         const SimOptions& o) {
  release.validate();
  o.validate();
  model.javelin.validate();
  Impl& w = *impl_;
  const State s0 = release.initial_state();
  if (o.method == Method::kDopri5) {
    w.dopri.init(model, env, o.ground, o, s0);
    Dopri5Adaptor a{w.dopri};
    return run_flight(a, model, env, release, o, s0, w.rows);
  }
  w.model = &model;
  w.env = &env;
  w.ground = o.ground;
  w.error = nullptr;
  w.landed = false;
  w.setup(o, s0);
  CvodeStepper<Impl> st(w, o.t_max_s, o.max_steps);
  return run_flight(st, model, env, release, o, s0, w.rows);
}

SimResult simulate(const FlightModel& model, const Environment& env, const Release& release,
                   const SimOptions& options) {
  Simulator sim;
  return sim.run(model, env, release, options);
}

std::string SimResult::brief_report() const {
  std::ostringstream os;
  os.precision(6);
  os << (status == SimStatus::kLanded ? "landed" : "NOT LANDED (" + message + ")") << ": distance "
     << distance_m << " m, flight time " << flight_time_s << " s, apex " << apex_m << " m, alpha "
     << rad_to_deg(alpha_min_rad) << " .. " << rad_to_deg(alpha_max_rad) << " deg, phidot "
     << phidot_min_rad_s << " .. " << phidot_max_rad_s << " rad/s";
  if (time_beyond_table_s > 0.0)
    os << ", " << time_beyond_table_s << " s beyond the measured alpha range";
  os << " [" << n_steps << " steps, " << n_rhs << " RHS evaluations]";
  return os.str();
}

}  // namespace turbojav
