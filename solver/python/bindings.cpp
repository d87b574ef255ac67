// The Python module's native part, `ordinate._native`: the command line's own `run` and
// `check` (solver/app/commands.hpp), called with the deck as a path or as text, plus a
// reader of the fields a run wrote. The Python package (ordinate/__init__.py) turns their
// results into Result and Plan objects and raises DeckError; everything here returns
// plain values, so that a run from Python takes exactly the command line's path and
// writes the same bits.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <vtkCellData.h>
#include <vtkDataArraySelection.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataReader.h>

#include <csignal>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/app/commands.hpp"
#include "solver/io/build_id.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/problem/interruption.hpp"

namespace py = pybind11;

namespace {

/// A deck error or a material error: the Python package raises DeckError for it.
struct DeckFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

extern "C" void stop_on_signal(int) { ordinate::request_stop(); }

/// One run or check at a time in the process: they share its signal handlers, the stop
/// flag, the output lock and PETSc's start. A second Python thread waits (without the
/// GIL, so that the first can finish).
std::mutex& process_state() {
  static std::mutex m;
  return m;
}

/// While a run holds the process, SIGINT and SIGTERM ask it to stop at its next safe
/// point (as on the command line, but a second signal does not kill the interpreter);
/// Python's own handlers come back afterwards.
class StopOnSignal {
 public:
  StopOnSignal() {
    ordinate::stop_flag().store(false);
    struct sigaction stop {};
    stop.sa_handler = stop_on_signal;
    sigemptyset(&stop.sa_mask);
    sigaction(SIGINT, &stop, &saved_int_);
    sigaction(SIGTERM, &stop, &saved_term_);
  }
  ~StopOnSignal() {
    sigaction(SIGINT, &saved_int_, nullptr);
    sigaction(SIGTERM, &saved_term_, nullptr);
    ordinate::stop_flag().store(false);  // the run has reported it; later calls start clear
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  struct sigaction saved_int_ {};
  struct sigaction saved_term_ {};
};

ordinate::app::RunArguments arguments(const std::string& deck, const std::string& text,
                                      const std::vector<std::string>& overrides, int threads) {
  ordinate::app::RunArguments args;
  args.deck = deck;
  args.deck_text = text;
  args.overrides = overrides;
  args.threads = threads;
  return args;
}

/// `ordinate run`: (exit code, message of a refused or failed run, interrupted).
py::tuple run(const std::string& deck, const std::string& text,
              const std::vector<std::string>& overrides, int threads, const std::string& out,
              bool quiet, bool estimate_error) {
  ordinate::app::RunArguments args = arguments(deck, text, overrides, threads);
  args.out_dir = out;
  args.quiet = quiet;
  args.estimate_error = estimate_error;
  std::string failure;
  args.failure = &failure;
  int code = 0;
  bool interrupted = false;
  {
    const py::gil_scoped_release unlocked;  // first: a thread waiting below holds no GIL
    const std::lock_guard<std::mutex> one_at_a_time(process_state());
    const StopOnSignal signals;
    code = ordinate::app::run_command(args);
    interrupted = ordinate::stop_requested();
  }
  std::fflush(stdout);
  return py::make_tuple(code, failure, interrupted);
}

/// `ordinate check` as data.
py::dict check(const std::string& deck, const std::string& text,
               const std::vector<std::string>& overrides, int threads) {
  ordinate::app::CheckedPlan plan;
  try {
    const py::gil_scoped_release unlocked;
    const std::lock_guard<std::mutex> one_at_a_time(process_state());
    ordinate::stop_flag().store(false);
    plan = ordinate::app::plan_of(arguments(deck, text, overrides, threads));
  } catch (const ordinate::io::DeckError& e) {
    throw DeckFailure(e.what());
  } catch (const ordinate::MaterialError& e) {
    throw DeckFailure(e.what());
  }
  py::dict d;
  d["name"] = plan.name;
  d["dimension"] = plan.dimension;
  d["threads"] = plan.threads;
  d["cells"] = plan.size.cells;
  d["ordinates"] = plan.size.ordinates;
  d["bins"] = plan.size.bins;
  d["unknowns"] = plan.size.unknowns();
  d["memory_bytes"] = plan.size.memory_bytes;
  py::list effects;
  for (const ordinate::Effect& e : plan.effects) {
    py::dict one;
    one["name"] = e.name;
    one["on"] = e.on;
    one["reason"] = e.reason;
    effects.append(one);
  }
  d["effects"] = effects;
  d["beams"] = plan.beams;
  d["warnings"] = plan.warnings;
  d["refusal"] = plan.refusal;
  d["estimated_seconds"] = plan.estimated_seconds;
  d["grind_ns"] = plan.grind_ns;
  d["sweeps"] = plan.sweeps;
  d["solves"] = plan.solves;
  d["pilot_converged"] = plan.pilot_converged;
  return d;
}

/// One cell array of a .vti the run wrote, as a numpy array over VTK's own buffer (no
/// copy): shape (nx, ny, nz, components) in Fortran order, so that a[i, j, k] is cell
/// (i, j, k) as the file stores it (x fastest); the package drops the axes the grid lacks.
py::array read_cell_array(const std::string& path, const std::string& name) {
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->UpdateInformation();
  vtkDataArraySelection* cells = reader->GetCellDataArraySelection();
  if (!cells->ArrayExists(name.c_str())) throw std::invalid_argument("no field " + name);
  cells->DisableAllArrays();
  reader->GetPointDataArraySelection()->DisableAllArrays();
  cells->EnableArray(name.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  vtkSmartPointer<vtkDoubleArray> array =
      image ? vtkDoubleArray::SafeDownCast(image->GetCellData()->GetArray(name.c_str())) : nullptr;
  if (!array) throw std::runtime_error("cannot read " + name + " (Float64) from " + path);
  int dims[3];
  image->GetDimensions(dims);
  const py::ssize_t components = array->GetNumberOfComponents();
  std::vector<py::ssize_t> shape, strides;
  py::ssize_t stride = static_cast<py::ssize_t>(sizeof(double)) * components;
  for (int a = 0; a < 3; ++a) {
    const py::ssize_t n = dims[a] > 1 ? dims[a] - 1 : 1;
    shape.push_back(n);
    strides.push_back(stride);
    stride *= n;
  }
  shape.push_back(components);
  strides.push_back(static_cast<py::ssize_t>(sizeof(double)));
  if (array->GetNumberOfTuples() != shape[0] * shape[1] * shape[2])
    throw std::runtime_error(path + ": " + name + " does not match the image's extent");
  auto* owner = new vtkSmartPointer<vtkDoubleArray>(array);
  py::capsule keep(owner, [](void* p) { delete static_cast<vtkSmartPointer<vtkDoubleArray>*>(p); });
  return py::array(py::dtype::of<double>(), shape, strides, array->GetPointer(0), keep);
}

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() = "Ordinate's native part: use the ordinate package";
  py::register_exception<DeckFailure>(m, "DeckFailure", PyExc_ValueError);
  m.def("run", &run, py::arg("deck"), py::arg("text"), py::arg("overrides"), py::arg("threads"),
        py::arg("out"), py::arg("quiet"), py::arg("estimate_error"));
  m.def("check", &check, py::arg("deck"), py::arg("text"), py::arg("overrides"),
        py::arg("threads"));
  m.def("read_cell_array", &read_cell_array, py::arg("path"), py::arg("name"));
  m.attr("version") = ORDINATE_VERSION;
  m.attr("commit") = ordinate::build_commit();
}
