// Helpers for plugin configs in YAML: sections of known keys, each read into one field of a config
// struct, with errors that name the config, the key and its line and column; and numbers written
// back in their shortest exact form. Used by the built-in codecs and priors.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <type_traits>
#include <map>
#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace base {
namespace config {

/// An error at `mark` (1-based line and column in the message) in the config called `config_name`.
Error error_at(const std::string& config_name, const YAML::Mark& mark, const std::string& message);

/// Reads one key's value into a field; throws YAML::Exception on a wrong type.
using FieldReader = std::function<void(const YAML::Node&)>;

/// Thrown by into() for a floating-point value that is not finite.
struct NotFinite : YAML::Exception {
  using YAML::Exception::Exception;
};

/// A reader storing the node as a T into `field` (which must outlive the reader). A floating-point
/// field refuses .nan and .inf (a learning rate of .inf would train to NaN).
template <class T>
FieldReader into(T& field) {
  return [&field](const YAML::Node& n) {
    const T value = n.as<T>();
    if constexpr (std::is_floating_point_v<T>)
      if (!std::isfinite(value)) throw NotFinite(n.Mark(), "must be a finite number, got " + n.Scalar());
    field = value;
  };
}

/// Reads the mapping `node` (absent: nothing) key by key through `fields`; an unknown key or a
/// value of the wrong type is an error naming `section.key` and its position.
Status read_section(const std::string& config_name, const YAML::Node& node, const std::string& section,
                    const std::map<std::string, FieldReader>& fields);

/// Reads a whole config: a mapping of sections (top-level keys), each read by read_section.
/// `yaml` empty or null: nothing is read. YAML syntax errors name their line.
Status read_sections(const std::string& config_name, const std::string& yaml,
                     const std::map<std::string, std::map<std::string, FieldReader>>& sections);

/// An error in `config_name` saying `what` unless `ok`.
Status check(const std::string& config_name, bool ok, const std::string& what);

/// The shortest decimal that reads back as the same double (2e-4, not 0.00020000000000000001).
std::string number(double value);

}  // namespace config
}  // namespace base
}  // namespace bvhtok
