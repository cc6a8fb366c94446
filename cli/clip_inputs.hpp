// What `bvhtok video` and `bvhtok view` read: the clips (optionally retargeted onto a character), the speech
// and the words. Each function reports its error on stderr and returns the exit code (kExitOk when read).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/skeleton/skeleton.hpp"
#include "transcript_flags.hpp"

namespace bvhtok::cli {

/// A clip and the label it is shown with (its file name).
struct LabelledClip {
  std::string label;
  Bvh clip;
};

/// Reads every BVH of `inputs`; with a `target` character (BVH, glTF, FBX or Collada), retargets each onto it
/// by joint names.
int read_labelled_clips(const std::vector<std::string>& inputs, const std::string& target, std::vector<LabelledClip>& clips);

/// Reads the speech (when `path` is not empty) into `audio`.
int read_speech(const std::string& path, std::optional<Audio>& audio);

/// Reads the words (when `path` is not empty) into `words`, as `flags` say.
int read_words(const std::string& path, const TranscriptFlags& flags, std::optional<Transcript>& words);

}  // namespace bvhtok::cli
