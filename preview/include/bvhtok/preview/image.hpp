// RGB images and their files: PNG (stb_image_write) and animated GIF (giflib), both written
// atomically (temporary file beside the target, renamed when complete).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok::preview {

/// One 8-bit sRGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

/// A width x height RGB image, rows top to bottom, 3 bytes a pixel.
struct Image {
  int width = 0;                    ///< pixels
  int height = 0;                   ///< pixels
  std::vector<std::uint8_t> pixels; ///< width * height * 3 bytes, row-major

  Image() = default;
  /// A width x height image filled with `fill`.
  Image(int width, int height, Rgb fill = {255, 255, 255});
  /// The colour at (x, y); both must be inside.
  Rgb at(int x, int y) const;
  /// Sets (x, y) to `c`; points outside are ignored.
  void set(int x, int y, Rgb c);
  /// Mixes `c` into (x, y) with coverage `alpha` in [0, 1]; points outside are ignored.
  void blend(int x, int y, Rgb c, double alpha);
  /// Copies `source` with its top-left corner at (x, y), clipped to this image.
  void paste(const Image& source, int x, int y);
};

/// Refuses a picture of `width` x `height` pixels above kMaxImagePixels or kMaxImageSide
/// (base/limits.hpp), checked before it is drawn; the error names `path`.
Status check_image_size(double width, double height, const std::string& path);

/// The PNG file content of `image` (stb_image_write).
std::string encode_png(const Image& image);
/// Writes `image` as a PNG file at `path`, atomically. The error names the path.
Status write_png(const std::string& path, const Image& image);

/// Writes `frames` (all of the same size, at least one) as an animated GIF that loops forever:
/// a 256-colour global palette (the renderer's colours, a grey ramp and a 6x6x6 colour cube, each
/// pixel mapped to the nearest entry), the NETSCAPE2.0 loop extension and one graphics control
/// block per frame. `delays_cs[i]` is frame i's display time in 1/100 s (at least 1; missing
/// entries repeat the last). Each frame after the first stores only the rectangle that changed.
/// Written atomically; the error names the path.
Status write_gif(const std::string& path, const std::vector<Image>& frames, const std::vector<int>& delays_cs);

/// The same, streamed: `count` frames of width x height pixels, frame i drawn by `draw(i, image)`
/// into an image of that size just before it is encoded (so a long animation is never held whole).
Status write_gif(const std::string& path, int width, int height, int count,
                 const std::function<void(int index, Image& frame)>& draw, const std::vector<int>& delays_cs);

}  // namespace bvhtok::preview
