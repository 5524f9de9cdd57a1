#pragma once
/// \file py_common.hpp
/// Shared helpers of the Python module: numpy views of C++ buffers (no copies), points in,
/// JSON text to Python objects, and the job argument every call accepts (a Job or a path).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "io/job_file.hpp"

namespace vgrade::python {

namespace py = pybind11;

/// A C-contiguous float64 array: what points arrive as (a copy only when the caller's array is
/// not already one).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A numpy array over the elements of `values` (moved to the heap and owned by the array),
/// with `shape` (its product must be the element count times `per_element`).
template <class T, class Scalar = T>
py::array_t<Scalar> owning_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<Scalar>(shape, reinterpret_cast<const Scalar*>(heap->data()), owner);
}

/// `obj` as (N, 3) points: a view of the caller's memory when it is C-contiguous float64.
/// Throws InputError naming `what` for any other shape.
DoubleArray points_array(const py::handle& obj, const char* what);
/// The points of an array from points_array (Vec3 is three packed doubles).
std::span<const Vec3> as_points(const DoubleArray& a);

/// Python's json.loads(text).
py::object json_loads(const std::string& text);
/// Python's json.dumps(obj).
std::string json_dumps(const py::handle& obj);

/// A Job, or a path (str or os.PathLike) to a job file, loaded.
std::shared_ptr<const io::Job> as_job(const py::handle& obj);
/// A str or os.PathLike as a filesystem path.
std::string as_path(const py::handle& obj);

/// The sub-module bindings (py_job.cpp, py_mesh.cpp, py_fields.cpp, py_run.cpp).
void bind_job(py::module_& m);
void bind_mesh(py::module_& m);
void bind_fields(py::module_& m);
void bind_run(py::module_& m);

}  // namespace vgrade::python
