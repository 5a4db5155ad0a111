// The `grainflow` Python module: the DIC engine, the synthetic speckle series and the
// result readers of the libraries, called from Python with NumPy arrays in and out.
// Errors keep the library's message (naming the file, key or value) and its kind:
// grainflow.ConfigError is a ValueError, InputError and OutputError are OSErrors.

#include <pybind11/pybind11.h>

#include "bindings.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/dic/field.h"

namespace py = pybind11;

PYBIND11_MODULE(grainflow, m) {
  m.doc() =
      "grainflow: digital image correlation, synthetic speckle series and the result files "
      "of the grainflow program, with NumPy arrays. Lengths in px or m, times in s, as the "
      "units dicts say.";
  m.attr("__version__") = GRAINFLOW_MODULE_VERSION;
  m.attr("status_legend") = grainflow::dic::status_legend();

  // Python users read the files of runs that are still writing them (a notebook watching
  // a simulation), and a reader must not keep the writer from its file: no HDF5 lock.
  grainflow::h5::set_read_file_locking(false);

  py::register_exception<grainflow::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<grainflow::InputError>(m, "InputError", PyExc_OSError);
  py::register_exception<grainflow::OutputError>(m, "OutputError", PyExc_OSError);

  grainflow::python::bind_correlate(m);
  grainflow::python::bind_series(m);
  grainflow::python::bind_synth(m);
  grainflow::python::bind_readers(m);
}
