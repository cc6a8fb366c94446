// find_takes: the GENEA, flat and BEAT folder layouts.
#include "bvhtok/motion/take_files.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/utf8.hpp"

namespace bvhtok {
inline namespace motion {

namespace fs = std::filesystem;

namespace {

// Transcript extensions in order of preference. A BEAT speaker folder's .json files are facial
// blendshape tracks, never transcripts.
const std::vector<std::string> kTranscriptExtensions = {".tsv", ".textgrid", ".json"};
const std::vector<std::string> kBeatTranscriptExtensions = {".tsv", ".textgrid"};

using FilesByExtension = std::map<std::string, std::map<std::string, std::string>>;

// Files of `dir` (not recursive) by lower-case extension -> stem -> path.
FilesByExtension files_by_extension(const fs::path& dir) {
  FilesByExtension out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) out[ascii_lower(e.path().extension().string())][e.path().stem().string()] = e.path().string();
  return out;
}

// Speakers from metadata CSV files (fname,has_finger,speaker_id) in `dir`.
void read_speakers(const fs::path& dir, std::map<std::string, std::string>& speakers) {
  const auto csv = files_by_extension(dir)[".csv"];  // a copy: the map returned is a temporary
  for (const auto& [stem, path] : csv) {
    std::ifstream in(path);
    remember_input(path);
    std::string line;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const std::size_t a = line.find(','), b = a == std::string::npos ? a : line.find(',', a + 1);
      if (b == std::string::npos) continue;
      speakers[fs::path(line.substr(0, a)).stem().string()] = line.substr(b + 1);
    }
  }
}

// Where one folder's takes are and how they are named.
struct TakeSource {
  fs::path bvh_dir, transcript_dir, audio_dir;
  std::string split;
  const std::vector<std::string>* transcript_extensions = &kTranscriptExtensions;
  std::string folder_speaker{};  // BEAT: the speaker folder's name
};

void add_takes(const TakeSource& source, const std::map<std::string, std::string>& speakers, std::vector<TakeFiles>& out) {
  auto bvhs = files_by_extension(source.bvh_dir)[".bvh"];
  auto transcripts = files_by_extension(source.transcript_dir);
  auto wavs = files_by_extension(source.audio_dir)[".wav"];
  for (const auto& [stem, path] : bvhs) {
    TakeFiles take;
    take.name = stem;
    take.split = source.split;
    take.bvh = path;
    for (const std::string& ext : *source.transcript_extensions)
      if (take.transcript.empty() && transcripts[ext].count(stem)) take.transcript = transcripts[ext][stem];
    if (wavs.count(stem)) take.audio = wavs[stem];
    if (auto it = speakers.find(stem); it != speakers.end()) take.speaker = it->second;
    if (!source.folder_speaker.empty()) {
      const std::string id = beat_speaker_id(stem);
      take.speaker = id.empty() ? source.folder_speaker : id;
    }
    out.push_back(std::move(take));
  }
}

std::vector<fs::path> sorted_subfolders(const fs::path& dir, bool (*wanted)(const fs::path&)) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_directory() && wanted(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

bool holds_bvh_folder(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "bvh", ec);
}
bool holds_bvh_files(const fs::path& dir) { return !files_by_extension(dir)[".bvh"].empty(); }

// BEAT: every speaker folder's takes; a take name in two folders is refused.
Status add_speaker_folders(const std::vector<fs::path>& folders, std::vector<TakeFiles>& takes) {
  std::map<std::string, std::string> first_folder;
  for (const fs::path& folder : folders) {
    const std::size_t before = takes.size();
    add_takes({folder, folder, folder, "trn", &kBeatTranscriptExtensions, folder.filename().string()}, {}, takes);
    for (std::size_t i = before; i < takes.size(); ++i) {
      auto [it, inserted] = first_folder.emplace(takes[i].name, takes[i].bvh);
      if (!inserted)
        return file_error(takes[i].bvh, "a take of this name is also in another speaker folder (" + it->second +
                                            "): take names must be unique in a dataset");
    }
  }
  return {};
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}
bool all_letters(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalpha(c); });
}

}  // namespace

std::string beat_speaker_id(const std::string& take_name) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t underscore = take_name.find('_', start);
    parts.push_back(take_name.substr(start, underscore - start));
    if (underscore == std::string::npos) break;
    start = underscore + 1;
  }
  if (parts.size() != 5 || !all_digits(parts[0]) || !all_letters(parts[1])) return "";
  for (std::size_t i = 2; i < 5; ++i)
    if (!all_digits(parts[i])) return "";
  return parts[0];
}

Expected<std::vector<TakeFiles>> find_takes(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return file_error(dir, "not a directory");
  std::vector<TakeFiles> takes;
  std::map<std::string, std::string> speakers;
  read_speakers(dir, speakers);
  const std::vector<fs::path> splits = sorted_subfolders(dir, holds_bvh_folder);
  for (const fs::path& split : splits) {
    read_speakers(split, speakers);
    add_takes({split / "bvh", split / "tsv", split / "wav", split.filename().string()}, speakers, takes);
  }
  if (splits.empty() && holds_bvh_files(dir)) add_takes({dir, dir, dir, "trn"}, speakers, takes);
  if (splits.empty() && takes.empty())
    if (Status s = add_speaker_folders(sorted_subfolders(dir, holds_bvh_files), takes); !s) return s.error();
  if (takes.empty())
    return file_error(dir, "no takes found: expected {trn,val}/bvh/NAME.bvh (with tsv/ and wav/ beside bvh/), "
                            "NAME.bvh, NAME.tsv and NAME.wav in one folder, or BEAT's speaker folders (1/1_wayne_0_1_1.bvh, "
                            ".TextGrid, .wav)");
  return takes;
}

}  // namespace motion
}  // namespace bvhtok
