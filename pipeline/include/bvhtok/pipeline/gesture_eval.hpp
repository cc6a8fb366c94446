// `bvhtok eval`'s pipeline: objective gesture metrics of BVH clips (data-spec/metrics.md): jerk and
// acceleration, speed and acceleration histograms with their Hellinger distances to pooled reference
// motion, the seam jerk ratio, beat alignment with speech onsets, diversity between clips, and the
// Frechet Gesture Distance through a trained FGD model. Units are the clips' file units (cm for
// GENEA) and seconds. Not to be confused with codec_eval.hpp (a codec's reconstruction error).
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/preview/plot.hpp"

namespace bvhtok {
inline namespace pipeline {

/// What to measure.
struct GestureEvalRequest {
  std::vector<std::string> inputs;      ///< BVH clips to evaluate (files; bvh_files_in expands folders)
  std::vector<std::string> references;  ///< reference BVH clips, pooled; empty: no histogram distances, no FGD
  std::string audio;                    ///< speech WAV for beat alignment; empty: none
  int seam_every = 0;                   ///< seam spacing in frames for the seam jerk ratio; 0: none
  int seam_first = 0;                   ///< frame of the first seam; 0: at seam_every
  const FgdExtractor* fgd = nullptr;    ///< a loaded FGD model (needs references); null: no FGD
  std::string fgd_file;                 ///< its path, for the report
  int bins = 50;                        ///< histogram bins
  /// The speed histogram's upper edge, units/s; 0: chosen from the motion (metrics::bins_for_motion:
  /// the 99th percentile of the references' speeds, or of the inputs' without references, rounded up).
  double velocity_max = 0;
  double acceleration_max = 0;  ///< the acceleration histogram's upper edge, units/s^2; 0: chosen likewise
  /// Frames per second every clip (input and reference) is resampled to before it is measured, as
  /// resample_to_fps does (GENEA measures at 30 fps); 0: each clip at its own rate. Seam frames count
  /// frames at this rate. FGD is unaffected (its model resamples to its own rate).
  double fps = 0;
  /// The joints measured, by name, in this order (every clip must have them); empty: all joints.
  std::vector<std::string> joints;
  std::string joints_source = "the joints measured";  ///< where `joints` come from, for the error naming one a clip lacks
  /// The preset applied (apply_gesture_eval_preset), or empty; an FGD model trained at another rate or
  /// with other chunk lengths than the preset's then gets a note.
  std::string preset{};
};

/// A set of evaluation definitions fixed by a benchmark, so that bvhtok's figures are computed as
/// its published ones were (data-spec/metrics.md, "Presets").
struct GestureEvalPreset {
  std::string name;                 ///< "genea2022"
  std::string description;          ///< one line for --help and the report
  double fps = 0;                   ///< the rate measured at
  std::vector<std::string> joints;  ///< the joints measured
  metrics::HistogramOptions velocity_bins, acceleration_bins;
  std::vector<int> fgd_chunk_frames;  ///< the FGD chunk lengths, frames at `fps` (eval train-fgd --preset)
};

/// The preset named `name`, or null. "genea2022": GENEA 2022's numerical evaluation (30 fps, its
/// 58 joints of the TWH skeleton, histograms of 980 bins of 0.05 units/s up to 49).
const GestureEvalPreset* find_gesture_eval_preset(const std::string& name);
/// The names of every preset, for messages.
std::vector<std::string> gesture_eval_preset_names();

/// `request` with the preset's definitions (rate, joints, bins) in place of its own, and its name.
void apply_gesture_eval_preset(const GestureEvalPreset& preset, GestureEvalRequest& request);

/// The figures of one input clip.
struct GestureClipResult {
  std::string file;
  metrics::JointPositions clip;                   ///< its joint positions (names, frames, fps)
  metrics::DerivativeStats jerk, acceleration;    ///< units/s^3, units/s^2
  metrics::Histogram velocity, acceleration_histogram;
  std::optional<double> velocity_hellinger, acceleration_hellinger;  ///< with references
  std::vector<double> fgd;                        ///< per chunk length of the FGD model (NaN: too few chunks)
  std::optional<metrics::SeamRatio> seam;         ///< with seam_every
  std::optional<double> beat_alignment;           ///< with audio
  std::size_t motion_beats = 0;
  /// With references of another joint set: the joints (by name) both have, on which the Hellinger
  /// distances were computed; empty when the joint sets are the same.
  std::vector<std::string> compared_joints;
};

/// The diversity of the inputs that share one joint set (names in order): diversity is only
/// defined between clips of one skeleton.
struct DiversityGroup {
  std::vector<std::string> files;  ///< the inputs of the group (2 or more)
  int joints = 0;                  ///< their joint count
  double diversity = 0;            ///< mean pairwise joint distance, units
};

/// Everything `bvhtok eval` reports.
struct GestureEvalReport {
  std::vector<GestureClipResult> inputs;
  metrics::Histogram reference_velocity, reference_acceleration;  ///< pooled over the references
  std::size_t audio_onsets = 0;
  std::vector<int> chunk_frames;           ///< the FGD model's chunk lengths (empty without FGD)
  std::vector<long> reference_chunks;      ///< reference chunks per chunk length
  std::vector<double> pooled_fgd;          ///< FGD of all inputs pooled, per chunk length
  std::optional<double> diversity;         ///< mean pairwise joint distance, when all inputs (2 or more) share a skeleton (units)
  std::vector<DiversityGroup> diversity_groups;  ///< per joint set with 2 or more inputs, when the inputs have several
  std::vector<std::string> notes;          ///< caveats worth printing (a rank-deficient reference covariance)
  /// With references: the Hellinger distances of all inputs' histograms summed (a system's clips pooled,
  /// as GENEA reports them) against the pooled reference.
  std::optional<double> pooled_velocity_hellinger, pooled_acceleration_hellinger;
  /// Where an upper edge of 0 in the request was chosen from: "the references" or "the inputs"; empty
  /// when the request gave both edges. The bins used are reference_velocity.bins and reference_acceleration.bins.
  std::string bins_chosen_from{};
};

/// Reads every clip (BVH warnings go to `warn`), measures them and, with a request.fgd, embeds each
/// input and reference once. Errors name the file: a clip of fewer than 4 frames, unreadable audio,
/// references of different joint sets (they are pooled), an input sharing no joint with the
/// references, a clip lacking the FGD model's joints. An input of another joint set than the
/// references is compared on the joints both have (by name; noted); diversity is computed among the
/// inputs of each joint set.
Expected<GestureEvalReport> evaluate_gestures(const GestureEvalRequest& request,
                                              const std::function<void(const Error&)>& warn = {});

/// The report as JSON text (data-spec/metrics.md: units, options, references, audio, fgd_model, inputs,
/// fgd, diversity), indented by 2, ending in a newline.
std::string gesture_report_json(const GestureEvalRequest& request, const GestureEvalReport& report);

/// The speed and acceleration histograms (every input, then the pooled reference when there is one)
/// and the per-joint jerk bars, for preview::plot_charts.
std::vector<preview::Chart> gesture_report_charts(const GestureEvalRequest& request, const GestureEvalReport& report);

}  // namespace pipeline
}  // namespace bvhtok
