#pragma once
// Tone controls of stippling (issue #16): levels (or a percentile stretch), inversion, gamma on the
// darkness and a white cutoff, applied to the image before it is stippled. The stippling is then
// computed on the adjusted image as usual (black dots on white internally); with `invert` the
// outputs are drawn inverted (white dots on black, see StippleResult::inverted), so what is drawn
// is the tone of the original image, light where it is light.
//
// Order (fixed): levels → invert → gamma → white cutoff, each on values in [0, 1] (1 = white):
//   levels        v' = clamp((v − B) / (W − B), 0, 1), B and W in the original image's values
//                 (given, or the p-th and (100 − p)-th percentiles of its luma with auto-levels)
//   invert        v' = 1 − v
//   gamma         v' = 1 − (1 − v)^γ: on the darkness 1 − v, so γ < 1 darkens (more ink) and
//                 γ > 1 lightens (less ink); black and white stay
//   white cutoff  pixels whose luma (Rec. 709) is ≥ T become 1 (paper) in every channel
// RGB images get the same mapping in every channel; the percentiles and the cutoff look at luma.
#include <optional>
#include <string>

#include "bbn/core/raster.hpp"

namespace bbn {

struct ToneLevels {
  double black = 0, white = 1;  ///< B < W, both in [0, 1]
};

struct ToneAdjust {
  std::optional<ToneLevels> levels;  ///< explicit black and white points
  double auto_levels_percent = 0;  ///< p in [0, 50): B, W = the p-th, (100−p)-th luma percentile
  bool invert = false;             ///< white dots on black
  double gamma = 1;                ///< on the darkness: darkness' = darkness^γ
  double white_cutoff = 1;         ///< luma ≥ T → paper; T ≥ 1: off

  /// True when nothing changes the image (the defaults).
  bool identity() const {
    return !levels && auto_levels_percent == 0 && !invert && gamma == 1 && white_cutoff >= 1;
  }
};

/// Checks the values (InputError naming the CLI option: --levels needs 0 ≤ B < W ≤ 1,
/// --auto-levels p in [0, 50), not both levels and auto-levels, --gamma > 0 and finite,
/// --white-cutoff in (0, 1] or ≥ 1 for off).
void validate(const ToneAdjust& t);

struct ToneAdjustment {
  Raster image;  ///< the adjusted image (same size and channels)
  /// The black and white points applied (given or from the percentiles); none without levels, or
  /// when the percentiles of an (almost) constant image coincide (then no stretch is applied).
  std::optional<ToneLevels> levels;
};

/// The tone adjustment of `image` (1 or 3 channels, values in [0, 1]) in the order above.
/// The identity adjustment returns the image unchanged (bit for bit). InputError: bad values
/// (validate) or a channel count other than 1 or 3.
ToneAdjustment adjust_tone(const Raster& image, const ToneAdjust& t);

/// `image` itself when t is the identity, otherwise adjust_tone(image, t).image stored in
/// `storage` (no copy at the defaults).
const Raster& toned_image(const Raster& image, const ToneAdjust& t, Raster& storage);

/// The adjustment in words for reports: "levels, invert, gamma, white cutoff".
inline constexpr const char* kToneOrder = "levels, invert, gamma, white cutoff";

/// Parses "B:W" (two numbers in [0, 1], B < W) for --levels (InputError naming --levels).
ToneLevels parse_tone_levels(const std::string& s);

}  // namespace bbn
