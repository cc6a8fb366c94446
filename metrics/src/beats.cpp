// Spectral-flux onsets (own radix-2 FFT), motion beats and the beat alignment score.
#include "bvhtok/metrics/beats.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>

namespace bvhtok::metrics {

namespace {

constexpr double kPi = 3.14159265358979323846;

// In-place iterative radix-2 FFT; a.size() must be a power of two.
void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double angle = -2.0 * kPi / static_cast<double>(len);
    const std::complex<double> w_len(std::cos(angle), std::sin(angle));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0, 0.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= w_len;
      }
    }
  }
}

bool power_of_two(int n) { return n > 0 && (n & (n - 1)) == 0; }

}  // namespace

std::vector<double> spectral_flux(const Audio& audio, const OnsetOptions& options) {
  if (!power_of_two(options.frame_size)) throw std::invalid_argument("onset frame size must be a power of two");
  if (options.hop < 1 || options.sample_rate < 1) throw std::invalid_argument("onset hop and rate must be >= 1");
  const std::vector<float> samples = audio.sample_rate == options.sample_rate
                                         ? audio.samples
                                         : resample_audio(audio.samples, audio.sample_rate, options.sample_rate);
  const std::size_t n = static_cast<std::size_t>(options.frame_size);
  const std::size_t hop = static_cast<std::size_t>(options.hop);
  const std::size_t frames = samples.empty() ? 0 : (samples.size() - 1) / hop + 1;
  std::vector<double> window(n);
  for (std::size_t i = 0; i < n; ++i) window[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(n - 1));
  std::vector<double> flux(frames, 0.0), previous(n / 2 + 1, 0.0), magnitude(n / 2 + 1);
  std::vector<std::complex<double>> buffer(n);
  for (std::size_t f = 0; f < frames; ++f) {
    const std::size_t start = f * hop;
    for (std::size_t i = 0; i < n; ++i)
      buffer[i] = start + i < samples.size() ? window[i] * samples[start + i] : 0.0;
    fft(buffer);
    double sum = 0;
    for (std::size_t k = 0; k <= n / 2; ++k) {
      magnitude[k] = std::abs(buffer[k]);
      if (f > 0) sum += std::max(0.0, magnitude[k] - previous[k]);
    }
    flux[f] = sum;
    previous.swap(magnitude);
  }
  return flux;
}

std::vector<double> audio_onsets(const Audio& audio, const OnsetOptions& options) {
  const std::vector<double> flux = spectral_flux(audio, options);
  const int count = static_cast<int>(flux.size());
  std::vector<double> onsets;
  if (count == 0) return onsets;
  double global = 0;
  for (double v : flux) global += v;
  global /= count;
  for (int i = 0; i < count; ++i) {
    if (!(flux[i] > 0)) continue;
    // A peak: the largest of flux[i-r .. i+r], the first one on ties.
    bool peak = true;
    for (int k = std::max(0, i - options.peak_radius); k <= std::min(count - 1, i + options.peak_radius) && peak; ++k)
      if (k < i ? flux[k] >= flux[i] : flux[k] > flux[i]) peak = false;
    if (!peak) continue;
    const int lo = std::max(0, i - options.average_radius), hi = std::min(count - 1, i + options.average_radius);
    double mean = 0;
    for (int k = lo; k <= hi; ++k) mean += flux[k];
    mean /= (hi - lo + 1);
    if (flux[i] > mean + options.delta * global)
      onsets.push_back((static_cast<double>(i) * options.hop + options.frame_size / 2.0) / options.sample_rate);
  }
  return onsets;
}

std::vector<int> motion_beats(const JointPositions& clip, double sigma_seconds) {
  std::vector<int> beats;
  const int frames = clip.frames;
  if (frames < 3 || clip.joints == 0) return beats;
  std::vector<double> speed(static_cast<std::size_t>(frames), 0.0);
  for (int f = 0; f < frames; ++f) {
    const int a = std::max(0, f - 1), b = std::min(frames - 1, f + 1);
    double sum = 0;
    for (int j = 0; j < clip.joints; ++j) sum += (clip.at(b, j) - clip.at(a, j)).norm();
    speed[static_cast<std::size_t>(f)] = sum / clip.joints * clip.fps / (b - a);
  }
  std::vector<double> smooth = speed;
  const double sigma = sigma_seconds * clip.fps;
  if (sigma > 0) {
    const int radius = static_cast<int>(std::ceil(3.0 * sigma));
    for (int f = 0; f < frames; ++f) {
      double sum = 0, weight = 0;
      for (int k = std::max(0, f - radius); k <= std::min(frames - 1, f + radius); ++k) {
        const double w = std::exp(-0.5 * (k - f) * (k - f) / (sigma * sigma));
        sum += w * speed[static_cast<std::size_t>(k)];
        weight += w;
      }
      smooth[static_cast<std::size_t>(f)] = sum / weight;
    }
  }
  for (int f = 1; f + 1 < frames; ++f)
    if (smooth[f] < smooth[f - 1] && smooth[f] < smooth[f + 1]) beats.push_back(f);
  return beats;
}

double beat_alignment(const std::vector<int>& motion_beat_frames, double fps, const std::vector<double>& onsets) {
  if (motion_beat_frames.empty() || onsets.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> onset_frames;
  onset_frames.reserve(onsets.size());
  for (double t : onsets) onset_frames.push_back(t * fps);
  std::sort(onset_frames.begin(), onset_frames.end());
  double total = 0;
  for (int b : motion_beat_frames) {
    const auto it = std::lower_bound(onset_frames.begin(), onset_frames.end(), static_cast<double>(b));
    double d = std::numeric_limits<double>::infinity();
    if (it != onset_frames.end()) d = std::min(d, *it - b);
    if (it != onset_frames.begin()) d = std::min(d, b - *(it - 1));
    total += std::exp(-d * d / 18.0);
  }
  return total / static_cast<double>(motion_beat_frames.size());
}

}  // namespace bvhtok::metrics
