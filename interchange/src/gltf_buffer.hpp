// Private to interchange/: appends typed arrays to a tinygltf model's one buffer, each as its own
// 4-byte-aligned buffer view with an accessor.
#pragma once

#include <tiny_gltf.h>

#include <cstring>
#include <vector>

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

}  // namespace gltf_internal
}  // namespace interchange
}  // namespace bvhtok
