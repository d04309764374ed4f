// Sobol sequence: direction integers from the Joe-Kuo primitive polynomials (sobol.hpp).
#include "turbojav/sobol.hpp"

#include <string>

#include "turbojav/errors.hpp"
#include "turbojav/synth.hpp"

namespace turbojav {
namespace {

// Joe & Kuo, new-joe-kuo-6.21201 (https://web.maths.unsw.edu.au/~fkuo/sobol/), dimensions
// 2..16: degree s of the primitive polynomial, its coefficient integer a, initial m_1..m_s.
struct JoeKuo {
  int s;
  unsigned a;
  unsigned m[8];
};
constexpr JoeKuo kJoeKuo[SobolSequence::kMaxDims - 1] = {
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
};

}  // namespace

SobolSequence::SobolSequence(int dims, std::uint64_t shift_seed) : dims_(dims) {
  detail::require(dims >= 1 && dims <= kMaxDims, "SobolSequence dims", dims,
                  "1 <= dims <= " + std::to_string(kMaxDims));
  v_.assign(static_cast<size_t>(dims) * 32, 0u);
  // Dimension 1: van der Corput, v[b] = 2^(31 - b).
  for (int b = 0; b < 32; ++b) v_[b] = 1u << (31 - b);
  for (int j = 1; j < dims; ++j) {
    const JoeKuo& p = kJoeKuo[j - 1];
    std::uint32_t* v = &v_[static_cast<size_t>(j) * 32];
    for (int b = 0; b < p.s; ++b) v[b] = p.m[b] << (31 - b);
    // Recurrence of Bratley & Fox: v_b = a_1 v_{b-1} ^ ... ^ a_{s-1} v_{b-s+1} ^ v_{b-s} ^ (v_{b-s} >> s).
    for (int b = p.s; b < 32; ++b) {
      std::uint32_t x = v[b - p.s] ^ (v[b - p.s] >> p.s);
      for (int k = 1; k < p.s; ++k)
        if ((p.a >> (p.s - 1 - k)) & 1u) x ^= v[b - k];
      v[b] = x;
    }
  }
  shift_.assign(static_cast<size_t>(dims), 0u);
  if (shift_seed != 0) {
    SynthRng rng(derive_seed(shift_seed, 0x50b01));
    for (auto& s : shift_) s = static_cast<std::uint32_t>(rng.next() >> 32);
  }
}

std::uint32_t SobolSequence::integer(std::uint32_t index, int dim) const {
  const std::uint32_t* v = &v_[static_cast<size_t>(dim) * 32];
  std::uint32_t g = index ^ (index >> 1), x = 0;
  for (int b = 0; g != 0; ++b, g >>= 1)
    if (g & 1u) x ^= v[b];
  return x ^ shift_[static_cast<size_t>(dim)];
}

}  // namespace turbojav
