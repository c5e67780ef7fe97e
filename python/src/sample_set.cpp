#include "sample_set.hpp"

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "args.hpp"
#include "arrays.hpp"
#include "bbn/io/output.hpp"
#include "bbn/io/points_csv.hpp"

namespace bbn::python {

namespace {

// A read-only (rows, cols) view of `data` that keeps `owner` (the SampleSet object) alive; cols 0:
// a 1-D array.
py::array view(const double* data, std::size_t rows, std::size_t cols, const py::object& owner) {
  py::array_t<double> a =
      cols == 0
          ? py::array_t<double>({py::ssize_t(rows)}, {py::ssize_t(sizeof(double))}, data, owner)
          : py::array_t<double>({py::ssize_t(rows), py::ssize_t(cols)},
                                {py::ssize_t(cols * sizeof(double)), py::ssize_t(sizeof(double))},
                                data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

const SampleSet& of(const py::object& self) {
  return *self.cast<const PySampleSet&>().samples;
}

}  // namespace

SampleSet from_arrays(const py::handle& positions, const py::handle& features,
                      const py::handle& radius, std::size_t min_rows, const char* name, int dim,
                      std::size_t feature_cols) {
  const Matrix p = as_matrix(positions, name, std::size_t(dim), min_rows);
  SampleSet s(dim, 0);
  s.positions = p.copy();
  if (!features.is_none()) {
    const bool flat = feature_cols <= 1 && py::isinstance<py::array>(features) &&
                      py::reinterpret_borrow<py::array>(features).ndim() == 1;
    const Matrix f =
        flat ? as_vector(features, "features", 1) : as_matrix(features, "features", feature_cols);
    if (f.rows != p.rows)
      throw py::value_error(
          fmt::format("features has {} rows, {} {}: one row a sample", f.rows, name, p.rows));
    s.feature_dim = int(f.cols);
    s.features = f.copy();
  }
  if (!radius.is_none()) {
    const Matrix r = as_vector(radius, "radius", 1);
    if (r.rows != p.rows)
      throw py::value_error(
          fmt::format("radius has {} values, {} {} rows: one a sample", r.rows, name, p.rows));
    for (std::size_t i = 0; i < r.rows; ++i)
      if (!(r.data[i] > 0))
        throw py::value_error(
            fmt::format("radius[{}] is {}: a conflict radius must be positive", i, r.data[i]));
    s.radius = r.copy();
  }
  return s;
}

py::object make_sample_set(SampleSet&& s, py::object report, std::vector<std::string> notes) {
  return py::cast(PySampleSet{std::make_shared<const SampleSet>(std::move(s)), std::move(report),
                              std::move(notes)});
}

SampleSet as_points(const py::handle& points, const py::handle& features) {
  if (py::isinstance<PySampleSet>(points)) {
    if (!features.is_none())
      throw py::value_error("features must be None when points is a SampleSet (it has its own)");
    const SampleSet& s = of(py::reinterpret_borrow<py::object>(points));
    if (s.size() < 2)
      throw py::value_error(fmt::format("points has {} samples: at least 2 needed", s.size()));
    return s;
  }
  if (!py::isinstance<py::array>(points))
    throw py::type_error(
        fmt::format("points must be a bbn.SampleSet or a float64 (N, 2) NumPy array, got {}",
                    py::str(py::type::of(points).attr("__name__")).cast<std::string>()));
  return from_arrays(points, features, py::none(), 2, "points");
}

void register_sample_set(py::module_& m) {
  py::class_<PySampleSet>(m, "SampleSet", R"doc(
A set of 2-D samples: what bbn.sample returns (and what bbn.rho, bbn.spectrum, bbn.dda take).

SampleSet(positions, features=None, radius=None) wraps arrays of your own: positions float64
(N, 2), features float64 (N, k) or (N,), radius float64 (N,) (per-sample conflict radii), all
C-contiguous and finite (copied).

Attributes (read-only NumPy views):
    positions  (N, 2) float64, normalised coordinates (unit area, origin top-left, y down)
    features   (N, k) float64 (k = 0 without a feature field, 1 grey, 3 RGB)
    radius     (N,) float64 per-sample conflict radius r(s) (adaptive runs), or None
    report     dict with the keys of `bbn sample --report` (empty for a set made from arrays)
    notes      list of str: the run's notes ("note: the domain saturated; radius reduced ...")
)doc")
      .def(py::init([](const py::handle& positions, const py::handle& features,
                       const py::handle& radius) {
             return PySampleSet{std::make_shared<const SampleSet>(
                                    from_arrays(positions, features, radius, 1, "positions")),
                                py::dict(),
                                {}};
           }),
           py::arg("positions"), py::arg("features") = py::none(), py::arg("radius") = py::none())
      .def_property_readonly(
          "positions",
          [](const py::object& self) {
            const SampleSet& s = of(self);
            return view(s.positions.data(), s.size(), std::size_t(s.position_dim), self);
          },
          "(N, 2) float64 positions (read-only view)")
      .def_property_readonly(
          "features",
          [](const py::object& self) {
            const SampleSet& s = of(self);
            if (s.feature_dim == 0)
              return py::array(py::array_t<double>(
                  std::vector<py::ssize_t>{py::ssize_t(s.size()), py::ssize_t(0)}));
            return view(s.features.data(), s.size(), std::size_t(s.feature_dim), self);
          },
          "(N, k) float64 features (read-only view; k = 0 without a feature field)")
      .def_property_readonly(
          "radius",
          [](const py::object& self) -> py::object {
            const SampleSet& s = of(self);
            if (!s.adaptive()) return py::none();
            return view(s.radius.data(), s.size(), 0, self);
          },
          "(N,) float64 per-sample conflict radius (adaptive runs), or None")
      .def_property_readonly(
          "report", [](const PySampleSet& s) { return s.report; },
          "dict: the keys of `bbn sample --report` (command, n, seconds, rho, radius, ...)")
      .def_property_readonly(
          "notes", [](const PySampleSet& s) { return py::cast(s.notes); },
          "list of str: the run's notes and warnings, as the CLI prints them after 'bbn: ' "
          "(the warnings are also raised as RuntimeWarning)")
      .def("__len__", [](const PySampleSet& s) { return s.samples->size(); })
      .def("__repr__",
           [](const PySampleSet& p) {
             const SampleSet& s = *p.samples;
             std::string extra;
             const py::dict r = p.report;
             for (const char* k : {"domain", "feature", "sigma_v", "seed", "rho"})
               if (r.contains(k))
                 extra += fmt::format(", {}={}", k, py::repr(r[k]).cast<std::string>());
             return fmt::format("SampleSet(n={}, features={}{}{})", s.size(), s.feature_dim,
                                s.adaptive() ? ", adaptive" : "", extra);
           })
      .def(
          "to_csv",
          [](const PySampleSet& p, const py::handle& path) {
            const std::string target = as_path(path, "path");
            const std::shared_ptr<const SampleSet> s = p.samples;
            py::gil_scoped_release release;
            io::write_output(target, io::Format::Csv, io::format_points(*s));
          },
          py::arg("path"), R"doc(
Writes the samples as `bbn sample -o PATH` does: CSV x,y[,v0..][,radius] with a header,
shortest round-trip numbers (np.loadtxt(path, delimiter=",", skiprows=1) reads them back
exactly), through the CLI's output layer (written to a temporary, then renamed into place; '-'
is standard output; the extension must be .csv). ValueError for a path that cannot be written.
)doc");
}

}  // namespace bbn::python
