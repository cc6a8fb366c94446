#include "bvhtok/plugins/distributed.hpp"

#include <cstdlib>
#include <limits>

namespace bvhtok {
inline namespace plugins {

namespace {
// The integer in environment variable `name`, or `fallback` when it is unset or empty.
Expected<long> integer_variable(const char* name, long fallback) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (*end != '\0') return general_error(std::string("environment variable ") + name + "='" + text + "' is not an integer");
  return value;
}
}  // namespace

Expected<DistributedOptions> distributed_options_from_environment() {
  DistributedOptions o;
  Expected<long> world = integer_variable("WORLD_SIZE", 1), rank = integer_variable("RANK", 0), port = integer_variable("MASTER_PORT", 29500);
  for (const auto* v : {&world, &rank, &port})
    if (!*v) return v->error();
  Expected<long> local = integer_variable("LOCAL_RANK", *rank);
  if (!local) return local.error();
  if (*world < 1 || *world > 4096) return general_error("WORLD_SIZE=" + std::to_string(*world) + " must be in 1 .. 4096");
  if (*rank < 0 || *rank >= *world)
    return general_error("RANK=" + std::to_string(*rank) + " must be in 0 .. WORLD_SIZE - 1 = " + std::to_string(*world - 1));
  if (*port < 1 || *port > 65535) return general_error("MASTER_PORT=" + std::to_string(*port) + " must be in 1 .. 65535");
  o.world_size = static_cast<int>(*world);
  o.rank = static_cast<int>(*rank);
  o.local_rank = static_cast<int>(*local);
  o.master_port = static_cast<int>(*port);
  if (const char* address = std::getenv("MASTER_ADDR"); address && *address) o.master_address = address;
  return o;
}

}  // namespace plugins
}  // namespace bvhtok
