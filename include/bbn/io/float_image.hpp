#pragma once
// 32-bit float images, PFM or TIFF, decoded into a raster of a given channel count: the reader
// the tensor fields (io/tensor_field.hpp, 3 channels) and the σv maps (io/sigma_v_map_file.hpp,
// 1 channel) share. PFM is read here ("PF" colour or "Pf" grey, either byte order, rows from the
// bottom up); TIFF through OpenCV (any compression; BGR turned around). Row 0 is the top. Values
// are not checked (NaN and ±∞ come through): what is valid is the caller's to say.
#include <string>
#include <string_view>

#include "bbn/core/raster.hpp"
#include "bbn/io/image.hpp"

namespace bbn::io {

/// What a file is meant to be, for the messages: "tensor field", "a tensor field must be ...".
struct FloatImageKind {
  const char* noun;
  const char* what;
  int channels;  ///< 1 or 3
};

/// Decodes a PFM or 32-bit float TIFF held in memory (`name` in messages) into `kind.channels`
/// channels. Throws InputError for an empty file, one that is neither PFM nor TIFF, a corrupt or
/// truncated one, one over `limits.max_pixels` (checked from the header before decoding), one that
/// is not 32-bit float or has another channel count.
Raster decode_float_image(std::string_view bytes, const std::string& name,
                          const FloatImageKind& kind, const ImageLimits& limits = {});

}  // namespace bbn::io
