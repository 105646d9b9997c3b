// Moving colliders' rigid motion (scene colliders[i].motion, docs/scene-format.md): the pose of a
// solid at a time from its keys, piecewise linear in the translation and in each of the three
// rotation angles, constant before the first key and after the last.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "tait/numbers.h"
#include "tait/sim/scene.h"

namespace tait::sim {

using Matrix3 = std::array<std::array<double, 3>, 3>;

/// A solid's pose at a time: p = centre + rotation (p_rest - rest_centre) for its points, and
/// the velocity field of the motion, v(p) = velocity + angular_velocity x (p - centre).
struct RigidPose {
  Vec3 centre{};           ///< m, world: the placed origin moved by the key's translation
  Matrix3 rotation{};      ///< R = Rz Ry Rx of the key's angles
  Vec3 velocity{};         ///< m/s, of the centre
  Vec3 angular_velocity{}; ///< rad/s, world
};

inline Matrix3 multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        c[i][j] += a[i][k] * b[k][j];
  return c;
}
inline Matrix3 transpose(const Matrix3& a) {
  Matrix3 t{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      t[i][j] = a[j][i];
  return t;
}
inline Vec3 rotate(const Matrix3& m, const Vec3& v) {
  return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
          m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
          m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// Rotation about one fixed axis (0 x, 1 y, 2 z) by `angle` radians, and its derivative with
/// respect to the angle.
inline Matrix3 axis_rotation(int axis, double angle, bool derivative = false) {
  const double c = std::cos(angle), s = std::sin(angle);
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  Matrix3 m{};
  if (!derivative) m[axis][axis] = 1;
  m[i][i] = derivative ? -s : c;
  m[j][j] = derivative ? -s : c;
  m[i][j] = derivative ? -c : -s;
  m[j][i] = derivative ? c : s;
  return m;
}

/// R = Rz(c) Ry(b) Rx(a) of angles in degrees (the placement's convention, collider.h).
inline Matrix3 euler_rotation(const Vec3& degrees) {
  const double k = kPi / 180;
  return multiply(axis_rotation(2, k * degrees[2]),
                  multiply(axis_rotation(1, k * degrees[1]), axis_rotation(0, k * degrees[0])));
}

/// The pose of a collider placed at `origin` (its translation) with `keys` at time t (s).
inline RigidPose pose_at(const std::vector<ColliderKey>& keys, const Vec3& origin, double t) {
  RigidPose pose;
  Vec3 translation = keys.front().translation, angles = keys.front().rotation;
  Vec3 rate{}, angle_rate{}; // per second, degrees per second
  if (t >= keys.back().time) {
    translation = keys.back().translation, angles = keys.back().rotation;
  } else if (t > keys.front().time) {
    std::size_t k = 0;
    while (keys[k + 1].time <= t)
      ++k;
    const ColliderKey &a = keys[k], &b = keys[k + 1];
    const double span = b.time - a.time, s = (t - a.time) / span;
    for (int i = 0; i < 3; ++i) {
      translation[i] = a.translation[i] + s * (b.translation[i] - a.translation[i]);
      angles[i] = a.rotation[i] + s * (b.rotation[i] - a.rotation[i]);
      rate[i] = (b.translation[i] - a.translation[i]) / span;
      angle_rate[i] = (b.rotation[i] - a.rotation[i]) / span;
    }
  }
  for (int i = 0; i < 3; ++i)
    pose.centre[i] = origin[i] + translation[i];
  pose.rotation = euler_rotation(angles);
  pose.velocity = rate;
  // The angular velocity from dR/dt R^T (skew-symmetric): dR/dt is the chain rule over the three
  // angles of R = Rz Ry Rx.
  const double k = kPi / 180;
  const Matrix3 Rx = axis_rotation(0, k * angles[0]), Ry = axis_rotation(1, k * angles[1]),
                Rz = axis_rotation(2, k * angles[2]);
  const Matrix3 dx = multiply(Rz, multiply(Ry, axis_rotation(0, k * angles[0], true)));
  const Matrix3 dy = multiply(Rz, multiply(axis_rotation(1, k * angles[1], true), Rx));
  const Matrix3 dz = multiply(axis_rotation(2, k * angles[2], true), multiply(Ry, Rx));
  Matrix3 dR{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      dR[i][j] =
          k * (angle_rate[0] * dx[i][j] + angle_rate[1] * dy[i][j] + angle_rate[2] * dz[i][j]);
  const Matrix3 W = multiply(dR, transpose(pose.rotation));
  pose.angular_velocity = {W[2][1], W[0][2], W[1][0]};
  return pose;
}

/// The fastest any point within `reach` (m) of the placed origin moves over the whole motion, m/s
/// (for the time step: the solid's speed counts as the flow's).
inline double fastest_motion(const std::vector<ColliderKey>& keys, const Vec3& origin,
                             double reach) {
  double fastest = 0;
  for (std::size_t k = 0; k + 1 < keys.size(); ++k) {
    // Linear and angular rates are constant over a segment; |omega| is not (it depends on the
    // angles), so it is taken at both ends and the middle.
    for (double s : {0.0, 0.5, 0.999999}) {
      const double t = keys[k].time + s * (keys[k + 1].time - keys[k].time);
      const RigidPose p = pose_at(keys, origin, t);
      const double v = std::sqrt(p.velocity[0] * p.velocity[0] + p.velocity[1] * p.velocity[1] +
                                 p.velocity[2] * p.velocity[2]);
      const double w = std::sqrt(p.angular_velocity[0] * p.angular_velocity[0] +
                                 p.angular_velocity[1] * p.angular_velocity[1] +
                                 p.angular_velocity[2] * p.angular_velocity[2]);
      fastest = std::max(fastest, v + w * reach);
    }
  }
  return fastest;
}

} // namespace tait::sim
