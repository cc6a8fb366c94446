// Private to interchange/: appends typed arrays to a tinygltf model's one buffer, each as its own
// 4-byte-aligned buffer view with an accessor; and the pieces both animation writers share (keyframe times,
// continuous quaternions, LINEAR channels).
#pragma once

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace interchange {
namespace gltf_internal {

class BufferBuilder {
 public:
  explicit BufferBuilder(tinygltf::Model& model) : model_(model) {
    if (model_.buffers.empty()) model_.buffers.emplace_back();
  }

  /// A new accessor over `count` elements of `type` (TINYGLTF_TYPE_*) made of `component` values
  /// (TINYGLTF_COMPONENT_TYPE_*), copied from `data`; `target` is 0 or a TINYGLTF_TARGET_*.
  /// Returns the accessor index.
  int add(const void* data, std::size_t bytes, std::size_t count, int component, int type, int target,
          std::vector<double> min = {}, std::vector<double> max = {}) {
    std::vector<unsigned char>& buffer = model_.buffers[0].data;
    while (buffer.size() % 4 != 0) buffer.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.size();
    view.byteLength = bytes;
    view.target = target;
    const std::size_t at = buffer.size();
    buffer.resize(at + bytes);
    if (bytes > 0) std::memcpy(buffer.data() + at, data, bytes);
    model_.bufferViews.push_back(view);
    tinygltf::Accessor accessor;
    accessor.bufferView = static_cast<int>(model_.bufferViews.size()) - 1;
    accessor.componentType = component;
    accessor.count = count;
    accessor.type = type;
    accessor.minValues = std::move(min);
    accessor.maxValues = std::move(max);
    model_.accessors.push_back(accessor);
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  /// Values in [-1, 1], `width` per element (4: VEC4), as normalized signed 16-bit integers round(v x 32767)
  /// (glTF core allows them for rotation outputs: half the bytes of floats, within 1/65534 per component).
  int add_normalized_shorts(const std::vector<float>& values, int width) {
    std::vector<std::int16_t> shorts;
    shorts.reserve(values.size());
    for (float v : values) shorts.push_back(static_cast<std::int16_t>(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f)));
    const int type = width == 4 ? TINYGLTF_TYPE_VEC4 : width == 3 ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_SCALAR;
    const int accessor = add(shorts.data(), shorts.size() * sizeof(std::int16_t), values.size() / static_cast<std::size_t>(width),
                             TINYGLTF_COMPONENT_TYPE_SHORT, type, 0);
    model_.accessors[static_cast<std::size_t>(accessor)].normalized = true;
    return accessor;
  }

  /// Floats, `width` per element (1 SCALAR, 3 VEC3, 4 VEC4, 16 MAT4).
  int add_floats(const std::vector<float>& values, int width, int target = 0, bool with_bounds = false) {
    const int type = width == 1 ? TINYGLTF_TYPE_SCALAR : width == 3 ? TINYGLTF_TYPE_VEC3 : width == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_MAT4;
    const std::size_t count = values.size() / static_cast<std::size_t>(width);
    std::vector<double> low, high;
    if (with_bounds && count > 0) {
      low.assign(values.begin(), values.begin() + width);
      high = low;
      for (std::size_t i = 0; i < values.size(); ++i) {
        const std::size_t c = i % static_cast<std::size_t>(width);
        low[c] = std::min(low[c], static_cast<double>(values[i]));
        high[c] = std::max(high[c], static_cast<double>(values[i]));
      }
    }
    return add(values.data(), values.size() * sizeof(float), count, TINYGLTF_COMPONENT_TYPE_FLOAT, type, target, low, high);
  }

 private:
  tinygltf::Model& model_;
};

/// Keyframe times f * frame_time seconds for f = 0 .. frames-1 as 32-bit floats; an error when they stop
/// increasing (a clip too long for float times).
inline Expected<std::vector<float>> keyframe_times(int frames, double frame_time) {
  std::vector<float> times;
  times.reserve(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    times.push_back(static_cast<float>(f * frame_time));
    if (f > 0 && !(times[static_cast<std::size_t>(f)] > times[static_cast<std::size_t>(f) - 1]))
      return general_error("the clip is too long for glTF's keyframe times (32-bit floats): frame " + std::to_string(f) + " at " +
                           shortest_decimal(f * frame_time) + " s does not come after the one before; cut it into parts or "
                           "lower its frame rate");
  }
  return times;
}

/// Appends `q` (normalised, x y z w) to `out`, negated when that keeps it in the hemisphere of `previous` (then
/// updated): interpolation between keys never goes the long way round.
inline void append_continuous(std::vector<float>& out, Eigen::Quaterniond q, Eigen::Quaterniond& previous) {
  q.normalize();
  if (previous.dot(q) < 0) q.coeffs() = -q.coeffs();
  previous = q;
  out.insert(out.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()), static_cast<float>(q.w())});
}

/// A LINEAR sampler from accessor `input` (times) to `output` and the channel driving `path` of `node`.
inline void add_linear_channel(tinygltf::Animation& animation, int input, int output, int node, const char* path) {
  tinygltf::AnimationSampler sampler;
  sampler.input = input;
  sampler.output = output;
  sampler.interpolation = "LINEAR";
  animation.samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = static_cast<int>(animation.samplers.size()) - 1;
  channel.target_node = node;
  channel.target_path = path;
  animation.channels.push_back(channel);
}

}  // namespace gltf_internal
}  // namespace interchange
}  // namespace bvhtok
