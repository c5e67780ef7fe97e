// libFuzzer target: σv-map files (bbn::io::decode_sigma_v_map: 1-channel float PFM / TIFF of
// multipliers, or a grey image; issue 19).
//
// Contract checked: any bytes either decode into a map or throw bbn::InputError. A decoded map
// has a grid within the pixel limit, every k = 1/m² finite and ≥ 0 within [k_min, k_max], and
// fits a domain of its own grid (or any, for 1 pixel).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "bbn/core/error.hpp"
#include "bbn/domain/planar_domain.hpp"
#include "bbn/domain/sigma_v_map.hpp"
#include "bbn/io/sigma_v_map_file.hpp"

namespace {

constexpr std::uint64_t kMaxPixels = std::uint64_t(1) << 18;

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_sigma_v_map: invariant broken: %s\n", what);
  __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bbn::SigmaVMap m;
  try {
    m = bbn::io::decode_sigma_v_map(bytes, "fuzz.pfm", {.max_pixels = kMaxPixels});
  } catch (const bbn::InputError&) {
    return 0;
  }
  const bbn::Raster& k = m.weights();
  check(k.width >= 1 && k.height >= 1 && k.channels == 1, "a 1-channel grid");
  check(k.pixels() <= kMaxPixels, "within the pixel limit");
  check(std::isfinite(m.k_min()) && std::isfinite(m.k_max()) && m.k_min() >= 0 &&
            m.k_min() <= m.k_max(),
        "a finite k range");
  for (float v : k.data) check(std::isfinite(v) && v >= m.k_min() && v <= m.k_max(), "k in range");
  if (k.width >= 2 && k.height >= 2) {
    try {
      m.check_fits(bbn::PlanarDomain::from_raster(bbn::Raster(k.width, k.height, 1, 0.5f)));
    } catch (const bbn::InputError&) {
      check(false, "fits a domain of its own grid");
    }
  }
  return 0;
}
