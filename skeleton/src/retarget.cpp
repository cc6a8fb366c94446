#include "bvhtok/skeleton/retarget.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bvhtok/base/limits.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/skeleton/rotation.hpp"

namespace bvhtok {
inline namespace skeleton {

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// source_of[t]: the source node driving target node t, or -1.
std::vector<int> source_indices(const JointMap& map, const Skeleton& source, const Skeleton& target) {
  std::vector<int> source_of(static_cast<std::size_t>(target.size()), -1);
  for (const auto& [t, s] : map.pairs) source_of[static_cast<std::size_t>(target.find(t))] = source.find(s);
  return source_of;
}

int nearest_mapped_ancestor(const Skeleton& s, int node, const std::vector<int>& source_of) {
  for (int p = s.node(node).parent; p >= 0; p = s.node(p).parent)
    if (source_of[static_cast<std::size_t>(p)] >= 0) return p;
  return -1;
}

// Each mapped target joint's bone tips: its mapped descendants with no mapped joint between.
std::vector<std::vector<int>> bone_tips(const Skeleton& target, const std::vector<int>& source_of) {
  std::vector<std::vector<int>> tips(static_cast<std::size_t>(target.size()));
  for (int n = 0; n < target.size(); ++n) {
    if (source_of[static_cast<std::size_t>(n)] < 0) continue;
    const int a = nearest_mapped_ancestor(target, n, source_of);
    if (a >= 0) tips[static_cast<std::size_t>(a)].push_back(n);
  }
  return tips;
}

// A row of `s` with every rotation 0 and every position channel at its OFFSET component.
std::vector<double> offset_row(const Skeleton& s) {
  std::vector<double> row(static_cast<std::size_t>(s.channel_count()), 0.0);
  for (const Joint& j : s.nodes())
    for (std::size_t c = 0; c < j.channels.size(); ++c)
      if (!is_rotation(j.channels[c])) row[static_cast<std::size_t>(j.first_channel) + c] = j.offset[axis_of(j.channels[c])];
  return row;
}

struct Pose {
  std::vector<Quaterniond> local_rotations, rotations;
  std::vector<Vector3d> local_translations, positions;
};

Pose pose_of_row(const Skeleton& s, const double* row) {
  const std::size_t n = static_cast<std::size_t>(s.size());
  Pose p{std::vector<Quaterniond>(n), std::vector<Quaterniond>(n), std::vector<Vector3d>(n), std::vector<Vector3d>(n)};
  local_pose_from_row(s, row, p.local_rotations.data(), p.local_translations.data());
  forward_kinematics_frame(s.parents(), p.local_rotations.data(), p.local_translations.data(), p.rotations.data(), p.positions.data());
  return p;
}

// The direction from node `from` to the centroid of `tips` (positions indexed through `index_of`).
template <class Positions, class Index>
Vector3d bone_direction(const Positions& positions, int from, const std::vector<int>& tips, Index index_of) {
  Vector3d centroid = Vector3d::Zero();
  for (int t : tips) centroid += positions(index_of(t));
  centroid /= static_cast<double>(tips.size());
  return centroid - positions(from);
}

double angle_degrees(const Vector3d& a, const Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 0;
  return radians_to_degrees(std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)));
}

// Target / source total rest length of the bones between mapped joints.
double limb_scale(const Skeleton& target, const Pose& target_rest, const Pose& source_rest, const std::vector<int>& source_of) {
  double t_sum = 0, s_sum = 0;
  for (int n = 0; n < target.size(); ++n) {
    const int s = source_of[static_cast<std::size_t>(n)];
    const int a = s < 0 ? -1 : nearest_mapped_ancestor(target, n, source_of);
    if (a < 0) continue;
    t_sum += (target_rest.positions[static_cast<std::size_t>(n)] - target_rest.positions[static_cast<std::size_t>(a)]).norm();
    s_sum += (source_rest.positions[static_cast<std::size_t>(s)] -
              source_rest.positions[static_cast<std::size_t>(source_of[static_cast<std::size_t>(a)])]).norm();
  }
  return t_sum > 0 && s_sum > 0 ? t_sum / s_sum : 1.0;
}

// The contact joints of RetargetOptions::feet_on_ground: mapped joints without mapped descendants in
// the lowest fifth of the target's rest height range.
std::vector<int> contact_joints(const Skeleton& target, const Pose& rest, const std::vector<int>& source_of,
                                const std::vector<std::vector<int>>& tips) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (int n = 0; n < target.size(); ++n) {
    low = std::min(low, rest.positions[static_cast<std::size_t>(n)].y());
    high = std::max(high, rest.positions[static_cast<std::size_t>(n)].y());
  }
  std::vector<int> out;
  for (int n = 0; n < target.size(); ++n)
    if (source_of[static_cast<std::size_t>(n)] >= 0 && tips[static_cast<std::size_t>(n)].empty() &&
        rest.positions[static_cast<std::size_t>(n)].y() <= low + 0.2 * (high - low))
      out.push_back(n);
  return out;
}

