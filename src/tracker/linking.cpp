// Pass 2b of track_video(): one chain of candidates linked across frames. Chains are grown from
// the best-supported seeds with a constant-velocity gate in the world (chain_from); the chain
// with the largest total score wins among those whose motion a thrown body can have
// (motion_plausible: its centroids fall with gravity).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "track_passes.hpp"
#include "turbojav/units.hpp"

namespace turbojav::track_detail {
namespace {

// Extend a chain from one seed candidate forwards and backwards: constant-velocity prediction
// in the world and a gate. Returns the pick per frame (-1 none) and the chain's total score.
std::pair<std::vector<int>, double> chain_from(const std::vector<FrameData>& fr,
                                               const Calibration& cal, const TrackOptions& o,
                                               long seed, int seed_idx) {
  const long n = static_cast<long>(fr.size());
  std::vector<int> pick(static_cast<size_t>(n), -1);
  const double dt = 1.0 / cal.fps, L = o.javelin.length_m;
  const double vgate = o.max_speed_mps * dt;
  pick[static_cast<size_t>(seed)] = seed_idx;
  double total = fr[static_cast<size_t>(seed)].cands[static_cast<size_t>(seed_idx)].score;
  constexpr long kMaxGap = 15;  // frames without a detection before a direction gives up
  for (int dir : {+1, -1}) {
    std::vector<std::pair<long, Vec2>> hist{
        {seed, fr[static_cast<size_t>(seed)].cands[static_cast<size_t>(seed_idx)].c_w}};
    for (long k = seed + dir; k >= 0 && k < n; k += dir) {
      const long gap = std::labs(k - hist.back().first);
      if (gap > kMaxGap) break;
      Vec2 pred = hist.back().second;
      double gate = vgate * static_cast<double>(gap) + 0.3 * L;
      if (hist.size() >= 2) {
        const auto& a = hist[hist.size() - 2];
        const auto& b = hist.back();
        const Vec2 v = (1.0 / static_cast<double>(b.first - a.first)) * (b.second - a.second);
        pred = b.second + static_cast<double>(k - b.first) * v;
        gate = 0.25 * L + 0.5 * norm(v) * static_cast<double>(gap) +
               0.5 * 9.81 * std::pow(gap * dt, 2) + 0.05 * L * static_cast<double>(gap);
      }
      int bi = -1;
      double bc = 1e300;
      const auto& cs = fr[static_cast<size_t>(k)].cands;
      for (size_t i = 0; i < cs.size(); ++i) {
        const double dist = norm(cs[i].c_w - pred);
        if (dist > gate) continue;
        const double cost = dist / gate - 0.2 * cs[i].score / cs[0].score;
        if (cost < bc) {
          bc = cost;
          bi = static_cast<int>(i);
        }
      }
      if (bi < 0) continue;
      pick[static_cast<size_t>(k)] = bi;
      total += cs[static_cast<size_t>(bi)].score;
      hist.push_back({k, cs[static_cast<size_t>(bi)].c_w});
    }
  }
  return {pick, total};
}

// Robust least-squares quadratic v = c0 + c1 tau + c2 tau^2 (tau = t - tm): Tukey's biweight at
// 4.685 robust sds, 4 rounds, the sd at least `min_scale` (a region's centroid moves along the
// body as its silhouette changes), so that a few frames picked on something else do not set the
// answer. sd_c2 from the robust scale and the weighted normal matrix; false if singular.
bool robust_quadratic(const std::vector<double>& t, const std::vector<double>& v, double tm,
                      double min_scale, Eigen::Vector3d& coef, double& sd_c2) {
  const long n = static_cast<long>(t.size());
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n), w = Eigen::VectorXd::Ones(n);
  for (long i = 0; i < n; ++i) {
    const double u = t[static_cast<size_t>(i)] - tm;
    A.row(i) << 1.0, u, u * u;
    b(i) = v[static_cast<size_t>(i)];
  }
  constexpr double kTukey = 4.685;
  double scale = min_scale;
  Eigen::Matrix3d N = Eigen::Matrix3d::Identity();
  for (int round = 0; round < 4; ++round) {
    const Eigen::MatrixXd Aw = w.asDiagonal() * A;
    N = A.transpose() * Aw;
    if (!(N.determinant() > 0)) return false;
    coef = N.ldlt().solve(Aw.transpose() * b);
    const Eigen::VectorXd r = b - A * coef;
    std::vector<double> ar(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) ar[static_cast<size_t>(i)] = std::fabs(r(i));
    scale = std::max(1.4826 * upper_median(ar), min_scale);
    for (long i = 0; i < n; ++i) {
      const double z = r(i) / (kTukey * scale);
      w(i) = std::fabs(z) < 1 ? (1 - z * z) * (1 - z * z) : 0.0;
    }
  }
  sd_c2 = scale * std::sqrt(std::max(0.0, N.inverse()(2, 2)));
  return true;
}

// The chain's centroids as a robust quadratic in time, x and y (robust_quadratic(), the scale at
// least 0.02 L: a region's centroid moves along the body as its silhouette changes); ok with
// >= kMinMotionFrames picks.
struct ChainFit {
  bool ok = false;
  long n = 0;
  double tm = 0, span_s = 0, sd_cy2 = 0;
  Eigen::Vector3d cx, cy;
  Vec2 at(double t) const {
    const Eigen::Vector3d ph(1.0, t - tm, (t - tm) * (t - tm));
    return {ph.dot(cx), ph.dot(cy)};
  }
};

ChainFit fit_chain(const std::vector<FrameData>& fr, const std::vector<int>& pick, double fps,
                   double L) {
  ChainFit f;
  std::vector<double> t, x, y;
  for (size_t k = 0; k < pick.size(); ++k)
    if (pick[k] >= 0) {
      const Vec2 c = fr[k].cands[static_cast<size_t>(pick[k])].c_w;
      t.push_back(static_cast<double>(k) / fps);
      x.push_back(c.x);
      y.push_back(c.y);
    }
  f.n = static_cast<long>(t.size());
  if (f.n < kMinMotionFrames) return f;
  f.tm = 0.5 * (t.front() + t.back());
  f.span_s = t.back() - t.front();
  double sdx = 0;
  f.ok = robust_quadratic(t, x, f.tm, 0.02 * L, f.cx, sdx) &&
         robust_quadratic(t, y, f.tm, 0.02 * L, f.cy, f.sd_cy2);
  return f;
}

}  // namespace

