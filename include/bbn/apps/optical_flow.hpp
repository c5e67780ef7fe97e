#pragma once
// Dense optical flow between consecutive video frames (OpenCV's video module, behind this
// interface so that no OpenCV header leaks out): DIS (Kroeger et al. 2016, fast, the default) or
// Farnebäck (2003).
#include <cstdint>
#include <memory>
#include <string>

#include "bbn/core/raster.hpp"

namespace bbn {

enum class FlowMethod { Dis, Farneback };
/// "dis" | "farneback" (InputError otherwise).
FlowMethod parse_flow_method(const std::string& s);
const char* to_string(FlowMethod m);

class OpticalFlow {
 public:
  explicit OpticalFlow(FlowMethod method = FlowMethod::Dis);
  ~OpticalFlow();
  OpticalFlow(const OpticalFlow&) = delete;
  OpticalFlow& operator=(const OpticalFlow&) = delete;

  /// The flow from `prev` to `next` (8-bit grey, width × height, row-major): a 2-channel raster
  /// (dx, dy) in pixels such that prev(p) ≈ next(p + flow(p)), so a point at p in prev is at
  /// p + flow(p) in next. `flow` is resized only when its size differs. Deterministic for the same
  /// input (OpenCV is given one thread inside this call if its result would otherwise depend on
  /// the thread count).
  void compute(const std::uint8_t* prev, const std::uint8_t* next, int width, int height,
               Raster& flow);
  FlowMethod method() const { return method_; }

 private:
  FlowMethod method_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bbn
