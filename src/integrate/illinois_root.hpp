#pragma once
// Illinois regula falsi on [a, b] with g(a) > 0 >= g(b) (private to turbojav_sim): the root
// finder both Dormand-Prince integrators run on their dense output.

namespace turbojav::detail {

/// @return the first point found where g <= 0, within ttol of the root (at most 200 steps).
/// g_at(t) evaluates g on the interpolant at t.
template <class G>
double illinois_root(double a, double ga, double b, double gb, double ttol, G&& g_at) {
  int side = 0;
  for (int it = 0; it < 200 && b - a > ttol; ++it) {
    double m = b - gb * (b - a) / (gb - ga);
    if (!(m > a && m < b)) m = 0.5 * (a + b);
    const double gm = g_at(m);
    if (gm > 0.0) {
      a = m;
      ga = gm;
      if (side == 1) gb *= 0.5;
      side = 1;
    } else {
      b = m;
      gb = gm;
      if (side == -1) ga *= 0.5;
      side = -1;
    }
  }
  return b;
}

}  // namespace turbojav::detail
