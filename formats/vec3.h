// The project's 3D vector: a point or direction in metres, std::array<double, 3> so that it is the
// type the file formats and camera maths already use, with the few operations the layers need.
#pragma once

#include <array>
#include <cmath>

namespace hair {

using Vec3 = std::array<double, 3>;

inline Vec3 Add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 Sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 Scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 Cross(const Vec3& a, const Vec3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
inline double Norm(const Vec3& a) { return std::sqrt(Dot(a, a)); }

/// `a` scaled to unit length when its length is above `min_norm`, else `fallback`.
inline Vec3 NormalizedOr(const Vec3& a, const Vec3& fallback, double min_norm = 0) {
  const double n = Norm(a);
  return n > min_norm ? Scale(a, 1.0 / n) : fallback;
}
/// `a` at unit length; the zero vector stays zero.
inline Vec3 Normalized(const Vec3& a) { return NormalizedOr(a, Vec3{0, 0, 0}); }

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return Add(a, b); }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return Sub(a, b); }
inline Vec3 operator*(const Vec3& a, double s) { return Scale(a, s); }
inline Vec3& operator+=(Vec3& a, const Vec3& b) { return a = Add(a, b); }

}  // namespace hair
