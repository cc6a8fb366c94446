#include "bvhtok/preview/image.hpp"

#include "bvhtok/base/limits.hpp"

#include <gif_lib.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "bvhtok/preview/render.hpp"
#include "bvhtok/base/files.hpp"

// stb_image_write's implementation lives here and nowhere else.
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace bvhtok::preview {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h * 3) {
  for (std::size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = fill.r;
    pixels[i + 1] = fill.g;
    pixels[i + 2] = fill.b;
  }
}

Rgb Image::at(int x, int y) const {
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  return {pixels[i], pixels[i + 1], pixels[i + 2]};
}

void Image::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  pixels[i] = c.r;
  pixels[i + 1] = c.g;
  pixels[i + 2] = c.b;
}

void Image::blend(int x, int y, Rgb c, double alpha) {
  if (x < 0 || y < 0 || x >= width || y >= height || alpha <= 0) return;
  if (alpha >= 1) return set(x, y, c);
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  const auto mix = [alpha](std::uint8_t from, std::uint8_t to) {
    return static_cast<std::uint8_t>(std::lround(from + (to - from) * alpha));
  };
  pixels[i] = mix(pixels[i], c.r);
  pixels[i + 1] = mix(pixels[i + 1], c.g);
  pixels[i + 2] = mix(pixels[i + 2], c.b);
}

void Image::paste(const Image& source, int x, int y) {
  const int x0 = std::max(0, x), x1 = std::min(width, x + source.width);
  if (x0 >= x1) return;
  for (int row = std::max(0, y); row < std::min(height, y + source.height); ++row) {
    const std::uint8_t* from = &source.pixels[(static_cast<std::size_t>(row - y) * source.width + (x0 - x)) * 3];
    std::copy(from, from + (x1 - x0) * 3, &pixels[(static_cast<std::size_t>(row) * width + x0) * 3]);
  }
}

// ---------------------------------------------------------------------------------------------
// PNG

std::string encode_png(const Image& image) {
  std::string out;
  stbi_write_png_to_func(
      [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
      },
      &out, image.width, image.height, 3, image.pixels.data(), image.width * 3);
  return out;
}

Status check_image_size(double width, double height, const std::string& path) {
  if (Status s = check_count(width * height, kMaxImagePixels, "pixels (" + std::to_string(static_cast<long long>(width)) + "x" +
                                                                   std::to_string(static_cast<long long>(height)) + ")", path);
      !s)
    return s;
  return check_count(std::max(width, height), kMaxImageSide, "pixels on one side", path);
}

Status write_png(const std::string& path, const Image& image) {
  if (Status s = check_image_size(image.width, image.height, path); !s) return s;
  const std::string content = encode_png(image);
  if (content.empty()) return file_error(path, "cannot encode the PNG image");
  return write_file_atomically(path, content);
}

// ---------------------------------------------------------------------------------------------
// GIF

namespace {

// The palette: the renderer's colours, a grey ramp, then a 6x6x6 cube; and a 32x32x32 lookup of the
// nearest entry for every 5-bit colour.
struct Palette {
  std::array<GifColorType, 256> colours{};
  std::vector<std::uint8_t> lookup = std::vector<std::uint8_t>(32 * 32 * 32);