namespace {

ChainMotion motion_of(const ChainFit& f) {
  ChainMotion m;
  m.n = f.n;
  if (!f.ok || f.span_s < kMinMotionSpan_s) return m;
  m.accel_y_mps2 = 2 * f.cy(2);
  m.sd_mps2 = 2 * f.sd_cy2;
  m.speed_mps = std::hypot(f.cx(1), f.cy(1));
  // Judged only where the fit tells a fall with gravity from level flight at 3 sd.
  m.known = m.sd_mps2 <= kStandardGravity_mps2 / 3;
  return m;
}

}  // namespace

ChainMotion chain_motion(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                         double fps, double L) {
  return motion_of(fit_chain(fr, pick, fps, L));
}

bool motion_plausible(const ChainMotion& m) {
  if (!m.known) return true;
  return m.speed_mps >= kMinFlightSpeed_mps &&
         std::fabs(m.accel_y_mps2 + kStandardGravity_mps2) <= kMaxAeroAccel_mps2 + 3 * m.sd_mps2;
}

namespace {

// Chain `seg` joined to `merged` in the frames merged leaves free, if the two lie on one
// trajectory: a robust quadratic in time fitted to their union leaves the median distance of
// each part's picks within kSegmentGate L, and the union's motion is plausible. A whole
// flight's centroid path is a quadratic in time to 1-4 cm (alt_render's and jav_render's
// flights, 2 s), a region's centroid scatters by 1-2 cm about it; a bird or a person on another
// path leaves the union's fit metres off. False (joined untouched) otherwise.
constexpr double kSegmentGate = 0.15;
bool join_on_trajectory(const std::vector<FrameData>& fr, const std::vector<int>& merged,
                        const std::vector<int>& seg, double fps, double L,
                        std::vector<int>& joined) {
  std::vector<int> u = merged;
  std::vector<char> from_seg(merged.size(), 0);
  long n_seg = 0;
  for (size_t k = 0; k < seg.size(); ++k)
    if (seg[k] >= 0 && merged[k] < 0) {
      u[k] = seg[k];
      from_seg[k] = 1;
      ++n_seg;
    }
  if (n_seg < 3) return false;
  const ChainFit f = fit_chain(fr, u, fps, L);
  if (!f.ok) return false;
  std::vector<double> d_seg, d_merged;
  for (size_t k = 0; k < u.size(); ++k) {
    if (u[k] < 0) continue;
    const double d =
        norm(fr[k].cands[static_cast<size_t>(u[k])].c_w - f.at(static_cast<double>(k) / fps));
    (from_seg[k] ? d_seg : d_merged).push_back(d);
  }
  if (!(upper_median(d_seg) <= kSegmentGate * L && upper_median(d_merged) <= kSegmentGate * L) ||
      !motion_plausible(motion_of(f)))
    return false;
  joined = std::move(u);
  return true;
}

}  // namespace

