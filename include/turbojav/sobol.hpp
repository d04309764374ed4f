#pragma once
/// @file sobol.hpp
/// @brief Sobol low-discrepancy sequence (Bratley & Fox 1988, ACM TOMS 14, 88, Algorithm 659)
/// with the Joe-Kuo direction numbers (S. Joe and F. Y. Kuo, SIAM J. Sci. Comput. 30, 2635
/// (2008), file new-joe-kuo-6.21201), in Gray-code order (Antonov & Saleev 1979), 32 bits, and
/// an optional random digital shift (x XOR s per dimension, s from a seed: each shifted point is
/// uniform on [0, 1)^d while the set keeps its net structure; L'Ecuyer & Lemieux 2002).
///
/// Point i, dimension j: x = XOR over the set bits b of g = i ^ (i >> 1) of v_j[b] (32-bit
/// direction integers), u = (x ^ s_j + 1/2) / 2^32, so 0 < u < 1 (finite normal quantiles).
/// Unshifted integers equal scipy.stats.qmc.Sobol(d, scramble=False, bits=32) * 2^32.
#include <cstdint>
#include <vector>

namespace turbojav {

class SobolSequence {
 public:
  static constexpr int kMaxDims = 16;  ///< dimensions with tabulated direction numbers
  /// @param dims 1..kMaxDims; @param shift_seed 0 = no shift, else the seed of the shifts
  /// @throws InvalidInput for dims outside 1..kMaxDims
  SobolSequence(int dims, std::uint64_t shift_seed);
  int dims() const { return dims_; }
  /// The 32-bit integer of point `index`, dimension `dim` (shift applied).
  std::uint32_t integer(std::uint32_t index, int dim) const;
  /// Coordinate of point `index`, dimension `dim`, in (0, 1).
  double uniform(std::uint32_t index, int dim) const {
    return (static_cast<double>(integer(index, dim)) + 0.5) * (1.0 / 4294967296.0);
  }

 private:
  int dims_;
  std::vector<std::uint32_t> v_;      // dims x 32 direction integers
  std::vector<std::uint32_t> shift_;  // per dimension
};

}  // namespace turbojav
