#pragma once
// Image files ⇄ rasters (PNG, JPEG, BMP, GIF, TGA, PGM/PPM, HDR via stb_image; PNG out via
// stb_image_write).
#include <cstdint>
#include <string>
#include <string_view>

#include "bbn/core/raster.hpp"

namespace bbn::io {

enum class ImageChannels { Grey = 1, Rgb = 3 };

/// How large an image bbn decodes. The size is read from the file's header and checked before
/// any pixel memory is allocated.
struct ImageLimits {
  std::uint64_t max_pixels = 100'000'000;  ///< width × height (the CLI's --max-pixels)
  bool downscale = false;  ///< fit a larger image into max_pixels (area average) instead of failing
};

/// Decodes an image held in memory (`name` is used in messages) as floats in [0, 1] (sRGB values,
/// as stored): grey (stb's integer luma, 0.299 R + 0.587 G + 0.114 B) or RGB. Transparent pixels
/// (grey+alpha, RGBA) are composited onto white paper. Throws InputError for an empty, unknown,
/// truncated or corrupt file (naming the format its first bytes say), one smaller than 2×2, or one
/// over the limits (naming --max-pixels and --downscale).
Raster decode_image(std::string_view bytes, const std::string& name, ImageChannels channels,
                    const ImageLimits& limits = {});

/// Grey from an RGB raster (values in [0, 1]) exactly as decode_image makes grey from an 8-bit
/// colour file: each channel rounded to 8 bits (as encode_png rounds), stb's integer luma, / 255.
/// So an 8-bit colour image given as an array gets the grey its file would. A grey raster is
/// returned as it is.
Raster grey_from_rgb(const Raster& image);

/// Reads and decodes an image file (see decode_image); "-" is standard input (read_input).
Raster load_image(const std::string& path, ImageChannels channels, const ImageLimits& limits = {});

/// Writes a 1- or 3-channel raster with values in [0, 1] as an 8-bit PNG (through the output
/// layer, as one output).
void write_png(const std::string& path, const Raster& image);

/// Encodes the same PNG to memory (for OutputSet::put and tests).
std::string encode_png(const Raster& image);

}  // namespace bbn::io