  Palette() {
    const Colours& c = default_colours();
    int n = 0;
    for (Rgb rgb : {c.background, c.grid, c.left, c.right, c.centre, c.text})
      colours[static_cast<std::size_t>(n++)] = {rgb.r, rgb.g, rgb.b};
    while (n < 40) {  // greys 0..255
      const auto v = static_cast<GifByteType>((n - 6) * 255 / 33);
      colours[static_cast<std::size_t>(n++)] = {v, v, v};
    }
    for (int r = 0; r < 6; ++r)
      for (int g = 0; g < 6; ++g)
        for (int b = 0; b < 6; ++b)
          colours[static_cast<std::size_t>(n++)] = {static_cast<GifByteType>(r * 51), static_cast<GifByteType>(g * 51),
                                                    static_cast<GifByteType>(b * 51)};
    for (int i = 0; i < 32 * 32 * 32; ++i) {
      const int r = ((i >> 10) & 31) * 8 + 4, g = ((i >> 5) & 31) * 8 + 4, b = (i & 31) * 8 + 4;
      int best = 0;
      long best_d = -1;
      for (int k = 0; k < 256; ++k) {
        const long dr = r - colours[k].Red, dg = g - colours[k].Green, db = b - colours[k].Blue;
        const long d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
        if (best_d < 0 || d < best_d) best = k, best_d = d;
      }
      lookup[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(best);
    }
  }

  std::uint8_t index(const std::uint8_t* rgb) const {
    const Rgb exact{rgb[0], rgb[1], rgb[2]};
    for (int k = 0; k < 6; ++k)  // the renderer's own colours map exactly
      if (exact.r == colours[k].Red && exact.g == colours[k].Green && exact.b == colours[k].Blue)
        return static_cast<std::uint8_t>(k);
    return lookup[static_cast<std::size_t>((rgb[0] >> 3) << 10 | (rgb[1] >> 3) << 5 | (rgb[2] >> 3))];
  }
};

const Palette& palette() {
  static const Palette p;
  return p;
}

int append_output(GifFileType* gif, const GifByteType* data, int size) {
  static_cast<std::string*>(gif->UserData)->append(reinterpret_cast<const char*>(data), static_cast<std::size_t>(size));
  return size;
}

Error gif_error(const std::string& path, int code) {
  const char* text = GifErrorString(code);
  return file_error(path, std::string("cannot encode the GIF: ") + (text ? text : "unknown giflib error"));
}

}  // namespace

Status write_gif(const std::string& path, const std::vector<Image>& frames, const std::vector<int>& delays_cs) {
  if (frames.empty()) return file_error(path, "no frames to write");
  const int w = frames[0].width, h = frames[0].height;
  for (const Image& f : frames)
    if (f.width != w || f.height != h) return file_error(path, "GIF frames differ in size");
  return write_gif(
      path, w, h, static_cast<int>(frames.size()),
      [&frames](int i, Image& into) { into = frames[static_cast<std::size_t>(i)]; }, delays_cs);
}

Status write_gif(const std::string& path, int w, int h, int count,
                 const std::function<void(int index, Image& frame)>& draw, const std::vector<int>& delays_cs) {
  if (count <= 0) return file_error(path, "no frames to write");
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535) return file_error(path, "GIF size out of range");
  const Palette& pal = palette();
  std::string out;
  int code = 0;
  GifFileType* gif = EGifOpen(&out, append_output, &code);
  if (!gif) return gif_error(path, code);
  EGifSetGifVersion(gif, true);
  ColorMapObject* map = GifMakeMapObject(256, pal.colours.data());
  bool ok = map && EGifPutScreenDesc(gif, w, h, 8, 0, map) == GIF_OK;
  // Loop forever: the NETSCAPE2.0 application extension, sub-block {1, loop count 0}.
  const GifByteType loop[3] = {1, 0, 0};
  ok = ok && EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_OK &&
       EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0") == GIF_OK && EGifPutExtensionBlock(gif, 3, loop) == GIF_OK &&
       EGifPutExtensionTrailer(gif) == GIF_OK;

  std::vector<std::uint8_t> previous, indices(static_cast<std::size_t>(w) * h);
  Image frame(w, h);
  for (std::size_t f = 0; ok && f < static_cast<std::size_t>(count); ++f) {
    draw(static_cast<int>(f), frame);
    if (frame.width != w || frame.height != h) {
      GifFreeMapObject(map);
      EGifCloseFile(gif, &code);
      return file_error(path, "GIF frames differ in size");
    }
    const std::uint8_t* rgb = frame.pixels.data();
    for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = pal.index(rgb + 3 * i);
    // The rectangle that differs from the previous frame (the whole frame first; 1 pixel if none).
    int x0 = 0, y0 = 0, x1 = w, y1 = h;
    if (!previous.empty()) {
      x0 = w, y0 = h, x1 = 0, y1 = 0;
      for (int y = 0; y < h; ++y) {
        const std::uint8_t* a = &indices[static_cast<std::size_t>(y) * w];
        const std::uint8_t* b = &previous[static_cast<std::size_t>(y) * w];
        int first = 0;
        while (first < w && a[first] == b[first]) ++first;
        if (first == w) continue;
        int last = w - 1;
        while (a[last] == b[last]) --last;
        x0 = std::min(x0, first), x1 = std::max(x1, last + 1), y0 = std::min(y0, y), y1 = y + 1;
      }
      if (x0 >= x1) x0 = 0, y0 = 0, x1 = 1, y1 = 1;
    }
    GraphicsControlBlock gcb;
    gcb.DisposalMode = DISPOSE_DO_NOT;
    gcb.UserInputFlag = false;
    const int delay = delays_cs.empty() ? 10 : delays_cs[std::min(f, delays_cs.size() - 1)];
    gcb.DelayTime = std::max(1, delay);
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType extension[4];
    EGifGCBToExtension(&gcb, extension);
    ok = EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension) == GIF_OK &&
         EGifPutImageDesc(gif, x0, y0, x1 - x0, y1 - y0, false, nullptr) == GIF_OK;
    for (int y = y0; ok && y < y1; ++y)
      ok = EGifPutLine(gif, &indices[static_cast<std::size_t>(y) * w + x0], x1 - x0) == GIF_OK;
    previous.swap(indices);
    indices.resize(previous.size());
  }
  if (!ok) code = gif->Error;
  GifFreeMapObject(map);
  int close_code = 0;
  if (EGifCloseFile(gif, &close_code) != GIF_OK && ok) {
    ok = false;
    code = close_code;
  }
  if (!ok) return gif_error(path, code);
  return write_file_atomically(path, out);
}

}  // namespace bvhtok::preview
