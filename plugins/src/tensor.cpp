#include "bvhtok/plugins/tensor.hpp"

namespace bvhtok {
inline namespace plugins {

std::int64_t TensorView::numel() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string TensorView::describe() const {
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? ", " : "") + std::to_string(shape[i]);
  return out + (dtype == DType::Float32 ? ") float32" : dtype == DType::Int32 ? ") int32" : ") int16");
}

Tensor Tensor::floats(std::vector<std::int64_t> shape) {
  Tensor t;
  t.dtype = DType::Float32;
  t.shape = std::move(shape);
  t.f32.assign(static_cast<std::size_t>(t.view().numel()), 0.0f);
  return t;
}

Tensor Tensor::ints(std::vector<std::int64_t> shape) {
  Tensor t;
  t.dtype = DType::Int32;
  t.shape = std::move(shape);
  t.i32.assign(static_cast<std::size_t>(t.view().numel()), 0);
  return t;
}

TensorView Tensor::view() const {
  TensorView v;
  v.dtype = dtype;
  v.shape = shape;
  v.data = dtype == DType::Float32 ? static_cast<const void*>(f32.data()) : static_cast<const void*>(i32.data());
  return v;
}

}  // namespace plugins
}  // namespace bvhtok
