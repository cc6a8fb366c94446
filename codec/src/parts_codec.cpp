#include "parts_codec.hpp"

#include <algorithm>
#include <cstring>
#include <istream>
#include <ostream>
#include <sstream>

namespace bvhtok::codec {

namespace {

// States of the parts in one stream: per part a u64 byte length and the bytes.
void write_chunk(std::ostream& out, const std::string& bytes) {
  const std::uint64_t size = bytes.size();
  out.write(reinterpret_cast<const char*>(&size), sizeof size);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// One part's bytes. The length is a claim of the stream: the bytes are read a MiB at a time, so a
// corrupt length never sizes an allocation beyond what the stream holds.
Expected<std::string> read_chunk(std::istream& in, const std::string& part) {
  std::uint64_t size = 0;
  if (!in.read(reinterpret_cast<char*>(&size), sizeof size)) return general_error("the parts state ends before part '" + part + "'");
  std::string bytes;
  constexpr std::uint64_t kPiece = 1 << 20;
  while (bytes.size() < size) {
    const std::size_t piece = static_cast<std::size_t>(std::min<std::uint64_t>(kPiece, size - bytes.size()));
    const std::size_t at = bytes.size();
    bytes.resize(at + piece);
    if (!in.read(&bytes[at], static_cast<std::streamsize>(piece)))
      return general_error("the parts state of part '" + part + "' is truncated: it claims " + std::to_string(size) + " bytes");
  }
  return bytes;
}

}  // namespace

Status check_windows(const TensorView& v, int frames, int features, const char* what) {
  if (v.dtype != DType::Float32 || v.shape.size() != 3 || v.shape[1] != frames || v.shape[2] != features)
    return general_error(std::string(what) + ": expected float32 (N, " + std::to_string(frames) + ", " + std::to_string(features) +
                         "), got " + v.describe());
  return {};
}

TensorView view_of(const std::vector<float>& values, std::int64_t n, int frames, int features) {
  TensorView v;
  v.shape = {n, frames, features};
  v.data = values.data();
  return v;
}

Expected<std::unique_ptr<Codec>> PartsCodec::create(const std::string& config_yaml, const CodecShape& shape) {
  Expected<PartsConfig> config = parse_parts_config(config_yaml);
  if (!config) return config.error();
  if (!shape.create_codec) return general_error("the parts codec needs a registry to create its inner codec '" + config->inner + "'");
  const int joint_count = static_cast<int>(shape.joints.size());
  if (shape.feature_size < 6 * joint_count)
    return general_error("the parts codec: " + std::to_string(shape.feature_size) + " features are fewer than 6 per joint of " +
                         std::to_string(joint_count));
  Expected<std::vector<BodyPartGroup>> groups = resolve_parts(*config, shape.joints);
  if (!groups) return general_error("the parts codec: " + groups.error().message);
  std::unique_ptr<PartsCodec> codec(new PartsCodec());
  codec->config_ = *config;
  codec->config_.parts = *groups;  // written out complete
  codec->frames_ = shape.window_frames;
  codec->features_ = shape.feature_size;
  for (const BodyPartGroup& g : *groups) {
    Part part;
    part.group = g;
    for (const std::string& joint : g.joints) {
      const int j = static_cast<int>(std::find(shape.joints.begin(), shape.joints.end(), joint) - shape.joints.begin());
      for (int c = 0; c < 6; ++c) part.columns.push_back(6 * j + c);
    }
    if (g.root)
      for (int c = 6 * joint_count; c < shape.feature_size; ++c) part.columns.push_back(c);
    Expected<std::unique_ptr<Codec>> inner =
        shape.create_codec(config->inner, config->inner_config, {shape.window_frames, static_cast<int>(part.columns.size()), g.joints, shape.create_codec});
    if (!inner) return general_error("the parts codec, part '" + g.name + "': " + inner.error().message);
    for (TokenStream s : (*inner)->streams()) {
      s.name = (*inner)->streams().size() == 1 ? g.name : g.name + " " + s.name;
      codec->streams_.push_back(std::move(s));
    }
    part.codec = std::move(*inner);
    codec->parts_.push_back(std::move(part));
  }
  return std::unique_ptr<Codec>(std::move(codec));
}

std::vector<float> PartsCodec::part_windows(const TensorView& windows, std::size_t k) const {
  const std::vector<int>& columns = parts_[k].columns;
  const std::size_t rows = static_cast<std::size_t>(windows.shape[0]) * static_cast<std::size_t>(frames_);
  std::vector<float> out(rows * columns.size());
  const float* in = windows.f32();
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < columns.size(); ++c)
      out[r * columns.size() + c] = in[r * static_cast<std::size_t>(features_) + static_cast<std::size_t>(columns[c])];
  return out;
}

Expected<Tensor> PartsCodec::encode(const TensorView& windows) const {
  if (Status s = check_windows(windows, frames_, features_, "encode"); !s) return s.error();
  const std::int64_t n = windows.shape[0];
  const std::int64_t total = tokens_per_window();
  Tensor out = Tensor::ints({n, total});
  std::int64_t first = 0;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const std::vector<float> columns = part_windows(windows, k);
    Expected<Tensor> tokens = parts_[k].codec->encode(view_of(columns, n, frames_, static_cast<int>(parts_[k].columns.size())));
    if (!tokens) return general_error("part '" + parts_[k].group.name + "': " + tokens.error().message);
    const std::int64_t width = tokens->shape[1];
    for (std::int64_t w = 0; w < n; ++w)
      std::copy_n(tokens->i32.begin() + w * width, width, out.i32.begin() + w * total + first);
    first += width;
  }
  return out;
}

