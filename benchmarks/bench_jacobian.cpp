// bench_jacobian: per-throw Jacobian of the fit's outputs (issue 9, "use derivatives where they
// pay"), by every candidate method, timed and checked against a tight reference.
//
//   bench_jacobian [--reps N] [--only SUBSTRING] [--data DIR]
//
// Table (markdown) on stdout, per-column errors on stderr; results in
// benchmarks/jacobian_results.md. HREF_SCALE=s multiplies the reference steps (to check them).
//
// Outputs, as src/loop/fit.cpp sees one throw: x, y, phi at the field-camera frames (60 Hz from t = 0,
// every frame before the landing of the nominal flight) and the landing distance (from the
// ground root, so its derivative carries dt_land/dp). Parameters: the release (V0, theta0,
// phi0, phidot0, y0) and k of pitch_damping_quadratic, at the paper's Fig. 3 release, k = 0.9.
//
// Methods
//   fd_cvode / fd_dopri5   forward differences of full simulations (the public Simulator, as
//                          predict_throw() runs them), fit.cpp's steps;
//   cvodes_*               one CVODES run with 6 forward sensitivities (Adams, fixed point);
//                          sensitivity RHS by CVODES's internal DQ (pbar = |p|) or user-supplied
//                          J s + df/dp with J by central or forward differences of the
//                          RHS; with Debian's serial N_Vector (built without optimisation) or
//                          with compiled kernels installed in its ops table ("+fast vector ops",
//                          like src/integrate/serial_vector_ops.cpp does for the Simulator's CVODE);
//   var_dopri5_*           Dormand-Prince 5(4) on the state + variational equations (42
//                          components), J by central (or forward) differences of the RHS.
// Reference: 4-point central differences (O(h^4)) of CVODE rtol = atol = 1e-12 simulations.
//
// Only the public API (turbojav/*.hpp, turbojav_sim) plus CVODES directly. NOTE: CVODES and
// CVODE export the same symbol names; this program links libsundials_cvodes first, so the
// Simulator inside turbojav_sim also runs on CVODES's copy of the integrator (same 6.4 code for
// a run without sensitivities; the distance check below shows the numbers are CVODE's).
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/stats.hpp"
#include "integrate/dopri5_step.hpp"
#include "integrate/serial_vector_ops.hpp"
#include "turbojav/io.hpp"
#include "turbojav/release.hpp"
#include "turbojav/residuals.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;
using Clock = std::chrono::steady_clock;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
constexpr int NP = 6;
using PVec = Eigen::Matrix<double, NP, 1>;
using PMat = Eigen::Matrix<double, 6, NP>;  // d state / d p

namespace {

using turbojav::detail::median;  // src/common/stats.hpp

// ---------------------------------------------------------------------------------------------
// The problem: model without the fitted effect, the effect's k as parameter p[5].
struct Problem {
  FlightModel model0;  // no effects
  Environment env;
  std::vector<double> ts;  // frame times
  double damp_coef = 0.0;  // phiddot += k * damp_coef * w |w|
  int n_out() const { return 3 * static_cast<int>(ts.size()) + 1; }
};

Release release_of(const PVec& p) { return release_from_vector(p); }  // release.hpp's packing

// d initial state / d p.
PMat initial_sens(const PVec& p) {
  PMat S = PMat::Zero();
  S(kVx, 0) = std::cos(p[1]);
  S(kVy, 0) = std::sin(p[1]);
  S(kVx, 1) = -p[0] * std::sin(p[1]);
  S(kVy, 1) = p[0] * std::cos(p[1]);
  S(kPhi, 2) = 1.0;
  S(kPhidot, 3) = 1.0;
  S(kY, 4) = 1.0;
  return S;
}

// ---------------------------------------------------------------------------------------------
// (a), (b): full simulations through the public Simulator, exactly as predict_throw() does.
struct SimOut {
  Vec out;
  long n_rhs = 0, n_steps = 0;
  double flight_time = 0.0;
};

SimOut simulate_outputs(Simulator& sim, const Problem& pb, const PVec& p, Method meth,
                        double rtol) {
  FlightModel m = pb.model0;
  m.effects.push_back(make_effect("pitch_damping_quadratic", {p[5]}));
  SimOptions o;
  o.method = meth;
  o.rtol = o.atol = rtol;
  o.sample_times_s = pb.ts;
  o.continue_past_ground = true;
  o.include_landing_sample = false;
  const SimResult r = sim.run(m, pb.env, release_of(p), o);
  const int ns = static_cast<int>(pb.ts.size());
  if (r.samples.rows() != ns) throw std::runtime_error("sample count mismatch");
  SimOut s;
  s.out.resize(pb.n_out());
  for (int k = 0; k < ns; ++k) {
    s.out[3 * k] = r.samples(k, kColX);
    s.out[3 * k + 1] = r.samples(k, kColY);
    s.out[3 * k + 2] = r.samples(k, kColPhi);
  }
  s.out[3 * ns] = r.distance_m;
  s.n_rhs = r.n_rhs;
  s.n_steps = r.n_steps;
  s.flight_time = r.flight_time_s;
  return s;
}

struct JacResult {
  Vec out;  // outputs at p
  Mat J;    // n_out x NP
  long n_rhs = 0, n_steps = 0;
};

// fit.cpp's forward-difference steps: kNuisStep for the release, 1e-5 max(1, |k|) for k.
PVec fit_steps(const PVec& p) {
  PVec h;
  h << 1e-4, 1e-5, 1e-5, 1e-4, 1e-5, 1e-5 * std::max(1.0, std::fabs(p[5]));
  return h;
}

JacResult fd_jacobian(Simulator& sim, const Problem& pb, const PVec& p, Method meth, double rtol,
                      const PVec& h) {
  JacResult jr;
  SimOut base = simulate_outputs(sim, pb, p, meth, rtol);
  jr.out = base.out;
  jr.n_rhs = base.n_rhs;
  jr.n_steps = base.n_steps;
  jr.J.resize(pb.n_out(), NP);
  for (int j = 0; j < NP; ++j) {
    PVec q = p;
    q[j] += h[j];
    SimOut s = simulate_outputs(sim, pb, q, meth, rtol);
    jr.J.col(j) = (s.out - base.out) / h[j];
    jr.n_rhs += s.n_rhs;
    jr.n_steps += s.n_steps;
  }
  return jr;
}

// Reference: (8 (f(+h) - f(-h)) - (f(+2h) - f(-2h))) / (12 h), CVODE 1e-12.
Mat reference_jacobian(Simulator& sim, const Problem& pb, const PVec& p, const PVec& h) {
  Mat J(pb.n_out(), NP);
  for (int j = 0; j < NP; ++j) {
    auto at = [&](double m) {
      PVec q = p;
      q[j] += m * h[j];
      return simulate_outputs(sim, pb, q, Method::kAdams, 1e-12).out;
    };
    J.col(j) = (8.0 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12.0 * h[j]);
  }
  return J;
}

// ---------------------------------------------------------------------------------------------
// The RHS with k as a parameter, and its state Jacobian by differences.
struct Rhs {
  const Problem* pb = nullptr;
  double k = 0.9;
  long n_eval = 0;

