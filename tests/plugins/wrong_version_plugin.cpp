// A plugin that claims another interface version: the registry must refuse it.
#include "bvhtok/plugins/registry.hpp"

extern "C" __attribute__((visibility("default"))) int bvhtok_plugin_interface_version() {
  return bvhtok::kPluginInterfaceVersion + 98;
}
extern "C" __attribute__((visibility("default"))) void bvhtok_register_plugin(bvhtok::PluginRegistrar*) {}
