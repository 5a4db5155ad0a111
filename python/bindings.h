#pragma once
// The parts of the `grainflow` Python module, one per concern; module.cpp calls each.

#include <pybind11/pybind11.h>

namespace grainflow::python {

void bind_correlate(pybind11::module_& m);  // correlate_binding.cpp
void bind_synth(pybind11::module_& m);      // synth_binding.cpp
void bind_readers(pybind11::module_& m);    // read_binding.cpp
void bind_series(pybind11::module_& m);     // series_binding.cpp

}  // namespace grainflow::python