// Moves frame f's root (its local translation, a root's world one) up or down so that the lowest
// contact joint is at the lowest of their source joints' heights times `scale`.
// `parents` are the target's; `rotations` and `positions` are scratch of one entry per target node.
void put_feet_on_ground(const std::vector<int>& parents, const std::vector<int>& contacts, const std::vector<int>& source_of,
                        const WorldPoses& source_world, int f, double scale, LocalPoses& out, std::vector<Quaterniond>& rotations,
                        std::vector<Vector3d>& positions) {
  forward_kinematics_frame(parents, &out.rotations[out.at(f, 0)], &out.translations[out.at(f, 0)], rotations.data(), positions.data());
  double target_low = std::numeric_limits<double>::infinity(), source_low = target_low;
  for (int c : contacts) {
    target_low = std::min(target_low, positions[static_cast<std::size_t>(c)].y());
    source_low = std::min(source_low, source_world.positions[source_world.at(f, source_of[static_cast<std::size_t>(c)])].y());
  }
  out.translations[out.at(f, 0)].y() += scale * source_low - target_low;
}

}  // namespace

std::vector<BoneDirectionError> bone_direction_errors(const Bvh& source, const Bvh& result, const JointMap& map) {
  const std::vector<int> source_of = source_indices(map, source.skeleton, result.skeleton);
  const std::vector<std::vector<int>> tips = bone_tips(result.skeleton, source_of);
  const WorldPoses s = forward_kinematics(source), r = forward_kinematics(result);
  std::vector<BoneDirectionError> out;
  for (int j = 0; j < result.skeleton.size(); ++j) {
    const std::vector<int>& tip = tips[static_cast<std::size_t>(j)];
    if (tip.empty()) continue;
    BoneDirectionError e{result.skeleton.node(j).name, tip.size() == 1 ? result.skeleton.node(tip[0]).name : "(children)", 0, 0};
    const int frames = std::min(source.frames, result.frames);
    for (int f = 0; f < frames; ++f) {
      const Vector3d dr = bone_direction([&](int n) { return r.positions[r.at(f, n)]; }, j, tip, [](int n) { return n; });
      const Vector3d ds = bone_direction([&](int n) { return s.positions[s.at(f, n)]; }, source_of[static_cast<std::size_t>(j)], tip,
                                         [&](int n) { return source_of[static_cast<std::size_t>(n)]; });
      const double a = angle_degrees(dr, ds);
      e.mean_degrees += a / frames;
      e.max_degrees = std::max(e.max_degrees, a);
    }
    out.push_back(e);
  }
  return out;
}

