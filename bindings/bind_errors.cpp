// Exception mapping: InvalidInput -> ValueError (pybind11's std::invalid_argument rule),
// DataError -> turbojav_core.DataError (with .file, .line), SolverError ->
// turbojav_core.SolverError (with .flag, .t_s). Messages are the engine's, unchanged.
#include "common.hpp"
#include "turbojav/errors.hpp"

namespace turbojav::py_bindings {

namespace {
// Exception types live for the whole process (never destroyed: no teardown-order issues).
PyObject* g_data_error = nullptr;
PyObject* g_solver_error = nullptr;

void raise_with(PyObject* type, const char* what, const py::dict& attrs) {
  py::object inst = py::reinterpret_steal<py::object>(PyObject_CallFunction(type, "s", what));
  if (!inst) return;  // Python error already set
  for (auto item : attrs) PyObject_SetAttr(inst.ptr(), item.first.ptr(), item.second.ptr());
  PyErr_SetObject(type, inst.ptr());
}
}  // namespace

void bind_errors(py::module_& m) {
  g_data_error = PyErr_NewExceptionWithDoc(
      "turbojav_core.DataError",
      "A file's content is unusable; the message names the file and line.\n"
      "Attributes: file (str), line (int, 0 if not a line).",
      PyExc_RuntimeError, nullptr);
  g_solver_error = PyErr_NewExceptionWithDoc(
      "turbojav_core.SolverError",
      "A numerical solver (CVODE, NLopt) gave up.\n"
      "Attributes: flag (int, the solver's return flag), t_s (float, time reached [s]).",
      PyExc_RuntimeError, nullptr);
  m.attr("DataError") = py::handle(g_data_error);
  m.attr("SolverError") = py::handle(g_solver_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DataError& e) {
      py::dict a;
      a["file"] = e.file();
      a["line"] = e.line();
      raise_with(g_data_error, e.what(), a);
    } catch (const SolverError& e) {
      py::dict a;
      a["flag"] = e.flag();
      a["t_s"] = e.t_s();
      raise_with(g_solver_error, e.what(), a);
    }
  });
}

}  // namespace turbojav::py_bindings
