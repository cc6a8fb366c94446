// Audio: reading every common WAV sample format (files written here with libsndfile), resampling with
// libsoxr (length, accuracy, anti-aliasing), the real TTS clip in ../shared/data, errors, write_wav.
#include <doctest/doctest.h>
#include <sndfile.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

constexpr double kPi = 3.14159265358979323846;

// amplitude * sin(2 pi f t) sampled at `rate`, `n` samples.
std::vector<double> sine(double frequency, double amplitude, int rate, std::size_t n) {
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = amplitude * std::sin(2.0 * kPi * frequency * static_cast<double>(i) / rate);
  return out;
}

std::vector<float> to_float(const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); }

// Writes interleaved `frames x channels` values with libsndfile in `format` (SF_FORMAT_*).
void write_with_sndfile(const std::string& path, int format, int rate, int channels, const std::vector<double>& interleaved) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = format;
  REQUIRE_MESSAGE(sf_format_check(&info), "libsndfile cannot write format 0x" << std::hex << format);
  SNDFILE* file = sf_open(path.c_str(), SFM_WRITE, &info);
  REQUIRE_MESSAGE(file != nullptr, sf_strerror(nullptr));
  const sf_count_t frames = static_cast<sf_count_t>(interleaved.size()) / channels;
  CHECK(sf_writef_double(file, interleaved.data(), frames) == frames);
  REQUIRE(sf_close(file) == 0);
}

// The 16-bit samples of a WAV file, read raw (no float scaling) with libsndfile.
std::vector<short> read_pcm16(const std::string& path) {
  SF_INFO info{};
  SNDFILE* file = sf_open(path.c_str(), SFM_READ, &info);
  REQUIRE_MESSAGE(file != nullptr, sf_strerror(nullptr));
  CHECK(info.format == (SF_FORMAT_WAV | SF_FORMAT_PCM_16));
  CHECK(info.channels == 1);
  std::vector<short> out(static_cast<std::size_t>(info.frames));
  CHECK(sf_readf_short(file, out.data(), info.frames) == info.frames);
  sf_close(file);
  return out;
}

