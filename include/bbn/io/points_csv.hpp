#pragma once
// points.csv: a header line naming the columns, then one sample per line: positions (x,y[,z]), then
// features (v0[,v1,...]), then optional extra columns (radius; stippling adds dot colour).
// Positions are in the domain's normalised coordinates (see PlanarDomain).
#include <string>
#include <vector>

#include "bbn/core/sample_set.hpp"

namespace bbn::io {

struct ExtraColumn {
  std::string name;
  std::vector<double> values;  ///< one per sample
};

/// Writes (atomically) with shortest round-trip formatting: the same samples give the same bytes.
void write_points(const std::string& path, const SampleSet& s,
                  const std::vector<ExtraColumn>& extra = {});
std::string format_points(const SampleSet& s, const std::vector<ExtraColumn>& extra = {});

/// Reads x,y[,z], v0..vK and radius columns (others are ignored). Throws InputError naming the file
/// and line for a missing file, a bad header, a non-numeric or non-finite value, or no samples.
SampleSet read_points(const std::string& path);

}  // namespace bbn::io
