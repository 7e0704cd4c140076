// Mat3: a row-major 3x3 matrix of doubles (inertia tensors, rotation matrices).
#pragma once

#include <array>

#include "tridem/math/vec3.hpp"

namespace tridem {

struct Mat3 {
  std::array<double, 9> m;  // row-major: m[3 * row + col]

  constexpr double& operator()(int r, int c) { return m[3 * r + c]; }
  constexpr double operator()(int r, int c) const { return m[3 * r + c]; }

  static constexpr Mat3 zero() { return {{0, 0, 0, 0, 0, 0, 0, 0, 0}}; }
  static constexpr Mat3 identity() { return {{1, 0, 0, 0, 1, 0, 0, 0, 1}}; }
  static constexpr Mat3 diagonal(const Vec3& d) { return {{d.x, 0, 0, 0, d.y, 0, 0, 0, d.z}}; }
  // The matrix whose columns are a, b, c.
  static constexpr Mat3 from_columns(const Vec3& a, const Vec3& b, const Vec3& c) {
    return {{a.x, b.x, c.x, a.y, b.y, c.y, a.z, b.z, c.z}};
  }
  constexpr Vec3 column(int c) const { return {m[c], m[3 + c], m[6 + c]}; }
  constexpr Vec3 row(int r) const { return {m[3 * r], m[3 * r + 1], m[3 * r + 2]}; }

  friend constexpr bool operator==(const Mat3&, const Mat3&) = default;
};

constexpr Vec3 operator*(const Mat3& a, const Vec3& v) {
  return {a.m[0] * v.x + a.m[1] * v.y + a.m[2] * v.z, a.m[3] * v.x + a.m[4] * v.y + a.m[5] * v.z,
          a.m[6] * v.x + a.m[7] * v.y + a.m[8] * v.z};
}
constexpr Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 r = Mat3::zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r(i, j) += a(i, k) * b(k, j);
  return r;
}
constexpr Mat3 operator+(const Mat3& a, const Mat3& b) {
  Mat3 r = a;
  for (int i = 0; i < 9; ++i) r.m[i] += b.m[i];
  return r;
}
constexpr Mat3 operator-(const Mat3& a, const Mat3& b) {
  Mat3 r = a;
  for (int i = 0; i < 9; ++i) r.m[i] -= b.m[i];
  return r;
}
constexpr Mat3 operator*(const Mat3& a, double s) {
  Mat3 r = a;
  for (double& v : r.m) v *= s;
  return r;
}
constexpr Mat3 operator*(double s, const Mat3& a) { return a * s; }
constexpr Mat3 transpose(const Mat3& a) {
  return {{a.m[0], a.m[3], a.m[6], a.m[1], a.m[4], a.m[7], a.m[2], a.m[5], a.m[8]}};
}
constexpr double determinant(const Mat3& a) { return dot(a.row(0), cross(a.row(1), a.row(2))); }
// Outer product a b^T.
constexpr Mat3 outer(const Vec3& a, const Vec3& b) {
  return {{a.x * b.x, a.x * b.y, a.x * b.z, a.y * b.x, a.y * b.y, a.y * b.z, a.z * b.x, a.z * b.y,
           a.z * b.z}};
}

}  // namespace tridem