double max_abs_difference(const std::vector<float>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

// RMS of a[i] - b[i] over [skip, n - skip); b empty means RMS of a.
double rms(const std::vector<float>& a, const std::vector<double>& b = {}, std::size_t skip = 0) {
  REQUIRE(a.size() > 2 * skip);
  double sum = 0.0;
  for (std::size_t i = skip; i < a.size() - skip; ++i) {
    const double d = a[i] - (b.empty() ? 0.0 : b[i]);
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(a.size() - 2 * skip));
}

std::vector<std::string> directory_entries(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  return names;
}

std::uintmax_t file_size(const std::string& path) { return std::filesystem::file_size(path); }

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

TEST_CASE("read_audio: every WAV sample format, mono and stereo, at 8, 22.05, 44.1 and 48 kHz") {
  struct Format {
    const char* name;
    int format;
    double tolerance;  // largest |read - written| the format's quantisation allows
  };
  const Format formats[] = {
      {"PCM_16", SF_FORMAT_WAV | SF_FORMAT_PCM_16, 4e-5},  // step 1/32768, write x32767 / read /32768
      {"PCM_24", SF_FORMAT_WAV | SF_FORMAT_PCM_24, 2e-7},
      {"PCM_32", SF_FORMAT_WAV | SF_FORMAT_PCM_32, 1e-7},  // float32 resolution
      {"FLOAT", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 1e-7},
      {"DOUBLE", SF_FORMAT_WAV | SF_FORMAT_DOUBLE, 1e-7},
      {"PCM_U8", SF_FORMAT_WAV | SF_FORMAT_PCM_U8, 0.01},  // step 1/128
      {"ULAW", SF_FORMAT_WAV | SF_FORMAT_ULAW, 0.02},      // 8-bit log: step 1/32 near 0.5
      {"ALAW", SF_FORMAT_WAV | SF_FORMAT_ALAW, 0.02},
      {"FLAC PCM_16", SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 4e-5},
      {"AIFF PCM_16", SF_FORMAT_AIFF | SF_FORMAT_PCM_16, 4e-5},
  };
  test::TempDir dir;
  for (const Format& f : formats)
    for (int rate : {8000, 22050, 44100, 48000})
      for (int channels : {1, 2}) {
        INFO(f.name << " " << rate << " Hz, " << channels << " channel(s)");
        const std::size_t n = static_cast<std::size_t>(rate / 4) + 7;  // 0.25 s and an odd tail
        const std::vector<double> s = sine(440.0, 0.5, rate, n);
        std::vector<double> interleaved;
        std::vector<double> expected;
        for (double v : s) {
          interleaved.push_back(v);
          if (channels == 2) interleaved.push_back(0.5 * v);  // right = half the left
          expected.push_back(channels == 2 ? 0.75 * v : v);   // the average of the two
        }
        const std::string path = dir.file("sine.snd");
        write_with_sndfile(path, f.format, rate, channels, interleaved);
        const Expected<Audio> audio = read_audio(path);
        REQUIRE_MESSAGE(audio.ok(), (audio.ok() ? "" : audio.error().to_string()));
        CHECK(audio->sample_rate == rate);
        CHECK(audio->samples.size() == n);
        CHECK(audio->duration() == doctest::Approx(static_cast<double>(n) / rate));
        CHECK(max_abs_difference(audio->samples, expected) <= f.tolerance);
      }
}

TEST_CASE("read_audio: N channels are averaged") {
  test::TempDir dir;
  const std::vector<double> s = sine(300.0, 0.8, 16000, 1600);
  std::vector<double> interleaved;
  std::vector<double> expected;
  for (double v : s) {
    for (double gain : {1.0, -0.25, 0.5, 0.0, 0.25}) interleaved.push_back(gain * v);
    expected.push_back(0.3 * v);  // (1 - 0.25 + 0.5 + 0 + 0.25) / 5
  }
  write_with_sndfile(dir.file("five.wav"), SF_FORMAT_WAV | SF_FORMAT_FLOAT, 16000, 5, interleaved);
  const Expected<Audio> audio = read_audio(dir.file("five.wav"));
  REQUIRE(audio.ok());
  CHECK(max_abs_difference(audio->samples, expected) <= 1e-6);
}

TEST_CASE("resample_audio 44.1 -> 16 kHz: a 1 kHz sine stays that sine") {
  const std::vector<float> in = to_float(sine(1000.0, 0.5, 44100, 44100));
  const std::vector<float> out = resample_audio(in, 44100, 16000);
  REQUIRE(out.size() == 16000);
  CHECK(rms(out, sine(1000.0, 0.5, 16000, 16000), 100) < 1e-4);
}

TEST_CASE("resample_audio 48 -> 16 kHz filters: 7 kHz passes, 12 kHz (above Nyquist) is removed") {
  const std::vector<float> pass = resample_audio(to_float(sine(7000.0, 0.5, 48000, 48000)), 48000, 16000);
  REQUIRE(pass.size() == 16000);
  CHECK(rms(pass, sine(7000.0, 0.5, 16000, 16000), 100) < 1e-4);  // in the passband (< 0.91 Nyquist)
  // Taking every third sample would turn 12 kHz into a full-amplitude 4 kHz alias (RMS 0.35).
  const std::vector<float> stop = resample_audio(to_float(sine(12000.0, 0.5, 48000, 48000)), 48000, 16000);
  REQUIRE(stop.size() == 16000);
  CHECK(rms(stop, {}, 100) < 1e-4);
}

TEST_CASE("resample_audio: upsampling 8 -> 16 kHz, identity, lengths round(n * to / from)") {
  const std::vector<float> up = resample_audio(to_float(sine(500.0, 0.5, 8000, 8001)), 8000, 16000);
  CHECK(up.size() == 16002);
  CHECK(rms(up, sine(500.0, 0.5, 16000, 16002), 100) < 1e-4);

  const std::vector<float> same = to_float(sine(440.0, 0.3, 16000, 999));
  CHECK(resample_audio(same, 16000, 16000) == same);

  struct Case {
    std::size_t n;
    int from, to;
    std::size_t expected;
  };
  for (const Case& c : {Case{1000, 44100, 16000, 363},  // 362.81
                        Case{1001, 44100, 16000, 363},  // 363.17
                        Case{3, 2, 1, 2},               // 1.5 rounds up
                        Case{5, 48000, 16000, 2},       // 1.67
                        Case{1, 48000, 16000, 0},       // 0.33
                        Case{0, 8000, 16000, 0},
                        Case{222336, 24000, 16000, 148224},
                        Case{7, 22050, 48000, 15}}) {  // 15.24
    INFO(c.n << " samples " << c.from << " -> " << c.to);
    const std::vector<float> out = resample_audio(std::vector<float>(c.n, 0.25f), c.from, c.to);
    CHECK(out.size() == c.expected);
  }
}

TEST_CASE("resample_audio: rates must be positive") {
  const std::vector<float> x(10, 0.0f);
  CHECK_THROWS_AS(resample_audio(x, 0, 16000), std::invalid_argument);
  CHECK_THROWS_AS(resample_audio(x, 16000, -1), std::invalid_argument);
  CHECK_THROWS_AS(resample_audio({}, 0, 0), std::invalid_argument);
}

TEST_CASE("the real TTS clip: 24 kHz, 9.264 s, and 16 kHz for the models") {
  const std::string path = test::shared_file("diffusestylegesture_tts/tts.wav");
  const Expected<Audio> audio = read_audio(path);
  REQUIRE_MESSAGE(audio.ok(), (audio.ok() ? "" : audio.error().to_string()));
  CHECK(audio->sample_rate == 24000);
  CHECK(audio->samples.size() == 222336);  // 444672 data bytes / 2
  CHECK(audio->duration() == doctest::Approx(9.264));
  CHECK(rms(audio->samples) > 0.01);

  const Expected<Audio> model = read_audio_at(path);
  REQUIRE(model.ok());
  CHECK(model->sample_rate == kModelSampleRate);
  CHECK(model->samples.size() == 148224);  // 222336 * 16000 / 24000
  CHECK(model->duration() == doctest::Approx(9.264));
  CHECK(rms(model->samples) == doctest::Approx(rms(audio->samples)).epsilon(0.05));

  const Expected<Audio> native = read_audio_at(path, 24000);
  REQUIRE(native.ok());
  CHECK(native->samples == audio->samples);
}

TEST_CASE("read_audio errors name the file and say what is wrong") {
  test::TempDir dir;

  SUBCASE("missing file") {
    const std::string path = dir.file("nope.wav");
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "cannot open: No such file or directory");
    CHECK_FALSE(read_audio_at(path).ok());
  }
  SUBCASE("a text file named .wav") {
    const std::string path = dir.file("words.wav");
    write_text(path, "This is not audio at all, just a few words of text.\nAnd a second line.\n");
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message.rfind("not an audio file libsndfile can read: ", 0) == 0);
  }
  SUBCASE("a directory") {
    const Expected<Audio> a = read_audio(dir.path.string());
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == dir.path.string());
    CHECK(a.error().message == "cannot open: is a directory");
  }
  SUBCASE("a WAV with zero frames") {
    const std::string path = dir.file("empty.wav");
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 16000, 1, {});
    CHECK(file_size(path) == 44);
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "no audio samples");
  }
  SUBCASE("a header announcing more than 24 hours") {
    // At the lowest supported rate, 1000 Hz, 86400001 frames are 24 hours and a millisecond (86 MB of
    // 8-bit samples: written once, refused from its header alone).
    const std::string path = dir.file("long.wav");
    SF_INFO info{};
    info.samplerate = 1000;
    info.channels = 1;
    info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_U8;
    SNDFILE* file = sf_open(path.c_str(), SFM_WRITE, &info);
    REQUIRE(file != nullptr);
    const std::vector<double> chunk(1000000, 0.0);
    for (int i = 0; i < 86; ++i) REQUIRE(sf_writef_double(file, chunk.data(), 1000000) == 1000000);
    REQUIRE(sf_writef_double(file, chunk.data(), 400001) == 400001);
    REQUIRE(sf_close(file) == 0);
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "header announces 86400001 frames at 1000 Hz, more than 24 hours");
  }
  SUBCASE("a sample rate outside 1000 .. 768000 Hz (data-spec/limits.md)") {
    // 1 Hz is legal in WAV, but 22 hours of it resampled to 16 kHz would be 1.3 billion samples.
    const std::string path = dir.file("slow.wav");
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 1, 1, std::vector<double>(100, 0.1));  // 1 Hz, mono
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "sample rate 1 Hz is outside the supported 1000 .. 768000 Hz (see data-spec/limits.md)");
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 1000, 1, std::vector<double>(100, 0.1));
    CHECK(read_audio(path).ok());
  }
  SUBCASE("a sample that is not a finite number") {
    const std::string path = dir.file("nan.wav");
    std::vector<double> samples(1000, 0.1);
    samples[500] = std::nan("");
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_FLOAT, 16000, 1, samples);
    const Expected<Audio> a = read_audio(path);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "sample 500 is not a finite number (NaN or infinity): the file is damaged");
  }
  SUBCASE("a finite sample far beyond full scale (the resampler would overflow); overs up to 1000 are kept") {
    const std::string path = dir.file("huge.wav");
    std::vector<double> samples(1000, 0.1);
    samples[7] = 2.5;
    samples[300] = -999.0;
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_FLOAT, 48000, 1, samples);
    const Expected<Audio> overs = read_audio_at(path, 16000);
    REQUIRE_MESSAGE(overs.ok(), (overs.ok() ? "" : overs.error().to_string()));
    for (float x : overs->samples) REQUIRE(std::isfinite(x));
    samples[600] = 3.0e38;
    write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_FLOAT, 48000, 1, samples);
    const Expected<Audio> a = read_audio_at(path, 16000);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().file == path);
    CHECK(a.error().message == "sample 600 is 3e+38, far outside the range of audio (full scale is 1; bvhtok reads up to 1000): "
                               "the file is damaged");
  }
  SUBCASE("invalid target rate") {
    const Expected<Audio> a = read_audio_at(test::shared_file("diffusestylegesture_tts/tts.wav"), 0);
    REQUIRE_FALSE(a.ok());
    CHECK(a.error().message == "target sample rate 0 Hz is outside the supported 1000 .. 768000 Hz");
  }
}

