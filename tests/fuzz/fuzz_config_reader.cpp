// libFuzzer harness for the YAML config readers: config::read_sections (base/src/yaml_config.cpp),
// the codec config (parse_codec_config, codec/src/codec_config.cpp, data-spec/codec-config.md), the
// prior config (parse_prior_config, prior/src/prior_config.cpp, data-spec/prior-config.md) and the
// joint subset file (load_joint_subset, skeleton/src/joint_subset.cpp, data-spec/joint-subsets.md).
// (The fgd-conv embedder config, parse_fgd_embedder_config, lives in a libtorch source and is not
// built here.) Build and run with `scripts/fuzz.sh SECONDS config`; seeds are in
// tests/fuzz/config_seeds/ and data/configs/, the dictionary in tests/fuzz/config.dict.
//
// Per input (the YAML text):
//   1. read_sections with a schema of every field type the configs use (int, long, double, bool,
//      string, list of ints); on failure the error names the config and has a message and a line
//      and column >= 0 (a column when it has a line).
//   2. parse_codec_config for quantizers vq, fsq and rvq, windows of 64 x 90 and 30 x 498 features. On
//      success: the promised ranges (codebook in [2, 65536], window a multiple of 2^downsample_steps,
//      tokens per window >= 1); codec_config_yaml of it parses again (the header promises
//      parse_codec_config reads it back) to the same config (its YAML text is compared).
//   3. parse_prior_config for two shapes (learned embeddings; 300-d word vectors). On success:
//      prior_config_yaml parses again to the same YAML text, and with word vectors the embedding
//      dimension is theirs.
//   4. parse_parts_config (codec/src/parts_config.cpp, the body-part codec). On success:
//      parts_config_yaml parses again to the same YAML text, and resolve_parts on the trinity-upper
//      joints either fails with a message or gives parts that hold every joint exactly once, one of
//      them the root part.
//   5. load_joint_subset on the text written to an anonymous memfd ("/proc/self/fd/N", the reader
//      takes a path). On success: at least one joint, a name; on failure the error names the file.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bvhtok/base/yaml_config.hpp"
#include "bvhtok/codec/codec_config.hpp"
#include "bvhtok/codec/parts_config.hpp"
#include "bvhtok/prior/prior_config.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

using fuzz_check::fail;

// A YAML error with a line has a column too.
void check_error(const bvhtok::Error& e, const std::string& file, const char* reader) {
  fuzz_check::check_error(e, file, reader);
  if (e.line > 0 && e.column == 0) fail("error with a line but no column", std::string(reader) + ": " + e.to_string());
}

// 1. The generic section reader.
void sections(const std::string& yaml) {
  using bvhtok::config::into;
  int i = 0;
  long l = 0;
  double d = 0;
  bool b = false;
  std::string s;
  std::vector<int> v;
  const bvhtok::Status st = bvhtok::config::read_sections(
      "fuzz config", yaml,
      {{"network", {{"width", into(i)}, {"steps", into(l)}, {"rate", into(d)}}},
       {"training", {{"reset", into(b)}, {"init", into(s)}, {"levels", into(v)}, {"batch_size", into(i)}}},
       {"audio", {{"strides", into(v)}, {"leaky_slope", into(d)}}}});
  if (!st) check_error(st.error(), "fuzz config", "read_sections");
}

// 2. The codec config.
void codec(const std::string& yaml, const char* quantizer, int window, int features) {
  namespace c = bvhtok::codec;
  const bvhtok::Expected<c::CodecConfig> config = c::parse_codec_config(yaml, quantizer, window, features);
  const std::string which = std::string("parse_codec_config(") + quantizer + ", " + std::to_string(window) + " x " +
                            std::to_string(features) + ")";
  if (!config) return check_error(config.error(), "codec config", which.c_str());
  const int codebook = config->codebook_size();
  const int steps = config->network.downsample_steps;
  if (codebook < 2 || codebook > 65536) fail("codec config accepted with a codebook outside [2, 65536]", which);
  if (steps < 0 || steps > 6 || window % (1 << steps) != 0 || config->tokens_per_window(window) < 1)
    fail("codec config accepted whose window is not a multiple of 2^downsample_steps", which);
  const std::string text = c::codec_config_yaml(*config);
  const bvhtok::Expected<c::CodecConfig> again = c::parse_codec_config(text, quantizer, window, features);
  if (!again) fail("codec_config_yaml output does not parse again", which + ": " + again.error().to_string() + "\n--- yaml ---\n" + text);
  const std::string text2 = c::codec_config_yaml(*again);
  if (text2 != text) fail("codec_config_yaml output parses to another config", which + "\n--- first ---\n" + text + "--- again ---\n" + text2);
}

