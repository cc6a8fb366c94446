// Plain arrays exchanged with codec and prior plugins, so that the plugin interface does not force
// any tensor library on a plugin: a shape and float32, int32 or int16 data in C (row-major) order.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bvhtok {
inline namespace plugins {

/// Int16 is only used in views (dataset audio, value / 32767 in [-1, 1]).
enum class DType : std::uint8_t { Float32, Int32, Int16 };

/// A non-owning view of an n-dimensional array. `data` points at numel() values of `dtype`.
struct TensorView {
  DType dtype = DType::Float32;
  std::vector<std::int64_t> shape;
  const void* data = nullptr;

  std::int64_t numel() const;
  const float* f32() const { return static_cast<const float*>(data); }
  const std::int32_t* i32() const { return static_cast<const std::int32_t*>(data); }
  const std::int16_t* i16() const { return static_cast<const std::int16_t*>(data); }
  /// "(N, 64, 108) float32", for messages.
  std::string describe() const;
};

/// An owning array (one of the two vectors is used, by dtype).
struct Tensor {
  DType dtype = DType::Float32;
  std::vector<std::int64_t> shape;
  std::vector<float> f32;
  std::vector<std::int32_t> i32;

  static Tensor floats(std::vector<std::int64_t> shape);  ///< zero-filled float32
  static Tensor ints(std::vector<std::int64_t> shape);    ///< zero-filled int32
  TensorView view() const;
};

}  // namespace plugins
}  // namespace bvhtok