  void f(double t, const double* y, double* dy) {
    State s;
    for (int i = 0; i < 6; ++i) s[i] = y[i];
    State d = state_derivative(pb->model0, pb->env, t, s);
    d[kPhidot] += k * pb->damp_coef * s[kPhidot] * std::fabs(s[kPhidot]);
    for (int i = 0; i < 6; ++i) dy[i] = d[i];
    ++n_eval;
  }
  // df/dk (only phiddot).
  double dfdk_phidot(const double* y) const {
    return pb->damp_coef * y[kPhidot] * std::fabs(y[kPhidot]);
  }
  // J = df/dy. Structure used: f = (Vx, Vy, ax, ay, phidot, phiddot) and no term depends on x, y
  // (true for the model and every effect of effects.hpp): rows 0, 1, 4 are exact, columns 0, 1
  // zero; rows 2, 3, 5 x columns 2..5 by central (8 RHS) or forward (4 RHS, f0 given) differences.
  void jac(double t, const double* y, const double* f0, bool central, double J[6][6]) {
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) J[r][c] = 0.0;
    J[kX][kVx] = 1.0;
    J[kY][kVy] = 1.0;
    J[kPhi][kPhidot] = 1.0;
    const double rel = central ? 6e-6 : 1.5e-8;  // ~eps^(1/3), ~eps^(1/2)
    double yp[6], fp[6], fm[6];
    for (int c = 2; c < 6; ++c) {
      for (int i = 0; i < 6; ++i) yp[i] = y[i];
      const double hh = rel * std::max(1.0, std::fabs(y[c]));
      volatile double tmp = y[c] + hh;
      const double h = tmp - y[c];
      yp[c] = y[c] + h;
      f(t, yp, fp);
      if (central) {
        yp[c] = y[c] - h;
        f(t, yp, fm);
        for (int r : {2, 3, 5}) J[r][c] = (fp[r] - fm[r]) / (2.0 * h);
      } else {
        for (int r : {2, 3, 5}) J[r][c] = (fp[r] - f0[r]) / h;
      }
    }
  }
};

// Outputs and their Jacobian from states and sensitivities at the frames and at the landing.
void fill_frame(JacResult& jr, int k, const double* y, const PMat& S) {
  jr.out[3 * k] = y[kX];
  jr.out[3 * k + 1] = y[kY];
  jr.out[3 * k + 2] = y[kPhi];
  jr.J.row(3 * k) = S.row(kX);
  jr.J.row(3 * k + 1) = S.row(kY);
  jr.J.row(3 * k + 2) = S.row(kPhi);
}
// Landing at y(t_L) = 0: dt_L/dp = -S_y / vy, d x_L / dp = S_x + vx dt_L/dp.
void fill_landing(JacResult& jr, int ns, const double* y, const PMat& S) {
  jr.out[3 * ns] = y[kX];
  const Eigen::Matrix<double, 1, NP> dt = -S.row(kY) / y[kVy];
  jr.J.row(3 * ns) = S.row(kX) + y[kVx] * dt;
}

// ---------------------------------------------------------------------------------------------
// Optional compiled serial N_Vector kernels for the CVODES run (Debian's libsundials_nvecserial
// is built without optimisation): the Simulator's own (src/integrate/serial_vector_ops.hpp,
// bit-identical to the serial vector), installed into the ops table of the vector CVODES clones
// all its vectors from. The vector-array operations of the sensitivities reach them through
// SUNDIALS's generic loops.

