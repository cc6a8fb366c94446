// `bvhtok export IN.bvh -o OUT.glb|OUT.gltf [--mesh mannequin|none] [--fps N] [--scale M] [--up y|z]`:
// a clip as glTF 2.0 for engines and viewers (interchange/gltf_export.hpp).
#include <cstdio>
#include <iostream>

#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct ExportFlags {
  std::string input, output, mesh = "mannequin", up = "y";
  double fps = 0, scale = 0;
};

void print_export(const ExportFlags& flags, const GltfExportReport& report) {
  std::printf("%s: %d joint nodes, %d frames (%d rotation and %d translation channels)%s, %zu bytes\n", flags.output.c_str(),
              report.joint_nodes, report.frames, report.rotation_channels, report.translation_channels,
              report.mesh_vertices > 0 ? (", mannequin of " + std::to_string(report.mesh_vertices) + " vertices").c_str() : ", no mesh",
              report.bytes);
  std::printf("units: %.6g m per BVH unit (%s), %s up -> glTF Y up\n", report.units.metres_per_unit, report.units.chosen_from.c_str(),
              report.units.up == UpAxis::Y ? "Y" : "Z");
}

int run_export(const ExportFlags& flags) {
  if (!is_gltf_path(flags.output)) {
    std::cerr << flags.output << ": error: export writes glTF 2.0: name the output .glb (binary) or .gltf (JSON)\n";
    return kExitUsage;
  }
  if (!outputs_writable({flags.output}, {flags.input})) return kExitOutputError;
  Bvh clip;
  if (!value_or_report(read_bvh(flags.input), clip)) return kExitInputError;
  if (flags.fps > 0 && !value_or_report(resample_to_fps(clip, flags.fps), clip)) return kExitInputError;
  GltfExportOptions options;
  options.mesh = flags.mesh == "none" ? ExportMesh::None : ExportMesh::Mannequin;
  options.up = flags.up == "z" ? UpAxis::Z : UpAxis::Y;
  if (flags.scale > 0) options.metres_per_unit = flags.scale;
  const std::string name = base_name(flags.input);
  options.animation_name = name.substr(0, name.rfind('.'));
  GltfExportReport report;
  if (!value_or_report(write_gltf(flags.output, clip, options), report)) return kExitOutputError;
  print_export(flags, report);
  return kExitOk;
}

}  // namespace

void add_export_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<ExportFlags>();
  CLI::App* cmd = app.add_subcommand("export", "Write a clip as glTF 2.0 (.glb/.gltf) for Blender, Unity, Unreal, three.js.");
  cmd->footer(
      "The skeleton becomes a glTF skin (one node per joint and End Site, BVH names kept, inverse bind matrices of the\n"
      "frame-0 translations with no rotation), the motion one animation (a rotation channel per joint; translation\n"
      "channels on the root and on joints whose position channels move; LINEAR keys at the clip's frame times). With\n"
      "--mesh mannequin (the default) a simple body is skinned to it: capsules, a head, palms. glTF is metres, Y up and\n"
      "right-handed: BVH units are guessed from the rest height (cm for GENEA's 170 units; --scale sets metres per\n"
      "unit), and a Z-up file (--up z) is turned to Y up. Specified in data-spec/gltf.md.\n\n"
      "Open it: Blender (File > Import > glTF 2.0, then play the timeline), Unity (a glTF importer such as glTFast),\n"
      "Unreal (File > Import), three.js (GLTFLoader and an AnimationMixer), or https://gltf-viewer.donmccurdy.com.\n\n"
      "Examples:\n"
      "  bvhtok export generated.bvh -o generated.glb\n"
      "  bvhtok export take.bvh -o take.gltf --fps 30 --mesh none\n"
      "  bvhtok export zup_take.bvh -o take.glb --up z --scale 0.001   (millimetres, Z up)");
  cmd->add_option("input", flags->input, "The clip (BVH)")->required()->check(kInputFile);
  cmd->add_option("-o,--output", flags->output, "The glTF file: .glb (binary, one file) or .gltf (JSON, buffer embedded)")->required();
  cmd->add_option("--mesh", flags->mesh, "The body skinned to the skeleton: mannequin (default) or none (the skeleton alone)")
      ->check(CLI::IsMember({"mannequin", "none"}));
  cmd->add_option("--fps", flags->fps, "Resample to this frame rate first (default: keep the clip's)")->check(kFrameRate);
  cmd->add_option("--scale", flags->scale, "Metres per BVH unit (default: guessed from the rest height; 0.01 for centimetres)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--up", flags->up, "The BVH file's up axis: y (default; GENEA, CMU, Mixamo) or z")->check(CLI::IsMember({"y", "z"}));
  cmd->callback([&run, flags] { run = [flags] { return run_export(*flags); }; });
}

}  // namespace bvhtok::cli
