// Beat alignment of motion with speech: onsets of the audio (spectral flux of 16 kHz mono audio),
// motion beats (local minima of the smoothed mean joint speed) and the Bailando-style score.
// Times in seconds; distances in motion frames. Definitions: data-spec/metrics.md.
#pragma once

#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/metrics/metrics.hpp"

namespace bvhtok::metrics {

/// Parameters of the spectral-flux onset detector (defaults as documented in data-spec/metrics.md).
struct OnsetOptions {
  int sample_rate = 16000;      ///< Hz; other audio is resampled to it first
  int frame_size = 1024;        ///< samples per analysis frame (a power of two), Hann window
  int hop = 320;                ///< samples between frames (20 ms at 16 kHz: 50 flux values per second)
  int average_radius = 10;      ///< moving-average threshold over flux[n-r .. n+r], frames
  double delta = 1.0;           ///< plus delta times the mean flux of the whole file
  int peak_radius = 2;          ///< a peak is the largest flux of flux[n-r .. n+r], frames
};

/// Half-wave rectified spectral flux, one value per analysis frame: flux[n] = sum_k max(0, |X_n(k)| -
/// |X_{n-1}(k)|) over the 513 bins of the Hann-windowed frame n (samples n*hop .. n*hop+frame_size-1,
/// zero past the end); flux[0] = 0. Frame n is timed at its centre, (n*hop + frame_size/2) / rate s.
std::vector<double> spectral_flux(const Audio& audio, const OnsetOptions& options = {});

/// Onset times in seconds: the peaks of spectral_flux above the moving-average threshold.
std::vector<double> audio_onsets(const Audio& audio, const OnsetOptions& options = {});

/// Frames (0-based) of the motion beats: the strict local minima of the mean joint speed (central
/// differences, one-sided at the ends, units/s) smoothed by a Gaussian of `sigma_seconds`.
std::vector<int> motion_beats(const JointPositions& clip, double sigma_seconds = 0.1);

/// Beat alignment score in [0, 1]: the mean over motion beats b of exp(-d_b^2 / 18), d_b the distance
/// in motion frames from b to the nearest onset (onset seconds * fps). NaN when there is no motion
/// beat or no onset.
double beat_alignment(const std::vector<int>& motion_beat_frames, double fps, const std::vector<double>& onsets);

}  // namespace bvhtok::metrics