Expected<Tensor> PartsCodec::decode(const TensorView& indices) const {
  const std::int64_t total = tokens_per_window();
  if (indices.dtype != DType::Int32 || indices.shape.size() != 2 || indices.shape[1] != total)
    return general_error("decode: expected int32 (N, " + std::to_string(total) + "), got " + indices.describe());
  const std::int64_t n = indices.shape[0];
  if (Status s = check_stream_tokens(streams_, indices.i32(), n, static_cast<int>(total)); !s)
    return general_error("decode: " + s.error().message);
  Tensor out = Tensor::floats({n, frames_, features_});
  std::int64_t first = 0;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const Part& part = parts_[k];
    const std::int64_t width = part.codec->tokens_per_window();
    Tensor tokens = Tensor::ints({n, width});
    for (std::int64_t w = 0; w < n; ++w) std::copy_n(indices.i32() + w * total + first, width, tokens.i32.begin() + w * width);
    Expected<Tensor> motion = part.codec->decode(tokens.view());
    if (!motion) return general_error("part '" + part.group.name + "': " + motion.error().message);
    const std::size_t cols = part.columns.size(), rows = static_cast<std::size_t>(n) * static_cast<std::size_t>(frames_);
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < cols; ++c)
        out.f32[r * static_cast<std::size_t>(features_) + static_cast<std::size_t>(part.columns[c])] = motion->f32[r * cols + c];
    first += width;
  }
  return out;
}

Status PartsCodec::save_parts(std::ostream& out, Status (Codec::*save_part)(std::ostream&) const, const char* what) const {
  for (const Part& part : parts_) {
    if (!part.started) {  // nothing to keep: it starts from its seed when it trains
      write_chunk(out, "");
      continue;
    }
    std::ostringstream state;
    if (Status s = (part.codec.get()->*save_part)(state); !s) return general_error("part '" + part.group.name + "': " + s.error().message);
    write_chunk(out, state.str());
  }
  return out ? Status{} : general_error(std::string("cannot write the parts codec's ") + what);
}

Status PartsCodec::load_parts(std::istream& in, Status (Codec::*load_part)(std::istream&)) {
  for (Part& part : parts_) {
    Expected<std::string> bytes = read_chunk(in, part.group.name);
    if (!bytes) return bytes.error();
    part.started = !bytes->empty();
    if (!part.started) continue;  // saved before it began training: it stays fresh
    std::istringstream state(*bytes);
    if (Status s = (part.codec.get()->*load_part)(state); !s) return general_error("part '" + part.group.name + "': " + s.error().message);
  }
  if (in.peek() != std::char_traits<char>::eof()) return general_error("the parts codec's state has bytes after its last part");
  return {};
}

Status PartsCodec::set_precision(Precision precision) {
  for (Part& part : parts_)
    if (Status s = part.codec->set_precision(precision); !s) return general_error("part '" + part.group.name + "': " + s.error().message);
  if (!parts_.empty()) config_.inner_config = parts_.front().codec->config_yaml();
  return {};
}

Status PartsCodec::save(std::ostream& out) const { return save_parts(out, &Codec::save, "state"); }
Status PartsCodec::load(std::istream& in) { return load_parts(in, &Codec::load); }
Status PartsCodec::save_training_state(std::ostream& out) const {
  return save_parts(out, &Codec::save_training_state, "training state");
}
Status PartsCodec::load_training_state(std::istream& in) { return load_parts(in, &Codec::load_training_state); }

long PartsCodec::trained_steps() const {
  long least = parts_.empty() ? 0 : parts_.front().codec->trained_steps();
  for (const Part& part : parts_) least = std::min(least, part.codec->trained_steps());
  return least;
}

}  // namespace bvhtok::codec
