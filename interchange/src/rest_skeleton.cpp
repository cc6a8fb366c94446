#include "rest_skeleton.hpp"

#include <cctype>
#include <set>

#include "bvhtok/skeleton/rotation.hpp"

namespace bvhtok {
inline namespace interchange {
namespace character_internal {

namespace {

constexpr double kDegreesPerRadian = 180.0 / kPi;

std::vector<std::string> unique_names(const std::vector<RestJoint>& joints, std::vector<std::string>& notes) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    std::string name = joints[j].name;
    for (char& c : name)
      if (std::isspace(static_cast<unsigned char>(c)) || c == '{' || c == '}') c = '_';
    if (name.empty()) name = "joint" + std::to_string(j);
    const std::string original = name;
    for (int k = 2; used.count(name); ++k) name = original + "_" + std::to_string(k);
    if (name != joints[j].name) notes.push_back("joint " + std::to_string(j) + " '" + joints[j].name + "' is named " + name);
    used.insert(name);
    names.push_back(name);
  }
  return names;
}

Joint make_joint(const std::string& name, int parent, const Eigen::Vector3d& offset) {
  Joint joint;
  joint.name = name;
  joint.parent = parent;
  joint.offset = offset;
  if (parent < 0) joint.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
  joint.channels.insert(joint.channels.end(), {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation});
  return joint;
}

// Builds the skeleton depth first without recursion (a chain of thousands of joints is fine).
class Builder {
 public:
  Builder(const std::vector<RestJoint>& joints, RestSkeleton& out) : joints_(joints), out_(out), children_(joints.size()) {
    names_ = unique_names(joints, out.notes);
    for (std::size_t j = 0; j < joints.size(); ++j)
      if (joints[j].parent >= 0) children_[static_cast<std::size_t>(joints[j].parent)].push_back(static_cast<int>(j));
  }

  void build() {
    for (std::size_t j = 0; j < joints_.size(); ++j)
      if (joints_[j].parent < 0) add_tree(static_cast<int>(j));
    out_.rest.skeleton = skeleton_;
    out_.rest.frames = 1;
    out_.rest.values.assign(row_.begin(), row_.end());
    out_.rest.set_frame_time(1.0 / 30);
  }

 private:
  struct Visit {
    int joint, parent_node;  // input joint, its parent's skeleton node (-1 for a root)
  };

  void add_tree(int root) {
    std::vector<Visit> stack = {{root, -1}};
    while (!stack.empty()) {
      const Visit v = stack.back();
      stack.pop_back();
      const int node = add_joint(v.joint, v.parent_node);
      const std::vector<int>& kids = children_[static_cast<std::size_t>(v.joint)];
      if (kids.empty()) add_end_site(v.joint, node, v.parent_node);
      for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back({*it, node});  // first child on top
    }
  }

  int add_joint(int joint, int parent_node) {
    const Eigen::Affine3d& w = joints_[static_cast<std::size_t>(joint)].world;
    const Eigen::Matrix3d r = w.rotation();
    const Eigen::Vector3d p = w.translation();
    const Eigen::Matrix3d parent_r = parent_node < 0 ? Eigen::Matrix3d::Identity() : rotation_[static_cast<std::size_t>(parent_node)];
    const Eigen::Vector3d offset =
        parent_node < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(parent_r.transpose() * (p - position_[static_cast<std::size_t>(parent_node)]));
    const int node = skeleton_.add(make_joint(names_[static_cast<std::size_t>(joint)], parent_node, offset));
    rotation_.push_back(r);
    position_.push_back(p);
    out_.joint_of_node.push_back(joint);
    if (parent_node < 0) row_.insert(row_.end(), {p.x(), p.y(), p.z()});
    const Eigen::Vector3d zxy = euler_from_matrix(parent_r.transpose() * r, EulerOrder::ZXY) * kDegreesPerRadian;
    row_.insert(row_.end(), {zxy.x(), zxy.y(), zxy.z()});
    return node;
  }

  // Along the bone into the leaf, a quarter of its length; for a lone root 0.1 up.
  void add_end_site(int joint, int node, int parent_node) {
    Joint end;
    end.name = names_[static_cast<std::size_t>(joint)] + "_End";
    end.parent = node;
    end.end_site = true;
    if (parent_node < 0) {
      end.offset = Eigen::Vector3d(0, 0.1, 0);
    } else {
      const Eigen::Vector3d bone = position_[static_cast<std::size_t>(node)] - position_[static_cast<std::size_t>(parent_node)];
      end.offset = 0.25 * (rotation_[static_cast<std::size_t>(node)].transpose() * bone);
    }
    skeleton_.add(end);
    rotation_.push_back(rotation_[static_cast<std::size_t>(node)]);
    position_.push_back(position_[static_cast<std::size_t>(node)]);
    out_.joint_of_node.push_back(-1);
  }

  const std::vector<RestJoint>& joints_;
  RestSkeleton& out_;
  std::vector<std::vector<int>> children_;
  std::vector<std::string> names_;
  Skeleton skeleton_;
  std::vector<double> row_;
  std::vector<Eigen::Matrix3d> rotation_;  // world rest rotation per skeleton node
  std::vector<Eigen::Vector3d> position_;  // world rest position per skeleton node
};

}  // namespace

RestSkeleton rest_skeleton(const std::vector<RestJoint>& joints) {
  RestSkeleton out;
  Builder(joints, out).build();
  return out;
}

}  // namespace character_internal
}  // namespace interchange
}  // namespace bvhtok
