#pragma once
// Physical output sizes for stipplings: lengths with units ("200mm", "8in", "2000px") and the SVG
// page they set. An SVG's user unit is the image pixel (viewBox "0 0 W H"); the page's width and
// height attributes carry the physical size, so every length given in a unit becomes image pixels
// through one factor, image_px_per_unit. Without a page size the SVG is W×H CSS pixels
// (1/96 in), as before, so millimetres still convert (at 96 per inch).
#include <optional>
#include <string>

namespace bbn {

enum class LengthUnit { Px, Mm, Cm, In };
/// "px" | "mm" | "cm" | "in".
const char* to_string(LengthUnit u);

struct Length {
  double value = 0;
  LengthUnit unit = LengthUnit::Px;
};
/// "200mm", "20cm", "8in", "2000px", or a bare number (pixels). Positive and finite; InputError
/// naming `option` otherwise ("--size '8ft': ...").
Length parse_length(const std::string& s, const std::string& option);
/// The length in millimetres (a pixel is a CSS pixel, 1/96 in).
double to_mm(Length l);
/// "200mm" form, shortest round-trip number.
std::string to_string(Length l);

/// Where an image of width_px × height_px image pixels lands on paper.
struct SvgPage {
  double width = 0, height = 0;      ///< in `unit`
  LengthUnit unit = LengthUnit::Px;  ///< Px: CSS pixels (the default page, one per image pixel)
  double image_px_per_unit = 1;      ///< image pixels per `unit`
  int width_px = 0, height_px = 0;   ///< the viewBox
  /// Image pixels per millimetre.
  double image_px_per_mm() const;
  /// A length in image pixels (the SVG's user unit). A Px length is an image pixel on the
  /// default page and a CSS pixel (1/96 in) on a physical one.
  double to_image_px(Length l) const;
};
/// The page of an image: `longer_side` the length of its longer side (the other side follows the
/// aspect); nullopt: one CSS pixel per image pixel. InputError for an empty image.
SvgPage svg_page(int width_px, int height_px, std::optional<Length> longer_side = std::nullopt);
/// ` width="200mm" height="133.4mm" viewBox="0 0 640 427"` (leading space, no unit for Px).
std::string svg_size_attributes(const SvgPage& page);

}  // namespace bbn