TEST_CASE("read_audio of a WAV cut off inside its data keeps the whole frames that are there") {
  test::TempDir dir;
  const std::string path = dir.file("cut.wav");
  const std::vector<double> s = sine(440.0, 0.5, 16000, 1000);
  std::vector<double> interleaved;
  for (double v : s) {
    interleaved.push_back(v);
    interleaved.push_back(-v);
  }
  write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 16000, 2, interleaved);
  REQUIRE(file_size(path) == 44 + 4000);
  // The data chunk still says 4000 bytes; 600 whole frames and 3 bytes of the next remain. libsndfile
  // notices that the chunk runs past the end of the file and announces only the whole frames.
  std::filesystem::resize_file(path, 44 + 600 * 4 + 3);
  const Expected<Audio> a = read_audio(path);
  REQUIRE_MESSAGE(a.ok(), (a.ok() ? "" : a.error().to_string()));
  REQUIRE(a->samples.size() == 600);
  CHECK(max_abs_difference(a->samples, std::vector<double>(600, 0.0)) <= 4e-5);  // left + right = 0

  // Mono, cut in the middle of the first sample: nothing is left.
  write_with_sndfile(path, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 16000, 1, s);
  std::filesystem::resize_file(path, 44 + 1);
  const Expected<Audio> none = read_audio(path);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().file == path);
  CHECK(none.error().message == "no audio samples");
}

