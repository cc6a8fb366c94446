#include "bvhtok/base/yaml_config.hpp"

#include <cstdlib>
#include <sstream>

namespace bvhtok {
inline namespace base {
namespace config {

Error error_at(const std::string& config_name, const YAML::Mark& mark, const std::string& message) {
  return Error{config_name, mark.line >= 0 ? mark.line + 1 : 0, mark.column >= 0 ? mark.column + 1 : 0, message};
}

Status read_section(const std::string& config_name, const YAML::Node& node, const std::string& section,
                    const std::map<std::string, FieldReader>& fields) {
  if (!node) return {};
  if (!node.IsMap()) return error_at(config_name, node.Mark(), "'" + section + "' must be a mapping");
  for (const auto& item : node) {
    const std::string key = item.first.as<std::string>();
    const auto field = fields.find(key);
    if (field == fields.end()) {
      std::string known;
      for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f.first;
      return error_at(config_name, item.first.Mark(), "unknown key '" + section + "." + key + "' (known: " + known + ")");
    }
    try {
      field->second(item.second);
    } catch (const NotFinite&) {
      return error_at(config_name, item.second.Mark(), "'" + section + "." + key + "' must be a finite number, got '" +
                                                           item.second.Scalar() + "'");
    } catch (const YAML::Exception&) {
      return error_at(config_name, item.second.Mark(), "'" + section + "." + key + "' has a value of the wrong type");
    }
  }
  return {};
}

Status read_sections(const std::string& config_name, const std::string& yaml,
                     const std::map<std::string, std::map<std::string, FieldReader>>& sections) {
  try {
    const YAML::Node root = YAML::Load(yaml);
    if (!root || root.IsNull()) return {};
    if (!root.IsMap()) return error_at(config_name, root.Mark(), "the " + config_name + " must be a YAML mapping");
    for (const auto& item : root) {
      const std::string key = item.first.as<std::string>();
      const auto section = sections.find(key);
      if (section == sections.end()) {
        std::string known;
        for (const auto& s : sections) known += (known.empty() ? "" : ", ") + s.first;
        return error_at(config_name, item.first.Mark(), "unknown key '" + key + "' (known: " + known + ")");
      }
      if (Status s = read_section(config_name, item.second, key, section->second); !s) return s;
    }
  } catch (const YAML::Exception& e) {
    return error_at(config_name, e.mark, e.msg);
  }
  return {};
}

Status check(const std::string& config_name, bool ok, const std::string& what) {
  if (ok) return {};
  return file_error(config_name, what);
}

std::string number(double value) {
  for (int precision = 6; precision <= 17; ++precision) {
    std::ostringstream out;
    out.precision(precision);
    out << value;
    // strtod, not stod: a subnormal number reads back with ERANGE, which stod turns into an exception.
    if (std::strtod(out.str().c_str(), nullptr) == value) return out.str();
  }
  return std::to_string(value);
}

}  // namespace config
}  // namespace base
}  // namespace bvhtok
