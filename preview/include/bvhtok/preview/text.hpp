// Labels in pictures: a 5x7 bitmap font (digits, capitals, 's', and . - _ : / ( ) , = ^ space; other
// lower-case letters are drawn as capitals, anything else as '?'), scaled by whole pixels.
#pragma once

#include <string>
#include <string_view>

#include "bvhtok/preview/image.hpp"

namespace bvhtok::preview {

/// Pixels `text` takes at `scale` (6 x scale a character, less the last gap).
int text_width(std::string_view text, int scale);

/// Draws `text` with its top-left corner at (x, y), 7 x scale pixels high.
void draw_text(Image& image, int x, int y, std::string_view text, int scale, Rgb colour);

/// Text centred in [x, x + width), cut to fit.
void draw_text_centred(Image& image, int x, int width, int y, std::string text, int scale, Rgb colour);

}  // namespace bvhtok::preview
