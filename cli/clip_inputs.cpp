#include "clip_inputs.hpp"

#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

int read_labelled_clips(const std::vector<std::string>& inputs, const std::string& target, std::vector<LabelledClip>& clips) {
  Bvh character;
  if (!target.empty() && !value_or_report(read_character_skeleton(target), character)) return kExitInputError;
  for (const std::string& input : inputs) {
    LabelledClip clip;
    clip.label = base_name(input);
    if (!value_or_report(read_bvh(input), clip.clip)) return kExitInputError;
    if (!target.empty() && !value_or_report(retarget_by_name(clip.clip, character, target), clip.clip)) return kExitInputError;
    clips.push_back(std::move(clip));
  }
  return kExitOk;
}

int read_speech(const std::string& path, std::optional<Audio>& audio) {
  if (path.empty()) return kExitOk;
  Audio read;
  if (!value_or_report(read_audio(path), read)) return kExitInputError;
  audio = std::move(read);
  return kExitOk;
}

int read_words(const std::string& path, const TranscriptFlags& flags, std::optional<Transcript>& words) {
  if (path.empty()) return kExitOk;
  Transcript read;
  if (!value_or_report(read_transcript(path, transcript_read_options(flags)), read)) return kExitInputError;
  words = std::move(read);
  return kExitOk;
}

}  // namespace bvhtok::cli
