// `bvhtok retarget IN.bvh --to TARGET.bvh -o OUT.bvh [--map MAP.yaml] [--print-map]`: a clip played by
// another skeleton (skeleton/retarget.hpp).
#include <cstdio>
#include <iostream>

#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/interchange/gltf_character.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct RetargetFlags {
  std::string input, target, output, map;
  bool print_map = false;
  RetargetOptions options;
};

bool ends_with_bvh(const std::string& path) {
  return path.size() >= 4 && (path.compare(path.size() - 4, 4, ".bvh") == 0 || path.compare(path.size() - 4, 4, ".BVH") == 0);
}

// The map as a YAML file `--map` reads, with the target joints left unmapped as comments.
void print_map(const JointMap& map, const Skeleton& target) {
  std::printf("map:\n");
  for (const Joint& j : target.nodes()) {
    if (j.end_site) continue;
    const std::string source = map.source_of(j.name);
    if (source.empty()) std::printf("  # %s: (unmapped: keeps its rest pose)\n", j.name.c_str());
    else std::printf("  %s: %s\n", j.name.c_str(), source.c_str());
  }
}

void print_report(const RetargetFlags& flags, const Bvh& out, const RetargetReport& report, const Skeleton& target) {
  double mean = 0, worst = 0;
  std::string worst_joint;
  for (const BoneDirectionError& b : report.bones) {
    mean += b.mean_degrees / static_cast<double>(report.bones.size());
    if (b.max_degrees >= worst) {
      worst = b.max_degrees;
      worst_joint = b.joint;
    }
  }
  std::printf("%s: %d frames of %s on %s: %zu of %d target joints mapped, root displacement x %.4g\n", flags.output.c_str(),
              out.frames, flags.input.c_str(), flags.target.c_str(), report.map.pairs.size(), target.joint_count(), report.scale);
  if (!report.bones.empty())
    std::printf("bone directions: %zu bones, mean %.3g deg from the source's, max %.3g deg (%s)\n", report.bones.size(), mean, worst,
                worst_joint.c_str());
  if (!report.contacts.empty()) {
    std::string contacts;
    for (const std::string& c : report.contacts) contacts += (contacts.empty() ? "" : ", ") + c;
    std::printf("feet on the ground: %s\n", contacts.c_str());
  }
  for (const std::string& note : report.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
}

// The retargeted clip as the output's kind asks: BVH; or glTF, into a copy of a glTF character, else with the mannequin.
Status write_retargeted(const RetargetFlags& flags, const Bvh& out, const GltfCharacter* character) {
  if (ends_with_bvh(flags.output)) return write_bvh(flags.output, out);
  const std::string name = base_name(flags.input);
  if (character) return write_gltf_onto_character(flags.output, flags.target, *character, out, name.substr(0, name.rfind('.')));
  GltfExportOptions options;
  options.animation_name = name.substr(0, name.rfind('.'));
  Expected<GltfExportReport> written = write_gltf(flags.output, out, options);
  return written ? Status{} : Status{written.error()};
}

int run_retarget(const RetargetFlags& flags) {
  if (!flags.output.empty() && !ends_with_bvh(flags.output) && !is_gltf_path(flags.output)) {
    std::cerr << flags.output << ": error: retarget writes BVH (OUT.bvh) or glTF (OUT.glb, OUT.gltf)\n";
    return kExitUsage;
  }
  if (flags.output.empty() && !flags.print_map) {
    std::cerr << "bvhtok retarget: give -o OUT.bvh, or --print-map to see the joint map\n";
    return kExitUsage;
  }
  if (!outputs_writable({flags.output}, {flags.input, flags.target, flags.map})) return kExitOutputError;
  Bvh source, target;
  GltfCharacter character;
  const bool gltf_target = is_gltf_path(flags.target);
  if (!value_or_report(read_bvh(flags.input), source)) return kExitInputError;
  if (gltf_target) {
    if (!value_or_report(read_gltf_character(flags.target), character)) return kExitInputError;
    for (const std::string& note : character.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
    target = character.rest;
  } else {
    std::vector<std::string> notes;
    if (!value_or_report(read_character_skeleton(flags.target, &notes), target)) return kExitInputError;
    for (const std::string& note : notes) std::fprintf(stderr, "note: %s\n", note.c_str());
  }
  JointMap extra;
  if (!flags.map.empty() && !value_or_report(load_joint_map(flags.map), extra)) return kExitInputError;
  JointMap map;
  if (!value_or_report(match_joints(source.skeleton, target.skeleton, extra, flags.map), map)) return kExitInputError;
  if (flags.print_map) print_map(map, target.skeleton);
  if (flags.output.empty()) return kExitOk;
  RetargetReport report;
  Bvh out;
  if (!value_or_report(retarget(source, target, map, &report, flags.options), out)) return kExitInputError;
  if (!ok_or_report(write_retargeted(flags, out, gltf_target ? &character : nullptr))) return kExitOutputError;
  print_report(flags, out, report, target.skeleton);
  return kExitOk;
}

}  // namespace

void add_retarget_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<RetargetFlags>();
  CLI::App* cmd = app.add_subcommand("retarget", "Play a clip on another skeleton (your character): bones follow the source's bones.");
  cmd->footer(
      "TARGET is the character: a BVH (its first frame is its rest pose; a 0-frame file: the pose of its OFFSETs) or a\n"
      "glTF file (.glb/.gltf: the joints of its largest skin, posed as the file's nodes are, in metres) or an FBX or\n"
      "Collada file (.fbx/.dae, a Mixamo character: the bones of its skinned meshes, in the file's units).\n"
      "OUT is a BVH on the character's skeleton, or a glTF: for a glTF character a copy of it with the clip as its\n"
      "first animation (its mesh and materials kept), for other characters the skeleton with the mannequin (as\n"
      "export). bvhtok writes no FBX: assimp's FBX exporter does not write a file Blender or assimp can read back.\n"
      "Joints are matched by name: the same name, then humanoid roles in the spellings of GENEA/TWH, Trinity, CMU,\n"
      "Mixamo (mixamorig:), BEAT and Unreal skeletons, then the joints between two matched ones along a chain (the\n"
      "spine, twist joints). --map MAP.yaml adds or overrides pairs (map: {target_joint: source_joint}; null leaves a\n"
      "joint unmapped); --print-map prints the map used in that form. Unmapped target joints keep their rest pose.\n"
      "Each mapped bone points along its source bone, whatever the rest poses (T-pose, A-pose, GENEA's); the root\n"
      "moves as the source's hips move from frame 0, scaled by the size of the skeletons. The report gives the angle\n"
      "between retargeted and source bones. Specified in data-spec/retarget.md.\n\n"
      "Examples:\n"
      "  bvhtok retarget generated.bvh --to my_character.bvh -o on_my_character.bvh\n"
      "  bvhtok retarget generated.bvh --to my_avatar.glb -o my_avatar_talking.glb   (open in Blender, Unity, three.js)\n"
      "  bvhtok retarget take.bvh --to cmu_rest.bvh --print-map > map.yaml   (edit, then --map map.yaml)");
  cmd->add_option("input", flags->input, "The clip (BVH)")->required()->check(kInputFile);
  cmd->add_option("--to", flags->target, "The character: a BVH (its first frame, or its OFFSETs, is its rest pose), glTF (.glb, .gltf), FBX or Collada (.fbx, .dae)")
      ->required()
      ->check(kInputFile);
  cmd->add_option("-o,--output", flags->output, "The retargeted clip: .bvh, or .glb/.gltf (onto a glTF character's own file)");
  cmd->add_option("--map", flags->map, "A YAML joint map (target joint: source joint), over the names matched")->check(kInputFile);
  cmd->add_flag("--print-map", flags->print_map, "Print the joint map used (YAML, for --map) to stdout");
  cmd->add_flag("--feet-on-ground", flags->options.feet_on_ground,
                "Move the root up or down each frame so that the lowest foot is as high as the source's (scaled; Y up, "
                "ground at y = 0): against floating or sinking with other leg lengths");
  cmd->callback([&run, flags] { run = [flags] { return run_retarget(*flags); }; });
}

}  // namespace bvhtok::cli
