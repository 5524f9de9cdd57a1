// vgrade.FieldSet (a job's fields as `vgrade fields slice` samples them) and vgrade.read_exr.
#include <optional>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "io/exr_io.hpp"
#include "pipeline/field_slice.hpp"
#include "py_common.hpp"

namespace vgrade::python {

namespace {

/// A job and its built fields.
struct PyFieldSet {
  std::shared_ptr<const io::Job> job;
  std::shared_ptr<const pipeline::JobFields> fields;
};

ExecutionPolicy policy_for(int threads) {
  if (threads < 0) throw InputError("", "threads", "must be 0 (all cores) or more");
  return threads == 1 ? ExecutionPolicy::Seq : ExecutionPolicy::Par;
}

py::tuple vec_tuple(const Vec3& v) { return py::make_tuple(v.x, v.y, v.z); }

py::array_t<double> sample_points(const PyFieldSet& fs, const py::handle& points,
                                  const std::string& name, bool distance,
                                  std::optional<int> layer, int threads) {
  const DoubleArray pts = points_array(points, "points");
  std::size_t index = 0;
  if (distance) {
    const auto k = fs.fields->find_part(name);
    if (!k) throw InputError(fs.job->source.string(), "parts", "no part named '" + name + "'");
    index = *k;
  } else {
    const auto c = fs.fields->find_channel(name);
    if (!c)
      throw InputError(fs.job->source.string(), "channels", "no channel named '" + name + "'");
    index = *c;
  }
  const auto n = static_cast<py::ssize_t>(pts.shape(0));
  py::array_t<double> out(n);
  const std::span<double> o(out.mutable_data(), static_cast<std::size_t>(n));
  const std::span<const Vec3> p = as_points(pts);
  const ExecutionPolicy policy = policy_for(threads);
  py::gil_scoped_release release;
  ThreadLimit limit(threads);
  if (distance)
    fs.fields->sample_sdf(index, p, o, policy);
  else
    fs.fields->sample(index, p, o, layer, policy);
  return out;
}

/// The frame of a field slice: origin (top-left corner), axes, pixel size, plane, layer.
py::dict frame_dict(const Vec3& origin, const Vec3& u, const Vec3& v, double pixel_mm,
                    int width, int height) {
  py::dict f;
  f["origin"] = vec_tuple(origin);
  f["u_axis"] = vec_tuple(u);
  f["v_axis"] = vec_tuple(v);
  f["pixel_mm"] = pixel_mm;
  f["width"] = width;
  f["height"] = height;
  return f;
}

py::dict exr_dict(io::ExrImage&& image) {
  py::dict channels;
  for (io::ExrChannel& c : image.channels)
    channels[py::str(c.name)] =
        owning_array(std::move(c.values), {py::ssize_t{image.height}, py::ssize_t{image.width}});
  py::dict attributes;
  for (const auto& [key, value] : image.attributes)
    std::visit(
        [&, &key = key](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, Vec3>)
            attributes[py::str(key)] = vec_tuple(v);
          else
            attributes[py::str(key)] = v;
        },
        value);
  py::dict out;
  out["width"] = image.width;
  out["height"] = image.height;
  out["channels"] = channels;
  out["attributes"] = attributes;
  auto attr = [&](const char* k) { return image.attributes.find(k); };
  const auto o = attr("vgrade.origin"), u = attr("vgrade.u_axis"), v = attr("vgrade.v_axis"),
             p = attr("vgrade.pixel_mm");
  const auto end = image.attributes.end();
  if (o != end && u != end && v != end && p != end &&
      std::holds_alternative<Vec3>(o->second) && std::holds_alternative<Vec3>(u->second) &&
      std::holds_alternative<Vec3>(v->second) && std::holds_alternative<double>(p->second)) {
    py::dict f = frame_dict(std::get<Vec3>(o->second), std::get<Vec3>(u->second),
                            std::get<Vec3>(v->second), std::get<double>(p->second), image.width,
                            image.height);
    if (const auto pl = attr("vgrade.plane"); pl != end && std::holds_alternative<std::string>(pl->second))
      f["plane"] = std::get<std::string>(pl->second);
    if (const auto l = attr("vgrade.layer"); l != end && std::holds_alternative<int>(l->second))
      f["layer"] = std::get<int>(l->second);
    out["frame"] = f;
  } else {
    out["frame"] = py::none();
  }
  return out;
}

}  // namespace

