#pragma once
// σv maps (domain/sigma_v_map.hpp) as files. Two kinds, told apart by their first bytes:
//   * a 1-channel 32-bit float PFM or TIFF of multipliers m (finite in [1e-6, 1e6], or +inf:
//     features ignored there), one per pixel of the domain's grid (or 1 pixel: a constant);
//   * any other image bbn reads (a grey PNG or PGM): its grey level g/gmax in [0, 1], as
//     io/image.hpp decodes it (8 bits a level), gives m = 2^((g/gmax − 0.5)·8): black 1/16,
//     mid-grey 1, white 16.
#include <string>
#include <string_view>

#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/image.hpp"

namespace bbn::io {

/// Decodes a σv-map file held in memory (`name` in messages). InputError naming the file for an
/// undecodable file, a float image with another channel count, a NaN, a multiplier ≤ 0 or out
/// of range (naming the first such pixel), or one over `limits.max_pixels` (never downscaled: a
/// map is not resampled).
SigmaVMap decode_sigma_v_map(std::string_view bytes, const std::string& name,
                             const ImageLimits& limits = {});

/// Reads a σv-map file (see decode_sigma_v_map); "-" is standard input.
SigmaVMap read_sigma_v_map(const std::string& path, const ImageLimits& limits = {});

}  // namespace bbn::io
