// Bit-identical, optimised serial N_Vector kernels; see serial_vector_ops.hpp for why.
#include "serial_vector_ops.hpp"

#include <cmath>

namespace turbojav::detail {
namespace {

using Real = realtype;

inline Real* data(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

// f(i) for i < n, fully unrolled for the flight state's n = 6 (most calls move 6 numbers).
template <class F>
inline void each(sunindextype n, F f) {
  if (n == 6) {
    f(0);
    f(1);
    f(2);
    f(3);
    f(4);
    f(5);
  } else {
    for (sunindextype i = 0; i < n; ++i) f(i);
  }
}

// y <- a x + y, with the serial vector's a = +-1 shortcuts (same rounding as a multiply by 1).
inline void axpy(Real a, N_Vector xv, N_Vector yv) {
  const Real* x = data(xv);
  Real* y = data(yv);
  const sunindextype n = length(xv);
  if (a == 1.0) {
    each(n, [&](sunindextype i) { y[i] += x[i]; });
  } else if (a == -1.0) {
    each(n, [&](sunindextype i) { y[i] -= x[i]; });
  } else {
    each(n, [&](sunindextype i) { y[i] += a * x[i]; });
  }
}

// The serial vector dispatches a x + b y to special cases whose rounding differs
// (c (x + y) is not c x + c y); the same order of tests is kept here.
void linear_sum(Real a, N_Vector xv, Real b, N_Vector yv, N_Vector zv) {
  if (b == 1.0 && zv == yv) return axpy(a, xv, yv);
  if (a == 1.0 && zv == xv) return axpy(b, yv, xv);
  const Real* x = data(xv);
  const Real* y = data(yv);
  Real* z = data(zv);
  const sunindextype n = length(xv);
  if (a == 1.0 && b == 1.0) {
    each(n, [&](sunindextype i) { z[i] = x[i] + y[i]; });
  } else if (a == 1.0 && b == -1.0) {
    each(n, [&](sunindextype i) { z[i] = x[i] - y[i]; });
  } else if (a == -1.0 && b == 1.0) {
    each(n, [&](sunindextype i) { z[i] = y[i] - x[i]; });
  } else if (a == 1.0) {
    each(n, [&](sunindextype i) { z[i] = b * y[i] + x[i]; });
  } else if (b == 1.0) {
    each(n, [&](sunindextype i) { z[i] = a * x[i] + y[i]; });
  } else if (a == -1.0) {
    each(n, [&](sunindextype i) { z[i] = b * y[i] - x[i]; });
  } else if (b == -1.0) {
    each(n, [&](sunindextype i) { z[i] = a * x[i] - y[i]; });
  } else if (a == b) {
    each(n, [&](sunindextype i) { z[i] = a * (x[i] + y[i]); });
  } else if (a == -b) {
    each(n, [&](sunindextype i) { z[i] = a * (x[i] - y[i]); });
  } else {
    each(n, [&](sunindextype i) { z[i] = a * x[i] + b * y[i]; });
  }
}

void scale(Real c, N_Vector xv, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  const sunindextype n = length(xv);
  if (zv == xv) {
    each(n, [&](sunindextype i) { z[i] *= c; });
  } else if (c == 1.0) {
    each(n, [&](sunindextype i) { z[i] = x[i]; });
  } else if (c == -1.0) {
    each(n, [&](sunindextype i) { z[i] = -x[i]; });
  } else {
    each(n, [&](sunindextype i) { z[i] = c * x[i]; });
  }
}

void set_const(Real c, N_Vector zv) {
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(zv); i < n; ++i) z[i] = c;
}

void prod(N_Vector xv, N_Vector yv, N_Vector zv) {
  const Real *x = data(xv), *y = data(yv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = x[i] * y[i];
}

void div(N_Vector xv, N_Vector yv, N_Vector zv) {
  const Real *x = data(xv), *y = data(yv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = x[i] / y[i];
}

void abs_value(N_Vector xv, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = std::fabs(x[i]);
}

void inv(N_Vector xv, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = 1.0 / x[i];
}

void add_const(N_Vector xv, Real b, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = x[i] + b;
}

Real dot(N_Vector xv, N_Vector yv) {
  const Real *x = data(xv), *y = data(yv);
  Real s = 0.0;
  for (sunindextype i = 0, n = length(xv); i < n; ++i) s += x[i] * y[i];
  return s;
}

Real max_norm(N_Vector xv) {
  const Real* x = data(xv);
  Real m = 0.0;
  for (sunindextype i = 0, n = length(xv); i < n; ++i)
    if (std::fabs(x[i]) > m) m = std::fabs(x[i]);
  return m;
}

Real wsqr_sum(N_Vector xv, N_Vector wv) {
  const Real *x = data(xv), *w = data(wv);
  Real s = 0.0;
  each(length(xv), [&](sunindextype i) {
    const Real p = x[i] * w[i];
    s += p * p;
  });
  return s;
}

Real wrms_norm(N_Vector xv, N_Vector wv) {
  return std::sqrt(wsqr_sum(xv, wv) / static_cast<Real>(length(xv)));
}

Real wl2_norm(N_Vector xv, N_Vector wv) { return std::sqrt(wsqr_sum(xv, wv)); }

Real min_value(N_Vector xv) {
  const Real* x = data(xv);
  Real m = x[0];
  for (sunindextype i = 1, n = length(xv); i < n; ++i)
    if (x[i] < m) m = x[i];
  return m;
}

Real l1_norm(N_Vector xv) {
  const Real* x = data(xv);
  Real s = 0.0;
  for (sunindextype i = 0, n = length(xv); i < n; ++i) s += std::fabs(x[i]);
  return s;
}

void compare(Real c, N_Vector xv, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  for (sunindextype i = 0, n = length(xv); i < n; ++i) z[i] = std::fabs(x[i]) >= c ? 1.0 : 0.0;
}

booleantype inv_test(N_Vector xv, N_Vector zv) {
  const Real* x = data(xv);
  Real* z = data(zv);
  booleantype ok = SUNTRUE;
  for (sunindextype i = 0, n = length(xv); i < n; ++i) {
    if (x[i] == 0.0)
      ok = SUNFALSE;
    else
      z[i] = 1.0 / x[i];
  }
  return ok;
}

// CVODE calls these two fused operations for its Nordsieck history; the serial vector leaves
// them unset, so SUNDIALS runs its generic fallback, which is reproduced here operation by
// operation (scale, then y += c x per term; z = y + a x per term through linear_sum).
int linear_combination(int nvec, Real* c, N_Vector* X, N_Vector z) {
  if (nvec < 1) return -1;
  scale(c[0], X[0], z);
  for (int i = 1; i < nvec; ++i) axpy(c[i], X[i], z);
  return 0;
}

int scale_add_multi(int nvec, Real* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) linear_sum(a[i], x, 1.0, Y[i], Z[i]);
  return 0;
}

}  // namespace

void use_fast_serial_ops(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = set_const;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = abs_value;
  o->nvinv = inv;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvmaxnorm = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvwsqrsumlocal = wsqr_sum;
  o->nvwl2norm = wl2_norm;
  o->nvmin = min_value;
  o->nvminlocal = min_value;
  o->nvmaxnormlocal = max_norm;
  o->nvl1norm = l1_norm;
  o->nvl1normlocal = l1_norm;
  o->nvdotprodlocal = dot;
  o->nvcompare = compare;
  o->nvinvtest = inv_test;
  o->nvinvtestlocal = inv_test;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
}

}  // namespace turbojav::detail
