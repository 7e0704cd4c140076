// Rigid-body time integration: symplectic Euler for translation, the DLM angular-momentum
// splitting for rotation (see integrator.hpp for the scheme and its references).
#include "tridem/dynamics/integrator.hpp"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "tridem/dynamics/rigid_body.hpp"
#include "tridem/math/quat.hpp"
#include "tridem/math/sincos.hpp"

namespace tridem {
namespace {

// A number for a message: %g keeps small inertias (1e-9 kg m²) readable, which %f would print 0.
std::string show(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

// Componentwise a / b.
Vec3 cwise_div(const Vec3& a, const Vec3& b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }
Vec3 cwise_mul(const Vec3& a, const Vec3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }

// a² = hi + lo exactly (Dekker 1971, with Veltkamp's split: no FMA needed). Relies on the IEEE
// evaluation the project compiles with (-ffp-contract=off, no -ffast-math). For a double, or
// for lanes of doubles (rotate_free_lanes below: the same operations lane by lane), likewise
// two_sum and norm2_minus_one.
template <class T>
[[gnu::always_inline]] inline void two_square(const T& a, T& hi, T& lo) {
  constexpr double veltkamp = 134217729.0;  // 2^27 + 1
  const T c = veltkamp * a;
  const T ah = c - (c - a), al = a - ah;
  hi = a * a;
  lo = ((ah * ah - hi) + 2.0 * ah * al) + al * al;
}
// a + b = s + e exactly (Knuth's TwoSum).
template <class T>
[[gnu::always_inline]] inline void two_sum(const T& a, const T& b, T& s, T& e) {
  s = a + b;
  const T bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}
// |q|² − 1, correct to a few units of eps² when |q|² is within a factor 2 of 1: the four squares
// and their sum are error-free transformations, and S − 1 is exact for S in [1/2, 2] (Sterbenz).
template <class T>
[[gnu::always_inline]] inline T norm2_minus_one(const T& w, const T& x, const T& y, const T& z) {
  T hw, lw, hx, lx, hy, ly, hz, lz;
  two_square(w, hw, lw);
  two_square(x, hx, lx);
  two_square(y, hy, ly);
  two_square(z, hz, lz);
  T s1, e1, s2, e2, s3, e3;
  two_sum(hw, hx, s1, e1);
  two_sum(s1, hy, s2, e2);
  two_sum(s2, hz, s3, e3);
  return (s3 - 1.0) + ((e1 + e2 + e3) + ((lw + lx) + (ly + lz)));
}
double norm2_minus_one(const Quat& q) { return norm2_minus_one(q.w, q.x, q.y, q.z); }

// q/|q|, rounded once per component from an accurate correction. Why not normalized(q): near
// |q| = 1 its sqrt and division are quantised at the ulp of 1, so |q|² − 1 is left at +0.45 eps
// on average — a bias, not noise. Every step turns the world ω into L_b = I ∘ Rᵀω and back, and
// with |q|² = 1 + δ that round trip scales |L| by 1 + O(δ): a systematic δ became a drift of
// |L| of ~3e-11 over 1.2e5 steps. Here d = |q|² − 1 is exact to O(eps²) and
// 1/sqrt(1 + d) = 1 − d/2 + O(d²), so each component is q_i + q_i g with g = −d/2 accurate to
// d² < 1e-20: the result is the correctly rounded unit quaternion (to a fraction of an ulp),
// unbiased. A step leaves |d| at a few eps; an input far from unit (|d| ≥ 1e-10: a user's
// orientation, not round-off) is first brought near 1 by normalized().
Quat renormalized(const Quat& q) {
  double d = norm2_minus_one(q);
  Quat p = q;
  if (!(std::fabs(d) < 1e-10)) {
    p = normalized(q);
    d = norm2_minus_one(p);
  }
  const double g = -0.5 * d;
  return {p.w + p.w * g, p.x + p.x * g, p.y + p.y * g, p.z + p.z * g};
}

// The exact rotation by the angle |w| dt about the world axis w/|w|, as a unit quaternion
// (identity for w = 0). sin(φ/2)/|w| is formed once, so the axis needs no normalisation.
Quat world_rotation(const Vec3& w, double dt) {
  const double n = norm(w);
  if (n == 0.0) return {};
  double sn, c;
  small_angle_sincos(0.5 * n * dt, sn, c);
  const double k = sn / n;
  return {c, w.x * k, w.y * k, w.z * k};
}

// The exact flow of T_K = L_K² / (2 I_K) for a time h (DLM 1997, eq. for the free rotor about
// one principal axis): with θ = h L_K / I_K,
//   L ← R_K(−θ) L  (L_K unchanged; the (j, l) components turn by −θ),
//   q ← q ⊗ (cos θ/2 + sin θ/2 e_K).
// (K, j, l) is a cyclic permutation of (0, 1, 2). One sin and one cos of θ/2; the full angle by
// the double-angle formulas cos θ = 1 − 2 sin²(θ/2) (no cancellation at small θ), sin θ =
// 2 sin(θ/2) cos(θ/2). Written out per axis so the compiler sees constant indices: no loops, no
// branches. For doubles, or for lanes of doubles (rotate_free_lanes: the same operations lane by
// lane, sin_cos on lanes below); w and u are q's real and vector parts, l_body is indexed by the
// axis.
inline void sin_cos(double x, double& s, double& c) { small_angle_sincos(x, s, c); }
template <int K, class T>
[[gnu::always_inline]] inline void free_rotor_flow(T& w, T (&u)[3], T (&l_body)[3],
                                                   const T& inv_inertia_k, double h) {
  constexpr int j = (K + 1) % 3, l = (K + 2) % 3;
  T sn, c;
  sin_cos(0.5 * h * l_body[K] * inv_inertia_k, sn, c);
  const T cos_t = 1.0 - 2.0 * sn * sn, sin_t = 2.0 * sn * c;

  const T lj = l_body[j], ll = l_body[l];
  l_body[j] = cos_t * lj + sin_t * ll;
  l_body[l] = cos_t * ll - sin_t * lj;

  // q ⊗ (c, sn e_K) = (w c − sn u_K, c u + sn w e_K + sn u × e_K), u × e_K = u_l e_j − u_j e_l.
  const T w0 = w, uk = u[K], uj = u[j], ul = u[l];
  w = w0 * c - sn * uk;
  u[K] = c * uk + sn * w0;
  u[j] = c * uj + sn * ul;
  u[l] = c * ul - sn * uj;
}
// The symmetric splitting 1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2) of the free flow.
template <class T>
[[gnu::always_inline]] inline void free_flow(T& w, T (&u)[3], T (&l_body)[3],
                                             const T (&inv_inertia)[3], double dt) {
  const double h2 = 0.5 * dt;
  free_rotor_flow<0>(w, u, l_body, inv_inertia[0], h2);
  free_rotor_flow<1>(w, u, l_body, inv_inertia[1], h2);
  free_rotor_flow<2>(w, u, l_body, inv_inertia[2], dt);
  free_rotor_flow<1>(w, u, l_body, inv_inertia[1], h2);
  free_rotor_flow<0>(w, u, l_body, inv_inertia[0], h2);
}

// ---------------------------------------------------------------------------------------------
// integrate_free's rotations on kFreeBodyLanes bodies at once (integrate_free_batch). Each of
// their operations is written over the lanes, a loop of kFreeBodyLanes that the compiler turns
// into packed instructions: per lane the same IEEE operations on the same operands in the same
// order, so the same bits. The bodies' chains of
// dependent operations (five sub-rotations in a row) also overlap, where one body at a time left
// the core waiting on each result.

// GCC's vector extension: the operators below are its lane-by-lane IEEE operations, packed
// in whatever registers the target has (four SSE2 registers for eight lanes, or two AVX ones).
typedef double LaneVector __attribute__((vector_size(kFreeBodyLanes * sizeof(double))));
struct Lanes {
  LaneVector v;
};
template <class F>
[[gnu::always_inline]] inline Lanes lanewise(F&& f) {
  Lanes r;
  for (int i = 0; i < kFreeBodyLanes; ++i) r.v[i] = f(i);
  return r;
}
[[gnu::always_inline]] inline Lanes operator+(const Lanes& a, const Lanes& b) {
  return {a.v + b.v};
}
[[gnu::always_inline]] inline Lanes operator-(const Lanes& a, const Lanes& b) {
  return {a.v - b.v};
}
[[gnu::always_inline]] inline Lanes operator*(const Lanes& a, const Lanes& b) {
  return {a.v * b.v};
}
[[gnu::always_inline]] inline Lanes operator/(const Lanes& a, const Lanes& b) {
  return {a.v / b.v};
}
[[gnu::always_inline]] inline Lanes operator*(const Lanes& a, double s) { return {a.v * s}; }
[[gnu::always_inline]] inline Lanes operator*(double s, const Lanes& a) { return {s * a.v}; }
[[gnu::always_inline]] inline Lanes operator+(double s, const Lanes& a) { return {s + a.v}; }
[[gnu::always_inline]] inline Lanes operator-(double s, const Lanes& a) { return {s - a.v}; }
[[gnu::always_inline]] inline Lanes operator-(const Lanes& a, double s) { return {a.v - s}; }
[[gnu::always_inline]] inline Lanes operator-(const Lanes& a) { return {-a.v}; }

struct Vec3Lanes {
  Lanes x, y, z;
};
struct QuatLanes {
  Lanes w, x, y, z;
};
// vec3.hpp's and quat.hpp's operations, operand for operand.
[[gnu::always_inline]] inline Vec3Lanes operator+(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
[[gnu::always_inline]] inline Vec3Lanes operator*(const Vec3Lanes& a, const Lanes& s) {
  return {a.x * s, a.y * s, a.z * s};
}
[[gnu::always_inline]] inline Vec3Lanes operator*(const Vec3Lanes& a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
[[gnu::always_inline]] inline Vec3Lanes cwise_mul(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
[[gnu::always_inline]] inline Vec3Lanes cwise_div(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.x / b.x, a.y / b.y, a.z / b.z};
}
[[gnu::always_inline]] inline Vec3Lanes cross(const Vec3Lanes& a, const Vec3Lanes& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
[[gnu::always_inline]] inline Lanes dot(const Vec3Lanes& a, const Vec3Lanes& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
// rotate(q, v) = v + q.w t + u × t, t = 2 (u × v), u = (q.x, q.y, q.z); 2.0 * w and q.w * t are
// Vec3 × double (each component times the scalar).
[[gnu::always_inline]] inline Vec3Lanes rotate(const QuatLanes& q, const Vec3Lanes& v) {
  const Vec3Lanes u{q.x, q.y, q.z};
  const Vec3Lanes t = cross(u, v) * 2.0;
  return (v + t * q.w) + cross(u, t);
}

// small_angle_sincos per lane: the polynomials on every lane, then x and 1 where x² is below
// the tiny bound, then the scalar function (libm) where |x| > 2^-5 or x is NaN: what the scalar
// function gives each lane.
[[gnu::always_inline]] inline void sin_cos(const Lanes& x, Lanes& s, Lanes& c) {
  const Lanes x2 = x * x;
  s = small_angle_sin(x, x2);
  c = small_angle_cos(x2);
  for (int i = 0; i < kFreeBodyLanes; ++i) {
    const bool tiny = x2.v[i] < kTinyAngleSquared;
    s.v[i] = tiny ? x.v[i] : s.v[i];
    c.v[i] = tiny ? 1.0 : c.v[i];
  }
  for (int i = 0; i < kFreeBodyLanes; ++i)
    if (!(std::fabs(x.v[i]) <= kSmallAngle)) [[unlikely]]
      tridem::small_angle_sincos(x.v[i], s.v[i], c.v[i]);
}

// renormalized per lane: norm2_minus_one's error-free sums on every lane, and a lane that is not
// near unit (the scalar function's first branch) taken again by the scalar function.
[[gnu::always_inline]] inline QuatLanes renormalized(const QuatLanes& q) {
  const Lanes d = norm2_minus_one(q.w, q.x, q.y, q.z);
  const Lanes g = -0.5 * d;
  QuatLanes r{q.w + q.w * g, q.x + q.x * g, q.y + q.y * g, q.z + q.z * g};
  for (int i = 0; i < kFreeBodyLanes; ++i)
    if (!(std::fabs(d.v[i]) < 1e-10)) [[unlikely]] {
      const Quat p = renormalized(Quat{q.w.v[i], q.x.v[i], q.y.v[i], q.z.v[i]});
      r.w.v[i] = p.w, r.x.v[i] = p.x, r.y.v[i] = p.y, r.z.v[i] = p.z;
    }
  return r;
}

// The lanes of kFreeBodyLanes bodies' fields.
template <class Get>
[[gnu::always_inline]] inline Lanes load(std::span<const FreeBody> b, Get&& get) {
  return lanewise([&](int i) { return get(b[i]); });
}
[[gnu::always_inline]] inline QuatLanes orientations(std::span<const FreeBody> b) {
  return {load(b, [](const FreeBody& f) { return f.state->orientation.w; }),
          load(b, [](const FreeBody& f) { return f.state->orientation.x; }),
          load(b, [](const FreeBody& f) { return f.state->orientation.y; }),
          load(b, [](const FreeBody& f) { return f.state->orientation.z; })};
}
[[gnu::always_inline]] inline Vec3Lanes angular_velocities(std::span<const FreeBody> b) {
  return {load(b, [](const FreeBody& f) { return f.state->angular_velocity.x; }),
          load(b, [](const FreeBody& f) { return f.state->angular_velocity.y; }),
          load(b, [](const FreeBody& f) { return f.state->angular_velocity.z; })};
}
[[gnu::always_inline]] inline Vec3Lanes velocities(std::span<const FreeBody> b) {
  return {load(b, [](const FreeBody& f) { return f.state->velocity.x; }),
          load(b, [](const FreeBody& f) { return f.state->velocity.y; }),
          load(b, [](const FreeBody& f) { return f.state->velocity.z; })};
}
[[gnu::always_inline]] inline Vec3Lanes torques(std::span<const FreeBody> b) {
  return {load(b, [](const FreeBody& f) { return f.torque->x; }),
          load(b, [](const FreeBody& f) { return f.torque->y; }),
          load(b, [](const FreeBody& f) { return f.torque->z; })};
}
// The new orientations and angular velocities into the bodies' states.
[[gnu::always_inline]] inline void store(std::span<const FreeBody> b, const QuatLanes& q,
                                         const Vec3Lanes& w) {
  for (int i = 0; i < kFreeBodyLanes; ++i) {
    BodyState& s = *b[i].state;
    s.orientation = {q.w.v[i], q.x.v[i], q.y.v[i], q.z.v[i]};
    s.angular_velocity = {w.x.v[i], w.y.v[i], w.z.v[i]};
  }
}

// The rotation of integrate_free for kFreeBodyLanes bodies that are not isotropic (their
// translation is integrate_free's, body by body), and kinetic_energy after it into `kinetic`
// unless that is null.
[[gnu::always_inline]] inline void rotate_free_lanes(std::span<const FreeBody> b, double dt,
                                                     double* kinetic) {
  QuatLanes q = orientations(b);
  const Vec3Lanes omega = angular_velocities(b);
  const Vec3Lanes torque = torques(b);
  const Vec3Lanes inertia{load(b, [](const FreeBody& f) { return f.inertia->inertia.x; }),
                          load(b, [](const FreeBody& f) { return f.inertia->inertia.y; }),
                          load(b, [](const FreeBody& f) { return f.inertia->inertia.z; })};
  const Lanes inv_inertia[3] = {
      load(b, [](const FreeBody& f) { return f.inertia->inv_inertia.x; }),
      load(b, [](const FreeBody& f) { return f.inertia->inv_inertia.y; }),
      load(b, [](const FreeBody& f) { return f.inertia->inv_inertia.z; })};
  const QuatLanes q_inv{q.w, -q.x, -q.y, -q.z};
  const Vec3Lanes l0 = cwise_mul(inertia, rotate(q_inv, omega)) + rotate(q_inv, torque) * dt;
  Lanes l_body[3] = {l0.x, l0.y, l0.z};
  Lanes u[3] = {q.x, q.y, q.z};
  free_flow(q.w, u, l_body, inv_inertia, dt);
  q.x = u[0], q.y = u[1], q.z = u[2];
  q = renormalized(q);
  const Vec3Lanes w = rotate(q, cwise_div(Vec3Lanes{l_body[0], l_body[1], l_body[2]}, inertia));
  store(b, q, w);
  if (kinetic == nullptr) return;
  // kinetic_energy's path for a body that is not isotropic: ½ m |v|² + ½ ω_b·(I ∘ ω_b) with
  // ω_b = Rᵀω, from the state just stored.
  const Vec3Lanes v = velocities(b);
  const Lanes mass = load(b, [](const FreeBody& f) { return f.inertia->mass; });
  const Vec3Lanes w_body = rotate(QuatLanes{q.w, -q.x, -q.y, -q.z}, w);
  const Lanes e = 0.5 * mass * dot(v, v) + 0.5 * dot(w_body, cwise_mul(inertia, w_body));
  for (int i = 0; i < kFreeBodyLanes; ++i) kinetic[i] = e.v[i];
}

// quat.hpp's product a b, operand for operand.
[[gnu::always_inline]] inline QuatLanes operator*(const QuatLanes& a, const QuatLanes& b) {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

// The rotation of integrate_free for kFreeBodyLanes isotropic bodies (spheres), and
// kinetic_energy after it into `kinetic` unless that is null.
[[gnu::always_inline]] inline void rotate_isotropic_lanes(std::span<const FreeBody> b, double dt,
                                                          double* kinetic) {
  const QuatLanes q = orientations(b);
  const Vec3Lanes omega = angular_velocities(b);
  const Vec3Lanes torque = torques(b);
  const Lanes inv_inertia = load(b, [](const FreeBody& f) { return f.inertia->inv_inertia.x; });
  // ω ← ω + τ (h / I), then world_rotation(ω, h) ⊗ q: the rotation by |ω| h about ω/|ω|
  // (the identity where ω = 0).
  const Vec3Lanes w = omega + torque * (dt * inv_inertia);
  const Lanes n = lanewise([&](int i) { return std::sqrt(dot(w, w).v[i]); });
  Lanes sn, c;
  sin_cos(0.5 * n * dt, sn, c);
  const Lanes k = sn / n;  // 0/0 on a lane at rest, whose turn is replaced just below
  QuatLanes turn{c, w.x * k, w.y * k, w.z * k};
  for (int i = 0; i < kFreeBodyLanes; ++i)
    if (n.v[i] == 0.0) turn.w.v[i] = 1.0, turn.x.v[i] = turn.y.v[i] = turn.z.v[i] = 0.0;
  const QuatLanes r = renormalized(turn * q);
  store(b, r, w);
  if (kinetic == nullptr) return;
  // kinetic_energy's isotropic path: ½ m |v|² + ½ I |ω|².
  const Vec3Lanes v = velocities(b);
  const Lanes mass = load(b, [](const FreeBody& f) { return f.inertia->mass; });
  const Lanes moment = load(b, [](const FreeBody& f) { return f.inertia->inertia.x; });
  const Lanes e = 0.5 * mass * dot(v, v) + 0.5 * moment * dot(w, w);
  for (int i = 0; i < kFreeBodyLanes; ++i) kinetic[i] = e.v[i];
}

// The lanes' rotations compiled for each instruction set: the same source, so the same
// operations on every lane in the same order (-ffp-contract=off: no fused multiply-adds), and
// the same bits. kFreeBodyLanes = 8 fills two AVX2 registers per operation (four SSE2 ones):
// two independent chains of the five dependent sub-rotations, where one register's chain left
// the core waiting on its results.
using RotateLanes = void (*)(std::span<const FreeBody>, bool isotropic, double dt, double*);
void rotate_lanes_baseline(std::span<const FreeBody> b, bool isotropic, double dt,
                           double* kinetic) {
  if (isotropic)
    rotate_isotropic_lanes(b, dt, kinetic);
  else
    rotate_free_lanes(b, dt, kinetic);
}
#if defined(__x86_64__)
#define TRIDEM_ROTATION_AVX2 1
[[gnu::target("avx2")]] void rotate_lanes_avx2(std::span<const FreeBody> b, bool isotropic,
                                               double dt, double* kinetic) {
  if (isotropic)
    rotate_isotropic_lanes(b, dt, kinetic);
  else
    rotate_free_lanes(b, dt, kinetic);
}
#endif

std::atomic<RotationCode>& active_code() {
  static std::atomic<RotationCode> code{
      rotation_code_available(RotationCode::avx2) ? RotationCode::avx2 : RotationCode::baseline};
  return code;
}

RotateLanes rotate_lanes() {
#ifdef TRIDEM_ROTATION_AVX2
  if (active_code().load(std::memory_order_relaxed) == RotationCode::avx2) return rotate_lanes_avx2;
#endif
  return rotate_lanes_baseline;
}

}  // namespace

bool rotation_code_available(RotationCode code) {
  switch (code) {
    case RotationCode::baseline:
      return true;
    case RotationCode::avx2:
#ifdef TRIDEM_ROTATION_AVX2
      return __builtin_cpu_supports("avx2");
#else
      return false;
#endif
  }
  return false;
}

RotationCode active_rotation_code() { return active_code().load(std::memory_order_relaxed); }

bool set_rotation_code(RotationCode code) {
  if (!rotation_code_available(code)) return false;
  active_code().store(code, std::memory_order_relaxed);
  return true;
}

bool BodyInertia::valid(double mass, const Vec3& principal_moments) {
  const Vec3& i = principal_moments;
  if (!positive_finite(mass) || !positive_finite(i.x) || !positive_finite(i.y) ||
      !positive_finite(i.z))
    return false;
  const double slack = 1e-10 * (i.x + i.y + i.z);
  return i.x + i.y + slack >= i.z && i.y + i.z + slack >= i.x && i.z + i.x + slack >= i.y;
}

Result<BodyInertia> BodyInertia::checked(double mass, const Vec3& principal_moments) {
  const Vec3& i = principal_moments;
  if (!positive_finite(mass))
    return Error{"inertia: mass must be finite and > 0 kg, not " + show(mass)};
  for (int k = 0; k < 3; ++k)
    if (!positive_finite(i[k]))
      return Error{"inertia: principal moment " + std::to_string(k + 1) +
                   " must be finite and > 0 kg m^2, not " + show(i[k])};
  if (!valid(mass, i))
    return Error{"inertia: principal moments (" + show(i.x) + ", " + show(i.y) + ", " + show(i.z) +
                 ") kg m^2 break the triangle inequality I_i + I_j >= I_k that every mass "
                 "distribution satisfies: the inertia is wrong"};
  return of(mass, i);
}

double kinetic_energy(const BodyState& s, const BodyInertia& m) {
  assert(!m.is_obstacle());
  // I = I·1 (every sphere): ½ I |ω|² in any frame, with no rotation to round.
  if (m.is_isotropic())
    return 0.5 * m.mass * norm2(s.velocity) + 0.5 * m.inertia.x * norm2(s.angular_velocity);
  const Vec3 w_body = rotate(conjugate(s.orientation), s.angular_velocity);
  return 0.5 * m.mass * norm2(s.velocity) + 0.5 * dot(w_body, cwise_mul(m.inertia, w_body));
}

Vec3 angular_momentum(const BodyState& s, const BodyInertia& m) {
  assert(!m.is_obstacle());
  const Quat& q = s.orientation;
  return rotate(q, cwise_mul(m.inertia, rotate(conjugate(q), s.angular_velocity)));
}

namespace {

// Translation: symplectic Euler, kick then drift.
void translate_free(BodyState& s, const BodyInertia& m, const Vec3& force, const Vec3& gravity,
                    double dt) {
  // Obstacles are kinematic: with inv_mass = 0 gravity alone would still accelerate them.
  assert(!m.is_obstacle() && "obstacles go through integrate_kinematic, not integrate_free");
  assert(m.inv_inertia.x > 0.0 && m.inv_inertia.y > 0.0 && m.inv_inertia.z > 0.0);
  s.velocity += dt * (force * m.inv_mass + gravity);
  s.position += dt * s.velocity;
}

// Rotation of a body that is not isotropic (rotate_free_lanes does the same on lanes).
void rotate_free(BodyState& s, const BodyInertia& m, const Vec3& torque, double dt) {
  // Body-frame angular momentum after the torque kick: L_b = I ∘ (Rᵀω) + h Rᵀτ.
  Quat q = s.orientation;
  const Quat q_inv = conjugate(q);
  Vec3 l_body =
      cwise_mul(m.inertia, rotate(q_inv, s.angular_velocity)) + dt * rotate(q_inv, torque);

  // Free flow, symmetric splitting 1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2).
  double u[3] = {q.x, q.y, q.z}, l[3] = {l_body.x, l_body.y, l_body.z};
  const double inv_inertia[3] = {m.inv_inertia.x, m.inv_inertia.y, m.inv_inertia.z};
  free_flow(q.w, u, l, inv_inertia, dt);
  q.x = u[0], q.y = u[1], q.z = u[2];
  l_body = {l[0], l[1], l[2]};

  // Unit to round-off already; renormalising (without bias, see renormalized) keeps it there
  // over millions of steps.
  s.orientation = renormalized(q);
  // ω = R (L_b / I). A division, not a product with inv_inertia: I·(1/I) may differ from 1 by an
  // ulp in a fixed direction, which the ω → L → ω round trip would compound every step into a
  // drift of |L| (about 1e-11 over 1e5 steps).
  s.angular_velocity = rotate(s.orientation, cwise_div(l_body, m.inertia));
}

// Rotation of an isotropic body (rotate_isotropic_lanes does the same on lanes). I = I·1: L = I ω
// in any frame, the torque-free ω is constant and the free flow is the exact rotation about it;
// no gyroscopic term exists (ω × Iω = 0).
void rotate_isotropic(BodyState& s, const BodyInertia& m, const Vec3& torque, double dt) {
  s.angular_velocity += torque * (dt * m.inv_inertia.x);
  s.orientation = renormalized(world_rotation(s.angular_velocity, dt) * s.orientation);
}

}  // namespace

void integrate_free(BodyState& s, const BodyInertia& m, const Vec3& force, const Vec3& torque,
                    const Vec3& gravity, double dt) {
  translate_free(s, m, force, gravity, dt);
  if (m.is_isotropic())
    rotate_isotropic(s, m, torque, dt);
  else
    rotate_free(s, m, torque, dt);
}

void integrate_free_batch(std::span<const FreeBody> bodies, const Vec3& gravity, double dt,
                          std::span<double> kinetic) {
  assert(kinetic.empty() || kinetic.size() == bodies.size());
  const bool energies = !kinetic.empty();
  // The bodies waiting for a full set of lanes, of each kind, and their places in `bodies`.
  struct Group {
    FreeBody body[kFreeBodyLanes];
    std::size_t place[kFreeBodyLanes];
    std::size_t n = 0;
  };
  Group turning, spheres;
  double lane_kinetic[kFreeBodyLanes];
  const RotateLanes rotate = rotate_lanes();
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    const FreeBody& b = bodies[k];
    translate_free(*b.state, *b.inertia, *b.force, gravity, dt);
    const bool isotropic = b.inertia->is_isotropic();
    Group& g = isotropic ? spheres : turning;
    g.body[g.n] = b;
    g.place[g.n++] = k;
    if (g.n < kFreeBodyLanes) continue;
    rotate(std::span<const FreeBody>(g.body), isotropic, dt, energies ? lane_kinetic : nullptr);
    if (energies)
      for (std::size_t i = 0; i < g.n; ++i) kinetic[g.place[i]] = lane_kinetic[i];
    g.n = 0;
  }
  // The last few of each kind, one by one.
  for (const Group* g : {&turning, &spheres})
    for (std::size_t i = 0; i < g->n; ++i) {
      const FreeBody& b = g->body[i];
      if (g == &spheres)
        rotate_isotropic(*b.state, *b.inertia, *b.torque, dt);
      else
        rotate_free(*b.state, *b.inertia, *b.torque, dt);
      if (energies) kinetic[g->place[i]] = kinetic_energy(*b.state, *b.inertia);
    }
}

void integrate_kinematic(BodyState& s, double dt) {
  s.position += dt * s.velocity;
  s.orientation = renormalized(world_rotation(s.angular_velocity, dt) * s.orientation);
}

double contact_period(double effective_mass, double stiffness) {
  assert(effective_mass > 0.0 && stiffness > 0.0);
  return std::numbers::pi * std::sqrt(effective_mass / stiffness);
}

double lever_effective_mass(double mass, double min_principal_inertia, double lever_arm) {
  assert(mass > 0.0 && min_principal_inertia > 0.0);
  return 1.0 / (1.0 / mass + lever_arm * lever_arm / min_principal_inertia);
}

double contact_effective_mass(double mass, const Vec3& principal_inertia,
                              std::span<const Vec3> points) {
  assert(mass > 0.0);
  const Vec3 d{1.0 / principal_inertia.x, 1.0 / principal_inertia.y, 1.0 / principal_inertia.z};
  double worst = 0.0;
  for (const Vec3& p : points) {
    const double r2 = norm2(p);
    if (!(r2 > 0.0)) continue;
    const Vec3 u = p / std::sqrt(r2);
    // An orthonormal basis (e1, e2) of the plane normal to u: e1 from the axis u is least along.
    const double ax = std::abs(u.x), ay = std::abs(u.y), az = std::abs(u.z);
    const Vec3 axis =
        ax <= ay && ax <= az ? Vec3{1, 0, 0} : (ay <= az ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
    const Vec3 e1 = normalized(cross(u, axis));
    const Vec3 e2 = cross(u, e1);
    // The 2 x 2 restriction [[a, b], [b, c]] of diag(d) and its largest eigenvalue.
    const double a = d.x * e1.x * e1.x + d.y * e1.y * e1.y + d.z * e1.z * e1.z;
    const double c = d.x * e2.x * e2.x + d.y * e2.y * e2.y + d.z * e2.z * e2.z;
    const double b = d.x * e1.x * e2.x + d.y * e1.y * e2.y + d.z * e1.z * e2.z;
    const double lambda = 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
    worst = std::max(worst, r2 * lambda);
  }
  return 1.0 / (1.0 / mass + worst);
}

}  // namespace tridem
