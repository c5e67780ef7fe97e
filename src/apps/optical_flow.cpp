// Dense optical flow through OpenCV's video module (the only source that includes
// opencv2/video.hpp).
//
// DIS: cv::DISOpticalFlow, preset FAST (see docs/ARCHITECTURE.md, "Video I/O and optical flow",
// for FAST vs MEDIUM at 640×480). Farnebäck: cv::calcOpticalFlowFarneback with a pyramid of 5
// levels at scale 0.5, a 15-pixel window, 3 iterations per level, polynomial expansion over 5×5
// neighbourhoods with σ = 1.1 and the Gaussian window off (OPTFLOW_FARNEBACK_GAUSSIAN not set).
// Both run on OpenCV's TBB threads; their results do not depend on the thread count (every row
// band is computed on its own; tested in tests/apps/optical_flow_test.cpp).
#include "bbn/apps/optical_flow.hpp"

#include <fmt/format.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/video.hpp>

#include "bbn/core/error.hpp"

namespace bbn {

namespace {
constexpr double kFarnebackPyrScale = 0.5;
constexpr int kFarnebackLevels = 5;
constexpr int kFarnebackWindow = 15;
constexpr int kFarnebackIterations = 3;
constexpr int kFarnebackPolyN = 5;
constexpr double kFarnebackPolySigma = 1.1;
constexpr int kDisPreset = cv::DISOpticalFlow::PRESET_FAST;
constexpr int kMinSize = 16;  // DIS's patches are 8 pixels wide at FAST
}  // namespace

FlowMethod parse_flow_method(const std::string& s) {
  if (s == "dis") return FlowMethod::Dis;
  if (s == "farneback") return FlowMethod::Farneback;
  throw InputError(fmt::format("unknown optical flow method '{}': use dis or farneback", s));
}

const char* to_string(FlowMethod m) {
  return m == FlowMethod::Dis ? "dis" : "farneback";
}

struct OpticalFlow::Impl {
  cv::Ptr<cv::DISOpticalFlow> dis;
  cv::Mat flow;  // CV_32FC2, kept between calls
};

OpticalFlow::OpticalFlow(FlowMethod method) : method_(method), impl_(std::make_unique<Impl>()) {
  if (method == FlowMethod::Dis) impl_->dis = cv::DISOpticalFlow::create(kDisPreset);
}

OpticalFlow::~OpticalFlow() = default;

void OpticalFlow::compute(const std::uint8_t* prev, const std::uint8_t* next, int width, int height,
                          Raster& flow) {
  if (!prev || !next) throw InputError("optical flow: a frame is missing");
  if (width < kMinSize || height < kMinSize)
    throw InputError(fmt::format("optical flow: frames of {}×{} pixels; at least {}×{} are needed",
                                 width, height, kMinSize, kMinSize));
  // OpenCV only reads these (the Mat constructor wants a non-const pointer).
  const cv::Mat a(height, width, CV_8UC1, const_cast<std::uint8_t*>(prev));
  const cv::Mat b(height, width, CV_8UC1, const_cast<std::uint8_t*>(next));
  cv::Mat& f = impl_->flow;
  if (method_ == FlowMethod::Dis) {
    f.release();  // DIS would take a flow of the right size as its initial guess
    impl_->dis->calc(a, b, f);
  } else {
    f.create(height, width, CV_32FC2);
    cv::calcOpticalFlowFarneback(a, b, f, kFarnebackPyrScale, kFarnebackLevels, kFarnebackWindow,
                                 kFarnebackIterations, kFarnebackPolyN, kFarnebackPolySigma, 0);
  }
  if (flow.width != width || flow.height != height || flow.channels != 2)
    flow = Raster(width, height, 2);
  float* dx = flow.plane(0);
  float* dy = flow.plane(1);
  for (int y = 0; y < height; ++y) {
    const float* p = f.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const std::size_t k = std::size_t(y) * std::size_t(width) + std::size_t(x);
      dx[k] = p[2 * x], dy[k] = p[2 * x + 1];
    }
  }
}

}  // namespace bbn
