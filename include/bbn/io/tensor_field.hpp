#pragma once
// J̇ fields (domain/anisotropy_field.hpp) as files: a 3-channel 32-bit float image, PFM or TIFF,
// whose red, green and blue channels are J̇'s a, b and c ([[a, b], [b, c]], in units of the
// domain's positions: 1 is no change), one pixel per pixel of the field's grid, row 0 the top
// (y = 0) as in every bbn image. PFM is read and written here (little or big endian in, little
// out); TIFF through OpenCV (any compression in, lossless LZW out; OpenCV's BGR order is turned
// around both ways). Write → read gives the same floats in either format.
#include <string>
#include <string_view>

#include "bbn/core/raster.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/io/image.hpp"
#include "bbn/io/output.hpp"

namespace bbn {
class PlanarDomain;
}

namespace bbn::io {

/// Decodes a tensor-field file held in memory (`name` in messages) into a 3-channel raster
/// (a, b, c). Throws InputError for an empty file, one that is neither PFM nor TIFF, a corrupt
/// one, an image over `limits.max_pixels` (checked from the header before decoding; no
/// downscaling: a field is not resampled), one that is not 32-bit float, not 3 channels, or has a
/// NaN or infinite value (naming the first such pixel). SPD is not checked here (from_jacobians).
Raster decode_tensor_field(std::string_view bytes, const std::string& name,
                           const ImageLimits& limits = {});

/// Reads a tensor-field file (see decode_tensor_field); "-" is standard input.
Raster read_tensor_field(const std::string& path, const ImageLimits& limits = {});

/// The field of a file on `domain`: read_tensor_field, AnisotropyField::from_jacobians over the
/// domain's rectangle and periodicity, then check_fits (a field of the domain's raster grid, or of
/// 1 pixel). InputError naming the file for every failure.
AnisotropyField load_anisotropy_field(const std::string& path, const PlanarDomain& domain,
                                      const ImageLimits& limits = {});

/// Encodes a 3-channel raster (a, b, c) as PFM (Format::Pfm) or 32-bit float TIFF (Format::Tiff).
/// Throws Error for another channel count or format.
std::string encode_tensor_field(const Raster& abc, Format format);

/// Writes a 3-channel raster as a tensor-field file through the output layer (one output); the
/// format is the path's extension (.pfm, .tif, .tiff; InputError otherwise).
void write_tensor_field(const std::string& path, const Raster& abc);

}  // namespace bbn::io
