#include "bvhtok/plugins/model_file.hpp"

#include <nlohmann/json.hpp>
#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "bvhtok/skeleton/atomic_file.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {

namespace {

constexpr char kMagic[8] = {'B', 'V', 'H', 'T', 'O', 'K', 'M', 'D'};
constexpr std::uint64_t kMaxSection = std::uint64_t(1) << 36;  // 64 GiB: any larger length is corruption

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put_section(std::string& out, const void* data, std::size_t bytes) {
  put_u64(out, bytes);
  out.append(static_cast<const char*>(data), bytes);
}

std::uint32_t crc32_of(const std::string& bytes, std::size_t length) {
  uLong crc = crc32(0L, Z_NULL, 0);
  std::size_t done = 0;
  while (done < length) {  // zlib takes uInt lengths
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(length - done, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), chunk);
    done += chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

// Reads little-endian fields and length-prefixed sections, refusing to run past the end.
class Cursor {
 public:
  Cursor(const std::string& bytes, std::size_t end, const std::string& path) : bytes_(bytes), end_(end), path_(path) {}
  Status u32(std::uint32_t& v, const char* what) { return integer(v, 4, what); }
  Status u64(std::uint64_t& v, const char* what) { return integer(v, 8, what); }
  Status section(std::string& out, const char* what) {
    std::uint64_t length = 0;
    if (Status s = u64(length, what); !s) return s;
    if (length > kMaxSection || length > end_ - pos_)
      return Error{path_, 0, 0, std::string("truncated or corrupted: the ") + what + " claims " + std::to_string(length) +
                                    " bytes, " + std::to_string(end_ - pos_) + " remain"};
    out.assign(bytes_.data() + pos_, static_cast<std::size_t>(length));
    pos_ += static_cast<std::size_t>(length);
    return {};
  }
  std::size_t position() const { return pos_; }

 private:
  template <class T>
  Status integer(T& v, std::size_t size, const char* what) {
    if (end_ - pos_ < size) return Error{path_, 0, 0, std::string("truncated: the file ends inside the ") + what};
    v = 0;
    for (std::size_t i = 0; i < size; ++i) v |= static_cast<T>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    pos_ += size;
    return {};
  }
  const std::string& bytes_;
  std::size_t end_, pos_ = 0;
  const std::string& path_;
};

std::string floats_to_bytes(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

}  // namespace

Status write_model_file(const std::string& path, const ModelFile& model) {
  const nlohmann::json header = {
      {"codec", model.codec},           {"codec_config", model.codec_config},
      {"window_frames", model.window_frames}, {"feature_size", model.feature_size},
      {"tokens_per_window", model.tokens_per_window}, {"codebook_size", model.codebook_size},
      {"dataset_options", model.dataset_options}, {"joints", model.joints},
      {"trained_steps", model.trained_steps}};
  std::string out(kMagic, sizeof kMagic);
  put_u32(out, kModelFileVersion);
  const std::string header_text = header.dump();
  put_section(out, header_text.data(), header_text.size());
  put_section(out, model.skeleton_bvh.data(), model.skeleton_bvh.size());
  const std::string mean = floats_to_bytes(model.mean), std = floats_to_bytes(model.std);
  put_section(out, mean.data(), mean.size());
  put_section(out, std.data(), std.size());
  put_section(out, model.state.data(), model.state.size());
  put_section(out, model.training_state.data(), model.training_state.size());
  put_u32(out, crc32_of(out, out.size()));
  return write_file_atomically(path, out);
}

Expected<ModelFile> read_model_file(const std::string& path) {
  std::string bytes;
  if (Status s = read_file(path, bytes); !s) return s.error();
  auto fail = [&](std::string why) { return Error{path, 0, 0, std::move(why)}; };
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    return fail("not a bvhtok model file (it does not start with BVHTOKMD)");
  if (bytes.size() < sizeof kMagic + 4 + 4) return fail("truncated: too short for a model file");
  // Version first (so a newer file is named as such), then the checksum over everything before it.
  Cursor fields(bytes, bytes.size() - 4, path);
  std::uint64_t magic = 0;
  std::uint32_t version = 0;
  fields.u64(magic, "magic");
  fields.u32(version, "version");
  if (version > kModelFileVersion)
    return fail("model file version " + std::to_string(version) + " is newer than this bvhtok reads (" +
                std::to_string(kModelFileVersion) + ")");
  if (version == 0) return fail("corrupted: model file version 0");
  std::uint32_t stored = 0;
  for (int i = 0; i < 4; ++i)
    stored |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[bytes.size() - 4 + static_cast<std::size_t>(i)])) << (8 * i);
  if (stored != crc32_of(bytes, bytes.size() - 4))
    return fail("corrupted or truncated: the CRC-32 checksum does not match the content");

  std::string header_text, mean, std;
  ModelFile model;
  for (auto [out, what] : {std::pair<std::string*, const char*>{&header_text, "header"}, {&model.skeleton_bvh, "skeleton"},
                           {&mean, "mean"}, {&std, "std"}, {&model.state, "codec state"}})
    if (Status s = fields.section(*out, what); !s) return s.error();
  if (version >= 2)
    if (Status s = fields.section(model.training_state, "training state"); !s) return s.error();
  if (fields.position() != bytes.size() - 4) return fail("corrupted: unexpected bytes after the last section");
  try {
    const nlohmann::json header = nlohmann::json::parse(header_text);
    model.codec = header.at("codec").get<std::string>();
    model.codec_config = header.at("codec_config").get<std::string>();
    model.window_frames = header.at("window_frames").get<int>();
    model.feature_size = header.at("feature_size").get<int>();
    model.tokens_per_window = header.at("tokens_per_window").get<int>();
    model.codebook_size = header.at("codebook_size").get<int>();
    model.dataset_options = header.at("dataset_options").get<std::string>();
    model.joints = header.at("joints").get<std::vector<std::string>>();
    model.trained_steps = header.value("trained_steps", 0L);
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string("malformed header: ") + e.what());
  }
  const std::size_t p = static_cast<std::size_t>(std::max(model.feature_size, 0));
  if (mean.size() != p * sizeof(float) || std.size() != p * sizeof(float))
    return fail("inconsistent: " + std::to_string(model.feature_size) + " features but statistics of " +
                std::to_string(mean.size() / sizeof(float)) + " and " + std::to_string(std.size() / sizeof(float)));
  model.mean.resize(p);
  model.std.resize(p);
  std::memcpy(model.mean.data(), mean.data(), mean.size());
  std::memcpy(model.std.data(), std.data(), std.size());
  return model;
}

}  // namespace bvhtok