// ---------------------------------------------------------------------------------------------
// (c) CVODES forward sensitivities.
struct CvodesConfig {
  int ism = CV_STAGGERED;  // CV_STAGGERED or CV_SIMULTANEOUS
  bool user_fs = true;     // false: CVODES internal DQ (centered unless dq_forward)
  bool dq_forward = false;
  bool central_jac = true;  // user fS: J by central differences
  bool errcon = true;       // sensitivities in the local error test
  double rtol = 1e-9;
  bool fast_ops = false;  // compiled N_Vector kernels (use_fast_serial_ops) instead of Debian's
  std::string name() const {
    std::ostringstream os;
    os << "cvodes" << (fast_ops ? "+fast vector ops" : "") << " "
       << (ism == CV_STAGGERED ? "staggered" : "simultaneous") << ", "
       << (user_fs ? (central_jac ? "user fS (central-FD J)" : "user fS (forward-FD J)")
                   : (dq_forward ? "internal DQ forward" : "internal DQ centered"))
       << ", errconS " << (errcon ? "on" : "off");
    return os.str();
  }
};

class CvodesSens {
 public:
  CvodesSens(const Problem& pb, const CvodesConfig& c) : pb_(pb), c_(c) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create");
    rhs_.pb = &pb;
    y_ = N_VNew_Serial(6, ctx_);
    dky_ = N_VNew_Serial(6, ctx_);
    if (c.fast_ops)
      turbojav::detail::use_fast_serial_ops(y_);  // before any clone: clones copy the ops table
    yS_ = N_VCloneVectorArray(NP, y_);
    dkyS_ = N_VCloneVectorArray(NP, y_);
    for (int i = 0; i < 6; ++i) NV_Ith_S(y_, i) = 0.0;
    for (int j = 0; j < NP; ++j) N_VConst(0.0, yS_[j]);
    mem_ = CVodeCreate(CV_ADAMS, ctx_);
    chk(CVodeInit(mem_, f_cb, 0.0, y_), "CVodeInit");
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    chk(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    chk(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    chk(CVodeSStolerances(mem_, c.rtol, c.rtol), "CVodeSStolerances");
    chk(CVodeSetMaxNumSteps(mem_, 200000), "CVodeSetMaxNumSteps");
    chk(CVodeSetStopTime(mem_, 60.0), "CVodeSetStopTime");
    chk(CVodeRootInit(mem_, 2, g_cb), "CVodeRootInit");
    int dirs[2] = {-1, -1};
    chk(CVodeSetRootDirection(mem_, dirs), "CVodeSetRootDirection");
    CVodeSetNoInactiveRootWarn(mem_);
    chk(CVodeSensInit(mem_, NP, c.ism, c.user_fs ? fS_cb : nullptr, yS_), "CVodeSensInit");
    // p: the RHS reads k from p_[5] (the DQ perturbs it); the release enters only through yS0.
    for (int j = 0; j < NP; ++j) plist_[j] = j;
    pbar_.fill(1.0);  // set again per run (CVODES copies pbar)
    chk(CVodeSetSensParams(mem_, p_.data(), pbar_.data(), plist_.data()), "CVodeSetSensParams");
    if (!c.user_fs)
      chk(CVodeSetSensDQMethod(mem_, c.dq_forward ? CV_FORWARD : CV_CENTERED, 0.0),
          "CVodeSetSensDQMethod");
    chk(CVodeSetSensErrCon(mem_, c.errcon ? SUNTRUE : SUNFALSE), "CVodeSetSensErrCon");
    if (c.ism == CV_SIMULTANEOUS) {
      nlsS_ = SUNNonlinSol_FixedPointSens(NP + 1, y_, 0, ctx_);
      chk(CVodeSetNonlinearSolverSensSim(mem_, nlsS_), "CVodeSetNonlinearSolverSensSim");
    } else {
      nlsS_ = SUNNonlinSol_FixedPointSens(NP, y_, 0, ctx_);
      chk(CVodeSetNonlinearSolverSensStg(mem_, nlsS_), "CVodeSetNonlinearSolverSensStg");
    }
  }
  ~CvodesSens() {
    CVodeFree(&mem_);
    SUNNonlinSolFree(nls_);
    SUNNonlinSolFree(nlsS_);
    N_VDestroyVectorArray(yS_, NP);
    N_VDestroyVectorArray(dkyS_, NP);
    N_VDestroy(y_);
    N_VDestroy(dky_);
    SUNContext_Free(&ctx_);
  }

  JacResult run(const PVec& p) {
    for (int j = 0; j < NP; ++j) {
      p_[j] = p[j];
      pbar_[j] = std::fabs(p[j]);  // scales of the DQ increments and of the EE tolerances
    }
    rhs_.k = p[5];
    rhs_.n_eval = 0;
    landed_ = false;
    const State s0 = release_of(p).initial_state();
    const PMat S0 = initial_sens(p);
    for (int i = 0; i < 6; ++i) NV_Ith_S(y_, i) = s0[i];
    for (int j = 0; j < NP; ++j)
      for (int i = 0; i < 6; ++i) NV_Ith_S(yS_[j], i) = S0(i, j);
    chk(CVodeReInit(mem_, 0.0, y_), "CVodeReInit");
    chk(CVodeSensReInit(mem_, c_.ism, yS_), "CVodeSensReInit");
    chk(CVodeSetSensParams(mem_, p_.data(), pbar_.data(), plist_.data()), "CVodeSetSensParams");
    chk(CVodeSensEEtolerances(mem_), "CVodeSensEEtolerances");  // rtolS = rtol, atolS = atol/|pbar|

    JacResult jr;
    const int ns = static_cast<int>(pb_.ts.size());
    jr.out.resize(pb_.n_out());
    jr.J.resize(pb_.n_out(), NP);
    size_t next = 0;
    while (next < pb_.ts.size() && pb_.ts[next] <= 0.0) {
      fill_frame(jr, static_cast<int>(next), s0.data(), S0);
      ++next;
    }
    double t = 0.0;
    PMat S;
    double yv[6];
    for (;;) {
      const int flag = CVode(mem_, 60.0, y_, &t, CV_ONE_STEP);
      if (flag < 0) throw std::runtime_error(std::string("CVode: ") + CVodeGetReturnFlagName(flag));
      for (; next < pb_.ts.size() && pb_.ts[next] <= t; ++next) {
        chk(CVodeGetDky(mem_, pb_.ts[next], 0, dky_), "CVodeGetDky");
        chk(CVodeGetSensDky(mem_, pb_.ts[next], 0, dkyS_), "CVodeGetSensDky");
        to_mat(dkyS_, S);
        for (int i = 0; i < 6; ++i) yv[i] = NV_Ith_S(dky_, i);
        fill_frame(jr, static_cast<int>(next), yv, S);
      }
      if (flag == CV_ROOT_RETURN) {
        int found[2] = {0, 0};
        CVodeGetRootInfo(mem_, found);
        if (found[0]) {
          double tr = 0.0;
          chk(CVodeGetSens(mem_, &tr, yS_), "CVodeGetSens");
          to_mat(yS_, S);
          for (int i = 0; i < 6; ++i) yv[i] = NV_Ith_S(y_, i);
          fill_landing(jr, ns, yv, S);
          break;
        }
      }
      if (flag == CV_TSTOP_RETURN) throw std::runtime_error("no landing");
    }
    if (next != pb_.ts.size()) throw std::runtime_error("frames after the landing");
    long nst = 0, nfe = 0, nfeS = 0;
    CVodeGetNumSteps(mem_, &nst);
    CVodeGetNumRhsEvals(mem_, &nfe);
    CVodeGetNumRhsEvalsSens(mem_, &nfeS);  // RHS calls of the internal DQ
    jr.n_steps = nst;
    jr.n_rhs = rhs_.n_eval;  // every RHS evaluation: CVODE's, the DQ's and the user fS's
    (void)nfe;
    (void)nfeS;
    return jr;
  }

 private:
  static void chk(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string(what) + " failed: " + std::to_string(flag));
  }
  static void to_mat(N_Vector* v, PMat& S) {
    for (int j = 0; j < NP; ++j)
      for (int i = 0; i < 6; ++i) S(i, j) = NV_Ith_S(v[j], i);
  }
  static int f_cb(realtype t, N_Vector y, N_Vector ydot, void* ud) {
    auto* self = static_cast<CvodesSens*>(ud);
    self->rhs_.k = self->p_[5];  // the internal DQ perturbs p_[5]
    self->rhs_.f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    for (int i = 0; i < 6; ++i)
      if (!std::isfinite(NV_Ith_S(ydot, i))) return 1;
    return 0;
  }
  static int g_cb(realtype, N_Vector y, realtype* g, void* ud) {
    auto* self = static_cast<CvodesSens*>(ud);
    g[0] = self->landed_ ? 1.0 : NV_Ith_S(y, kY);
    g[1] = NV_Ith_S(y, kVy);
    return 0;
  }
  static int fS_cb(int Ns, realtype t, N_Vector y, N_Vector ydot, N_Vector* yS, N_Vector* ySdot,
                   void* ud, N_Vector, N_Vector) {
    auto* self = static_cast<CvodesSens*>(ud);
    const double* yy = N_VGetArrayPointer(y);
    double J[6][6];
    self->rhs_.jac(t, yy, N_VGetArrayPointer(ydot), self->c_.central_jac, J);
    const double dk = self->rhs_.dfdk_phidot(yy);
    for (int j = 0; j < Ns; ++j) {
      const double* s = N_VGetArrayPointer(yS[j]);
      double* d = N_VGetArrayPointer(ySdot[j]);
      for (int r = 0; r < 6; ++r) {
        double a = 0.0;
        for (int c = 0; c < 6; ++c) a += J[r][c] * s[c];
        d[r] = a;
      }
      if (j == 5) d[kPhidot] += dk;
    }
    return 0;
  }

