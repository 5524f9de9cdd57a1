// vgrade.Job, vgrade.load_job and the helpers every binding shares.
#include <filesystem>

#include "core/error.hpp"
#include "io/job_file.hpp"
#include "pipeline/job_runner.hpp"
#include "py_common.hpp"

namespace vgrade::python {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");

DoubleArray points_array(const py::handle& obj, const char* what) {
  DoubleArray a = DoubleArray::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw InputError("", what, "expected an (N, 3) array of float coordinates");
  }
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw InputError("", what, "expected an (N, 3) array, got shape " +
                                   py::str(py::tuple(py::cast(std::vector<py::ssize_t>(
                                               a.shape(), a.shape() + a.ndim()))))
                                       .cast<std::string>());
  return a;
}

std::span<const Vec3> as_points(const DoubleArray& a) {
  return {reinterpret_cast<const Vec3*>(a.data()), static_cast<std::size_t>(a.shape(0))};
}

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

std::string json_dumps(const py::handle& obj) {
  return py::module_::import("json").attr("dumps")(obj).cast<std::string>();
}

std::string as_path(const py::handle& obj) {
  return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
}

std::shared_ptr<const io::Job> as_job(const py::handle& obj) {
  if (py::isinstance<io::Job>(obj)) return obj.cast<std::shared_ptr<io::Job>>();
  const std::string path = as_path(obj);
  py::gil_scoped_release release;
  return std::make_shared<const io::Job>(io::load_job(path));
}

namespace {

py::list part_list(const io::Job& job) {
  py::list parts;
  for (const io::Part& p : job.parts) {
    py::dict d;
    d["name"] = p.name;
    d["role"] = std::string(io::to_string(p.role));
    d["mesh"] = p.mesh.string();
    parts.append(d);
  }
  return parts;
}

}  // namespace

void bind_job(py::module_& m) {
  py::class_<io::Job, std::shared_ptr<io::Job>>(
      m, "Job", "A validated job (docs/job-format.md); vgrade.load_job or Job.from_dict.")
      .def_static(
          "from_dict",
          [](const py::dict& d, py::object base_dir, const std::string& source) {
            const std::string text = json_dumps(d);
            const std::filesystem::path folder =
                base_dir.is_none() ? std::filesystem::current_path()
                                   : std::filesystem::path(as_path(base_dir));
            py::gil_scoped_release release;
            return std::make_shared<io::Job>(io::parse_job(text, source, folder));
          },
          py::arg("d"), py::arg("base_dir") = py::none(), py::arg("source") = "<dict>",
          "A job from a dict with a job file's keys. Relative paths resolve against base_dir "
          "(default: the current folder); errors name `source` as their file.")
      .def_property_readonly("name", [](const io::Job& j) { return j.name; })
      .def_property_readonly("source", [](const io::Job& j) { return j.source.string(); })
      .def_property_readonly("folder", [](const io::Job& j) { return j.folder.string(); })
      .def_property_readonly("parts", [](const io::Job& j) { return part_list(j); },
                             "[{name, role, mesh}] in file order")
      .def_property_readonly("channels",
                             [](const io::Job& j) {
                               std::vector<std::string> names;
                               for (const auto& c : j.channels) names.push_back(c.name);
                               return names;
                             })
      .def(
          "validate",
          [](const io::Job& j) {
            std::vector<std::string> warnings;
            {
              py::gil_scoped_release release;
              pipeline::check_job(j, &warnings);
            }
            return warnings;
          },
          "What `vgrade validate` checks (meshes load and place, layer count, fields compile, "
          "voxel budget; nothing sliced or built). Returns the warnings; raises InputError.")
      .def("__repr__", [](const io::Job& j) {
        return "<vgrade.Job '" + j.name + "' from " + j.source.string() + ">";
      });

  m.def(
      "load_job",
      [](const py::object& path) {
        const std::string p = as_path(path);
        py::gil_scoped_release release;
        return std::make_shared<io::Job>(io::load_job(p));
      },
      py::arg("path"), "Reads and validates a job file (as `vgrade run` does).");
}

}  // namespace vgrade::python