Expected<Bvh> retarget(const Bvh& source, const Bvh& target, const JointMap& map, RetargetReport* report,
                       const RetargetOptions& options) {
  if (map.pairs.empty()) return general_error("no joint of the target is mapped to a joint of the source: nothing to retarget");
  if (Status s = check_joint_map(map, source.skeleton, target.skeleton, ""); !s) return s.error();
  // The output holds frames x target channels values (and the poses a few times that): refused before allocating.
  if (Status s = check_count(static_cast<double>(source.frames) * std::max(1, target.skeleton.channel_count()), kMaxClipValues,
                             "values of the retargeted clip (" + std::to_string(source.frames) + " frames x " +
                                 std::to_string(target.skeleton.channel_count()) + " channels)",
                             "");
      !s)
    return s.error();
  const Skeleton& ts = target.skeleton;
  const std::size_t nodes = static_cast<std::size_t>(ts.size());
  const std::vector<int> source_of = source_indices(map, source.skeleton, ts);
  const std::vector<std::vector<int>> tips = bone_tips(ts, source_of);
  const std::vector<double> target_rest_row = target.frames > 0 ? std::vector<double>(target.frame(0), target.frame(0) + ts.channel_count())
                                                                : offset_row(ts);
  const std::vector<double> source_rest_row = offset_row(source.skeleton);
  const Pose t0 = pose_of_row(ts, target_rest_row.data()), s0 = pose_of_row(source.skeleton, source_rest_row.data());
  const double scale = limb_scale(ts, t0, s0, source_of);
  // Per mapped joint with tips: C, the rest bone direction of the target onto the source's, and that
  // target direction in the joint's own frame (fixed: the joints inside a bone keep their rest pose).
  std::vector<Quaterniond> rest_correction(nodes, Quaterniond::Identity());
  std::vector<Vector3d> local_bone(nodes, Vector3d::Zero());
  for (std::size_t j = 0; j < nodes; ++j) {
    if (source_of[j] < 0 || tips[j].empty()) continue;
    const Vector3d dt = bone_direction([&](int n) { return t0.positions[static_cast<std::size_t>(n)]; }, static_cast<int>(j), tips[j],
                                       [](int n) { return n; });
    const Vector3d ds = bone_direction([&](int n) { return s0.positions[static_cast<std::size_t>(n)]; }, source_of[j], tips[j],
                                       [&](int n) { return source_of[static_cast<std::size_t>(n)]; });
    if (dt.norm() > 1e-12 && ds.norm() > 1e-12) rest_correction[j] = Quaterniond::FromTwoVectors(dt, ds);
    local_bone[j] = t0.rotations[j].conjugate() * dt;
  }
  int top = -1;  // the mapped joint nearest the root: its source joint's displacement moves the root
  for (std::size_t j = 0; j < nodes && top < 0; ++j)
    if (source_of[j] >= 0) top = static_cast<int>(j);
  const bool root_moves = ts.node(0).has_position_channels();
  const WorldPoses sw = forward_kinematics(source);
  const std::size_t top_source = static_cast<std::size_t>(source_of[static_cast<std::size_t>(top)]);
  const std::vector<int> contacts = options.feet_on_ground ? contact_joints(ts, t0, source_of, tips) : std::vector<int>{};
  LocalPoses out(source.frames, ts.size());
  std::vector<Quaterniond> world(nodes), scratch_rotations(nodes);
  std::vector<Vector3d> scratch_positions(nodes);
  const std::vector<int> parents = ts.parents();
  for (int f = 0; f < source.frames; ++f) {
    for (std::size_t j = 0; j < nodes; ++j) {
      const int parent = parents[j];
      const Quaterniond parent_world = parent < 0 ? Quaterniond::Identity() : world[static_cast<std::size_t>(parent)];
      Quaterniond local = t0.local_rotations[j];
      if (source_of[j] >= 0) {
        const std::size_t s = static_cast<std::size_t>(source_of[j]);
        Quaterniond w = sw.rotations[sw.at(f, static_cast<int>(s))] * s0.rotations[s].conjugate() * rest_correction[j] * t0.rotations[j];
        if (!tips[j].empty()) {
          const Vector3d now = w * local_bone[j];
          const Vector3d wanted = bone_direction([&](int n) { return sw.positions[sw.at(f, n)]; }, static_cast<int>(s), tips[j],
                                                 [&](int n) { return source_of[static_cast<std::size_t>(n)]; });
          if (now.norm() > 1e-12 && wanted.norm() > 1e-12) w = Quaterniond::FromTwoVectors(now, wanted) * w;
        }
        local = (parent_world.conjugate() * w).normalized();
      }
      world[j] = (parent_world * local).normalized();
      out.rotations[out.at(f, static_cast<int>(j))] = local;
      out.translations[out.at(f, static_cast<int>(j))] = t0.local_translations[j];
    }
    if (root_moves)
      out.translations[out.at(f, 0)] += scale * (sw.positions[sw.at(f, static_cast<int>(top_source))] - sw.positions[sw.at(0, static_cast<int>(top_source))]);
    if (root_moves && !contacts.empty())
      put_feet_on_ground(parents, contacts, source_of, sw, f, scale, out, scratch_rotations, scratch_positions);
  }
  Bvh result;
  result.skeleton = ts;
  result.frames = source.frames;
  result.frame_time = source.frame_time;
  result.frame_time_text = source.frame_time_text;
  result.values = channels_from_local_poses(ts, out, target_rest_row.data());
  if (report) {
    report->map = map;
    report->scale = scale;
    report->bones = bone_direction_errors(source, result, map);
    if (!root_moves) report->notes.push_back("the target's root '" + ts.node(0).name + "' has no position channels: it stays in place");
    for (int c : contacts) report->contacts.push_back(ts.node(c).name);
    if (options.feet_on_ground && contacts.empty())
      report->notes.push_back("no mapped joint without mapped descendants lies low in the target's rest pose: the feet are not put on the ground");
  }
  return result;
}

Expected<Bvh> retarget_by_name(const Bvh& source, const Bvh& target, const std::string& target_name, RetargetReport* report,
                               const RetargetOptions& options) {
  Expected<JointMap> map = match_joints(source.skeleton, target.skeleton, {}, target_name);
  if (!map) return map.error();
  Expected<Bvh> out = retarget(source, target, *map, report, options);
  if (!out) return file_error(target_name, out.error().message);
  return out;
}

}  // namespace skeleton
}  // namespace bvhtok
