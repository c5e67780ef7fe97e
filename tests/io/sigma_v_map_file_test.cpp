// σv-map files (io/sigma_v_map_file.hpp): float PFM multipliers as given, grey images through the
// rule m = 2^((g/gmax − 0.5)·8), checked against values written here.
#include "bbn/io/sigma_v_map_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "support/helpers.hpp"
#include "support/images.hpp"

namespace bbn {

TEST(SigmaVMapFile, PfmMultipliersAndGreyLevelsGiveTheirK) {
  // A big-endian 2×1 PFM (scale +1), rows bottom up: m = 2 and +∞.
  std::string pfm = "Pf\n2 1\n1\n";
  for (const float m : {2.f, std::numeric_limits<float>::infinity()}) {
    unsigned char b[4];
    std::memcpy(b, &m, 4);
    for (int k = 3; k >= 0; --k) pfm.push_back(char(b[k]));
  }
  const SigmaVMap f = io::decode_sigma_v_map(pfm, "m.pfm");
  EXPECT_EQ(f.weights().at(0, 0), 0.25f);
  EXPECT_EQ(f.weights().at(1, 0), 0.f);
  // An 8-bit grey PNG: 0 → m = 1/16 (k = 256), 255 → 16 (k = 1/256), 51 → 2^(0.2·8 − 4).
  const SigmaVMap g =
      io::decode_sigma_v_map(test::png_bytes(3, 2, 1, {0, 255, 51, 0, 0, 0}), "g.png");
  EXPECT_FLOAT_EQ(g.weights().at(0, 0), 256.f);
  EXPECT_FLOAT_EQ(g.weights().at(1, 0), 1.f / 256);
  const double m51 = std::exp2((51.0 / 255 - 0.5) * 8);
  EXPECT_FLOAT_EQ(g.weights().at(2, 0), float(1 / (m51 * m51)));
  // An 8-bit PGM: level 128 of 255, m = 2^((128/255 − 0.5)·8), just over 1.
  const SigmaVMap p =
      io::decode_sigma_v_map(std::string("P5\n2 2\n255\n") + std::string(4, char(128)), "p.pgm");
  const double m128 = std::exp2((128.0 / 255 - 0.5) * 8);
  EXPECT_NEAR(p.weights().at(1, 1), 1 / (m128 * m128), 1e-6);
  EXPECT_NE(test::error_of([&] {
              io::decode_sigma_v_map("PF\n1 1\n-1\n" + std::string(12, '\0'), "c.pfm");
            }).find("3-channel (colour) PFM"),
            std::string::npos);
}

}  // namespace bbn
