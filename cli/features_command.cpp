// `bvhtok from-features FEATURES.npy --skeleton SKEL.bvh -o OUT.bvh`: feature arrays back to BVH.
#include <fstream>
#include <iostream>

#include "bvhtok/motion/features.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct FromFeaturesFlags {
  std::string features, root, skeleton, output;
  double fps = 0;
};

int fail(const Error& e, int code) {
  std::cerr << e.to_string() << '\n';
  return code;
}

int run_from_features(const FromFeaturesFlags& flags) {
  if (!outputs_writable({flags.output}, {flags.skeleton, flags.features, flags.root})) return kExitOutputError;
  Expected<Bvh> skeleton = read_bvh(flags.skeleton);
  if (!skeleton) return fail(skeleton.error(), kExitInputError);
  Expected<NpyArray> array = read_npy(flags.features);
  if (!array) return fail(array.error(), kExitInputError);
  if (array->shape.size() != 3 || array->shape[2] != 6)
    return fail({flags.features, 0, 0, "expected a frames x joints x 6 array"}, kExitInputError);
  Features features;
  features.frames = static_cast<int>(array->shape[0]);
  features.joints = static_cast<int>(array->shape[1]);
  features.rotations_6d = std::move(array->data);
  std::string root = flags.root;
  if (root.empty() && std::ifstream(root_positions_path(flags.features))) root = root_positions_path(flags.features);
  if (!root.empty()) {
    Expected<NpyArray> positions = read_npy(root);
    if (!positions) return fail(positions.error(), kExitInputError);
    if (positions->shape.size() != 2 || positions->shape[1] != 3 || positions->shape[0] != array->shape[0])
      return fail({root, 0, 0, "expected a frames x 3 array with as many frames as the features"}, kExitInputError);
    features.root_positions = std::move(positions->data);
  }
  const double frame_time = flags.fps > 0 ? 1.0 / flags.fps : skeleton->frame_time;
  Expected<Bvh> bvh = bvh_from_features(skeleton->skeleton, features, frame_time);
  if (!bvh) {
    Error e = bvh.error();
    e.file = flags.features;
    return fail(e, kExitInputError);
  }
  if (flags.fps <= 0) bvh->frame_time_text = skeleton->frame_time_text;
  if (Status s = write_bvh(flags.output, *bvh); !s) return fail(s.error(), kExitOutputError);
  return kExitOk;
}

}  // namespace

void add_features_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<FromFeaturesFlags>();
  CLI::App* cmd = app.add_subcommand(
      "from-features", "Turn a T x J x 6 feature file (as written by `convert --features`) back into a BVH clip "
                       "on a given skeleton.");
  cmd->footer(
      "The skeleton file supplies the hierarchy, OFFSETs and channel orders: use the BVH written next to the\n"
      "features (the same joints in the same order). The root position comes from --root, or from NAME.root.npy\n"
      "beside the features if it exists, else from the root's OFFSET.\n\n"
      "Example:\n"
      "  bvhtok convert take.bvh -o upper.bvh --fps 20 --joints twh-upper --features upper.npy\n"
      "  bvhtok from-features upper.npy --skeleton upper.bvh -o upper_back.bvh");
  cmd->add_option("features", flags->features, "Feature file (.npy, float32, frames x joints x 6)")
      ->required()
      ->check(kInputFile);
  cmd->add_option("--skeleton", flags->skeleton, "BVH file whose hierarchy the features belong to")
      ->required()
      ->check(kInputFile);
  cmd->add_option("--root", flags->root, "Root positions (.npy, frames x 3)")->check(kInputFile);
  cmd->add_option("--fps", flags->fps, "Frame rate of the features (default: the skeleton file's)")
      ->check(kFrameRate);
  cmd->add_option("-o,--output", flags->output, "Output BVH file")->required();
  cmd->callback([&run, flags] { run = [flags] { return run_from_features(*flags); }; });
}

}  // namespace bvhtok::cli