TEST_CASE("read_audio of a cut FLAC file returns the samples decoded before the cut, without an error") {
  // FLAC announces its length in STREAMINFO, so here the read itself ends early.
  test::TempDir dir;
  const std::string path = dir.file("cut.flac");
  const std::vector<double> s = sine(440.0, 0.5, 16000, 16000);
  write_with_sndfile(path, SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 16000, 1, s);
  std::filesystem::resize_file(path, file_size(path) / 2);
  const Expected<Audio> a = read_audio(path);
  REQUIRE_MESSAGE(a.ok(), (a.ok() ? "" : a.error().to_string()));
  CHECK(a->samples.size() > 0);
  CHECK(a->samples.size() < s.size());
  CHECK(max_abs_difference(a->samples, std::vector<double>(s.begin(), s.begin() + static_cast<long>(a->samples.size()))) <= 4e-5);
}

TEST_CASE("write_wav: mono 16-bit PCM that reads back within the quantisation step") {
  test::TempDir dir;
  const std::string path = dir.file("out.wav");
  Audio audio;
  audio.sample_rate = 22050;
  for (int i = 0; i <= 2000; ++i) audio.samples.push_back(static_cast<float>(-1.0 + i / 1000.0));  // -1 .. 1 ramp
  for (float v : to_float(sine(440.0, 0.9, 22050, 1000))) audio.samples.push_back(v);
  REQUIRE(write_wav(path, audio).ok());
  CHECK(file_size(path) == 44 + 2 * audio.samples.size());

  // The stored integers are round(x * 32767).
  const std::vector<short> pcm = read_pcm16(path);
  REQUIRE(pcm.size() == audio.samples.size());
  bool exact = true;
  for (std::size_t i = 0; i < pcm.size(); ++i) exact = exact && pcm[i] == std::lround(audio.samples[i] * 32767.0);
  CHECK(exact);
  CHECK(pcm.front() == -32767);
  CHECK(pcm[2000] == 32767);

  // read_audio scales 16-bit PCM by 1/32768 (libsndfile), so the round trip is within 1.5 / 32768.
  const Expected<Audio> back = read_audio(path);
  REQUIRE(back.ok());
  CHECK(back->sample_rate == 22050);
  std::vector<double> expected(audio.samples.begin(), audio.samples.end());
  CHECK(max_abs_difference(back->samples, expected) <= 1.5 / 32768 + 1e-9);
}

