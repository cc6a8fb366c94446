#include "bvhtok/skeleton/skeleton.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace bvhtok {
inline namespace skeleton {

namespace {
constexpr std::array<std::string_view, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                           "Xrotation", "Yrotation", "Zrotation"};
}

bool is_rotation(Channel channel) { return channel >= Channel::Xrotation; }

int axis_of(Channel channel) { return static_cast<int>(channel) % 3; }

std::string_view channel_name(Channel channel) { return kChannelNames[static_cast<std::size_t>(channel)]; }

std::optional<Channel> parse_channel(std::string_view name) {
  for (std::size_t i = 0; i < kChannelNames.size(); ++i)
    if (kChannelNames[i] == name) return static_cast<Channel>(i);
  return std::nullopt;
}

std::vector<Channel> Joint::rotation_channels() const {
  std::vector<Channel> out;
  for (Channel c : channels)
    if (is_rotation(c)) out.push_back(c);
  return out;
}

bool Joint::has_position_channels() const {
  for (Channel c : channels)
    if (!is_rotation(c)) return true;
  return false;
}

int Skeleton::add(Joint joint) {
  if (joint.parent < -1 || joint.parent >= size())
    throw std::invalid_argument("Skeleton::add: parent index out of range");
  joint.first_channel = channel_count_;
  channel_count_ += static_cast<int>(joint.channels.size());
  nodes_.push_back(std::move(joint));
  return size() - 1;
}

int Skeleton::joint_count() const {
  int n = 0;
  for (const Joint& j : nodes_) n += j.end_site ? 0 : 1;
  return n;
}

int Skeleton::find(std::string_view name) const {
  for (int i = 0; i < size(); ++i)
    if (!nodes_[static_cast<std::size_t>(i)].end_site && nodes_[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

std::vector<int> Skeleton::children(int index) const {
  std::vector<int> out;
  for (int i = index + 1; i < size(); ++i)
    if (nodes_[static_cast<std::size_t>(i)].parent == index) out.push_back(i);
  return out;
}

std::vector<int> Skeleton::parents() const {
  std::vector<int> out;
  out.reserve(nodes_.size());
  for (const Joint& j : nodes_) out.push_back(j.parent);
  return out;
}

double Bvh::nominal_fps() const {
  const double rate = 1.0 / frame_time;
  const double rounded = std::round(rate);
  if (rounded >= 1 && std::abs(rate - rounded) <= 1e-4 * rounded) return rounded;
  return rate;
}

double Bvh::duration() const { return frames > 1 ? (frames - 1) * frame_time : 0.0; }

void Bvh::set_frame_time(double seconds) {
  frame_time = seconds;
  char text[64];
  std::snprintf(text, sizeof text, "%.7f", seconds);
  frame_time_text = text;
}

}  // namespace skeleton
}  // namespace bvhtok
