// Reading BVH files. The accepted dialect and every rejection are specified in data-spec/bvh.md.
//
//   bvhtok::BvhReadOptions options;
//   options.on_warning = [](const bvhtok::Error& w) { std::cerr << w.to_string("warning") << '\n'; };
//   bvhtok::Expected<bvhtok::Bvh> bvh = bvhtok::read_bvh("take.bvh", options);
//   if (!bvh) { std::cerr << bvh.error().to_string() << '\n'; return 1; }
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

struct BvhReadOptions {
  /// When the `Frames:` count disagrees with the number of data rows: false (default) keeps the rows
  /// that are there and reports a warning; true makes it an error.
  bool strict = false;
  /// Deepest allowed nesting of ROOT/JOINT/End Site blocks (a ROOT is depth 1).
  int max_depth = 256;
  /// Called for each warning (file, line and message filled in). May be empty.
  std::function<void(const Error&)> on_warning;
};

/// Reads and parses the file at `path`. Errors name the file, line and column.
Expected<Bvh> read_bvh(const std::string& path, const BvhReadOptions& options = {});

/// Parses BVH text held in memory; `file_name` is used in diagnostics only.
Expected<Bvh> parse_bvh(std::string_view text, const std::string& file_name, const BvhReadOptions& options = {});

}  // namespace skeleton
}  // namespace bvhtok