  const Problem& pb_;
  CvodesConfig c_;
  Rhs rhs_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, dky_ = nullptr;
  N_Vector* yS_ = nullptr;
  N_Vector* dkyS_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr, nlsS_ = nullptr;
  std::array<double, NP> p_{}, pbar_{};
  std::array<int, NP> plist_{};
  bool landed_ = false;
};

// ---------------------------------------------------------------------------------------------
// (d) Dopri5 on state + variational equations, z = (y, S e_0, ..., S e_5), 42 components.
using namespace turbojav::detail::dopri5;  // the step of src/ (dopri5_step.hpp), one implementation

struct VarConfig {
  double rtol = 1e-9;
  bool errcon_sens = false;  // sensitivities in the error norm (atolS = atol / |p|)
  bool central_jac = true;
  std::string name() const {
    std::ostringstream os;
    os << "variational dopri5, " << (central_jac ? "central-FD J" : "forward-FD J")
       << ", error test " << (errcon_sens ? "state + sensitivities" : "state only");
    return os.str();
  }
};

class VarDopri5 {
 public:
  static constexpr int N = 6 + 6 * NP;
  using Z = std::array<double, N>;
  VarDopri5(const Problem& pb, const VarConfig& c) : pb_(pb), c_(c) { rhs_.pb = &pb; }

  void F(double t, const double* z, double* dz) {
    rhs_.f(t, z, dz);
    double J[6][6];
    rhs_.jac(t, z, dz, c_.central_jac, J);
    const double dk = rhs_.dfdk_phidot(z);
    for (int j = 0; j < NP; ++j) {
      const double* s = z + 6 + 6 * j;
      double* d = dz + 6 + 6 * j;
      for (int r = 0; r < 6; ++r) {
        double a = 0.0;
        for (int cc = 2; cc < 6; ++cc) a += J[r][cc] * s[cc];
        d[r] = a;
      }
      if (j == 5) d[kPhidot] += dk;
    }
  }

