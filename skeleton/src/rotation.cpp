#include "bvhtok/skeleton/rotation.hpp"

#include <cmath>

namespace bvhtok {
inline namespace skeleton {

namespace {

// Parity of an order: +1 for the cyclic ones (XYZ, YZX, ZXY), -1 for the others.
double parity(const std::array<int, 3>& a) { return ((a[1] - a[0] + 3) % 3 == 1) ? 1.0 : -1.0; }

// The angle equal to `angle` modulo 2 pi that is nearest to `target`.
double unwrap_near(double angle, double target) {
  const double two_pi = 2 * kPi;
  return angle + two_pi * std::round((target - angle) / two_pi);
}

// Given the first angle `a`, the remaining two of R = R_i(a) R_j(b) R_k(c), exact for that a.
Eigen::Vector3d complete_from_first(const Eigen::Matrix3d& r, const std::array<int, 3>& ax, double s, double a) {
  const int i = ax[0], j = ax[1], k = ax[2];
  const Eigen::Matrix3d rest = axis_rotation_matrix(i, a).transpose() * r;  // = R_j(b) R_k(c)
  const double b = std::atan2(s * rest(i, k), rest(k, k));
  const double c = std::atan2(s * rest(j, i), rest(j, j));
  return {a, b, c};
}

double distance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).squaredNorm(); }

Eigen::Vector3d unwrap_all(Eigen::Vector3d v, const Eigen::Vector3d& near) {
  for (int n = 0; n < 3; ++n) v[n] = unwrap_near(v[n], near[n]);
  return v;
}

}  // namespace

std::array<int, 3> euler_axes(EulerOrder order) {
  switch (order) {
    case EulerOrder::XYZ: return {0, 1, 2};
    case EulerOrder::XZY: return {0, 2, 1};
    case EulerOrder::YXZ: return {1, 0, 2};
    case EulerOrder::YZX: return {1, 2, 0};
    case EulerOrder::ZXY: return {2, 0, 1};
    case EulerOrder::ZYX: return {2, 1, 0};
  }
  return {0, 1, 2};
}

std::string_view euler_order_name(EulerOrder order) {
  switch (order) {
    case EulerOrder::XYZ: return "XYZ";
    case EulerOrder::XZY: return "XZY";
    case EulerOrder::YXZ: return "YXZ";
    case EulerOrder::YZX: return "YZX";
    case EulerOrder::ZXY: return "ZXY";
    case EulerOrder::ZYX: return "ZYX";
  }
  return "?";
}

std::optional<EulerOrder> euler_order_from_axes(int a0, int a1, int a2) {
  for (EulerOrder order : kAllEulerOrders) {
    const auto ax = euler_axes(order);
    if (ax[0] == a0 && ax[1] == a1 && ax[2] == a2) return order;
  }
  return std::nullopt;
}

Eigen::Matrix3d axis_rotation_matrix(int axis, double radians) {
  return Eigen::AngleAxisd(radians, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

Eigen::Quaterniond axis_rotation_quaternion(int axis, double radians) {
  const double half = 0.5 * radians;
  const double s = std::sin(half);
  Eigen::Quaterniond q(std::cos(half), 0, 0, 0);
  q.vec()[axis] = s;
  return q;
}

Eigen::Matrix3d matrix_from_euler(const Eigen::Vector3d& radians, EulerOrder order) {
  const auto ax = euler_axes(order);
  return axis_rotation_matrix(ax[0], radians[0]) * axis_rotation_matrix(ax[1], radians[1]) *
         axis_rotation_matrix(ax[2], radians[2]);
}

Eigen::Quaterniond quaternion_from_euler(const Eigen::Vector3d& radians, EulerOrder order) {
  const auto ax = euler_axes(order);
  return axis_rotation_quaternion(ax[0], radians[0]) * axis_rotation_quaternion(ax[1], radians[1]) *
         axis_rotation_quaternion(ax[2], radians[2]);
}

Eigen::Vector3d euler_from_matrix(const Eigen::Matrix3d& r, EulerOrder order, const Eigen::Vector3d& near) {
  const auto ax = euler_axes(order);
  const double s = parity(ax);
  const int j = ax[1], k = ax[2];
  // cos(b) times (sin a, cos a) sits in R[j][k] and R[k][k]; both vanish at gimbal lock.
  const double sin_a_cos_b = -s * r(j, k);
  const double cos_a_cos_b = r(k, k);
  if (std::hypot(sin_a_cos_b, cos_a_cos_b) < 1e-9) {
    // Gimbal lock: only a combination of the first and third angles is defined. Keep the first at
    // the hint; the third then follows exactly.
    return unwrap_all(complete_from_first(r, ax, s, near[0]), near);
  }
  const double a = std::atan2(sin_a_cos_b, cos_a_cos_b);
  const Eigen::Vector3d solution = complete_from_first(r, ax, s, a);
  // The other solution: R_i(a + pi) R_j(pi - b) R_k(c + pi) is the same rotation.
  const Eigen::Vector3d first = unwrap_all(solution, near);
  const Eigen::Vector3d second = unwrap_all(Eigen::Vector3d(a + kPi, kPi - solution[1], solution[2] + kPi), near);
  return distance2(first, near) <= distance2(second, near) ? first : second;
}

Vector6d sixd_from_matrix(const Eigen::Matrix3d& rotation) {
  Vector6d out;
  out << rotation.col(0), rotation.col(1);
  return out;
}

Eigen::Matrix3d matrix_from_sixd(const Vector6d& sixd) {
  const Eigen::Vector3d a1 = sixd.head<3>();
  const Eigen::Vector3d a2 = sixd.tail<3>();
  constexpr double tiny = 1e-12;
  const double n1 = a1.norm();
  const Eigen::Vector3d b1 = n1 > tiny ? Eigen::Vector3d(a1 / n1) : Eigen::Vector3d::UnitX();
  Eigen::Vector3d b2 = a2 - b1.dot(a2) * b1;
  double n2 = b2.norm();
  if (n2 <= tiny) {
    // a2 is parallel to b1 (or zero): take the coordinate axis least aligned with b1.
    Eigen::Index least = 0;
    b1.cwiseAbs().minCoeff(&least);
    b2 = Eigen::Vector3d::Unit(least) - b1[least] * b1;
    n2 = b2.norm();
  }
  b2 /= n2;
  Eigen::Matrix3d out;
  out.col(0) = b1;
  out.col(1) = b2;
  out.col(2) = b1.cross(b2);
  return out;
}

}  // namespace skeleton
}  // namespace bvhtok
