#pragma once
// Image files ⇄ rasters (PNG, JPEG, BMP, TGA, PGM/PPM via stb_image; PNG out via stb_image_write).
#include <string>

#include "bbn/core/raster.hpp"

namespace bbn::io {

enum class ImageChannels { Grey = 1, Rgb = 3 };

/// Loads an image as floats in [0, 1] (sRGB values, as stored), converted to grey (Rec. 709 luma)
/// or RGB. Throws InputError for a missing, unreadable or corrupt file, or one smaller than 2×2.
Raster load_image(const std::string& path, ImageChannels channels);

/// Writes a 1- or 3-channel raster with values in [0, 1] as an 8-bit PNG (atomically).
void write_png(const std::string& path, const Raster& image);

/// Encodes the same PNG to memory (for tests and composite outputs).
std::string encode_png(const Raster& image);

}  // namespace bbn::io
