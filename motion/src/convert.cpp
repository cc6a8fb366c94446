#include "bvhtok/motion/convert.hpp"

#include <cstdio>

#include "bvhtok/skeleton/bvh_writer.hpp"

namespace bvhtok {

Expected<Bvh> convert_clip(const Bvh& bvh, const ConvertOptions& options, const std::string& file_name) {
  Bvh clip = bvh;
  if (options.fps) {
    Expected<Bvh> resampled = resample_to_fps(clip, *options.fps, options.method);
    if (!resampled) {
      Error e = resampled.error();
      e.file = file_name;
      return e;
    }
    clip = std::move(resampled).value();
  }
  if (options.joints) {
    Expected<Bvh> selected = select_joints(clip, *options.joints, file_name);
    if (!selected) return selected.error();
    clip = std::move(selected).value();
  }
  return clip;
}

Status convert_file(const std::string& input, const std::string& output_bvh, const std::string& output_features,
                    const ConvertOptions& options) {
  Expected<Bvh> bvh = read_bvh(input, options.read);
  if (!bvh) return bvh.error();
  Expected<Bvh> clip = convert_clip(*bvh, options, input);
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

}  // namespace bvhtok
