// What the codec and prior training drivers (codec_model.cpp, prior_model.cpp) share: storing a plugin's
// state in its file, the checks before resuming a checkpoint, and the run itself with its checkpoints.
// Private to pipeline/. `Plugin` is Codec or Prior; `File` is ModelFile or PriorFile (fields state,
// trained_steps, training_state).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/precision.hpp"
#include "bvhtok/pipeline/train_request.hpp"

namespace bvhtok {
inline namespace pipeline {

/// Puts `plugin`'s state (and, with `with_training_state`, its training state) into `file`; `steps` is
/// the count of steps done, for plugins that do not count them (trained_steps() == 0).
template <class Plugin, class File>
Status store_state(const Plugin& plugin, File& file, bool with_training_state, long steps) {
  std::ostringstream state;
  if (Status s = plugin.save(state); !s) return s;
  file.state = state.str();
  file.trained_steps = plugin.trained_steps() > 0 ? plugin.trained_steps() : steps;
  file.training_state.clear();
  if (!with_training_state) return {};
  std::ostringstream training;
  if (Status s = plugin.save_training_state(training); !s) return s;
  file.training_state = training.str();
  return {};
}

/// "PATH: cannot resume: why".
inline Error cannot_resume(const std::string& path, const std::string& why) { return file_error(path, "cannot resume: " + why); }

/// The first line where the resolved configs `given` and `stored` differ, as "`given line` where the
/// checkpoint has `stored line`" (a line missing on one side reads "nothing").
std::string first_config_difference(const std::string& given, const std::string& stored);

/// A config resolved as a resumed run will use it: `fresh` is the plugin created from it for the
/// checkpoint's shape, `precision` the --precision the run will compute in; its config_yaml() writes
/// every value out, as a checkpoint's does. A config the plugin refuses is its error, as for a new run
/// (the CLI names the config file and line).
template <class Plugin>
Expected<std::string> resolved_config(Expected<std::unique_ptr<Plugin>> fresh, const std::optional<Precision>& precision,
                                      const TrainRequest& request) {
  if (!fresh) return fresh.error();
  if (precision)
    if (Status s = (*fresh)->set_precision(*precision); !s) return cannot_resume(request.resume, s.error().message);
  return (*fresh)->config_yaml();
}

/// Why `checkpoint` (read from request.resume, of a plugin whose config is `checkpoint_config`) cannot be
/// resumed as `request` asks, whatever its kind: no training state (`finished` names what it is then),
/// or a given config other than the checkpoint's. Both configs are compared resolved by `resolve`
/// (YAML -> Expected<std::string>, resolved_config with --precision applied to both, as the run will
/// apply it), so the YAML a run was started with is accepted again, written any way. The stored config
/// is resolved too, not taken as written: a checkpoint of an older bvhtok lacks keys added since.
template <class File, class Resolve>
Status check_resumable(const File& checkpoint, const std::string& checkpoint_config, const TrainRequest& request,
                       const std::string& finished, const Resolve& resolve) {
  if (checkpoint.training_state.empty())
    return cannot_resume(request.resume, "it holds no training state (" + finished + ", not a checkpoint)");
  if (request.config_yaml.empty()) return {};
  const Expected<std::string> given = resolve(request.config_yaml), stored = resolve(checkpoint_config);
  if (!given) return given.error();
  if (!stored) return cannot_resume(request.resume, "its own config: " + stored.error().message);
  if (*given != *stored)
    return cannot_resume(request.resume, "the given config differs from the checkpoint's: " +
                                             first_config_difference(*given, *stored) + " (give the run's own config or none)");
  return {};
}

/// Gives `plugin` (loaded from the checkpoint) the checkpoint's training state.
template <class Plugin, class File>
Status restore_training_state(Plugin& plugin, const File& checkpoint, const TrainRequest& request) {
  std::istringstream training(checkpoint.training_state);
  if (Status s = plugin.load_training_state(training); !s) return cannot_resume(request.resume, s.error().message);
  return {};
}

/// Trains `plugin` on `data` as `request` says: rank 0 writes `file` with the state and training
/// state to request.checkpoint every checkpoint_every steps and at the end (so a finished run can be
/// extended; plugins that cannot save a training state train without checkpoints); returns `file`
/// with the final state.
template <class Plugin, class File, class Data, class Progress>
Expected<File> train_into_file(const TrainRequest& request, Plugin& plugin, File file, const Data& data,
                               const std::function<void(const Progress&)>& progress,
                               Status (*write)(const std::string&, const File&)) {
  TrainOptions options = request.options;
  const int rank = options.distributed.rank;
  std::ostringstream probe;
  if (!request.checkpoint.empty() && options.checkpoint_every > 0 && plugin.save_training_state(probe).ok())
    options.checkpoint = [&](long step) -> Status {
      if (rank != 0) return {};  // the ranks hold the same weights: rank 0 writes them
      File checkpoint = file;
      if (Status s = store_state(plugin, checkpoint, true, step); !s) return s;
      return write(request.checkpoint, checkpoint);
    };
  else
    options.checkpoint_every = 0;
  if (Status s = plugin.train(data, options, progress); !s) return s.error();
  if (options.checkpoint)  // the last checkpoint is the finished run, so a resumed run can extend it
    if (Status s = options.checkpoint(options.steps); !s) return s.error();
  if (Status s = store_state(plugin, file, false, options.steps); !s) return s.error();
  return file;
}

}  // namespace pipeline
}  // namespace bvhtok
