// libFuzzer harness for the three readers of bvhtok's section container (pipeline/src/section_file.cpp):
// read_model_file (model_file.cpp, data-spec/model.md), read_prior_file (prior_file.cpp,
// data-spec/prior.md) and read_fgd_model_file (fgd_model.cpp, data-spec/fgd-model.md). One harness
// for all three: every input goes to each reader, and each refuses the others' magic at once, so a
// seed of one kind explores that reader. Build and run with `scripts/fuzz.sh SECONDS model`; seeds
// are in tests/fuzz/model_seeds/ (regenerate with tests/fuzz/make_container_seeds.py), the
// dictionary in tests/fuzz/model.dict.
//
// The readers only take a path: each input is written to an anonymous memfd (memfd_create) and read
// as "/proc/self/fd/N". Every file ends with a CRC-32 of what precedes it, which random mutations
// nearly always break, so each input is read twice: as it is, and with its last 4 bytes replaced by
// the CRC-32 of the bytes before them (skipped when that changes nothing), which reaches the
// section and header checks.
//
// Per input and variant, for each reader:
//   1. On failure: the error names the path and has a message.
//   2. On success, what the readers promise:
//      model: mean and std hold feature_size values each (so feature_size >= 0);
//      prior: window, tokens per window, codebook, audio samples per window, fps and audio rate
//             positive, vocabulary and word vector sizes >= 0, vocabulary_size words;
//      FGD:   joints and chunk lengths not empty, every chunk length >= 1, fps, scale and
//             feature_size positive.
//   3. On success: the writer (write_model_file, write_prior_file, write_fgd_model_file) into a
//      per-process temporary folder, then the reader again; every field must read back the same
//      (skipped when a double is not finite: JSON has no infinity, the writer would store null).
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <zlib.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

using fuzz_check::fail;

using fuzz_check::check_error;