void bind_fields(py::module_& m) {
  py::class_<PyFieldSet>(m, "FieldSet",
                         "A job's fields as `vgrade fields slice` samples them: every channel "
                         "on distance grids and every part's signed distance.")
      .def(py::init([](const py::object& job, int threads) {
             PyFieldSet fs;
             fs.job = as_job(job);
             policy_for(threads);
             py::gil_scoped_release release;
             ThreadLimit limit(threads);
             fs.fields = std::make_shared<const pipeline::JobFields>(*fs.job);
             return fs;
           }),
           py::arg("job"), py::kw_only(), py::arg("threads") = 0,
           "Builds the fields of `job` (a Job or a job file path).")
      .def_property_readonly("channels",
                             [](const PyFieldSet& fs) { return fs.fields->channel_names(); })
      .def_property_readonly("parts",
                             [](const PyFieldSet& fs) {
                               std::vector<std::string> names;
                               for (const auto& p : fs.fields->parts()) names.push_back(p.name);
                               return names;
                             })
      .def("layer_at", [](const PyFieldSet& fs, double z) { return fs.fields->layer_at(z); },
           py::arg("z"), "The build layer a job-frame height falls in (for `layer` in formulas).")
      .def(
          "sample",
          [](const PyFieldSet& fs, const std::string& channel, const py::object& points,
             std::optional<int> layer, int threads) {
            return sample_points(fs, points, channel, false, layer, threads);
          },
          py::arg("channel"), py::arg("points"), py::kw_only(), py::arg("layer") = py::none(),
          py::arg("threads") = 0,
          "Channel values at (N, 3) points (job frame, mm; no copy for C-contiguous float64), "
          "each on the layer its height falls in unless `layer` is given. (N,) float64.")
      .def(
          "sdf",
          [](const PyFieldSet& fs, const std::string& part, const py::object& points,
             int threads) { return sample_points(fs, points, part, true, std::nullopt, threads); },
          py::arg("part"), py::arg("points"), py::kw_only(), py::arg("threads") = 0,
          "Signed distance to a part (mm, negative inside) at (N, 3) points. (N,) float64.")
      .def(
          "slice",
          [](const PyFieldSet& fs, const std::string& plane, double resolution, double margin,
             int threads) {
            pipeline::FieldSliceOptions options;
            options.resolution_mm = resolution;
            options.margin_mm = margin;
            policy_for(threads);
            pipeline::FieldSlice s;
            try {
              options.plane = pipeline::parse_slice_plane(plane);
              py::gil_scoped_release release;
              ThreadLimit limit(threads);
              s = pipeline::slice_fields(*fs.job, *fs.fields, options);
            } catch (const InputError& e) {
              // The library names the CLI's flag or its own parameter; here the argument.
              if (e.source() == "--plane")
                throw InputError("FieldSet.slice", "plane", e.message());
              if (e.param() == Param::SliceResolution)
                throw InputError("FieldSet.slice", "resolution", e.message());
              throw;
            }
            py::dict channels;
            for (std::size_t c = 0; c < s.names.size(); ++c)
              channels[py::str(s.names[c])] =
                  owning_array(std::move(s.values[c]), {py::ssize_t{s.height}, py::ssize_t{s.width}});
            py::dict frame = frame_dict(s.origin, s.u_axis, s.v_axis, s.pixel_mm, s.width, s.height);
            frame["plane"] = plane;
            frame["layer"] = s.layer;
            py::dict out;
            out["channels"] = channels;
            out["frame"] = frame;
            return out;
          },
          py::arg("plane"), py::kw_only(), py::arg("resolution") = 0.0, py::arg("margin") = 2.0,
          py::arg("threads") = 0,
          "The plane as `vgrade fields slice` samples it: {'channels': {name: (H, W) float32}, "
          "'frame': {origin, u_axis, v_axis, pixel_mm, width, height, plane, layer}}. Pixel "
          "(i, j) (row j from the top) is centred at origin + (i+0.5)·p·u − (j+0.5)·p·v.");

  m.def(
      "read_exr",
      [](const py::object& path) {
        const std::string p = as_path(path);
        io::ExrImage image;
        {
          py::gil_scoped_release release;
          image = io::read_exr(p);
        }
        return exr_dict(std::move(image));
      },
      py::arg("path"),
      "Reads a float EXR: {'width', 'height', 'channels': {name: (H, W) float32}, "
      "'attributes': {...}, 'frame': the field-slice frame of its header, or None}.");
}

}  // namespace vgrade::python
