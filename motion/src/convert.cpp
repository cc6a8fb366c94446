#include "bvhtok/motion/convert.hpp"

#include <cstdio>

#include "bvhtok/skeleton/bvh_writer.hpp"

namespace bvhtok {
inline namespace motion {

namespace {
Error in_file(Error e, const std::string& file_name) {
  if (e.file.empty()) e.file = file_name;
  return e;
}
}  // namespace

Expected<Bvh> convert_clip(Bvh bvh, const ConvertOptions& options, const std::string& file_name) {
  const bool resample = options.fps && !(*options.fps > 0 && same_rate(bvh, *options.fps));
  if (!options.joints) {
    if (!resample) return bvh;
    Expected<Bvh> resampled = resample_to_fps(bvh, *options.fps, options.method);
    return resampled ? std::move(resampled) : Expected<Bvh>(in_file(resampled.error(), file_name));
  }
  Expected<LocalPoses> poses = resample ? resample_to_poses(bvh, *options.fps, options.method)
                                        : Expected<LocalPoses>(local_poses_from_channels(bvh));
  if (!poses) return in_file(poses.error(), file_name);
  Expected<PoseSubset> subset = select_joint_poses(bvh.skeleton, *poses, *options.joints, file_name);
  if (!subset) return subset.error();
  Bvh out;
  if (resample) out.set_frame_time(1.0 / *options.fps);
  else {
    out.frame_time = bvh.frame_time;
    out.frame_time_text = bvh.frame_time_text;
  }
  out.frames = subset->poses.frames;
  out.values = subset_channels(*subset, bvh.skeleton, bvh.frames > 0 ? bvh.frame(0) : nullptr);
  out.skeleton = std::move(subset->skeleton);
  return out;
}

Status convert_file(const std::string& input, const std::string& output_bvh, const std::string& output_features,
                    const ConvertOptions& options) {
  Expected<Bvh> bvh = read_bvh(input, options.read);
  if (!bvh) return bvh.error();
  Expected<Bvh> clip = convert_clip(std::move(bvh).value(), options, input);
  if (!clip) return clip.error();
  // Everything is computed before anything is written; if the feature file then cannot be written, the BVH just
  // written is removed again, so a failed conversion leaves no new output.
  const Features features = output_features.empty() ? Features{} : features_from_bvh(*clip, options.root_positions);
  if (!output_bvh.empty())
    if (Status s = write_bvh(output_bvh, *clip); !s) return s;
  if (!output_features.empty())
    if (Status s = write_features(output_features, features); !s) {
      if (!output_bvh.empty()) std::remove(output_bvh.c_str());
      return s;
    }
  return {};
}

}  // namespace motion
}  // namespace bvhtok
