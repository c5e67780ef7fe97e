// libFuzzer target: tensor-field files (bbn::io::decode_tensor_field: PFM, 32-bit float TIFF).
//
// Contract checked: any bytes either decode into a 3-channel raster of finite floats within the
// pixel limit or throw bbn::InputError. A decoded field survives a PFM and a TIFF round trip
// bit for bit, and AnisotropyField::from_jacobians either builds it or throws InputError (a
// field that is not symmetric positive definite).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "bbn/core/error.hpp"
#include "bbn/domain/anisotropy_field.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/tensor_field.hpp"

namespace {

constexpr std::uint64_t kMaxPixels = std::uint64_t(1) << 18;

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_tensor_field: invariant broken: %s\n", what);
  __builtin_trap();
}

void check_same(const bbn::Raster& a, const bbn::Raster& b, const char* what) {
  check(a.width == b.width && a.height == b.height && a.channels == b.channels, what);
  check(std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0, what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bbn::Raster r;
  try {
    r = bbn::io::decode_tensor_field(bytes, "fuzz.pfm", {.max_pixels = kMaxPixels});
  } catch (const bbn::InputError&) {
    return 0;
  }
  check(r.width >= 1 && r.height >= 1 && r.channels == 3, "a 3-channel raster");
  check(r.pixels() <= kMaxPixels, "within the pixel limit");
  check(r.data.size() == r.pixels() * 3, "data size");
  for (float v : r.data) check(std::isfinite(v), "finite values");
  for (bbn::io::Format f : {bbn::io::Format::Pfm, bbn::io::Format::Tiff}) {
    bbn::Raster back;
    try {
      back = bbn::io::decode_tensor_field(bbn::io::encode_tensor_field(r, f), "again");
    } catch (const bbn::InputError& e) {
      std::fprintf(stderr, "fuzz_tensor_field: its own encoding is refused: %s\n", e.what());
      __builtin_trap();
    }
    check_same(r, back, f == bbn::io::Format::Pfm ? "PFM round trip" : "TIFF round trip");
  }
  try {
    const bbn::AnisotropyField field = bbn::AnisotropyField::from_jacobians(r, 1, 1, false);
    check(field.min_eigenvalue() > 0, "a positive definite metric");
  } catch (const bbn::InputError&) {
  }
  return 0;
}
