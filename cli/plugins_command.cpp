// `bvhtok plugins [--plugin PATH]`: the codecs and priors bvhtok can use and where each came from.
#include <cstdio>
#include <cstdlib>

#include "bvhtok/plugins/registry.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

int load_requested_plugins(const std::vector<std::string>& plugins) {
  Registry& registry = Registry::instance();
  if (const char* path = std::getenv("BVHTOK_PLUGIN_PATH"))
    if (!ok_or_report(registry.load_plugin_directories(path))) return kExitInputError;
  for (const std::string& plugin : plugins)
    if (!ok_or_report(registry.load_plugin(plugin))) return kExitInputError;
  return kExitOk;
}

void add_plugins_command(CLI::App& app, Runner& run) {
  auto plugins = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand("plugins", "List the codecs, priors and motion embedders bvhtok knows: built in, or loaded from plugin libraries.");
  cmd->footer("Plugins are shared libraries exporting bvhtok_plugin_interface_version and bvhtok_register_plugin\n"
              "(see plugins/examples/kmeans_codec/README.md). They are loaded from --plugin and from every *.so in\n"
              "the ':'-separated directories of BVHTOK_PLUGIN_PATH. The built-in torch codecs (vqvae, fsq), prior (gpt) and\n"
              "embedder (fgd-conv) "
              "are plugin libraries too, installed beside bvhtok and loaded only by the commands that need a model.\n"
              "Interface version: " +
              std::to_string(kPluginInterfaceVersion) + ".\n\nExample:\n  bvhtok plugins --plugin ./libbvhtok_kmeans_codec.so");
  cmd->add_option("--plugin", *plugins, "A plugin library to load (repeatable)")->check(kInputFile);
  cmd->callback([&run, plugins] {
    run = [plugins] {
      if (!ok_or_report(Registry::instance().load_builtin_plugins())) return static_cast<int>(kExitInputError);
      if (int code = load_requested_plugins(*plugins); code != kExitOk) return code;
      const auto& codecs = Registry::instance().codecs();
      std::printf("interface version %d; %zu codec(s)\n", kPluginInterfaceVersion, codecs.size());
      for (const CodecEntry& c : codecs)
        std::printf("  %-12s %s\n  %-12s from %s\n", c.name.c_str(), c.description.c_str(), "", c.origin.c_str());
      const auto& priors = Registry::instance().priors();
      std::printf("%zu prior(s)\n", priors.size());
      for (const PriorEntry& p : priors)
        std::printf("  %-12s %s\n  %-12s from %s\n", p.name.c_str(), p.description.c_str(), "", p.origin.c_str());
      const auto& embedders = Registry::instance().embedders();
      std::printf("%zu motion embedder(s) (FGD feature extractors)\n", embedders.size());
      for (const EmbedderEntry& e : embedders)
        std::printf("  %-12s %s\n  %-12s from %s\n", e.name.c_str(), e.description.c_str(), "", e.origin.c_str());
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace bvhtok::cli
