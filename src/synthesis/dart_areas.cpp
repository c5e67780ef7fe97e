// The areas a dart-throwing run measures, without the run (see dart_throwing.hpp).
#include <algorithm>
#include <cmath>

#include "bbn/core/error.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

double dart_weighted_area(const PlanarDomain& domain, const DartThrowingOptions& opt) {
  const double sp = opt.metric.sigma_p;
  const bool lifted = !opt.metric.spatial_only() && domain.feature_dim() > 0;
  const double px2 = domain.pixel_size() * domain.pixel_size() / (sp * sp);
  if (!opt.importance) return lifted ? domain.lifted_area(opt.metric) : domain.area() / (sp * sp);
  const Raster& I = *opt.importance;
  if (!domain.has_raster() || I.width != domain.raster_width() ||
      I.height != domain.raster_height() || I.channels != 1)
    throw InputError("the importance field must be one channel on the domain's pixel grid");
  double imax = opt.importance_max;
  if (!(imax > 0))
    for (float v : I.data) imax = std::max(imax, double(v));
  if (!(imax > 0)) return 0;
  const double floor_importance = 1.0 / (opt.max_radius_ratio * opt.max_radius_ratio);
  const Raster element = lifted ? domain.area_element_raster(opt.metric) : Raster();
  double s = 0;
  for (std::size_t i = 0; i < I.pixels(); ++i) {
    if (!(I.data[i] > 0)) continue;
    const double ieff = std::clamp(double(I.data[i]) / imax, floor_importance, 1.0);
    s += float((element.empty() ? 1.0f : element.data[i]) * ieff);
  }
  return s * px2;
}

}  // namespace bbn
