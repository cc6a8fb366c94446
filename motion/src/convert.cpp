#include "bvhtok/motion/convert.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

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

bool ConvertJob::is_output_error(const Error& error) const {
  return error.file == output || error.file == features || (!features.empty() && error.file == root_positions_path(features));
}

std::vector<ConvertJob> convert_jobs_for_directory(const std::string& input_dir, const std::string& output_dir,
                                                   const std::string& features_dir) {
  namespace fs = std::filesystem;
  auto is_bvh = [](const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext == ".bvh";
  };
  std::vector<ConvertJob> jobs;
  for (const auto& entry : fs::recursive_directory_iterator(input_dir)) {
    if (!entry.is_regular_file() || !is_bvh(entry.path())) continue;
    const fs::path relative = fs::relative(entry.path(), input_dir);
    ConvertJob job{entry.path().string(), (fs::path(output_dir) / relative).string(), ""};
    if (!features_dir.empty()) job.features = (fs::path(features_dir) / relative).replace_extension(".npy").string();
    jobs.push_back(std::move(job));
  }
  std::sort(jobs.begin(), jobs.end(), [](const ConvertJob& a, const ConvertJob& b) { return a.input < b.input; });
  return jobs;
}

void convert_files(const std::vector<ConvertJob>& jobs, const ConvertOptions& options, unsigned threads,
                   const std::function<void(std::size_t, const Status&)>& done) {
  std::atomic<std::size_t> next{0};
  std::mutex report;
  auto worker = [&] {
    for (std::size_t i = next++; i < jobs.size(); i = next++) {
      const Status s = convert_file(jobs[i].input, jobs[i].output, jobs[i].features, options);
      std::lock_guard<std::mutex> lock(report);
      if (done) done(i, s);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < std::min<std::size_t>(std::max(1u, threads), jobs.size()); ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

}  // namespace motion
}  // namespace bvhtok
