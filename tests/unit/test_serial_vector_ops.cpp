// The optimised serial N_Vector kernels (src/integrate/serial_vector_ops.cpp) against SUNDIALS' own serial
// vector, bit for bit: every operation, every special case of the linear sum (a, b = +-1, a = b,
// a = -b, in place), and the fused operations against SUNDIALS' generic fallback.
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cstring>
#include <random>
#include <vector>

#include "catch.hpp"
#include "integrate/serial_vector_ops.hpp"

namespace {

struct Pair {  // the same numbers in a stock serial vector and one with the fast ops
  N_Vector ref, fast;
};

class Vectors {
 public:
  explicit Vectors(int n) : n_(n) {
    SUNContext_Create(nullptr, &ctx_);
    proto_ref_ = N_VNew_Serial(n, ctx_);
    proto_fast_ = N_VNew_Serial(n, ctx_);
    turbojav::detail::use_fast_serial_ops(proto_fast_);
  }
  ~Vectors() {
    for (auto& p : made_) {
      N_VDestroy(p.ref);
      N_VDestroy(p.fast);
    }
    N_VDestroy(proto_ref_);
    N_VDestroy(proto_fast_);
    SUNContext_Free(&ctx_);
  }
  Pair make(std::mt19937& rng) {
    Pair p{N_VClone(proto_ref_), N_VClone(proto_fast_)};  // clones carry the ops table
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int i = 0; i < n_; ++i) NV_Ith_S(p.ref, i) = NV_Ith_S(p.fast, i) = u(rng);
    made_.push_back(p);
    return p;
  }

 private:
  int n_;
  SUNContext ctx_ = nullptr;
  N_Vector proto_ref_ = nullptr, proto_fast_ = nullptr;
  std::vector<Pair> made_;
};

bool same_bits(const Pair& p) {
  return std::memcmp(NV_DATA_S(p.ref), NV_DATA_S(p.fast), sizeof(double) * NV_LENGTH_S(p.ref)) == 0;
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("fast serial vector kernels equal SUNDIALS' serial vector bit for bit", "[unit]") {
  for (int n : {6, 7, 1}) {  // the flight state, and the generic loop
    INFO("length " << n);
    Vectors v(n);
    std::mt19937 rng(42 + n);
    const std::vector<double> coeffs = {1.0, -1.0, 0.3, -0.3, 2.5, 0.0};
    for (double a : coeffs)
      for (double b : coeffs) {
        INFO("a = " << a << ", b = " << b);
        Pair x = v.make(rng), y = v.make(rng), z = v.make(rng);
        N_VLinearSum(a, x.ref, b, y.ref, z.ref);
        N_VLinearSum(a, x.fast, b, y.fast, z.fast);
        REQUIRE(same_bits(z));
        N_VLinearSum(a, x.ref, b, y.ref, y.ref);  // in place, both operands
        N_VLinearSum(a, x.fast, b, y.fast, y.fast);
        REQUIRE(same_bits(y));
        N_VLinearSum(a, x.ref, b, y.ref, x.ref);
        N_VLinearSum(a, x.fast, b, y.fast, x.fast);
        REQUIRE(same_bits(x));
        N_VScale(a, x.ref, z.ref);
        N_VScale(a, x.fast, z.fast);
        REQUIRE(same_bits(z));
        N_VScale(b, z.ref, z.ref);
        N_VScale(b, z.fast, z.fast);
        REQUIRE(same_bits(z));
      }
    Pair x = v.make(rng), y = v.make(rng), w = v.make(rng), z = v.make(rng);
    N_VAbs(w.ref, w.ref);
    N_VAbs(w.fast, w.fast);
    REQUIRE(same_bits(w));
    REQUIRE(same_bits(N_VWrmsNorm(x.ref, w.ref), N_VWrmsNorm(x.fast, w.fast)));
    REQUIRE(same_bits(N_VWL2Norm(x.ref, w.ref), N_VWL2Norm(x.fast, w.fast)));
    REQUIRE(same_bits(N_VMaxNorm(x.ref), N_VMaxNorm(x.fast)));
    REQUIRE(same_bits(N_VMin(x.ref), N_VMin(x.fast)));
    REQUIRE(same_bits(N_VL1Norm(x.ref), N_VL1Norm(x.fast)));
    REQUIRE(same_bits(N_VDotProd(x.ref, y.ref), N_VDotProd(x.fast, y.fast)));
    N_VProd(x.ref, y.ref, z.ref), N_VProd(x.fast, y.fast, z.fast);
    REQUIRE(same_bits(z));
    N_VDiv(x.ref, w.ref, z.ref), N_VDiv(x.fast, w.fast, z.fast);
    REQUIRE(same_bits(z));
    N_VInv(w.ref, z.ref), N_VInv(w.fast, z.fast);
    REQUIRE(same_bits(z));
    N_VAddConst(x.ref, 0.7, z.ref), N_VAddConst(x.fast, 0.7, z.fast);
    REQUIRE(same_bits(z));
    N_VCompare(1.0, x.ref, z.ref), N_VCompare(1.0, x.fast, z.fast);
    REQUIRE(same_bits(z));
    N_VConst(0.25, z.ref), N_VConst(0.25, z.fast);
    REQUIRE(same_bits(z));
    REQUIRE(N_VInvTest(w.ref, z.ref) == N_VInvTest(w.fast, z.fast));
    REQUIRE(same_bits(z));

    // Fused operations: ours against SUNDIALS' generic fallback (the stock serial vector has
    // them switched off), for 1..4 vectors, into a new vector and in place.
    for (int m = 1; m <= 4; ++m) {
      INFO(m << " vectors");
      std::vector<double> c = {1.0, -0.5, 2.0, -1.0};
      std::vector<Pair> X;
      for (int k = 0; k < m; ++k) X.push_back(v.make(rng));
      std::vector<N_Vector> xr, xf;
      for (auto& p : X) {
        xr.push_back(p.ref);
        xf.push_back(p.fast);
      }
      Pair out = v.make(rng);
      REQUIRE(N_VLinearCombination(m, c.data(), xr.data(), out.ref) == 0);
      REQUIRE(N_VLinearCombination(m, c.data(), xf.data(), out.fast) == 0);
      REQUIRE(same_bits(out));
      REQUIRE(N_VLinearCombination(m, c.data(), xr.data(), xr[0]) == 0);  // z = X[0]
      REQUIRE(N_VLinearCombination(m, c.data(), xf.data(), xf[0]) == 0);
      REQUIRE(same_bits(X[0]));
      std::vector<Pair> Y, Z;
      for (int k = 0; k < m; ++k) {
        Y.push_back(v.make(rng));
        Z.push_back(v.make(rng));
      }
      std::vector<N_Vector> yr, yf, zr, zf;
      for (int k = 0; k < m; ++k) {
        yr.push_back(Y[k].ref), yf.push_back(Y[k].fast), zr.push_back(Z[k].ref),
            zf.push_back(Z[k].fast);
      }
      REQUIRE(N_VScaleAddMulti(m, c.data(), out.ref, yr.data(), zr.data()) == 0);
      REQUIRE(N_VScaleAddMulti(m, c.data(), out.fast, yf.data(), zf.data()) == 0);
      for (auto& p : Z) REQUIRE(same_bits(p));
      REQUIRE(N_VScaleAddMulti(m, c.data(), out.ref, yr.data(), yr.data()) == 0);  // in place
      REQUIRE(N_VScaleAddMulti(m, c.data(), out.fast, yf.data(), yf.data()) == 0);
      for (auto& p : Y) REQUIRE(same_bits(p));
    }
  }
}
