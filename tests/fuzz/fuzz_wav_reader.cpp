// libFuzzer harness for the audio reader (audio/src/audio.cpp): read_audio and read_audio_at, that
// is libsndfile's header parsing (WAV and every other container it opens) and bvhtok's header checks,
// channel mix-down and libsoxr resampling. Build and run with `scripts/fuzz.sh SECONDS wav`; seeds are
// in tests/fuzz/wav_seeds/, the dictionary in tests/fuzz/wav.dict.
//
// bvhtok's reader only takes a path (sf_open), not libsndfile's virtual I/O, so each input is
// written to an anonymous memfd (memfd_create) and read as "/proc/self/fd/N": no file on disk, no
// file name extension (libsndfile goes by content). libsndfile and its codecs are the system's,
// not instrumented: coverage guides the fuzzer through bvhtok's code only, and a memory error inside
// libsndfile shows only when it faults (or in an intercepted call such as memcpy). Leaks inside the
// codec libraries are suppressed (tests/fuzz/lsan.supp).
//
// Per input:
//   1. read_audio. On failure: the error names the path, has no line or column and a message.
//      On success: sample_rate > 0, 1 <= samples <= what libsndfile's own header (sf_open on the same
//      file, checked here) announces, the same rate as that header; for integer sample formats
//      (8/16/24/32-bit PCM, u-law, A-law) every sample is in [-1, 1] (the header promises [-1, 1) for
//      integer formats; 32-bit PCM's largest value rounds to exactly 1.0f in float, so 1 is allowed).
//      Float and double files are passed through as stored, so NaN and infinities are not checked.
//   2. read_audio_at(path, 16000) when the output would have at most kMaxResampled samples (a
//      hostile header at 1 Hz would otherwise ask for gigabytes; one target rate only, as libsoxr's
//      filter set-up costs about half of each execution): it must succeed, have exactly the target
//      rate and llround(n * to / from) samples, and finite values whenever the input's are.
//      read_audio_at(path, 0) must be an error.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <sndfile.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bvhtok/audio/audio.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

// Resampled lengths above which read_audio_at is not called (each sample costs the filter's work).
constexpr double kMaxResampled = 1 << 19;

using fuzz_check::fail;

// What libsndfile itself says about the file (format 0 when it does not open it).
SF_INFO sndfile_header(const std::string& path) {
  SF_INFO info{};
  if (SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info)) {
    sf_close(f);
  } else {
    info = SF_INFO{};
  }
  return info;
}

bool integer_samples(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
    case SF_FORMAT_PCM_16:
    case SF_FORMAT_PCM_24:
    case SF_FORMAT_PCM_32:
    case SF_FORMAT_ULAW:
    case SF_FORMAT_ALAW:
      return true;
    default:
      return false;
  }
}

std::string describe(const bvhtok::Audio& a, const SF_INFO& info) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "audio: rate=%d samples=%zu; libsndfile header: format=0x%x rate=%d channels=%d frames=%lld",
                a.sample_rate, a.samples.size(), info.format, info.samplerate, info.channels,
                static_cast<long long>(info.frames));
  return buffer;
}

// An audio error has no line or column.
void check_error(const bvhtok::Error& e, const std::string& path, const char* reader) {
  fuzz_check::check_error(e, path, reader);
  if (e.line != 0 || e.column != 0) fail("audio error with a line or column", std::string(reader) + ": " + e.to_string());
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void check_resampled(const std::string& path, const bvhtok::Audio& source, int rate) {
  const double expected = std::llround(static_cast<double>(source.samples.size()) * rate / source.sample_rate);
  if (expected > kMaxResampled) return;
  const bvhtok::Expected<bvhtok::Audio> at = bvhtok::read_audio_at(path, rate);
  const std::string which = "read_audio_at(" + std::to_string(rate) + ")";
  if (!at) fail("read_audio_at failed on a file read_audio accepts", which + ": " + at.error().to_string());
  if (at->sample_rate != rate) fail("read_audio_at returned another rate", which + ": " + std::to_string(at->sample_rate));
  if (static_cast<double>(at->samples.size()) != expected)
    fail("read_audio_at returned the wrong number of samples",
         which + ": " + std::to_string(at->samples.size()) + " samples, expected " + std::to_string(expected) + " from " +
             std::to_string(source.samples.size()) + " at " + std::to_string(source.sample_rate) + " Hz");
  if (source.sample_rate == rate && at->samples != source.samples && all_finite(source.samples))
    fail("read_audio_at at the file's own rate changed the samples", which);
  if (all_finite(source.samples) && !all_finite(at->samples))
    fail("resampling finite samples gave a non-finite value", which);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-wav");
  file.write(data, size);
  const std::string& path = file.path();

  const bvhtok::Expected<bvhtok::Audio> audio = bvhtok::read_audio(path);
  if (!audio) {
    check_error(audio.error(), path, "read_audio");
    return 0;
  }
  const SF_INFO info = sndfile_header(path);
  const bvhtok::Audio& a = *audio;
  if (a.sample_rate <= 0) fail("sample rate not positive", describe(a, info));
  if (a.samples.empty()) fail("success without samples", describe(a, info));
  if (info.format == 0) fail("read_audio succeeded on a file libsndfile does not open", describe(a, info));
  if (a.sample_rate != info.samplerate) fail("sample rate differs from the file's header", describe(a, info));
  if (info.frames != SF_COUNT_MAX && static_cast<sf_count_t>(a.samples.size()) > info.frames)
    fail("more samples than the header announces frames", describe(a, info));
  if (integer_samples(info.format))
    for (std::size_t i = 0; i < a.samples.size(); ++i)
      if (!(a.samples[i] >= -1.0f && a.samples[i] <= 1.0f))
        fail("integer-format sample outside [-1, 1]", describe(a, info) + "\nsample " + std::to_string(i) + " = " +
                                                           std::to_string(a.samples[i]));
  if (a.duration() <= 0) fail("duration not positive", describe(a, info));

  check_resampled(path, a, bvhtok::kModelSampleRate);
  const bvhtok::Expected<bvhtok::Audio> zero = bvhtok::read_audio_at(path, 0);
  if (zero) fail("read_audio_at(path, 0) succeeded", describe(a, info));
  check_error(zero.error(), path, "read_audio_at(0)");
  return 0;
}
