// Minimal 3-vector for the pure geometry code (no LAMMPS dependency).
#ifndef PERICRACK_VEC3_H
#define PERICRACK_VEC3_H

#include <cmath>

namespace pericrack {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
  Vec3() = default;
  Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  double operator[](int k) const { return k == 0 ? x : (k == 1 ? y : z); }
};

inline Vec3 operator+(const Vec3 &a, const Vec3 &b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3 &a, const Vec3 &b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, const Vec3 &a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(const Vec3 &a, const Vec3 &b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3 &a, const Vec3 &b)
{
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3 &a) { return std::sqrt(dot(a, a)); }
inline bool finite(const Vec3 &a)
{
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

// a times the power of two that brings its largest component into [1, 2): exact, so that lengths,
// dot products and directions computed from it are those of a, scaled, without overflow or
// underflow. a itself when zero or not finite.
inline Vec3 pow2_scaled(const Vec3 &a)
{
  const double m = std::fmax(std::fabs(a.x), std::fmax(std::fabs(a.y), std::fabs(a.z)));
  if (!(m > 0.0) || !std::isfinite(m)) return a;
  const int e = std::ilogb(m);
  return {std::scalbn(a.x, -e), std::scalbn(a.y, -e), std::scalbn(a.z, -e)};
}

// a / |a| from pow2_scaled(a): bit for bit a / |a| wherever |a| does not overflow, and right where
// it would. False, and out untouched, when a is zero or not finite.
inline bool unit_vector(const Vec3 &a, Vec3 &out)
{
  if (!finite(a)) return false;
  const Vec3 s = pow2_scaled(a);
  if (!(norm(s) > 0.0)) return false;
  out = (1.0 / norm(s)) * s;
  return true;
}

}    // namespace pericrack

#endif
