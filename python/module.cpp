// The `vgrade` Python module: the library's pipeline functions, called as the CLI calls them.
#include <cctype>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "py_common.hpp"

namespace vgrade::python {

namespace {

/// The exception class vgrade.InputError (a ValueError), set once at import.
PyObject* input_error_type = nullptr;

/// Reads "line N" or "line N, column M" at the start of `field`; false for a JSON path.
bool parse_line_locator(const std::string& field, long* line, long* column) {
  if (field.rfind("line ", 0) != 0) return false;
  std::size_t pos = 5;
  if (pos >= field.size() || !std::isdigit(static_cast<unsigned char>(field[pos]))) return false;
  *line = std::strtol(field.c_str() + pos, nullptr, 10);
  const std::size_t col = field.find(", column ");
  if (col != std::string::npos) *column = std::strtol(field.c_str() + col + 9, nullptr, 10);
  return true;
}

/// Raises vgrade.InputError for `e`: .file (the file or option at fault), .path (the JSON path
/// or parameter), .line and .column (text formats), .message; str() is what the CLI prints.
/// Text of a message as Python str; bytes that are not UTF-8 (a job file's own) become U+FFFD.
py::str text(const std::string& s) {
  return py::reinterpret_steal<py::str>(
      PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "replace"));
}

void raise_input_error(const InputError& e) {
  py::object type = py::reinterpret_borrow<py::object>(input_error_type);
  py::object exc = type(text(e.what()));
  long line = -1, column = -1;
  const bool located = parse_line_locator(e.field(), &line, &column);
  auto or_none = [](const std::string& s) -> py::object {
    return s.empty() ? py::none() : py::object(text(s));
  };
  exc.attr("file") = or_none(e.source());
  exc.attr("path") = located ? py::none() : or_none(e.field());
  exc.attr("line") = line >= 0 ? py::object(py::int_(line)) : py::none();
  exc.attr("column") = column >= 0 ? py::object(py::int_(column)) : py::none();
  exc.attr("message") = text(e.message());
  PyErr_SetObject(input_error_type, exc.ptr());
}

}  // namespace

}  // namespace vgrade::python

PYBIND11_MODULE(vgrade, m) {
  namespace py = pybind11;
  using namespace vgrade::python;
  m.doc() =
      "vgrade: process planning for site-specific control in additive manufacturing.\n"
      "The same pipeline functions the vgrade command calls (docs/python.md).";
  m.attr("__version__") = VGRADE_VERSION;

  input_error_type = PyErr_NewExceptionWithDoc(
      "vgrade.InputError",
      "Bad input: .file (file or option at fault), .path (JSON path or parameter, or None), "
      ".line and .column (for text formats, else None), .message.",
      PyExc_ValueError, nullptr);
  m.attr("InputError") = py::reinterpret_borrow<py::object>(input_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const vgrade::InputError& e) {
      raise_input_error(e);
    } catch (const vgrade::Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    }
  });

  bind_job(m);
  bind_mesh(m);
  bind_fields(m);
  bind_run(m);
}
