// `bvhtok subsets [NAME|FILE]`: the joint subset presets, or the joints of one subset.
#include <iostream>

#include "bvhtok/skeleton/joint_subset.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

void add_subsets_command(CLI::App& app, Runner& run) {
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("subsets", "List the joint subset presets, or the joints of one preset or YAML file.");
  cmd->footer("A YAML subset file looks like:\n  name: arms\n  joints: [b_spine3, b_r_shoulder, b_r_arm, b_r_forearm]\n"
              "See data-spec/joint-subsets.md.\n\nExamples:\n  bvhtok subsets\n  bvhtok subsets twh-upper");
  cmd->add_option("subset", *name, "A preset name or a YAML file");
  cmd->callback([&run, name] {
    run = [name] {
      if (name->empty()) {
        for (const std::string& preset : joint_subset_preset_names())
          std::cout << preset << " (" << joint_subset_preset(preset)->joints.size() << " joints)\n";
        return static_cast<int>(kExitOk);
      }
      Expected<JointSubset> subset = resolve_joint_subset(*name);
      if (!subset) {
        std::cerr << subset.error().to_string() << '\n';
        return static_cast<int>(kExitInputError);
      }
      for (const std::string& joint : subset->joints) std::cout << joint << '\n';
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace bvhtok::cli
