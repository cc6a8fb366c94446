#include "bvhtok/plugins/registry.hpp"

#include "library_file.hpp"

#include <dlfcn.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdlib>
#include <filesystem>

#ifndef BVHTOK_PLUGIN_DIR_FROM_BINDIR
#define BVHTOK_PLUGIN_DIR_FROM_BINDIR "../lib/bvhtok/plugins"
#endif

namespace bvhtok {
inline namespace plugins {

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

namespace {
template <class Entry>
const Entry* named(const std::vector<Entry>& entries, const std::string& name) {
  for (const Entry& e : entries)
    if (e.name == name) return &e;
  return nullptr;
}

// An error naming `kind` and the plugin at `path` when an entry of `scratch` takes a registered name.
template <class Entry>
Status check_new_names(const std::vector<Entry>& scratch, const std::vector<Entry>& existing, const char* kind,
                       const std::string& path) {
  for (const Entry& e : scratch)
    if (const Entry* taken = named(existing, e.name))
      return file_error(path, std::string("plugin registers ") + kind + " '" + e.name + "', which " + taken->origin +
                                   " already provides");
  return {};
}

template <class Entry>
void append(std::vector<Entry>& from, std::vector<Entry>& into) {
  for (Entry& e : from) into.push_back(std::move(e));
}

template <class Entry>
void mark_builtin(std::vector<Entry>& entries, std::size_t from) {
  for (std::size_t i = from; i < entries.size(); ++i) entries[i].origin = "built-in: " + entries[i].origin;
}
}  // namespace

void Registry::add_codec(CodecEntry entry) {
  entry.origin = loading_.empty() ? "built-in" : loading_;
  codecs_.push_back(std::move(entry));
}

void Registry::add_prior(PriorEntry entry) {
  entry.origin = loading_.empty() ? "built-in" : loading_;
  priors_.push_back(std::move(entry));
}

void Registry::add_embedder(EmbedderEntry entry) {
  entry.origin = loading_.empty() ? "built-in" : loading_;
  embedders_.push_back(std::move(entry));
}

template <class Entry>
const Entry* Registry::find_loading_builtins(const std::vector<Entry>& entries, const std::string& name) {
  if (const Entry* e = named(entries, name)) return e;
  if (builtin_loaded_) return nullptr;
  (void)load_builtin_plugins();
  return named(entries, name);
}

const CodecEntry* Registry::find_codec(const std::string& name) { return find_loading_builtins(codecs_, name); }
Expected<std::unique_ptr<Codec>> Registry::create_codec(const std::string& name, const std::string& config_yaml, CodecShape shape) {
  const CodecEntry* entry = find_codec(name);
  if (!entry) {
    std::string known;
    for (const CodecEntry& c : codecs_) known += (known.empty() ? "" : ", ") + c.name;
    const Status builtin = load_builtin_plugins();
    return general_error("no codec named '" + name + "' is registered (known: " + (known.empty() ? "none" : known) +
                         "); load the plugin library that provides it (by path, or from a folder on BVHTOK_PLUGIN_PATH)" +
                         (builtin ? "" : " (the built-in plugins failed to load: " + builtin.error().to_string() + ")"));
  }
  shape.create_codec = [this](const std::string& inner, const std::string& yaml, const CodecShape& inner_shape) {
    return create_codec(inner, yaml, inner_shape);
  };
  return entry->create(config_yaml, shape);
}

const PriorEntry* Registry::find_prior(const std::string& name) { return find_loading_builtins(priors_, name); }
const EmbedderEntry* Registry::find_embedder(const std::string& name) { return find_loading_builtins(embedders_, name); }

void Registry::set_builtin_plugin_directories(std::vector<std::string> directories) {
  builtin_directories_ = std::move(directories);
  builtin_loaded_ = false;
}

Status Registry::load_builtin_plugins() {
  if (builtin_loaded_) return builtin_status_;
  builtin_loaded_ = true;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 0);  // before libgomp is loaded: it reads this once
  // OpenBLAS (libtorch's BLAS) reads this when it is loaded, with the plugins: its idle threads then
  // sleep after 2^(4+4) cycles instead of spinning on sched_yield for about a second, taking a core
  // from oneDNN's threads (tokenize was 15-20 % slower for it on 2 cores).
  ::setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);
  std::string list;
  std::error_code ec;
  for (const std::string& dir : builtin_directories_)
    if (std::filesystem::is_directory(dir, ec)) list += (list.empty() ? "" : ":") + dir;
  const std::size_t codecs = codecs_.size(), priors = priors_.size(), embedders = embedders_.size();
  builtin_status_ = load_plugin_directories(list);
  mark_builtin(codecs_, codecs);
  mark_builtin(priors_, priors);
  mark_builtin(embedders_, embedders);
  return builtin_status_;
}

Status Registry::load_plugin(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return file_error(path, std::string("cannot load plugin: ") + std::strerror(errno));
  const std::pair<unsigned long, unsigned long> file_id{info.st_dev, info.st_ino};
  if (std::find(loaded_files_.begin(), loaded_files_.end(), file_id) != loaded_files_.end()) return {};  // loaded already
  if (Status s = detail::check_library_file(path); !s) return s;
  // A bare name is a file here, not a library for the loader to look up in its search path.
  const std::string file = path.find('/') == std::string::npos ? "./" + path : path;
  void* library = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) return file_error(path, std::string("cannot load plugin: ") + ::dlerror());
  using VersionFn = int (*)();
  using RegisterFn = void (*)(PluginRegistrar*);
  auto version = reinterpret_cast<VersionFn>(::dlsym(library, "bvhtok_plugin_interface_version"));
  auto register_plugin = reinterpret_cast<RegisterFn>(::dlsym(library, "bvhtok_register_plugin"));
  if (!version || !register_plugin) {
    ::dlclose(library);
    return file_error(path, "not a bvhtok plugin: it exports no bvhtok_plugin_interface_version / "
                             "bvhtok_register_plugin (see BVHTOK_PLUGIN in bvhtok/plugins/registry.hpp)");
  }
  if (const int v = version(); v != kPluginInterfaceVersion) {
    ::dlclose(library);
    return file_error(path, "plugin built for interface version " + std::to_string(v) + "; this bvhtok has version " +
                                 std::to_string(kPluginInterfaceVersion) + ": rebuild it against this bvhtok");
  }
  // Register into a scratch list first, so a name clash leaves the registry unchanged.
  Registry scratch;
  scratch.loading_ = path;
  register_plugin(&scratch);
  for (const Status& s : {check_new_names(scratch.codecs_, codecs_, "codec", path),
                          check_new_names(scratch.priors_, priors_, "prior", path),
                          check_new_names(scratch.embedders_, embedders_, "embedder", path)})
    if (!s) {
      // The entries' code lives in the library: drop them before it is unloaded.
      scratch.codecs_.clear();
      scratch.priors_.clear();
      scratch.embedders_.clear();
      ::dlclose(library);
      return s;
    }
  loaded_files_.push_back(file_id);
  append(scratch.codecs_, codecs_);
  append(scratch.priors_, priors_);
  append(scratch.embedders_, embedders_);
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

}  // namespace plugins
}  // namespace bvhtok
