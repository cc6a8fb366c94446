// The joint hierarchy of a BVH file: joints and End Sites in depth-first file order, each with its
// OFFSET and its CHANNELS, and the channel values of every frame (`Bvh`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/large_buffer.hpp"

namespace bvhtok {
inline namespace skeleton {

/// One of the six BVH channel names. Positions are in file units (centimetres for GENEA), rotations
/// in degrees.
enum class Channel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

/// True for Xrotation, Yrotation, Zrotation.
bool is_rotation(Channel channel);
/// 0 for X, 1 for Y, 2 for Z.
int axis_of(Channel channel);
/// The BVH spelling, e.g. "Zrotation".
std::string_view channel_name(Channel channel);
/// Parses a BVH channel name (exact spelling, case-sensitive as every writer emits it); nullopt if unknown.
std::optional<Channel> parse_channel(std::string_view name);

/// A ROOT, a JOINT or an End Site.
struct Joint {
  std::string name;                ///< BVH name; End Sites get "<parent>_End" (they have none in the file)
  int parent = -1;                 ///< index of the parent node, -1 for a ROOT
  Eigen::Vector3d offset{0, 0, 0}; ///< OFFSET: translation from the parent, file units
  std::vector<Channel> channels;   ///< CHANNELS in file order; empty for End Sites
  int first_channel = 0;           ///< column of channels[0] within a frame row
  bool end_site = false;           ///< true for an End Site (no channels, no children)

  /// Rotation channels only, in file order (the intrinsic rotation order).
  std::vector<Channel> rotation_channels() const;
  /// True if any position channel is present (they replace the OFFSET components they name).
  bool has_position_channels() const;
};

/// Joints and End Sites in depth-first file order: a parent always comes before its children.
class Skeleton {
 public:
  /// Appends a node; its parent must already be present (or -1). Sets `first_channel`.
  /// Returns the new node's index.
  int add(Joint joint);

  const std::vector<Joint>& nodes() const { return nodes_; }
  const Joint& node(int index) const { return nodes_[static_cast<std::size_t>(index)]; }
  int size() const { return static_cast<int>(nodes_.size()); }
  /// Number of channel values in one frame row.
  int channel_count() const { return channel_count_; }
  /// Number of ROOT and JOINT nodes (End Sites not counted).
  int joint_count() const;
  /// Index of the ROOT/JOINT with this exact name, or -1. End Sites are not found by name.
  int find(std::string_view name) const;
  /// Indices of the direct children of `index`, in file order.
  std::vector<int> children(int index) const;
  /// Parent index of every node (the flat form FK uses).
  std::vector<int> parents() const;

 private:
  std::vector<Joint> nodes_;
  int channel_count_ = 0;
};

/// The content of a BVH file: the hierarchy and `frames` rows of `skeleton.channel_count()` values.
struct Bvh {
  Skeleton skeleton;
  LargeVector<double> values;   ///< frame-major: values[f * channel_count + c]; degrees and file units
  int frames = 0;               ///< number of rows in `values`
  double frame_time = 0;        ///< seconds per frame, as parsed from `frame_time_text`
  std::string frame_time_text;  ///< the exact text of `Frame Time:`, kept for round trips

  /// Pointer to the first value of frame `f`.
  const double* frame(int f) const { return values.data() + static_cast<std::size_t>(f) * skeleton.channel_count(); }
  double* frame(int f) { return values.data() + static_cast<std::size_t>(f) * skeleton.channel_count(); }
  /// Frames per second, 1 / frame_time.
  double fps() const { return 1.0 / frame_time; }
  /// The nominal rate for labels and timing: 1 / frame_time rounded to an integer when it is within
  /// 0.01 % of one (0.0333333 -> 30, .0083333 -> 120), else 1 / frame_time.
  double nominal_fps() const;
  /// Duration in seconds from the first frame to the last, (frames - 1) * frame_time; 0 for <= 1 frame.
  double duration() const;
  /// Sets frame_time and writes its text with 7 decimals ("0.0500000").
  void set_frame_time(double seconds);
};

}  // namespace skeleton
}  // namespace bvhtok
