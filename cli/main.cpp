// bvhtok: co-speech gesture motion toolkit. See `bvhtok --help` and README.md.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>

#include "bvhtok/base/notice.hpp"
#include "bvhtok/base/temporary_files.hpp"

#include "commands.hpp"
#include "launch.hpp"

namespace {
// libgomp (pulled in by libsoxr, and used by libtorch) reads OMP_WAIT_POLICY once, when it is
// loaded, which is before main. Its default spin-waiting made torch training 75x slower on a busy
// 2-core machine, so bvhtok re-executes itself once with OMP_WAIT_POLICY=PASSIVE unless the user
// chose a policy.
void ensure_passive_openmp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY")) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then run as we are
}

// Every floating-point flag of every command refuses NaN and infinities ("nan", "inf", "1e999").
void refuse_non_finite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (end != text.c_str() && !std::isfinite(value)) return "must be a finite number, got '" + text + "'";
        return {};
      },
      "", "finite");
  for (CLI::Option* option : app.get_options())
    if (option->get_type_name().find("FLOAT") != std::string::npos) option->check(finite);
  for (CLI::App* sub : app.get_subcommands({})) refuse_non_finite_numbers(*sub);
}

// Runs the parsed command; anything it did not expect becomes one error line and exit 1.
int run_command(const bvhtok::cli::Runner& run) {
  try {
    return run ? run() : bvhtok::cli::kExitUsage;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory (an input or a flag asks for more than this machine has)\n";
  } catch (const std::exception& e) {
    std::cerr << "error: unexpected failure: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "error: unexpected failure of an unknown kind\n";
  }
  return bvhtok::cli::kExitInputError;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace bvhtok::cli;
  ensure_passive_openmp(argv);
  set_command_line(argc, argv);
  bvhtok::remove_temporaries_on_signal();
  bvhtok::guard_inputs();  // no command ever replaces one of its inputs (data-spec/outputs.md)
  bvhtok::set_notice_handler([](const std::string& text) { std::cerr << "note: " << text << '\n'; });
  CLI::App app{
      "bvhtok: clean speech-and-motion capture, turn it into features and tokens, train the two models of the\n"
      "DeepMotion GENEA 2022 entry (a VQ-VAE tokenizer and a GPT prior), and get gestures for speech back as BVH.\n\n"
      "Examples:\n"
      "  bvhtok info take.bvh\n"
      "  bvhtok convert take.bvh -o take_upper.bvh --fps 20 --joints twh-upper --features take_upper.npy\n"
      "  bvhtok convert takes/ -o cleaned/ --fps 20 --joints twh-full --features features/\n"
      "  bvhtok dataset build genea2022/ -o datasets/upper --joints twh-upper\n"
      "  bvhtok codec train --dataset datasets/upper --codec vqvae -o upper.model\n"
      "  bvhtok prior train --dataset datasets/upper --codec upper.model -o upper.prior\n"
      "  bvhtok generate --codec upper.model --prior upper.prior --audio talk.wav --transcript talk.tsv -o talk.bvh\n"
      "  bvhtok render take.bvh -o take.png\n"
      "  bvhtok view talk.bvh -o talk.html\n"
      "  bvhtok eval take.bvh --audio take.wav --json eval.json --plot eval.png\n\n"
      "Exit codes: 0 success, 1 invalid or missing input (the message names file:line),\n"
      "            2 bad command line, 3 an output could not be written or was refused (it names an input,\n"
      "            or a folder that is not ours to replace), 130/143 interrupted by SIGINT/SIGTERM\n"
      "            (temporaries removed, outputs untouched).",
      "bvhtok"};
  app.require_subcommand(1);
  // Command-line errors read like every other error (subcommands inherit this).
  app.failure_message([](const CLI::App* command, const CLI::Error& e) {
    if (input_was_refused()) return "error: " + std::string(e.what()) + "\n";
    return "error: " + std::string(e.what()) + "\nRun `" + command->get_name() + " --help` for the options.\n";
  });
  app.set_version_flag("--version", "bvhtok 0.1.0");
  Runner run;
  add_info_command(app, run);
  add_convert_command(app, run);
  add_features_command(app, run);
  add_subsets_command(app, run);
  add_retarget_command(app, run);
  add_export_command(app, run);
  add_video_command(app, run);
  add_clean_command(app, run);
  add_dataset_command(app, run);
  add_plugins_command(app, run);
  add_codec_commands(app, run);
  add_prior_commands(app, run);
  add_generate_command(app, run);
  add_render_command(app, run);
  add_view_command(app, run);
  add_eval_command(app, run);
  refuse_non_finite_numbers(app);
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
    return input_was_refused() ? kExitInputError : kExitUsage;
  }
  return run_command(run);
}