  JacResult run(const PVec& p) {
    rhs_.k = p[5];
    rhs_.n_eval = 0;
    const double rtol = c_.rtol, atol = c_.rtol;
    std::array<double, N> atolv;
    for (int i = 0; i < 6; ++i) atolv[i] = atol;
    for (int j = 0; j < NP; ++j)
      for (int i = 0; i < 6; ++i) atolv[6 + 6 * j + i] = atol / std::fabs(p[j]);
    const int nerr = c_.errcon_sens ? N : 6;

    const State s0 = release_of(p).initial_state();
    const PMat S0 = initial_sens(p);
    Z y0, y1, k1, k2, k3, k4, k5, k6, k7, yt;
    for (int i = 0; i < 6; ++i) y0[i] = s0[i];
    for (int j = 0; j < NP; ++j)
      for (int i = 0; i < 6; ++i) y0[6 + 6 * j + i] = S0(i, j);
    std::array<double, 5 * N> cont;
    JacResult jr;
    const int ns = static_cast<int>(pb_.ts.size());
    jr.out.resize(pb_.n_out());
    jr.J.resize(pb_.n_out(), NP);
    auto emit = [&](int k, const Z& z) {
      PMat S;
      for (int j = 0; j < NP; ++j)
        for (int i = 0; i < 6; ++i) S(i, j) = z[6 + 6 * j + i];
      fill_frame(jr, k, z.data(), S);
    };
    auto dense = [&](double t0, double h, double ts, Z& z) {
      dense_eval<N>(N, (ts - t0) / h, cont.data(), N, z.data());
    };
    size_t next = 0;
    while (next < pb_.ts.size() && pb_.ts[next] <= 0.0) emit(static_cast<int>(next++), y0);

    F(0.0, y0.data(), k1.data());
    // Starting step of the library's Dopri5 (Hairer), on the state components.
    double h = initial_step<6>(y0.data(), k1.data(), rtol, atol, 60.0,
                               [&](double tt, const double* yy, double* ff) {
                                 rhs_.f(tt, yy, ff);
                                 return true;
                               });
    double t = 0.0;
    StepControl control;
    const StepArrays arrays{y0.data(), k1.data(), k2.data(), k3.data(), k4.data(),
                            k5.data(), k6.data(), k7.data(), yt.data(), y1.data()};
    long nsteps = 0;
    for (;;) {
      double hh = h;
      double tn = 0.0;
      for (;;) {
        tn = t + hh;
        stages<N>(N, t, hh, tn, arrays, [&](double ts, const double* z, double* k) {
          F(ts, z, k);
          return true;
        });
        double err = 0.0;
        for (int i = 0; i < nerr; ++i) {
          const double e = error_estimate(arrays, hh, i);
          const double sk = atolv[i] + rtol * std::max(std::fabs(y0[i]), std::fabs(y1[i]));
          err += (e / sk) * (e / sk);
        }
        err = std::sqrt(err / nerr);
        if (err <= 1.0) {
          h = control.next_after_accept(hh, err);
          dense_coefficients<N>(N, hh, arrays, cont.data(), N);
          ++nsteps;
          break;
        }
        hh = StepControl::retry_after_reject(hh, err);
      }
      // Landing root on the interpolant (Illinois), before the frames past it.
      double t_land = std::numeric_limits<double>::infinity();
      if (y0[kY] > 0.0 && y1[kY] <= 0.0) {
        double a = t, b = tn, ga = y0[kY], gb = y1[kY];
        int side = 0;
        Z zm;
        const double ttol = 1e-14 * std::max(1.0, tn);
        for (int it = 0; it < 200 && b - a > ttol; ++it) {
          double m = b - gb * (b - a) / (gb - ga);
          if (!(m > a && m < b)) m = 0.5 * (a + b);
          dense(t, hh, m, zm);
          if (zm[kY] > 0.0) {
            a = m, ga = zm[kY];
            if (side == 1) gb *= 0.5;
            side = 1;
          } else {
            b = m, gb = zm[kY];
            if (side == -1) ga *= 0.5;
            side = -1;
          }
        }
        t_land = b;
      }
      for (; next < pb_.ts.size() && pb_.ts[next] <= std::min(tn, t_land); ++next) {
        Z z;
        dense(t, hh, pb_.ts[next], z);
        emit(static_cast<int>(next), z);
      }
      if (std::isfinite(t_land)) {
        Z z;
        dense(t, hh, t_land, z);
        PMat S;
        for (int j = 0; j < NP; ++j)
          for (int i = 0; i < 6; ++i) S(i, j) = z[6 + 6 * j + i];
        fill_landing(jr, ns, z.data(), S);
        break;
      }
      t = tn;
      y0 = y1;
      k1 = k7;
      if (t > 60.0) throw std::runtime_error("no landing");
    }
    if (next != pb_.ts.size()) throw std::runtime_error("frames after the landing");
    jr.n_steps = nsteps;
    jr.n_rhs = rhs_.n_eval;
    return jr;
  }

 private:
  const Problem& pb_;
  VarConfig c_;
  Rhs rhs_;
};

