#pragma once
// The turbo-jav's side-view outline, shared by the footage renderer (which draws it) and the
// tracker's silhouette fit (which fits its blurred along-axis profile): an ogive tip, the tube
// and two fins seen edge-on that flare linearly to the trailing edge. Private to src/tracker/.
//
// Half-width r(a) at the distance a from the tip along the axis [m]:
//   tip   0 <= a <= c:        r = R (1 - (1 - a / c)^2)          (ogive, c = tip_length_m)
//   tube  c <= a <= a_f:      r = R                               (a_f = fin_root_m)
//   fins  a_f <= a <= l:      r = R + (F - R) (a - a_f) / (l - a_f)  (F = fin_half_span_m)
// R = 0.4 d (the visible tube, d the body diameter), c = 0.1 l, a_f = 0.78 l, F = max(R, span/2)
// with the fin span 0.13 m at the trailing edge.
#include <algorithm>
#include <array>

#include "turbojav/javelin.hpp"

namespace turbojav::track_detail {

struct JavelinOutline {
  double length_m = 0.696;         ///< l
  double tip_length_m = 0.0696;    ///< c, the ogive's length
  double tube_half_width_m = 0.0;  ///< R
  double fin_root_m = 0.0;         ///< a_f, where the fins start to flare
  double fin_half_span_m = 0.065;  ///< F, half the span at the trailing edge

  static constexpr double kDefaultFinSpan_m = 0.13;

  /// The turbo-jav's outline for the model's length and diameter.
  static JavelinOutline turbo_jav(const JavelinModel& jm, double fin_span_m = kDefaultFinSpan_m) {
    JavelinOutline o;
    o.length_m = jm.length_m;
    o.tube_half_width_m = 0.5 * jm.diameter_m * 0.8;
    o.tip_length_m = 0.1 * jm.length_m;
    o.fin_root_m = 0.78 * jm.length_m;
    o.fin_half_span_m = std::max(o.tube_half_width_m, 0.5 * fin_span_m);
    return o;
  }

  /// The outline's pieces as polynomials in x = a - a0 on [a0, a0 + h]: full width 2 r.
  /// Piece 0 is the tip, pieces 1 and 2 the body (tube, fins).
  struct Piece {
    double a0, h;
    std::array<double, 3> c;  ///< width = c0 + c1 x + c2 x^2
  };
  std::array<Piece, 3> pieces() const {
    const double R = tube_half_width_m, c = tip_length_m, l = length_m, F = fin_half_span_m;
    // 2 R (1 - (1 - x / c)^2) = 2 R (2 x / c - x^2 / c^2)
    return {Piece{0.0, c, {0.0, 4.0 * R / c, -2.0 * R / (c * c)}},
            Piece{c, fin_root_m - c, {2.0 * R, 0.0, 0.0}},
            Piece{fin_root_m, l - fin_root_m, {2.0 * R, 2.0 * (F - R) / (l - fin_root_m), 0.0}}};
  }
};

}  // namespace turbojav::track_detail
