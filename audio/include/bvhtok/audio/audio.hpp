// Speech audio: reading WAV (and the other formats libsndfile reads) as mono float samples, and
// resampling with libsoxr. Sample values are in [-1, 1]; times in seconds; rates in Hz.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace audio {

/// The sample rate the models use.
constexpr int kModelSampleRate = 16000;
/// The largest sample magnitude read_audio accepts (full scale is 1): float files may carry overs,
/// but a sample beyond 60 dB over full scale is a damaged file (and would overflow the resampler).
constexpr double kMaxSampleMagnitude = 1000.0;

/// Mono audio.
struct Audio {
  int sample_rate = 0;         ///< Hz
  std::vector<float> samples;  ///< one channel, nominally [-1, 1]
  /// Length in seconds.
  double duration() const { return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0.0; }
};

/// Reads any file libsndfile opens (WAV in every common sample format: 8/16/24/32-bit PCM, float,
/// double, A-law, u-law; also FLAC, AIFF, OGG). Several channels are mixed down by averaging. Integer
/// formats give [-1, 1) (libsndfile scales n-bit PCM by 2^-(n-1)); float and double files are passed
/// through as stored. A file whose data ends before its header says (truncated) gives the samples
/// that could be read, without an error. Errors name the file: missing or unreadable ("cannot open:
/// ..."), not audio ("not an audio file libsndfile can read: ..."), zero frames ("no audio samples"),
/// an absurd header (rate or channels <= 0, a frame count that overflows or exceeds 24 hours).
/// data-spec/audio.md has the exact rules.
Expected<Audio> read_audio(const std::string& path);

/// `samples` at `from_rate` resampled to `to_rate` with libsoxr's high-quality filter (no dropped or
/// repeated samples); the output has round(n * to_rate / from_rate) samples (halves away from zero).
/// Same rate: a copy. Throws std::invalid_argument when a rate is <= 0 (a caller's bug, not bad
/// input) and std::runtime_error should libsoxr report an error.
std::vector<float> resample_audio(const std::vector<float>& samples, int from_rate, int to_rate);

/// read_audio, then resample_audio to `rate` (default 16 kHz); `rate` <= 0 is an Error naming the path.
Expected<Audio> read_audio_at(const std::string& path, int rate = kModelSampleRate);

/// Writes a mono 16-bit PCM WAV (the canonical 44-byte header, then little-endian samples) atomically
/// (temporary file + rename, see write_file_atomically). Each value is clipped to [-1, 1] and stored as
/// round(x * 32767); NaN is stored as 0. Errors: sample rate <= 0, more samples than a WAV holds, and
/// the I/O errors of write_file_atomically, each naming the path.
Status write_wav(const std::string& path, const Audio& audio);

/// The bytes write_wav writes (for embedding, e.g. in the web player); `name` is named in the errors.
Expected<std::string> wav_bytes(const Audio& audio, const std::string& name);

}  // namespace audio
}  // namespace bvhtok
