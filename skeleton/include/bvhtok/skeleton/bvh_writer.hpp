// Writing BVH files. Layout: tab indentation, "End Site", LF line endings, OFFSETs with up to 6
// decimals (trailing zeros dropped), channel values in fixed point with exactly 6 decimals, so a
// value read back differs from the one written by at most 5e-7 (degrees or file units). The frame
// time keeps its original text (`Bvh::frame_time_text`). See data-spec/bvh.md.
#pragma once

#include <string>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// Number of decimals written for channel values and OFFSETs.
constexpr int kBvhDecimals = 6;

/// The BVH text of `bvh`.
std::string format_bvh(const Bvh& bvh);

/// The BVH text of `bvh` up to and including its "Frame Time:" line, declaring `frames` frames: the
/// head of a file whose motion lines follow later, as a stream (then append_bvh_motion per part).
std::string format_bvh_header(const Bvh& bvh, int frames);

/// Appends the motion lines of `bvh`'s frames (one line a frame, as format_bvh writes them) to `out`.
void append_bvh_motion(std::string& out, const Bvh& bvh);

/// Writes `bvh` to `path` through a temporary file and a rename (base/files.hpp).
Status write_bvh(const std::string& path, const Bvh& bvh);

/// Appends `value` in fixed point with kBvhDecimals decimals ("-12.500000"); -0 prints as 0.
/// With `trim`, trailing zeros (and a bare '.') are dropped ("-12.5", "3").
void append_fixed(std::string& out, double value, bool trim = false);

}  // namespace skeleton
}  // namespace bvhtok
