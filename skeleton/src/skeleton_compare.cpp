#include "bvhtok/skeleton/skeleton_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace bvhtok {
inline namespace skeleton {

namespace {

// The ROOT and JOINT nodes, in file order.
std::vector<int> joints_of(const Skeleton& s) {
  std::vector<int> out;
  for (int i = 0; i < s.size(); ++i)
    if (!s.node(i).end_site) out.push_back(i);
  return out;
}

std::string parent_name(const Skeleton& s, int joint) {
  const int parent = s.node(joint).parent;
  return parent < 0 ? "none (a root)" : "'" + s.node(parent).name + "'";
}

double total_bone_length(const Skeleton& s, const std::vector<int>& joints) {
  double sum = 0;
  for (int j : joints)
    if (s.node(j).parent >= 0) sum += s.node(j).offset.norm();
  return sum;
}

std::string vector_text(const Eigen::Vector3d& v) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.4g %.4g %.4g)", v.x(), v.y(), v.z());
  return text;
}

}  // namespace

std::string skeleton_difference(const Skeleton& a, const Skeleton& b, const std::string& a_name, const std::string& b_name,
                                const SkeletonCompareOptions& options) {
  const std::vector<int> ja = joints_of(a), jb = joints_of(b);
  if (ja.size() != jb.size())
    return b_name + " has " + std::to_string(jb.size()) + " joints, " + a_name + " " + std::to_string(ja.size());
  for (std::size_t k = 0; k < ja.size(); ++k) {
    const Joint& x = a.node(ja[k]);
    const Joint& y = b.node(jb[k]);
    if (x.name != y.name)
      return "joint " + std::to_string(k + 1) + " is '" + y.name + "' in " + b_name + " and '" + x.name + "' in " + a_name;
    if (parent_name(a, ja[k]) != parent_name(b, jb[k]))
      return "the parent of '" + x.name + "' is " + parent_name(b, jb[k]) + " in " + b_name + " and " + parent_name(a, ja[k]) +
             " in " + a_name;
  }
  const double size_a = total_bone_length(a, ja), size_b = total_bone_length(b, jb);
  if (size_a > 0 && size_b > 0) {
    const double ratio = size_a > size_b ? size_a / size_b : size_b / size_a;
    if (ratio > options.max_size_ratio) {
      char text[160];
      std::snprintf(text, sizeof text, "is %.3g times %s than ", ratio, size_b > size_a ? "larger" : "smaller");
      return b_name + "'s skeleton " + text + a_name + "'s (bone lengths summed): other units?";
    }
  }
  for (std::size_t k = 0; k < ja.size(); ++k) {
    const Eigen::Vector3d& u = a.node(ja[k]).offset;
    const Eigen::Vector3d& v = b.node(jb[k]).offset;
    if (a.node(ja[k]).parent < 0 || u.norm() <= 1e-6 * size_a || v.norm() <= 1e-6 * size_b) continue;
    const double cosine = std::clamp(u.normalized().dot(v.normalized()), -1.0, 1.0);
    const double degrees = std::acos(cosine) * 180.0 / 3.14159265358979323846;
    if (degrees > options.max_rest_angle_degrees) {
      char text[64];
      std::snprintf(text, sizeof text, "%.0f degrees", degrees);
      return "'" + a.node(ja[k]).name + "' rests " + text + " away from its direction in " + a_name + " (OFFSET " +
             vector_text(v) + " in " + b_name + ", " + vector_text(u) + " in " + a_name + "): another rest pose or rig";
    }
  }
  return "";
}

}  // namespace skeleton
}  // namespace bvhtok
