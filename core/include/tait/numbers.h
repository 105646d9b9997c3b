// Mathematical constants shared by every stage (C++17 has no <numbers>): one spelling of pi.
#pragma once

namespace tait {

/// pi in the floating-point type Real (the double literal rounded once to Real).
template <typename Real> inline constexpr Real pi_v = Real(3.14159265358979323846);
/// pi in double.
inline constexpr double kPi = pi_v<double>;
/// One degree in radians, and one radian in degrees.
inline constexpr double kRadiansPerDegree = kPi / 180.0;
inline constexpr double kDegreesPerRadian = 180.0 / kPi;

} // namespace tait
