// Property tests of the rotation conversions over many random and near-singular rotations.
#include <doctest/doctest.h>

#include <random>

#include "bvhtok/skeleton/rotation.hpp"

using namespace bvhtok;

namespace {

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd d(a.transpose() * b);
  return std::abs(d.angle());
}

Eigen::Vector3d random_angles(std::mt19937& rng, double range) {
  std::uniform_real_distribution<double> u(-range, range);
  return {u(rng), u(rng), u(rng)};
}

}  // namespace

TEST_CASE("axis rotations follow the right-hand rule and BVH's intrinsic order") {
  // Rz(90 deg) takes X to Y.
  const Eigen::Vector3d y = axis_rotation_matrix(2, kPi / 2) * Eigen::Vector3d::UnitX();
  CHECK(y.isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  // ZXY means R = Rz * Rx * Ry.
  const Eigen::Vector3d angles(0.3, -0.7, 1.1);
  const Eigen::Matrix3d expected = axis_rotation_matrix(2, 0.3) * axis_rotation_matrix(0, -0.7) * axis_rotation_matrix(1, 1.1);
  CHECK(matrix_from_euler(angles, EulerOrder::ZXY).isApprox(expected, 1e-14));
  CHECK(quaternion_from_euler(angles, EulerOrder::ZXY).toRotationMatrix().isApprox(expected, 1e-14));
}

TEST_CASE("Euler -> matrix -> Euler round trip in all six orders, 20000 random rotations each") {
  std::mt19937 rng(42);
  for (EulerOrder order : kAllEulerOrders) {
    CAPTURE(euler_order_name(order));
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Vector3d angles = random_angles(rng, kPi);
      const Eigen::Matrix3d r = matrix_from_euler(angles, order);
      const Eigen::Vector3d back = euler_from_matrix(r, order, angles);
      worst = std::max(worst, angle_between(r, matrix_from_euler(back, order)));
      // The hint is one of the solutions, so the nearest solution is the hint itself.
      REQUIRE((back - angles).cwiseAbs().maxCoeff() < 1e-7);
    }
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("Euler from matrix reproduces the rotation from any hint, and picks the nearest solution") {
  std::mt19937 rng(7);
  for (EulerOrder order : kAllEulerOrders) {
    CAPTURE(euler_order_name(order));
    for (int i = 0; i < 5000; ++i) {
      const Eigen::Vector3d angles = random_angles(rng, kPi);
      const Eigen::Vector3d hint = random_angles(rng, 3 * kPi);
      const Eigen::Matrix3d r = matrix_from_euler(angles, order);
      const Eigen::Vector3d back = euler_from_matrix(r, order, hint);
      REQUIRE(angle_between(r, matrix_from_euler(back, order)) < 1e-12);
      // No other representative (the alternative solution, shifted by 2 pi) is nearer to the hint.
      const Eigen::Vector3d alternative(back[0] + kPi, kPi - back[1], back[2] + kPi);
      for (const Eigen::Vector3d& candidate : {back, alternative})
        for (int shift = 0; shift < 27; ++shift) {
          Eigen::Vector3d c = candidate;
          c[0] += 2 * kPi * (shift % 3 - 1);
          c[1] += 2 * kPi * (shift / 3 % 3 - 1);
          c[2] += 2 * kPi * (shift / 9 - 1);
          REQUIRE((c - hint).squaredNorm() >= (back - hint).squaredNorm() - 1e-9);
        }
    }
  }
}

TEST_CASE("a slowly turning rotation decomposes without +/-180 degree flips") {
  for (EulerOrder order : kAllEulerOrders) {
    CAPTURE(euler_order_name(order));
    Eigen::Vector3d previous = Eigen::Vector3d(3.0, 0.2, -3.0);  // near +/-180 on the outer axes
    for (int step = 0; step < 2000; ++step) {
      const double t = step * 0.01;
      const Eigen::Vector3d angles(3.0 + 0.5 * t, 0.2 + 0.3 * std::sin(t), -3.0 - 0.4 * t);
      const Eigen::Vector3d back = euler_from_matrix(matrix_from_euler(angles, order), order, previous);
      REQUIRE((back - previous).cwiseAbs().maxCoeff() < 0.05);  // continuous: tiny steps only
      REQUIRE((back - angles).cwiseAbs().maxCoeff() < 1e-8);     // and it tracks the unwrapped path
      previous = back;
    }
  }
}

TEST_CASE("gimbal lock in all six orders: the first angle follows the hint, the matrix is exact") {
  std::mt19937 rng(3);
  for (EulerOrder order : kAllEulerOrders) {
    CAPTURE(euler_order_name(order));
    for (double middle : {kPi / 2, -kPi / 2}) {
      for (int i = 0; i < 500; ++i) {
        const Eigen::Vector3d angles(random_angles(rng, kPi)[0], middle, random_angles(rng, kPi)[2]);
        const Eigen::Matrix3d r = matrix_from_euler(angles, order);
        const Eigen::Vector3d hint(0.25, middle, 0);
        const Eigen::Vector3d back = euler_from_matrix(r, order, hint);
        REQUIRE(angle_between(r, matrix_from_euler(back, order)) < 1e-9);
        REQUIRE(std::abs(back[0] - 0.25) < 1e-9);
        REQUIRE(std::isfinite(back[2]));
      }
    }
    // Near-singular (middle angle 1e-7 rad from 90 degrees) still reproduces the matrix.
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d angles(random_angles(rng, kPi)[0], kPi / 2 - 1e-7 * (1 + i % 5), random_angles(rng, kPi)[2]);
      const Eigen::Matrix3d r = matrix_from_euler(angles, order);
      REQUIRE(angle_between(r, matrix_from_euler(euler_from_matrix(r, order, angles), order)) < 1e-9);
    }
  }
}

TEST_CASE("6D representation: first two columns, back by Gram-Schmidt") {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Matrix3d r = matrix_from_euler(random_angles(rng, kPi), EulerOrder::ZXY);
    const Vector6d v = sixd_from_matrix(r);
    REQUIRE(v.head<3>().isApprox(r.col(0)));
    REQUIRE(v.tail<3>().isApprox(r.col(1)));
    REQUIRE(angle_between(matrix_from_sixd(v), r) < 1e-12);
    // Non-orthonormal, scaled input (as a network produces) still yields a proper rotation, close to r.
    Vector6d noisy = 3.0 * v;
    for (int k = 0; k < 6; ++k) noisy[k] += noise(rng);
    const Eigen::Matrix3d m = matrix_from_sixd(noisy);
    REQUIRE((m.transpose() * m).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    REQUIRE(m.determinant() == doctest::Approx(1.0).epsilon(1e-12));
    REQUIRE(angle_between(m, r) < 0.2);
  }
  // Degenerate input falls back to a valid rotation.
  for (const Vector6d& bad : {Vector6d::Zero().eval(), (Vector6d() << 1, 0, 0, 2, 0, 0).finished()}) {
    const Eigen::Matrix3d m = matrix_from_sixd(bad);
    CHECK((m.transpose() * m).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    CHECK(m.determinant() == doctest::Approx(1.0));
  }
}

TEST_CASE("orders and axes map both ways") {
  for (EulerOrder order : kAllEulerOrders) {
    const auto ax = euler_axes(order);
    CHECK(euler_order_from_axes(ax[0], ax[1], ax[2]) == order);
  }
  CHECK_FALSE(euler_order_from_axes(0, 0, 1).has_value());
  CHECK(degrees_to_radians(180.0) == doctest::Approx(kPi));
  CHECK(radians_to_degrees(kPi / 2) == doctest::Approx(90.0));
}