TEST_CASE("write_wav clips to [-1, 1] and writes NaN as 0") {
  test::TempDir dir;
  const std::string path = dir.file("clip.wav");
  const Audio audio{8000, {1.5f, -3.0f, 1.0f, -1.0f, 0.0f, 0.5f, std::nanf(""), 1e30f, -INFINITY}};
  REQUIRE(write_wav(path, audio).ok());
  CHECK(read_pcm16(path) == std::vector<short>{32767, -32767, 32767, -32767, 0, 16384, 0, 32767, -32767});
}

TEST_CASE("write_wav is atomic and its errors name the path") {
  test::TempDir dir;
  const std::string path = dir.file("speech.wav");
  REQUIRE(write_wav(path, Audio{16000, std::vector<float>(100, 0.25f)}).ok());
  REQUIRE(write_wav(path, Audio{16000, std::vector<float>(50, -0.25f)}).ok());  // replaces it
  CHECK(directory_entries(dir.path) == std::vector<std::string>{"speech.wav"});   // no temporary left
  CHECK(read_pcm16(path) == std::vector<short>(50, -8192));

  const std::string missing = dir.file("no-such-dir/speech.wav");
  const Status s = write_wav(missing, Audio{16000, {0.0f}});
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().file == missing);
  CHECK(s.error().message.find("temporary file") != std::string::npos);
  CHECK(directory_entries(dir.path) == std::vector<std::string>{"speech.wav"});

  const Status bad_rate = write_wav(dir.file("zero.wav"), Audio{0, {0.0f}});
  REQUIRE_FALSE(bad_rate.ok());
  CHECK(bad_rate.error().file == dir.file("zero.wav"));
  CHECK(bad_rate.error().message == "cannot write a WAV file at sample rate 0");
  CHECK_FALSE(std::filesystem::exists(dir.file("zero.wav")));

  // No samples: a valid 44-byte WAV, which read_audio refuses.
  REQUIRE(write_wav(dir.file("empty.wav"), Audio{16000, {}}).ok());
  CHECK(file_size(dir.file("empty.wav")) == 44);
  CHECK(read_pcm16(dir.file("empty.wav")).empty());
  CHECK(read_audio(dir.file("empty.wav")).error().message == "no audio samples");
}

TEST_CASE("read_audio and resample_audio fill long recordings on huge pages where the kernel has them") {
  std::ifstream setting("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string thp;
  std::getline(setting, thp);
  const bool huge = !thp.empty() && thp.find("[never]") == std::string::npos;
  test::TempDir dir;
  Audio minutes{48000, std::vector<float>(48000 * 120)};  // two minutes: 23 MB of float samples, 5,625 pages of 4 KiB
  for (std::size_t i = 0; i < minutes.samples.size(); ++i) minutes.samples[i] = 0.5f * std::sin(0.01f * static_cast<float>(i));
  REQUIRE(write_wav(dir.file("long.wav"), minutes).ok());
  auto faults = [] {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_minflt;
  };
  long before = faults();
  Expected<Audio> read = read_audio(dir.file("long.wav"));
  const long read_faults = faults() - before;
  REQUIRE(read.ok());
  REQUIRE(read->samples.size() == minutes.samples.size());
  CHECK(std::abs(read->samples[12345] - minutes.samples[12345]) < 1e-4);
  before = faults();
  const std::vector<float> resampled = resample_audio(read->samples, 48000, 44100);
  const long resample_faults = faults() - before;
  MESSAGE("page faults: read " << read_faults << ", resample " << resample_faults << " (4 KiB pages would be 5,625 and 5,168)");
  CHECK(resampled.size() == 44100 * 120);
  // Against filling plain vectors of the same sizes here (with AddressSanitizer, both sides also
  // fault in its shadow memory, on 4 KiB pages).
  auto plain_faults = [&](std::size_t floats) {
    std::vector<float> plain;
    plain.reserve(floats);
    const long start = faults();
    plain.resize(floats, 1.f);
    return faults() - start;
  };
  const long plain_read = plain_faults(read->samples.size()), plain_resample = plain_faults(resampled.size());
  MESSAGE("plain vectors: " << plain_read << " and " << plain_resample);
  if (huge) {
    CHECK(read_faults * 2 < plain_read);  // measured: 536 against 5,625 (1,977 against about 6,300 under ASan)
    CHECK(resample_faults * 3 < plain_resample * 2);
  } else {
    CHECK(read_faults * 4 > plain_read * 3);
  }
}