// ---------------------------------------------------------------------------------------------
// Accuracy measures. Rows weighted by the fit's sigmas (residual units).
struct Weights {
  Vec w;
};
Vec row_weights(const Problem& pb, double s_pos, double s_phi, double s_tape) {
  const int ns = static_cast<int>(pb.ts.size());
  Vec w(pb.n_out());
  for (int k = 0; k < ns; ++k) {
    w[3 * k] = w[3 * k + 1] = 1.0 / s_pos;
    w[3 * k + 2] = 1.0 / s_phi;
  }
  w[3 * ns] = 1.0 / s_tape;
  return w;
}

// max over columns of |W (J - Jref)|_2 / |W Jref|_2, and the same for the landing row alone.
double col_error(const Mat& J, const Mat& Jr, const Vec& w) {
  double e = 0.0;
  for (int j = 0; j < NP; ++j)
    e = std::max(
        e, (w.asDiagonal() * (J.col(j) - Jr.col(j))).norm() / (w.asDiagonal() * Jr.col(j)).norm());
  return e;
}
double landing_row_error(const Mat& J, const Mat& Jr, const PVec& scale) {
  // d distance / d p_j scaled by a typical p_j change, relative to the largest such entry.
  const int r = static_cast<int>(J.rows()) - 1;
  double num = 0.0, den = 0.0;
  for (int j = 0; j < NP; ++j) {
    num = std::max(num, std::fabs((J(r, j) - Jr(r, j)) * scale[j]));
    den = std::max(den, std::fabs(Jr(r, j) * scale[j]));
  }
  return num / den;
}

