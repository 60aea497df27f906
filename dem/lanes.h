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

#include "dem/types.h"

namespace dem {

using Lanes = double __attribute__((vector_size(16)));
using LaneMask = decltype(Lanes{} < Lanes{});  // per lane: all ones or zero (long)
constexpr int kLanes = 2;

template <class T>
inline T splat(Real v) {
  if constexpr (std::is_same_v<T, Real>) return v;
  else return T{v, v};
}
inline Lanes load_lanes(const Real* p) {  // two consecutive values
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline Real lane_sqrt(Real a) { return std::sqrt(a); }
inline Lanes lane_sqrt(Lanes a) { return Lanes{std::sqrt(a[0]), std::sqrt(a[1])}; }  // one sqrtpd
inline Real lane_abs(Real a) { return std::abs(a); }
inline Lanes lane_abs(Lanes a) {  // clears the sign bit, as std::abs does
  return (Lanes)((LaneMask)a & (LaneMask){0x7fffffffffffffffL, 0x7fffffffffffffffL});
}

template <class T>
struct V3 {
  T x, y, z;
};
template <class T> inline V3<T> operator+(const V3<T>& a, const V3<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T> inline V3<T> operator-(const V3<T>& a, const V3<T>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T> inline V3<T> operator-(const V3<T>& a) { return {-a.x, -a.y, -a.z}; }
template <class T, class S> inline V3<T> operator*(const S& s, const V3<T>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class T, class S> inline V3<T> operator*(const V3<T>& a, const S& s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T> inline V3<T> operator/(const V3<T>& a, const T& s) { return {a.x / s, a.y / s, a.z / s}; }
template <class T> inline T dot(const V3<T>& a, const V3<T>& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
template <class T>
inline V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

inline V3<Real> v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline Vec3 vec3(const V3<Real>& v) { return {v.x, v.y, v.z}; }
inline V3<Lanes> v3(const Vec3& a, const Vec3& b) {  // a in lane 0, b in lane 1
  return {Lanes{a.x(), b.x()}, Lanes{a.y(), b.y()}, Lanes{a.z(), b.z()}};
}
inline Vec3 lane(const V3<Lanes>& v, int l) { return {v.x[l], v.y[l], v.z[l]}; }

}  // namespace dem
