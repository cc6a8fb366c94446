#include "bvhtok/plugins/registry.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#ifndef BVHTOK_PLUGIN_DIR_FROM_BINDIR
#define BVHTOK_PLUGIN_DIR_FROM_BINDIR "../lib/bvhtok/plugins"
#endif

namespace bvhtok {

namespace {
std::vector<std::string> default_builtin_directories() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path dir = exe.parent_path();
  return {(dir / "plugins").string(), (dir / BVHTOK_PLUGIN_DIR_FROM_BINDIR).lexically_normal().string()};
}
}  // namespace

Registry::Registry() : builtin_directories_(default_builtin_directories()) {}

Registry& Registry::instance() {
  static Registry registry;
  return registry;
}

void Registry::add_codec(CodecEntry entry) {
  entry.origin = loading_.empty() ? "built-in" : loading_;
  codecs_.push_back(std::move(entry));
}

void Registry::add_prior(PriorEntry entry) {
  entry.origin = loading_.empty() ? "built-in" : loading_;
  priors_.push_back(std::move(entry));
}

const PriorEntry* Registry::registered_prior(const std::string& name) const {
  for (const PriorEntry& p : priors_)
    if (p.name == name) return &p;
  return nullptr;
}

const PriorEntry* Registry::find_prior(const std::string& name) {
  if (const PriorEntry* p = registered_prior(name)) return p;
  if (builtin_loaded_) return nullptr;
  (void)load_builtin_plugins();
  return registered_prior(name);
}

const CodecEntry* Registry::registered_codec(const std::string& name) const {
  for (const CodecEntry& c : codecs_)
    if (c.name == name) return &c;
  return nullptr;
}

const CodecEntry* Registry::find_codec(const std::string& name) {
  if (const CodecEntry* c = registered_codec(name)) return c;
  if (builtin_loaded_) return nullptr;
  (void)load_builtin_plugins();
  return registered_codec(name);
}

void Registry::set_builtin_plugin_directories(std::vector<std::string> directories) {
  builtin_directories_ = std::move(directories);
  builtin_loaded_ = false;
}

Status Registry::load_builtin_plugins() {
  if (builtin_loaded_) return builtin_status_;
  builtin_loaded_ = true;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 0);  // before libgomp is loaded: it reads this once
  std::string list;
  std::error_code ec;
  for (const std::string& dir : builtin_directories_)
    if (std::filesystem::is_directory(dir, ec)) list += (list.empty() ? "" : ":") + dir;
  const std::size_t codecs_before = codecs_.size(), priors_before = priors_.size();
  builtin_status_ = load_plugin_directories(list);
  for (std::size_t i = codecs_before; i < codecs_.size(); ++i) codecs_[i].origin = "built-in: " + codecs_[i].origin;
  for (std::size_t i = priors_before; i < priors_.size(); ++i) priors_[i].origin = "built-in: " + priors_[i].origin;
  return builtin_status_;
}

Status Registry::load_plugin(const std::string& path) {
  void* library = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) return Error{path, 0, 0, std::string("cannot load plugin: ") + ::dlerror()};
  using VersionFn = int (*)();
  using RegisterFn = void (*)(PluginRegistrar*);
  auto version = reinterpret_cast<VersionFn>(::dlsym(library, "bvhtok_plugin_interface_version"));
  auto register_plugin = reinterpret_cast<RegisterFn>(::dlsym(library, "bvhtok_register_plugin"));
  if (!version || !register_plugin) {
    ::dlclose(library);
    return Error{path, 0, 0, "not a bvhtok plugin: it exports no bvhtok_plugin_interface_version / "
                             "bvhtok_register_plugin (see BVHTOK_PLUGIN in bvhtok/plugins/registry.hpp)"};
  }
  if (const int v = version(); v != kPluginInterfaceVersion) {
    ::dlclose(library);
    return Error{path, 0, 0, "plugin built for interface version " + std::to_string(v) + "; this bvhtok has version " +
                                 std::to_string(kPluginInterfaceVersion) + ": rebuild it against this bvhtok"};
  }
  // Register into a scratch list first, so a name clash leaves the registry unchanged.
  Registry scratch;
  scratch.loading_ = path;
  register_plugin(&scratch);
  for (const CodecEntry& c : scratch.codecs_)
    if (const CodecEntry* existing = registered_codec(c.name)) {
      ::dlclose(library);
      return Error{path, 0, 0, "plugin registers codec '" + c.name + "', which " + existing->origin + " already provides"};
    }
  for (const PriorEntry& p : scratch.priors_)
    if (const PriorEntry* existing = registered_prior(p.name)) {
      ::dlclose(library);
      return Error{path, 0, 0, "plugin registers prior '" + p.name + "', which " + existing->origin + " already provides"};
    }
  for (CodecEntry& c : scratch.codecs_) codecs_.push_back(std::move(c));
  for (PriorEntry& p : scratch.priors_) priors_.push_back(std::move(p));
  return {};  // the library stays loaded for the life of the process: its code backs the entries
}

Status Registry::load_plugin_directories(const std::string& path_list) {
  std::size_t start = 0;
  while (start <= path_list.size()) {
    const std::size_t colon = std::min(path_list.find(':', start), path_list.size());
    const std::string dir = path_list.substr(start, colon - start);
    start = colon + 1;
    std::error_code ec;
    if (dir.empty() || !std::filesystem::is_directory(dir, ec)) continue;
    std::vector<std::string> libraries;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec))
      if (e.is_regular_file() && e.path().extension() == ".so") libraries.push_back(e.path().string());
    std::sort(libraries.begin(), libraries.end());
    for (const std::string& library : libraries)
      if (Status s = load_plugin(library); !s) return s;
  }
  return {};
}

}  // namespace bvhtok