struct StepCmp {
  double rel_prior = 0.0, rel_noprior = 0.0, dk_prior = 0.0, dk_noprior = 0.0;
};
// Gauss-Newton step for the weighted residual r: (A^T A + P) dp = -A^T r, A = W J.
PVec gn_step(const Mat& J, const Vec& w, const Vec& r, const PVec& prior_inv_var) {
  const Mat A = w.asDiagonal() * J;
  Mat N = A.transpose() * A;
  for (int j = 0; j < NP; ++j) N(j, j) += prior_inv_var[j];
  return N.ldlt().solve(-A.transpose() * r);
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = TURBOJAV_BENCH_DATA_DIR;
  int reps = 31;
  std::string only;  // run only the cases whose name contains this
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc)
      only = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc)
      data = argv[++i];
    else {
      std::cerr << "usage: bench_jacobian [--reps N] [--only SUBSTRING] [--data DIR]\n";
      return 2;
    }
  }
  try {
    Problem pb;
    pb.model0.aero = read_aero_csv(data + "/aero_coefficients.csv");
    pb.model0.javelin = read_javelin_json(data + "/javelin.json");
    {
      const JavelinModel& j = pb.model0.javelin;
      const double L = j.length_m;
      pb.damp_coef = -0.5 * pb.env.air.rho_kgm3 * L * L * L * j.side_area_m2() / j.inertia_kgm2;
    }
    const Release rel = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
    PVec p;
    p << rel.V0_mps, rel.theta0_rad, rel.phi0_rad, rel.phidot0_rad_s, rel.y0_m, 0.9;

    Simulator sim;
    // Frame grid: 60 Hz from t = 0, every frame before the nominal landing (as the campaign's
    // field tracks: the last frame is the last one above ground).
    double t_land = 0.0;
    {
      FlightModel m = pb.model0;
      m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
      SimOptions o;
      o.rtol = o.atol = 1e-12;
      const SimResult r = sim.run(m, pb.env, rel, o);
      t_land = r.flight_time_s;
      std::printf("Fig. 3 release, k = 0.9: distance %.9f m, flight time %.6f s (CVODE 1e-12)\n",
                  r.distance_m, r.flight_time_s);
      SimOptions o9;
      const SimResult r9 = sim.run(m, pb.env, rel, o9);
      std::printf(
          "default CVODE 1e-9 distance through this binary: %.14f m (must equal jav_sim simulate "
          "--k 0.9)\n",
          r9.distance_m);
    }
    for (int k = 0; k / 60.0 < t_land; ++k) pb.ts.push_back(k / 60.0);
    const int ns = static_cast<int>(pb.ts.size());
    std::printf(
        "frames: %d (t = 0 .. %.4f s at 60 Hz), outputs %d (x, y, phi per frame + distance), "
        "parameters %d\n",
        ns, pb.ts.back(), pb.n_out(), NP);
    std::printf("load average at start: ");
    {
      FILE* f = std::fopen("/proc/loadavg", "r");
      char buf[128] = {0};
      if (f && std::fgets(buf, sizeof buf, f)) std::printf("%s", buf);
      if (f) std::fclose(f);
    }

    // Reference and its own uncertainty (two step sets).
    PVec href;
    href << 1e-2, 1e-3, 3e-3, 3e-3, 3e-3, 3e-3;  // per column: smallest h vs 2h difference
    if (const char* e = std::getenv("HREF_SCALE")) href *= std::atof(e);
    const Mat Jref = reference_jacobian(sim, pb, p, href);
    const Mat Jref2 = reference_jacobian(sim, pb, p, 2.0 * href);
    const Vec w = row_weights(pb, 0.02, deg_to_rad(1.0), 0.05);
    PVec pscale;  // typical parameter changes (prior sigmas; k: 0.01)
    pscale << 0.15, deg_to_rad(0.5), deg_to_rad(1.0), 0.5, 0.03, 0.01;
    std::printf(
        "reference: 4-point central differences, CVODE 1e-12, h = (%g, %g, %g, %g, %g, %g); "
        "h vs 2h: column error %.1e, distance row %.1e\n",
        href[0], href[1], href[2], href[3], href[4], href[5], col_error(Jref, Jref2, w),
        landing_row_error(Jref, Jref2, pscale));
    std::printf("reference h vs 2h per column: ");
    for (int j = 0; j < NP; ++j)
      std::printf("%.1e ", (w.asDiagonal() * (Jref.col(j) - Jref2.col(j))).norm() /
                               (w.asDiagonal() * Jref.col(j)).norm());
    std::printf("\nreference columns |W J_j|: ");
    for (int j = 0; j < NP; ++j) std::printf("%.3g ", (w.asDiagonal() * Jref.col(j)).norm());
    std::printf("\nreference d distance / d p: ");
    for (int j = 0; j < NP; ++j) std::printf("%.6g ", Jref(pb.n_out() - 1, j));
    std::printf("\n");

    // A realistic residual: 'measured' = truth (release off by about one prior sigma, k 0.95)
    // + noise 2 cm / 1 deg / 5 cm tape; residual at p from the reference simulation.
    Vec r;
    {
      PVec ptrue = p;
      ptrue += (PVec() << 0.1, deg_to_rad(0.3), deg_to_rad(-0.5), 0.2, 0.02, 0.05).finished();
      Vec meas = simulate_outputs(sim, pb, ptrue, Method::kAdams, 1e-12).out;
      std::mt19937 rng(9);
      std::normal_distribution<double> g(0.0, 1.0);
      for (int i = 0; i < meas.size(); ++i) meas[i] += g(rng) / w[i];
      const Vec sim0 = simulate_outputs(sim, pb, p, Method::kAdams, 1e-12).out;
      r = w.asDiagonal() * (sim0 - meas);
    }
    PVec prior_iv, no_prior = PVec::Zero();
    for (int j = 0; j < 5; ++j) prior_iv[j] = 1.0 / (pscale[j] * pscale[j]);
    prior_iv[5] = 0.0;
    const PVec dref_p = gn_step(Jref, w, r, prior_iv), dref_n = gn_step(Jref, w, r, no_prior);
    {
      const Mat A = w.asDiagonal() * Jref;
      Eigen::JacobiSVD<Mat> svd(A);
      const auto sv = svd.singularValues();
      std::printf(
          "residual: %d entries, |r|^2 = %.1f; cond(W J) = %.2e; reference GN step dk = %+.6f "
          "(with release priors), %+.6f (without)\n",
          static_cast<int>(r.size()), r.squaredNorm(), sv[0] / sv[NP - 1], dref_p[5], dref_n[5]);
    }

    struct Row {
      std::string name;
      double rtol;
      double t_med, t_min;
      long n_rhs, n_steps;
      double col_err, dist_err, step_p, step_n, dk_p, dk_n;
    };
    std::vector<Row> rows;
    // Every case is registered first, then timed in interleaved rounds (one call of each case
    // per round), so that the load of the shared machine weighs on every case alike.
    struct Case {
      std::string name;
      double rtol;
      std::function<JacResult()> fn;
    };
    std::vector<Case> cases;
    auto measure = [&](const std::string& name, double rtol, std::function<JacResult()> fn) {
      if (only.empty() || name.find(only) != std::string::npos)
        cases.push_back({name, rtol, std::move(fn)});
    };
    auto run_cases = [&] {
      std::vector<JacResult> first;
      for (auto& c : cases) first.push_back(c.fn());  // warm-up and the numbers
      std::vector<std::vector<double>> tv(cases.size());
      for (int i = 0; i < reps; ++i)
        for (size_t c = 0; c < cases.size(); ++c) {
          const auto t0 = Clock::now();
          JacResult q = cases[c].fn();
          tv[c].push_back(std::chrono::duration<double>(Clock::now() - t0).count());
          if (q.J.size() == 0) std::cerr << "";
        }
      for (size_t c = 0; c < cases.size(); ++c) {
        const JacResult& jr = first[c];
        Row row;
        row.name = cases[c].name;
        row.rtol = cases[c].rtol;
        row.t_med = median(tv[c]);
        row.t_min = *std::min_element(tv[c].begin(), tv[c].end());
        row.n_rhs = jr.n_rhs;
        row.n_steps = jr.n_steps;
        row.col_err = col_error(jr.J, Jref, w);
        row.dist_err = landing_row_error(jr.J, Jref, pscale);
        const PVec sp = gn_step(jr.J, w, r, prior_iv), sn = gn_step(jr.J, w, r, no_prior);
        auto rel = [&](const PVec& a, const PVec& b) {
          return ((a - b).cwiseQuotient(pscale)).norm() / (b.cwiseQuotient(pscale)).norm();
        };
        row.step_p = rel(sp, dref_p);
        row.step_n = rel(sn, dref_n);
        row.dk_p = std::fabs(sp[5] - dref_p[5]) / std::fabs(dref_p[5]);
        row.dk_n = std::fabs(sn[5] - dref_n[5]) / std::fabs(dref_n[5]);
        rows.push_back(row);
        std::fprintf(stderr, "  %-78s rtol %g %9.1f us  rhs %7ld  col err", row.name.c_str(),
                     row.rtol, row.t_med * 1e6, row.n_rhs);
        for (int j = 0; j < NP; ++j)
          std::fprintf(stderr, " %.1e",
                       (w.asDiagonal() * (jr.J.col(j) - Jref.col(j))).norm() /
                           (w.asDiagonal() * Jref.col(j)).norm());
        std::fprintf(stderr, "\n");
      }
    };

    const PVec hfit = fit_steps(p);
    // (a) what fit does today.
    measure("fd_cvode (fit today: forward differences, 7 simulations)", 1e-9,
            [&] { return fd_jacobian(sim, pb, p, Method::kAdams, 1e-9, hfit); });
    // (b) forward differences with Dopri5.
    for (double tol : {1e-9, 1e-10})
      measure("fd_dopri5 (forward differences, 7 simulations)", tol,
              [&, tol] { return fd_jacobian(sim, pb, p, Method::kDopri5, tol, hfit); });
    // The same with 10x larger steps (truncation vs integrator noise).
    measure("fd_cvode, 10x fit's steps", 1e-9,
            [&] { return fd_jacobian(sim, pb, p, Method::kAdams, 1e-9, 10.0 * hfit); });
    measure("fd_dopri5, 10x fit's steps", 1e-9,
            [&] { return fd_jacobian(sim, pb, p, Method::kDopri5, 1e-9, 10.0 * hfit); });
    // One simulation alone (the cost unit of the fit).
    measure("one simulation, cvode (no Jacobian)", 1e-9, [&] {
      JacResult jr;
      SimOut s = simulate_outputs(sim, pb, p, Method::kAdams, 1e-9);
      jr.out = s.out;
      jr.J = Jref;
      jr.n_rhs = s.n_rhs;
      jr.n_steps = s.n_steps;
      return jr;
    });
    measure("one simulation, dopri5 (no Jacobian)", 1e-9, [&] {
      JacResult jr;
      SimOut s = simulate_outputs(sim, pb, p, Method::kDopri5, 1e-9);
      jr.out = s.out;
      jr.J = Jref;
      jr.n_rhs = s.n_rhs;
      jr.n_steps = s.n_steps;
      return jr;
    });
    // (c) CVODES forward sensitivities.
    std::vector<CvodesConfig> cc;
    for (int ism : {CV_STAGGERED, CV_SIMULTANEOUS})
      for (bool user : {true, false})
        for (bool ec : {true, false}) {
          CvodesConfig c;
          c.ism = ism;
          c.user_fs = user;
          c.errcon = ec;
          cc.push_back(c);
        }
    {
      CvodesConfig c;  // forward DQ for completeness
      c.user_fs = false;
      c.dq_forward = true;
      c.errcon = false;
      cc.push_back(c);
      c = CvodesConfig();
      c.central_jac = false;
      c.errcon = false;
      cc.push_back(c);
      for (double tol : {1e-8, 1e-10}) {
        c = CvodesConfig();
        c.errcon = false;
        c.rtol = tol;
        cc.push_back(c);
      }
      // The main configurations again with compiled vector kernels.
      for (int ism : {CV_STAGGERED, CV_SIMULTANEOUS})
        for (bool ec : {false, true}) {
          c = CvodesConfig();
          c.fast_ops = true;
          c.ism = ism;
          c.errcon = ec;
          // Forward-difference J with the simultaneous corrector stalls (step size -> 0 at
          // t = 0.03 s, with or without these kernels): its noise defeats the fixed-point
          // convergence test on the sensitivities. Central J there.
          c.central_jac = ec || ism == CV_SIMULTANEOUS;
          cc.push_back(c);
        }
      c = CvodesConfig();
      c.fast_ops = true;
      c.user_fs = false;
      c.errcon = false;
      cc.push_back(c);
    }
    std::vector<std::unique_ptr<CvodesSens>> cvs;
    for (const auto& c : cc) {
      cvs.push_back(std::make_unique<CvodesSens>(pb, c));
      CvodesSens* cs = cvs.back().get();
      measure(c.name(), c.rtol, [cs, &p] { return cs->run(p); });
    }
    // (d) Dopri5 on the variational equations.
    std::vector<VarConfig> vc;
    for (bool ec : {false, true})
      for (bool cj : {true, false}) {
        VarConfig v;
        v.errcon_sens = ec;
        v.central_jac = cj;
        vc.push_back(v);
      }
    for (double tol : {1e-6, 1e-7, 1e-8, 1e-10, 1e-12}) {
      VarConfig v;
      v.rtol = tol;
      v.central_jac = tol > 1e-9 ? false : true;
      vc.push_back(v);
    }
    std::vector<std::unique_ptr<VarDopri5>> vds;
    for (const auto& v : vc) {
      vds.push_back(std::make_unique<VarDopri5>(pb, v));
      VarDopri5* vd = vds.back().get();
      measure(v.name(), v.rtol, [vd, &p] { return vd->run(p); });
    }
    run_cases();

    std::printf("load average at end: ");
    {
      FILE* f = std::fopen("/proc/loadavg", "r");
      char buf[128] = {0};
      if (f && std::fgets(buf, sizeof buf, f)) std::printf("%s", buf);
      if (f) std::fclose(f);
    }
    std::printf(
        "\n| method | rtol = atol | median time | min time | steps | RHS evals | max column error "
        "| distance-row error | GN step error (priors) | GN step error (no priors) | dk error "
        "(priors) "
        "| dk error (no priors) |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (const auto& rw : rows) {
      std::printf("| %s | %g | %.0f us | %.0f us | %ld | %ld |", rw.name.c_str(), rw.rtol,
                  rw.t_med * 1e6, rw.t_min * 1e6, rw.n_steps, rw.n_rhs);
      if (rw.name.find("no Jacobian") != std::string::npos)
        std::printf(" - | - | - | - | - | - |\n");
      else
        std::printf(" %.1e | %.1e | %.1e | %.1e | %.1e | %.1e |\n", rw.col_err, rw.dist_err,
                    rw.step_p, rw.step_n, rw.dk_p, rw.dk_n);
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_jacobian: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
