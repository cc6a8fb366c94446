// The registry of codecs, priors and motion embedders by name: built-in ones register at start-up, external
// ones are shared libraries loaded at run time.
//
// A plugin library exports two C functions (use BVHTOK_PLUGIN below):
//   int  bvhtok_plugin_interface_version(void);          // returns kPluginInterfaceVersion
//   void bvhtok_register_plugin(bvhtok::PluginRegistrar*); // registers its codecs, priors, embedders
// It must be built with the same compiler family and C++ standard library as bvhtok (the interface
// passes C++ objects), against the installed package: find_package(bvhtok), bvhtok::plugins.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/plugins/embedder.hpp"
#include "bvhtok/plugins/prior.hpp"

namespace bvhtok {
inline namespace plugins {

/// What a plugin registers.
struct CodecEntry {
  std::string name;         ///< unique; how --codec NAME finds it
  std::string description;  ///< one line for `bvhtok plugins`
  CodecFactory create;
  std::string origin;       ///< "built-in" (or "built-in: PATH") or the library's path (filled in by the registry)
};

/// What a plugin registers for a prior.
struct PriorEntry {
  std::string name;         ///< unique among priors; how a prior file names its prior
  std::string description;  ///< one line for `bvhtok plugins`
  PriorFactory create;
  std::string origin;       ///< filled in by the registry, as for codecs
};

/// What a plugin registers for a motion embedder (the feature extractor of the FGD).
struct EmbedderEntry {
  std::string name;         ///< unique among embedders; how an FGD model file names its embedder
  std::string description;  ///< one line for `bvhtok plugins`
  EmbedderFactory create;
  std::string origin;       ///< filled in by the registry, as for codecs
};

/// The registration handle a plugin's bvhtok_register_plugin receives.
class PluginRegistrar {
 public:
  virtual ~PluginRegistrar() = default;
  virtual void add_codec(CodecEntry entry) = 0;
  virtual void add_prior(PriorEntry entry) = 0;
  virtual void add_embedder(EmbedderEntry entry) = 0;
};

class Registry : public PluginRegistrar {
 public:
  /// The process-wide registry, with the built-in codecs already registered.
  static Registry& instance();

  void add_codec(CodecEntry entry) override;
  void add_prior(PriorEntry entry) override;
  void add_embedder(EmbedderEntry entry) override;
  const std::vector<CodecEntry>& codecs() const { return codecs_; }
  const std::vector<PriorEntry>& priors() const { return priors_; }
  const std::vector<EmbedderEntry>& embedders() const { return embedders_; }
  /// The codec registered under `name`, or nullptr. A name not registered yet makes the registry
  /// load the built-in plugin libraries first (load_builtin_plugins), so torch-based codecs are
  /// loaded only by the commands that use them.
  const CodecEntry* find_codec(const std::string& name);
  /// The codec `name` created for `shape` from `config_yaml`, with shape.create_codec set to this
  /// registry's (so a codec made of codecs finds them). Errors: no such codec (naming the registered
  /// ones), and the codec's own.
  Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, CodecShape shape);
  /// The prior registered under `name`, or nullptr; loads the built-in plugins as find_codec does.
  const PriorEntry* find_prior(const std::string& name);
  /// The embedder registered under `name`, or nullptr; loads the built-in plugins as find_codec does.
  const EmbedderEntry* find_embedder(const std::string& name);

  /// The directories searched for built-in plugin libraries (the torch codecs and priors):
  /// by default `<dir of the executable>/plugins` (the build tree) and
  /// `<dir of the executable>/<relative path to libdir>/bvhtok/plugins` (the installed layout).
  void set_builtin_plugin_directories(std::vector<std::string> directories);
  /// Loads the built-in plugin libraries once (later calls return the first result). Sets
  /// OMP_WAIT_POLICY=PASSIVE and OPENBLAS_THREAD_TIMEOUT=4 unless the environment already sets
  /// them: OpenMP spin-waiting makes torch training many times slower on a busy machine, and
  /// OpenBLAS's spinning idle threads slow oneDNN's convolutions.
  Status load_builtin_plugins();

  /// dlopen()s `path` and registers what it exports. Errors name the path: not loadable (dlerror),
  /// no bvhtok entry points, another interface version ("built for interface version 2; this
  /// bvhtok has version 1"), or a codec, prior or embedder name that is already registered.
  /// The same library file under a second path (a link, a second folder of BVHTOK_PLUGIN_PATH) is
  /// loaded once; a damaged or truncated library is refused before it is mapped.
  Status load_plugin(const std::string& path);
  /// Loads every *.so in each directory of `path_list` (':'-separated, like BVHTOK_PLUGIN_PATH).
  Status load_plugin_directories(const std::string& path_list);

 private:
  Registry();
  template <class Entry>
  const Entry* find_loading_builtins(const std::vector<Entry>& entries, const std::string& name);
  std::vector<CodecEntry> codecs_;
  std::vector<PriorEntry> priors_;
  std::vector<EmbedderEntry> embedders_;
  std::string loading_;  // origin of the entries being registered
  std::vector<std::pair<unsigned long, unsigned long>> loaded_files_;  // device and inode of each library loaded
  std::vector<std::string> builtin_directories_;
  bool builtin_loaded_ = false;
  Status builtin_status_;
};

}  // namespace plugins
}  // namespace bvhtok

/// Defines a plugin's two entry points; the body registers its codecs, priors and embedders through `registrar`.
///   BVHTOK_PLUGIN(registrar) { registrar->add_codec({"mycodec", "what it does", &create_my_codec, ""}); }
#define BVHTOK_PLUGIN(registrar)                                                                     \
  extern "C" __attribute__((visibility("default"))) int bvhtok_plugin_interface_version() {        \
    return ::bvhtok::kPluginInterfaceVersion;                                                       \
  }                                                                                                 \
  extern "C" __attribute__((visibility("default"))) void bvhtok_register_plugin(::bvhtok::PluginRegistrar* registrar)
