// Rotations: Euler angles in the six Tait-Bryan orders, rotation matrices, unit quaternions and the
// 6D representation of Zhou et al. 2019. All angles here are in RADIANS; BVH files hold degrees and
// are converted at the boundary (pose.hpp).
//
// Convention: an Euler order lists the axes as BVH CHANNELS do, and the rotations are intrinsic in
// that order: order ZXY with angles (z, x, y) is R = Rz(z) * Rx(x) * Ry(y). Matrices act on column
// vectors (v_parent = R * v_child).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string_view>

namespace bvhtok {
inline namespace skeleton {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The six orders with three distinct axes, named as their CHANNELS read left to right.
enum class EulerOrder { XYZ, XZY, YXZ, YZX, ZXY, ZYX };

/// All six orders, for loops in tests and tools.
constexpr std::array<EulerOrder, 6> kAllEulerOrders = {EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ,
                                                       EulerOrder::YZX, EulerOrder::ZXY, EulerOrder::ZYX};

/// The axes (0 = X, 1 = Y, 2 = Z) of an order, first to last.
std::array<int, 3> euler_axes(EulerOrder order);
/// "ZXY" and so on.
std::string_view euler_order_name(EulerOrder order);
/// The order whose axes are (a0, a1, a2); nullopt unless they are a permutation of 0, 1, 2.
std::optional<EulerOrder> euler_order_from_axes(int a0, int a1, int a2);

/// Rotation by `radians` about axis 0 (X), 1 (Y) or 2 (Z).
Eigen::Matrix3d axis_rotation_matrix(int axis, double radians);
Eigen::Quaterniond axis_rotation_quaternion(int axis, double radians);

/// R = R_a0(angles[0]) * R_a1(angles[1]) * R_a2(angles[2]) for the axes of `order`. Radians.
Eigen::Matrix3d matrix_from_euler(const Eigen::Vector3d& radians, EulerOrder order);
Eigen::Quaterniond quaternion_from_euler(const Eigen::Vector3d& radians, EulerOrder order);

/// Euler angles (radians, in the order's axis order) of a rotation matrix, choosing among the
/// equivalent solutions ((a, b, c), (a + pi, pi - b, c + pi), and every angle plus multiples of 2 pi)
/// the one nearest `near` (sum of squared differences): pass the previous frame's angles to avoid
/// +/-180 degree flips. At gimbal lock (middle angle at +/-90 degrees, |cos b| < 1e-9) the first angle
/// is taken from `near` and the third absorbs the rest, so the result still reproduces the matrix.
Eigen::Vector3d euler_from_matrix(const Eigen::Matrix3d& rotation, EulerOrder order,
                                  const Eigen::Vector3d& near = Eigen::Vector3d::Zero());

/// The 6D representation: the first two columns of the matrix, flattened column by column:
/// (r00, r10, r20, r01, r11, r21).
Vector6d sixd_from_matrix(const Eigen::Matrix3d& rotation);
/// Back to a rotation matrix by Gram-Schmidt (the input need not be orthonormal, as network output is
/// not): b1 = a1 / |a1|, b2 = normalised (a2 - (b1 . a2) b1), b3 = b1 x b2. Degenerate input (a
/// zero first column, or a second column parallel to it) falls back to the nearest valid frame:
/// X for b1, then any unit vector orthogonal to b1 for b2.
Eigen::Matrix3d matrix_from_sixd(const Vector6d& sixd);

constexpr double kPi = 3.14159265358979323846;
constexpr double degrees_to_radians(double degrees) { return degrees * (kPi / 180.0); }
constexpr double radians_to_degrees(double radians) { return radians * (180.0 / kPi); }

}  // namespace skeleton
}  // namespace bvhtok
