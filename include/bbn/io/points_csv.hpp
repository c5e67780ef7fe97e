#pragma once
// points.csv: a header line naming the columns, then one sample per line: positions (x,y[,z]), then
// features (v0[,v1,...]), then optional extra columns (radius; stippling adds dot colour).
// Positions are in the domain's normalised coordinates (see PlanarDomain).
#include <string>
#include <string_view>
#include <vector>

#include "bbn/core/sample_set.hpp"

namespace bbn::io {

struct ExtraColumn {
  std::string name;
  std::vector<double> values;  ///< one per sample
};

/// Writes (through the output layer, as one output) with shortest round-trip formatting: the same
/// samples give the same bytes.
void write_points(const std::string& path, const SampleSet& s,
                  const std::vector<ExtraColumn>& extra = {});
/// `leading` columns come before the positions (the video's id column).
std::string format_points(const SampleSet& s, const std::vector<ExtraColumn>& extra = {},
                          const std::vector<ExtraColumn>& leading = {});

/// Reads x,y[,z], v0..vK and radius columns (a UTF-8 byte-order mark is skipped). Every other
/// column (e.g. stippling's dot_radius_px) must hold finite numbers too; it is returned in
/// `others` (header order, one value per sample) when given, ignored otherwise. "-" is standard
/// input. Throws InputError naming the file and line for a missing file, a bad header, a
/// non-numeric or non-finite value, a radius ≤ 0, or no samples.
SampleSet read_points(const std::string& path, std::vector<ExtraColumn>* others = nullptr);

/// The same for text held in memory (`name` is used in messages).
SampleSet parse_points(std::string_view text, const std::string& name,
                       std::vector<ExtraColumn>* others = nullptr);

/// The most feature columns a points file may have.
inline constexpr int kMaxFeatureColumns = 16;

}  // namespace bbn::io