bool same_floats(const std::vector<float>& a, const std::vector<float>& b) {  // bitwise: NaN == NaN
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

const fuzz_files::TempDir& temp_dir() {
  static fuzz_files::TempDir dir;
  return dir;
}

// --- model file ----------------------------------------------------------------------------------------
bool same(const bvhtok::ModelFile& a, const bvhtok::ModelFile& b) {
  return a.codec == b.codec && a.codec_config == b.codec_config && a.window_frames == b.window_frames &&
         a.feature_size == b.feature_size && a.tokens_per_window == b.tokens_per_window &&
         a.codebook_size == b.codebook_size && a.dataset_options == b.dataset_options && a.joints == b.joints &&
         a.skeleton_bvh == b.skeleton_bvh && same_floats(a.mean, b.mean) && same_floats(a.std, b.std) &&
         a.state == b.state && a.trained_steps == b.trained_steps && a.training_state == b.training_state;
}

bool same(const bvhtok::PriorFile& a, const bvhtok::PriorFile& b);
bool same(const bvhtok::FgdModelFile& a, const bvhtok::FgdModelFile& b);

// Writes `file` with `write` to round-trip.KIND in the temporary folder, reads it back with `read`
// (then removes it) and checks that what was read is the same (`same` of its type); `detail` is
// printed with a failure.
template <class File, class Write, class Read>
void check_round_trip(const File& file, Write write, Read read, const std::string& kind, const std::string& detail) {
  const std::string name = "round-trip." + kind;
  const std::string copy = temp_dir().file(name);
  if (bvhtok::Status s = write(copy, file); !s) fail(("writing the " + kind + " file failed").c_str(), s.error().to_string());
  const auto again = read(copy);
  temp_dir().remove(name);
  if (!again) fail(("the written " + kind + " file does not read back").c_str(), again.error().to_string());
  if (!same(file, *again)) fail(("the " + kind + " file reads back different").c_str(), detail);
}

void model(const std::string& path) {
  const bvhtok::Expected<bvhtok::ModelFile> m = bvhtok::read_model_file(path);
  if (!m) return check_error(m.error(), path, "read_model_file");
  const std::string sizes = "feature_size=" + std::to_string(m->feature_size) + " mean=" + std::to_string(m->mean.size()) +
                            " std=" + std::to_string(m->std.size());
  if (m->feature_size < 0 || m->mean.size() != static_cast<std::size_t>(m->feature_size) ||
      m->std.size() != static_cast<std::size_t>(m->feature_size))
    fail("model file accepted whose mean and std do not hold feature_size values each", sizes);
  check_round_trip(*m, bvhtok::write_model_file, bvhtok::read_model_file, "model", sizes);
}

// --- prior file ----------------------------------------------------------------------------------------
bool same(const bvhtok::PriorFile& a, const bvhtok::PriorFile& b) {
  const bvhtok::PriorShape &x = a.shape, &y = b.shape;
  return a.prior == b.prior && a.prior_config == b.prior_config && x.window_frames == y.window_frames &&
         x.tokens_per_window == y.tokens_per_window && x.codebook_size == y.codebook_size &&
         x.audio_samples_per_window == y.audio_samples_per_window && x.vocabulary_size == y.vocabulary_size &&
         x.word_vector_size == y.word_vector_size && a.fps == b.fps && a.audio_rate == b.audio_rate &&
         a.vocabulary == b.vocabulary && a.codec == b.codec && a.codec_path == b.codec_path &&
         a.codec_file == b.codec_file && a.trained_steps == b.trained_steps && a.state == b.state &&
         a.training_state == b.training_state;
}

void prior(const std::string& path) {
  const bvhtok::Expected<bvhtok::PriorFile> p = bvhtok::read_prior_file(path);
  if (!p) return check_error(p.error(), path, "read_prior_file");
  const bvhtok::PriorShape& s = p->shape;
  char shape[256];
  std::snprintf(shape, sizeof shape, "T=%d K=%d V=%d S=%d vocabulary=%d (%zu words) word_vectors=%d fps=%.17g audio_rate=%d",
                s.window_frames, s.tokens_per_window, s.codebook_size, s.audio_samples_per_window, s.vocabulary_size,
                p->vocabulary.size(), s.word_vector_size, p->fps, p->audio_rate);
  if (s.window_frames <= 0 || s.tokens_per_window <= 0 || s.codebook_size <= 0 || s.audio_samples_per_window <= 0 ||
      s.vocabulary_size < 0 || s.word_vector_size < 0 || !(p->fps > 0) || p->audio_rate <= 0)
    fail("prior file accepted with a size or rate that is not positive", shape);
  if (p->vocabulary.size() != static_cast<std::size_t>(s.vocabulary_size))
    fail("prior file accepted whose vocabulary does not hold vocabulary_size words", shape);
  if (!std::isfinite(p->fps)) return;
  check_round_trip(*p, bvhtok::write_prior_file, bvhtok::read_prior_file, "prior", shape);
}

// --- FGD model file ------------------------------------------------------------------------------------
bool same(const bvhtok::FgdModelFile& a, const bvhtok::FgdModelFile& b) {
  return a.embedder == b.embedder && a.embedder_config == b.embedder_config && a.joints == b.joints && a.fps == b.fps &&
         a.chunk_frames == b.chunk_frames && a.scale == b.scale && a.feature_size == b.feature_size &&
         a.trained_steps == b.trained_steps && a.training_clips == b.training_clips && a.state == b.state;
}

void fgd(const std::string& path) {
  const bvhtok::Expected<bvhtok::FgdModelFile> f = bvhtok::read_fgd_model_file(path);
  if (!f) return check_error(f.error(), path, "read_fgd_model_file");
  char shape[256];
  std::snprintf(shape, sizeof shape, "joints=%zu chunks=%zu fps=%.17g scale=%.17g feature_size=%d", f->joints.size(),
                f->chunk_frames.size(), f->fps, f->scale, f->feature_size);
  bool chunks_ok = !f->chunk_frames.empty();
  for (int c : f->chunk_frames) chunks_ok &= c >= 1;
  if (f->joints.empty() || !chunks_ok || !(f->fps > 0) || !(f->scale > 0) || f->feature_size <= 0)
    fail("FGD model file accepted with no joints, no chunks, or a rate, scale or size that is not positive", shape);
  if (!std::isfinite(f->fps) || !std::isfinite(f->scale)) return;
  check_round_trip(*f, bvhtok::write_fgd_model_file, bvhtok::read_fgd_model_file, "fgd", shape);
}

void read_all(fuzz_files::MemFile& file, const std::uint8_t* data, std::size_t size) {
  file.write(data, size);
  model(file.path());
  prior(file.path());
  fgd(file.path());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-model");
  read_all(file, data, size);

  if (size < 16) return 0;  // magic, version, checksum: shorter is refused before the checksum
  std::vector<std::uint8_t> fixed(data, data + size);
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), fixed.data(), static_cast<uInt>(size - 4));
  for (int i = 0; i < 4; ++i) fixed[size - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>((crc >> (8 * i)) & 0xff);
  if (std::memcmp(fixed.data() + size - 4, data + size - 4, 4) != 0) read_all(file, fixed.data(), size);
  return 0;
}
