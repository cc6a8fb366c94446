// Take discovery: which files of a folder make up each take (motion, transcript, audio, speaker),
// for the three layouts users have. Specified in data-spec/dataset.md ("Input layouts").
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

/// The files of one take.
struct TakeFiles {
  std::string name;        ///< file stem, e.g. trn_2022_v1_000 or 2_scott_0_3_3
  std::string split;       ///< "trn", "val", ... ("trn" for a flat or BEAT folder)
  std::string bvh, transcript, audio;  ///< paths; empty when missing
  std::string speaker;     ///< from a metadata CSV, a BEAT file name or a speaker folder; or empty
};

/// Finds the takes of `dir`, in one of three layouts (sorted by split, then folder, then name):
/// - GENEA: `{SPLIT}/bvh/NAME.bvh` with `{SPLIT}/tsv/NAME.tsv` (or .TextGrid, .json) and
///   `{SPLIT}/wav/NAME.wav`, for every SPLIT folder holding a `bvh/` folder; speakers from metadata
///   CSV files (fname,has_finger,speaker_id) in `dir` or a SPLIT folder;
/// - flat: NAME.bvh, NAME.tsv|TextGrid|json and NAME.wav in `dir` itself (speakers as for GENEA);
/// - BEAT (v1): no BVH in `dir`, but per-speaker folders of NAME.bvh, NAME.TextGrid (or .tsv) and
///   NAME.wav (BEAT's .json facial and .csv/.txt annotation files are not read); the speaker is the
///   leading number of a BEAT name (`2_scott_0_3_3` -> "2"), otherwise the folder's name. A name
///   found in two speaker folders is an error.
/// Missing partner files are left empty (build_dataset reports the take).
Expected<std::vector<TakeFiles>> find_takes(const std::string& dir);

/// The speaker of a BEAT take name `ID_NAME_TYPE_FIRST_LAST` (digits, letters, digits, digits,
/// digits: `2_scott_0_3_3` -> "2"); empty for any other name.
std::string beat_speaker_id(const std::string& take_name);

}  // namespace motion
}  // namespace bvhtok
