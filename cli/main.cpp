// bvhtok: co-speech gesture motion toolkit. See `bvhtok --help` and README.md.
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace bvhtok::cli;
  CLI::App app{
      "bvhtok: clean speech-and-motion capture, turn it into features and tokens, and write BVH back.\n\n"
      "Examples:\n"
      "  bvhtok info take.bvh\n"
      "  bvhtok convert take.bvh -o take_upper.bvh --fps 20 --joints twh-upper --features take_upper.npy\n"
      "  bvhtok convert takes/ -o cleaned/ --fps 20 --joints twh-full --features features/\n"
      "  bvhtok dataset build genea2022/ -o datasets/upper --joints twh-upper\n\n"
      "Exit codes: 0 success, 1 invalid or missing input (the message names file:line),\n"
      "            2 bad command line, 3 an output could not be written.",
      "bvhtok"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "bvhtok 0.1.0");
  Runner run;
  add_info_command(app, run);
  add_convert_command(app, run);
  add_features_command(app, run);
  add_subsets_command(app, run);
  add_clean_command(app, run);
  add_dataset_command(app, run);
  add_plugins_command(app, run);
  add_codec_commands(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  return run ? run() : kExitUsage;
}
