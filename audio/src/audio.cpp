// Speech audio: libsndfile for reading, libsoxr for resampling, a hand-built RIFF header for writing.
// data-spec/audio.md is the contract.
#include "bvhtok/audio/audio.hpp"

#include <sndfile.h>
#include <soxr.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/large_buffer.hpp"
#include "bvhtok/base/limits.hpp"

namespace bvhtok {
inline namespace audio {

namespace {

constexpr sf_count_t kReadChunkFrames = 8192;
constexpr sf_count_t kMaxSeconds = 24 * 60 * 60;  // longer headers are taken as corrupt
constexpr std::size_t kWavHeaderBytes = 44;

struct SndfileCloser {
  void operator()(SNDFILE* file) const { sf_close(file); }
};
using SndfilePtr = std::unique_ptr<SNDFILE, SndfileCloser>;

Error audio_error(const std::string& path, std::string message) { return file_error(path, std::move(message)); }

// libsndfile's reason for the last failed sf_open, less its "System error : " prefix and final '.'.
std::string sndfile_reason() {
  std::string reason = sf_strerror(nullptr);
  const std::string prefix = "System error : ";
  if (reason.rfind(prefix, 0) == 0) reason.erase(0, prefix.size());
  if (!reason.empty() && reason.back() == '.') reason.pop_back();
  return reason;
}

// Why sf_open failed: a file libsndfile does not recognise is "not an audio file", anything else
// (missing, unreadable) "cannot open", followed by libsndfile's reason.
Error open_error(const std::string& path) {
  const int code = sf_error(nullptr);
  if (code == SF_ERR_UNRECOGNISED_FORMAT || code == SF_ERR_MALFORMED_FILE || code == SF_ERR_UNSUPPORTED_ENCODING)
    return audio_error(path, "not an audio file libsndfile can read: " + sndfile_reason());
  return audio_error(path, "cannot open: " + sndfile_reason());
}

// The most frames a header may announce: 24 hours at its rate.
sf_count_t max_frames(int sample_rate) { return kMaxSeconds * sample_rate; }

// Rejects headers that cannot describe a real recording; an empty string means the header is usable.
// frames == SF_COUNT_MAX is libsndfile's "length unknown" and is checked while reading instead.
std::string header_problem(const SF_INFO& info) {
  if (info.samplerate < kMinAudioRate || info.samplerate > kMaxAudioRate)
    return "sample rate " + std::to_string(info.samplerate) + " Hz is outside the supported " + std::to_string(kMinAudioRate) +
           " .. " + std::to_string(kMaxAudioRate) + " Hz (see data-spec/limits.md)";
  if (info.channels <= 0) return "invalid channel count " + std::to_string(info.channels);
  if (info.frames <= 0) return "no audio samples";
  if (info.frames == SF_COUNT_MAX) return {};
  if (info.frames > std::numeric_limits<sf_count_t>::max() / info.channels)
    return "header announces " + std::to_string(info.frames) + " frames of " + std::to_string(info.channels) +
           " channels: the sample count overflows";
  if (info.frames > kMaxAudioSamples)
    return "header announces " + std::to_string(info.frames) + " frames, more than the limit of " + std::to_string(kMaxAudioSamples);
  if (info.frames > max_frames(info.samplerate))
    return "header announces " + std::to_string(info.frames) + " frames at " + std::to_string(info.samplerate) +
           " Hz, more than 24 hours";
  return {};
}

// Reads up to `info.frames` frames, averaging the channels of each. Stops early at the end of the
// data (a truncated file keeps what was read); fails when nothing was read or, for a stream of
// unknown length, when it passes 24 hours.
Expected<std::vector<float>> read_mono(SNDFILE* file, const SF_INFO& info, const std::string& path) {
  const std::size_t channels = static_cast<std::size_t>(info.channels);
  std::vector<float> interleaved(static_cast<std::size_t>(kReadChunkFrames) * channels);
  std::vector<float> mono;
  // Reserve the announced length (saves regrowing) but never trust it for more than 10 minutes at
  // 48 kHz: a 258-byte FLAC header may announce half a billion frames; longer audio grows as read.
  constexpr sf_count_t kMaxReserve = 10 * 60 * 48000;
  if (info.frames > 0) mono.reserve(static_cast<std::size_t>(std::min(info.frames, kMaxReserve)));
  advise_huge_pages(mono.data(), mono.capacity() * sizeof(float));  // ten minutes at 48 kHz: 570 faults, not 28,165
  sf_count_t total = 0;
  while (total < info.frames) {
    const sf_count_t want = std::min(kReadChunkFrames, info.frames - total);
    const sf_count_t got = sf_readf_float(file, interleaved.data(), want);
    if (got <= 0) break;
    for (sf_count_t f = 0; f < got; ++f) {
      const float* frame = interleaved.data() + static_cast<std::size_t>(f) * channels;
      double sum = 0.0;
      for (std::size_t c = 0; c < channels; ++c) sum += frame[c];
      if (!std::isfinite(sum))
        return audio_error(path, "sample " + std::to_string(total + f) + " is not a finite number (NaN or infinity): the file is damaged");
      const double value = sum / static_cast<double>(channels);
      if (std::abs(value) > kMaxSampleMagnitude) {
        char text[200];
        std::snprintf(text, sizeof text, "sample %lld is %g, far outside the range of audio (full scale is 1; bvhtok reads up to %g): the file is damaged",
                      static_cast<long long>(total + f), value, kMaxSampleMagnitude);
        return audio_error(path, text);
      }
      mono.push_back(static_cast<float>(value));
    }
    total += got;
    if (total > max_frames(info.samplerate)) return audio_error(path, "audio longer than 24 hours");
  }
  if (mono.empty()) return audio_error(path, "no audio samples");
  return mono;
}

// round(n * to / from), the resampled length.
std::size_t resampled_length(std::size_t n, int from_rate, int to_rate) {
  return static_cast<std::size_t>(std::llround(static_cast<double>(n) * to_rate / from_rate));
}

// Appends `value` as `bytes` little-endian bytes.
void append_le(std::string& out, std::uint32_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

// The canonical 44-byte header of a mono 16-bit PCM WAV with `samples` samples.
std::string wav_header(int sample_rate, std::uint32_t samples) {
  const std::uint32_t data_bytes = samples * 2;
  std::string h;
  h.reserve(kWavHeaderBytes);
  h += "RIFF";
  append_le(h, 36 + data_bytes, 4);
  h += "WAVEfmt ";
  append_le(h, 16, 4);                                           // fmt chunk size
  append_le(h, 1, 2);                                            // WAVE_FORMAT_PCM
  append_le(h, 1, 2);                                            // channels
  append_le(h, static_cast<std::uint32_t>(sample_rate), 4);      // frames per second
  append_le(h, static_cast<std::uint32_t>(sample_rate) * 2, 4);  // bytes per second
  append_le(h, 2, 2);                                            // bytes per frame
  append_le(h, 16, 2);                                           // bits per sample
  h += "data";
  append_le(h, data_bytes, 4);
  return h;
}

// A sample as 16-bit PCM: clipped to [-1, 1], scaled by 32767, rounded to nearest; NaN gives 0.
std::int16_t to_pcm16(float x) {
  if (std::isnan(x)) return 0;
  return static_cast<std::int16_t>(std::lround(std::clamp(x, -1.0f, 1.0f) * 32767.0f));
}

}  // namespace

Expected<Audio> read_audio(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return audio_error(path, "cannot open: is a directory");
  SF_INFO info{};
  SndfilePtr file(sf_open(path.c_str(), SFM_READ, &info));
  if (!file) return open_error(path);
  remember_input(path);
  const std::string problem = header_problem(info);
  if (!problem.empty()) return audio_error(path, problem);
  Expected<std::vector<float>> mono = read_mono(file.get(), info, path);
  if (!mono) return mono.error();
  return Audio{info.samplerate, std::move(mono).value()};
}

std::vector<float> resample_audio(const std::vector<float>& samples, int from_rate, int to_rate) {
  if (from_rate <= 0 || to_rate <= 0)
    throw std::invalid_argument("resample_audio: sample rates must be positive, got " + std::to_string(from_rate) +
                                " -> " + std::to_string(to_rate));
  if (from_rate == to_rate) return samples;
  const std::size_t length = resampled_length(samples.size(), from_rate, to_rate);
  std::vector<float> out;
  out.reserve(length);
  advise_huge_pages(out.data(), out.capacity() * sizeof(float));
  out.resize(length, 0.0f);
  if (samples.empty() || out.empty()) return out;
  // Streamed through one soxr object in chunks straight into the sized output: soxr_oneshot grows an
  // internal buffer step by step (thousands of mremap calls for ten minutes of audio).
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  soxr_error_t error = nullptr;
  std::unique_ptr<soxr, void (*)(soxr_t)> resampler(
      soxr_create(from_rate, to_rate, 1, &error, &io, &quality, nullptr), &soxr_delete);
  if (error || !resampler) throw std::runtime_error(std::string("resample_audio: libsoxr failed: ") + (error ? error : "?"));
  constexpr std::size_t kChunk = 1 << 16;
  std::size_t consumed = 0, written = 0;
  while (written < out.size()) {
    const bool input_left = consumed < samples.size();
    const std::size_t feed = input_left ? std::min(kChunk, samples.size() - consumed) : 0;
    std::size_t used = 0, produced = 0;
    error = soxr_process(resampler.get(), input_left ? samples.data() + consumed : nullptr, feed, &used,
                         out.data() + written, out.size() - written, &produced);
    if (error) throw std::runtime_error(std::string("resample_audio: libsoxr failed: ") + error);
    consumed += used;
    written += produced;
    if (!input_left && produced == 0) break;  // flushed; should soxr stop short, the tail stays silent
  }
  return out;
}

Expected<Audio> read_audio_at(const std::string& path, int rate) {
  if (rate < kMinAudioRate || rate > kMaxAudioRate)
    return audio_error(path, "target sample rate " + std::to_string(rate) + " Hz is outside the supported " +
                                 std::to_string(kMinAudioRate) + " .. " + std::to_string(kMaxAudioRate) + " Hz");
  Expected<Audio> audio = read_audio(path);
  if (!audio) return audio;
  if (audio->sample_rate != rate) {
    const double samples = static_cast<double>(audio->samples.size()) * rate / audio->sample_rate;
    if (Status s = check_count(samples, kMaxAudioSamples, "audio samples at " + std::to_string(rate) + " Hz", path); !s)
      return s.error();
    audio->samples = resample_audio(audio->samples, audio->sample_rate, rate);
    audio->sample_rate = rate;
  }
  return audio;
}

Expected<std::string> wav_bytes(const Audio& audio, const std::string& name) {
  if (audio.sample_rate <= 0)
    return audio_error(name, "cannot write a WAV file at sample rate " + std::to_string(audio.sample_rate));
  const std::size_t max_samples = (std::numeric_limits<std::uint32_t>::max() - 36) / 2;
  if (audio.samples.size() > max_samples)
    return audio_error(name, "too many samples for a WAV file (" + std::to_string(audio.samples.size()) + ")");
  std::string bytes = wav_header(audio.sample_rate, static_cast<std::uint32_t>(audio.samples.size()));
  bytes.reserve(kWavHeaderBytes + 2 * audio.samples.size());
  for (float x : audio.samples)
    append_le(bytes, static_cast<std::uint16_t>(to_pcm16(x)), 2);
  return bytes;
}

Status write_wav(const std::string& path, const Audio& audio) {
  Expected<std::string> bytes = wav_bytes(audio, path);
  if (!bytes) return bytes.error();
  return write_file_atomically(path, *bytes);
}

}  // namespace audio
}  // namespace bvhtok