// Pick one candidate (or none, -1) per frame: chains grown from the best-supported seeds (a
// candidate plus the best candidates near it in the neighbouring frames); the chain with the
// largest total score wins, so a consistent javelin beats a bird that is sometimes better, and
// among the chains whose motion is plausible (a gliding bird with a javelin's axis ratio and a
// stronger signal flies level: seed 67 of the second renderer's crowd scene followed one for 60
// frames). The first kSeeds seeds are grown as before the motion test; more (all, if need be: a
// chain costs ~n x 30 distances) only while no chain long enough to judge is plausible. The
// winner: the best total of the judged plausible chains, else of those too short to judge, else
// of all; then the segments of the same flight join it.
std::vector<int> link(const std::vector<FrameData>& fr, const Calibration& cal,
                      const TrackOptions& o) {
  const long n = static_cast<long>(fr.size());
  const double vgate = o.max_speed_mps / cal.fps, L = o.javelin.length_m;
  struct Seed {
    double support;
    long frame;
    int idx;
  };
  std::vector<Seed> seeds;
  for (long k = 0; k < n; ++k) {
    const auto& cs = fr[static_cast<size_t>(k)].cands;
    for (size_t i = 0; i < std::min<size_t>(cs.size(), 4); ++i) {
      double sc = cs[i].score;
      for (long j : {k - 1, k + 1}) {
        if (j < 0 || j >= n) continue;
        double b = 0;
        for (const auto& q : fr[static_cast<size_t>(j)].cands)
          if (norm(q.c_w - cs[i].c_w) < vgate + 0.3 * L) b = std::max(b, q.score);
        sc += b;
      }
      seeds.push_back({sc, k, static_cast<int>(i)});
    }
  }
  std::sort(seeds.begin(), seeds.end(),
            [](const Seed& a, const Seed& b) { return a.support > b.support; });
  // Candidates already in a grown chain: a seed among them would grow the same chain again.
  std::vector<std::vector<char>> used(static_cast<size_t>(n));
  for (long k = 0; k < n; ++k)
    used[static_cast<size_t>(k)].assign(fr[static_cast<size_t>(k)].cands.size(), 0);
  auto grow = [&](const Seed& sd) {
    auto chain = chain_from(fr, cal, o, sd.frame, sd.idx);
    for (long k = 0; k < n; ++k)
      if (chain.first[static_cast<size_t>(k)] >= 0)
        used[static_cast<size_t>(k)][static_cast<size_t>(chain.first[static_cast<size_t>(k)])] = 1;
    return chain;
  };
  struct Grown {
    double total;
    std::vector<int> pick;
    ChainMotion motion;
  };
  std::vector<Grown> grown;
  // The first chain of the largest total among those `keep` accepts (-1: none).
  auto best_of = [&](auto keep) {
    long b = -1;
    for (size_t i = 0; i < grown.size(); ++i)
      if (keep(grown[i]) && (b < 0 || grown[i].total > grown[static_cast<size_t>(b)].total))
        b = static_cast<long>(i);
    return b;
  };
  auto judged = [](const Grown& g) { return g.motion.known && motion_plausible(g.motion); };
  constexpr size_t kSeeds = 12;
  for (size_t s = 0; s < seeds.size(); ++s) {
    if (s >= kSeeds && best_of(judged) >= 0) break;
    const auto& sd = seeds[s];
    const auto f = static_cast<size_t>(sd.frame);
    const long any = best_of([](const Grown&) { return true; });
    if ((any >= 0 && grown[static_cast<size_t>(any)].pick[f] == sd.idx) ||
        (s >= kSeeds && used[f][static_cast<size_t>(sd.idx)]))
      continue;  // already in a chain
    auto [pick, total] = grow(sd);
    const ChainMotion m = chain_motion(fr, pick, cal.fps, L);
    grown.push_back({total, std::move(pick), m});
  }
  const long i_judged = best_of(judged);
  if (i_judged < 0) {
    const long i_short = best_of(
        [](const Grown& g) { return !g.motion.known && motion_plausible(g.motion); });
    const long i = i_short >= 0 ? i_short : best_of([](const Grown&) { return true; });
    if (i < 0) return std::vector<int>(static_cast<size_t>(n), -1);
    return grown[static_cast<size_t>(i)].pick;
  }
  std::vector<int> chosen = grown[static_cast<size_t>(i_judged)].pick;
  // A javelin lost for more than the chain's gap (against a sky of its own brightness, say)
  // leaves the rest of its flight to another chain: the chains grown above, best first, then
  // chains grown from the unused seeds in the frames the chosen one leaves free (at most
  // kMaxSegmentChains), join it where they lie on its trajectory.
  constexpr int kMaxSegmentChains = 24;
  std::stable_sort(grown.begin(), grown.end(),
                   [](const Grown& a, const Grown& b) { return a.total > b.total; });
  for (const auto& g : grown) join_on_trajectory(fr, chosen, g.pick, cal.fps, L, chosen);
  int tries = 0;
  for (size_t s = 0; s < seeds.size() && tries < kMaxSegmentChains; ++s) {
    const auto& sd = seeds[s];
    const auto f = static_cast<size_t>(sd.frame);
    if (chosen[f] >= 0 || used[f][static_cast<size_t>(sd.idx)]) continue;
    ++tries;
    join_on_trajectory(fr, chosen, grow(sd).first, cal.fps, L, chosen);
  }
  return chosen;
}

}  // namespace turbojav::track_detail
