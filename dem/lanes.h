// Two bonds at a time: a pair of doubles in one SSE2 register (baseline x86-64), as a GCC vector
// extension type. + - * / and sqrt act lane by lane with the IEEE rounding of the scalar
// operation, and baseline x86-64 has no FMA to contract into, so code written once on a number
// type T (Real for one bond, Lanes for two) gives bit for bit the same result in each lane as
// with Real. The 3-vector helpers below spell out Eigen's evaluation order for Vector3d (a dot
// product is (x x' + y y') + z z', Eigen's 2-wide packet then the tail), so that kernels on V3<T>
// and the Eigen code elsewhere (contacts, tools, energies) agree to the last bit; the bond-law
// tests check it.
#pragma once

#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>

#include "dem/scalar.h"

namespace dem {

// A GCC vector of W doubles: W = 2 is one SSE2 register (baseline x86-64), 4 one AVX2
// register, 8 one AVX-512 register. The wider ones are used only inside functions compiled for
// that instruction set (dem/bond_kernel*.cpp), chosen at run time.
template <int W>
struct LaneVector {
  typedef double type __attribute__((vector_size(W * sizeof(double))));
};
template <int W>
using LanesOf = typename LaneVector<W>::type;
using Lanes = LanesOf<2>;
using LaneMask = decltype(Lanes{} < Lanes{});  // per lane: all ones or zero (long)
constexpr int kLanes = 2;

// A concept, so that the subscript is only tried on a type that is not Real: in a plain `&&`
// clang instantiates decltype(T{}[0]) for double too, a hard error (the fuzz build, clang 14).
template <class T>
concept LaneVectorType =
    !std::is_same_v<T, Real> && sizeof(T) % sizeof(Real) == 0 && requires(T t) {
  requires std::is_same_v<std::remove_cvref_t<decltype(t[0])>, Real>;
};
template <class T>
inline constexpr bool is_lanes = LaneVectorType<T>;
template <class T>
inline constexpr int lane_count = std::is_same_v<T, Real>
                                      ? 1
                                      : static_cast<int>(sizeof(T) / sizeof(Real));

template <class T>
[[gnu::always_inline]] inline T splat(Real v) {
  if constexpr (std::is_same_v<T, Real>) {
    return v;
  } else {
    T r{};
    for (int l = 0; l < lane_count<T>; ++l) r[l] = v;
    return r;
  }
}
// The lanes f(0), f(1), ...: one scalar per lane, inserted into the register.
template <class T, class F, std::size_t... L>
[[gnu::always_inline]] inline T pack_lanes(F f, std::index_sequence<L...>) {
  return T{f(static_cast<int>(L))...};
}
template <class T, class F>
[[gnu::always_inline]] inline T pack_lanes(F f) {
  return pack_lanes<T>(f, std::make_index_sequence<lane_count<T>>{});
}
template <class T>
[[gnu::always_inline]] inline T load_lanes(const Real* p) {  // lane_count<T> consecutive values
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
[[gnu::always_inline]] inline void store_lanes(Real* p, const T& v) {
  std::memcpy(p, &v, sizeof v);
}

inline Real lane_sqrt(Real a) {
  return std::sqrt(a);
}
template <class T>
requires is_lanes<T>
[[gnu::always_inline]] inline T lane_sqrt(T a) {  // one sqrtpd / vsqrtpd
  T r{};
  for (int l = 0; l < lane_count<T>; ++l) r[l] = __builtin_sqrt(a[l]);
  return r;
}
inline Real lane_abs(Real a) {
  return std::abs(a);
}
template <class T>
requires is_lanes<T>
[[gnu::always_inline]] inline T lane_abs(T a) {  // clears the sign bit, as std::abs does
  using M = decltype(a < a);
  return (T)((M)a & (M{} + 0x7fffffffffffffffL));
}

template <class T>
struct V3 {
  T x, y, z;
};
template <class T>
inline V3<T> operator+(const V3<T>& a, const V3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline V3<T> operator-(const V3<T>& a, const V3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
inline V3<T> operator-(const V3<T>& a) {
  return {-a.x, -a.y, -a.z};
}
template <class T, class S>
inline V3<T> operator*(const S& s, const V3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T, class S>
inline V3<T> operator*(const V3<T>& a, const S& s) {
  return {a.x * s, a.y * s, a.z * s};
}
template <class T>
inline V3<T> operator/(const V3<T>& a, const T& s) {
  return {a.x / s, a.y / s, a.z / s};
}
template <class T>
inline T dot(const V3<T>& a, const V3<T>& b) {
  return (a.x * b.x + a.y * b.y) + a.z * b.z;
}
template <class T>
inline V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

}  // namespace dem