// 3. The prior config.
void prior(const std::string& yaml, const bvhtok::PriorShape& shape, const char* which) {
  namespace p = bvhtok::prior;
  const bvhtok::Expected<p::PriorConfig> config = p::parse_prior_config(yaml, shape);
  if (!config) return check_error(config.error(), "prior config", which);
  if (shape.word_vector_size > 0 && config->text.embedding_dim != shape.word_vector_size)
    fail("with word vectors the embedding dimension is not theirs", which);
  const std::string text = p::prior_config_yaml(*config);
  const bvhtok::Expected<p::PriorConfig> again = p::parse_prior_config(text, shape);
  if (!again) fail("prior_config_yaml output does not parse again", std::string(which) + ": " + again.error().to_string() + "\n--- yaml ---\n" + text);
  const std::string text2 = p::prior_config_yaml(*again);
  if (text2 != text) fail("prior_config_yaml output parses to another config", std::string(which) + "\n--- first ---\n" + text + "--- again ---\n" + text2);
}

// 4. The joint subset file.
void joint_subset(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-subset");
  file.write(data, size);
  const bvhtok::Expected<bvhtok::JointSubset> subset = bvhtok::load_joint_subset(file.path());
  if (!subset) return check_error(subset.error(), file.path(), "load_joint_subset");
  if (subset->joints.empty()) fail("joint subset accepted without joints", subset->name);
  if (subset->name.empty()) fail("joint subset without a name", std::to_string(subset->joints.size()) + " joints");
}

// 4. The body-part codec's config.
void parts(const std::string& yaml) {
  namespace c = bvhtok::codec;
  const bvhtok::Expected<c::PartsConfig> config = c::parse_parts_config(yaml);
  if (!config) {
    if (config.error().message.empty()) fail("parse_parts_config failed without a message", yaml);
    return;
  }
  const std::string written = c::parts_config_yaml(*config);
  const bvhtok::Expected<c::PartsConfig> again = c::parse_parts_config(written);
  if (!again) fail("parts_config_yaml does not parse again", written + "\n" + again.error().to_string());
  if (c::parts_config_yaml(*again) != written) fail("parts_config_yaml changed on a second round", written);
  static const std::vector<std::string> joints = bvhtok::joint_subset_preset("trinity-upper")->joints;
  const bvhtok::Expected<std::vector<c::BodyPartGroup>> groups = c::resolve_parts(*config, joints);
  if (!groups) {
    if (groups.error().message.empty()) fail("resolve_parts failed without a message", yaml);
    return;
  }
  std::map<std::string, int> seen;
  int roots = 0;
  for (const c::BodyPartGroup& g : *groups) {
    roots += g.root;
    for (const std::string& j : g.joints) ++seen[j];
  }
  if (roots != 1) fail("resolve_parts gave other than one root part", std::to_string(roots) + " in " + yaml);
  for (const std::string& j : joints)
    if (seen[j] != 1) fail("resolve_parts put a joint in other than one part", j + " in " + std::to_string(seen[j]) + ": " + yaml);
  if (seen.size() != joints.size()) fail("resolve_parts gave joints the features do not have", yaml);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  sections(yaml);
  for (const char* quantizer : {"vq", "fsq", "rvq"}) {
    codec(yaml, quantizer, 64, 90);
    codec(yaml, quantizer, 30, 498);
  }
  bvhtok::PriorShape learned;  // the defaults: T 64, K 16, S 51200 (800 samples per frame)
  learned.codebook_size = 64;
  learned.vocabulary_size = 10;
  prior(yaml, learned, "parse_prior_config(learned embeddings)");
  bvhtok::PriorShape vectors = learned;
  vectors.window_frames = 60;
  vectors.audio_samples_per_window = 60 * 640;
  vectors.word_vector_size = 300;
  prior(yaml, vectors, "parse_prior_config(word vectors)");
  parts(yaml);
  joint_subset(data, size);
  return 0;
}
