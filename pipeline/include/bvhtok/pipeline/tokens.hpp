// Motion as tokens: windows of a cleaned clip encoded by a codec, the token file that stores them
// (data-spec/tokens.md), and the way back to BVH with overlapping windows blended.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace pipeline {

/// The token file's content.
struct TokenFile {
  std::string path;                 ///< the token file it was read from (not stored in it; for messages)
  std::string source;               ///< the BVH the tokens came from
  std::string codec;                ///< the model's codec name
  std::uint32_t model_crc = 0;      ///< CRC-32 of the model file's config header (identifies the model)
  double fps = 0;
  int window = 0, step = 0;         ///< frames
  int frames = 0;                   ///< frames of the cleaned clip
  int tokens_per_window = 0;        ///< every stream's together
  TokenStreams streams;             ///< the first streams of the model's codec (all, unless tokenized with fewer); empty: the model's one stream
  std::vector<int> start_frames;    ///< one per window
  std::vector<std::int32_t> tokens; ///< windows x tokens_per_window, the streams side by side (stream 0's first)
};

/// A value identifying a model's configuration (codec, config, shapes, dataset options, joints).
std::uint32_t model_identity(const ModelFile& model);

Status write_token_file(const std::string& path, const TokenFile& tokens);
/// Reads a token file, checking every value where it is read: tokens are whole numbers 0 .. 2^31-1,
/// windows lie inside the clip, and the clip is within kMaxClipFrames (base/limits.hpp).
Expected<TokenFile> read_token_file(const std::string& path);

/// Version of the token file written by write_token_file (2 added the token streams).
constexpr int kTokenFileVersion = 2;

/// Cleans `bvh_path` as the model's dataset was cleaned, cuts windows every `step` frames (plus one
/// window ending at the last frame, so every frame is covered), normalises and encodes them. With
/// `streams` >= 1, only the first `streams` token streams are kept (residual layers: a coarser
/// motion); that needs a codec that decodes stream prefixes. Negative: every stream.
Expected<TokenFile> tokenize_bvh(const std::string& bvh_path, const ModelFile& model, const Codec& codec, int streams = -1);

/// How many leading streams a `--streams` value names: "0..K" is streams 0 to K (K + 1 of them), "all"
/// every one. Errors name the value and the model's streams.
Expected<int> parse_stream_range(const std::string& text, const TokenStreams& streams);

/// Decodes the windows (any prefix of the streams, where the codec decodes prefixes), undoes the normalisation, blends overlapping windows (each frame is the
/// weighted mean of the windows covering it, weights rising linearly from a window's edges to its
/// middle; 6D rotations re-orthonormalised) and writes the motion on the model's skeleton.
Expected<Bvh> decode_tokens(const TokenFile& tokens, const ModelFile& model, const Codec& codec);

/// decode_tokens, then the motion put onto the full skeleton of the BVH file at `template_path`
/// (`bvhtok decode --template`): unfold_onto_template (motion/dataset.hpp) with the model's root mode.
/// The output has every joint of the template, the decoded frames and frame time. Errors: those of
/// decode_tokens, the template's read errors (file, line, column), and a template that lacks (or
/// misspells) a joint of the model, naming the joint and the template file.
Expected<Bvh> decode_tokens_onto_template(const TokenFile& tokens, const ModelFile& model, const Codec& codec,
                                          const std::string& template_path);

}  // namespace pipeline
}  // namespace bvhtok
