// The `limbwave` Python module (pybind11): scenarios, trials, maps and campaigns from Python.
//
//   import limbwave
//   sc = limbwave.load_scenario("assets/scenarios/fig2_falling_ball.yaml", sets=["planner.r=48"])
//   r = limbwave.run_trial(sc, "gcm-h3")            # the result record, as a dict
//   m = limbwave.build_map(sc)                       # m.G, m.classes, m.trajectory: NumPy arrays
//   s = limbwave.bench(["free-fall"], ["gcm-h3", "pf-khatib"], trials=20, out="runs/x")
//
// Errors in scenario files raise limbwave.ScenarioError, whose `diagnostics` are (file, line,
// column, message) tuples and whose text is the FILE:LINE:COL report `limbwave validate` prints.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "limbwave/gcm.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/scenario_json.hpp"
#include "limbwave/sim/campaign.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

namespace py = pybind11;
using namespace limbwave;

namespace {

// JSON text → a Python object, through the json module (the record is small; one conversion).
py::object from_json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

PyObject* g_scenario_error = nullptr;

[[noreturn]] void raise_diagnostics(const std::vector<sim::Diagnostic>& ds) {
  py::list items;
  for (const auto& d : ds) items.append(py::make_tuple(d.file, d.line, d.col, d.message));
  py::object err = py::reinterpret_borrow<py::object>(g_scenario_error)(sim::report(ds));
  err.attr("diagnostics") = items;
  PyErr_SetObject(g_scenario_error, err.ptr());
  throw py::error_already_set();
}

Scenario load(const std::string& path, const std::vector<std::string>& sets) {
  const sim::LoadResult r = sim::load_scenario_file(path, sets);
  if (!r.ok()) raise_diagnostics(r.diagnostics);
  return *r.scenario;
}

// A GCM map that owns its planner: the arrays it hands out view the planner's workspace.
struct Map {
  std::shared_ptr<GcmPlanner> planner;
  Plan plan;
};

// A per-cell value over the lattice as `limbwave map` exports it: [level, j, i] (H3) or [j, i]
// (H2), i and j from -r to r, without the solver's padding.
template <class T, class F>
py::array lattice_array(const Map& m, F value) {
  const Lattice& lat = m.planner->lattice();
  const int n = 2 * lat.r() + 1;
  py::array_t<T> a(lat.h3() ? std::vector<py::ssize_t>{lat.levels(), n, n} : std::vector<py::ssize_t>{n, n});
  T* o = a.mutable_data();
  for (int k = 0; k < lat.levels(); ++k)
    for (int j = -lat.r(); j <= lat.r(); ++j)
      for (int i = -lat.r(); i <= lat.r(); ++i) *o++ = value(lat.index(i, j, k));
  return a;
}

py::array lattice_copy_f(const Map& m) {
  const Lattice& lat = m.planner->lattice();
  const GcmData& ws = m.planner->workspace();
  return lattice_array<float>(m, [&](size_t c) { return lat.open()[c] ? ws.b[c] : std::numeric_limits<float>::quiet_NaN(); });
}

py::array lattice_classes(const Map& m) {
  const Lattice& lat = m.planner->lattice();
  const GcmData& ws = m.planner->workspace();
  return lattice_array<uint8_t>(m, [&](size_t c) -> uint8_t {
    return !lat.open()[c] ? 4 : (ws.flag[c] & kCellFrozen) ? ws.cls[c] : std::isfinite(ws.b[c]) ? 0 : 3;
  });
}

// b over the whole padded workspace, without a copy: a read-only view kept alive by the Map.
py::array lattice_b_view(py::object self) {
  const Map& m = self.cast<const Map&>();
  const Lattice& lat = m.planner->lattice();
  const GcmData& ws = m.planner->workspace();
  const std::vector<py::ssize_t> shape = {lat.nz(), lat.ny(), lat.nx()};
  const std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(sizeof(float)) * lat.nx() * lat.ny(),
                                            static_cast<py::ssize_t>(sizeof(float)) * lat.nx(), sizeof(float)};
  py::array a(py::dtype::of<float>(), shape, strides, ws.b.data(), self);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array trajectory(const Map& m) {
  const auto& pts = m.plan.trajectory.points;
  py::array_t<double> a({static_cast<py::ssize_t>(pts.size()), py::ssize_t{7}});
  auto v = a.mutable_unchecked<2>();
  for (size_t r = 0; r < pts.size(); ++r) {
    const PathPoint& p = pts[r];
    const double row[7] = {p.t, p.xh.x(), p.xh.y(), p.alpha, p.q[0], p.q[1], p.q[2]};
    for (int c = 0; c < 7; ++c) v(r, c) = row[c];
  }
  return a;
}

Map build_map(const Scenario& s, double at) {
  if (!(at >= 0 && at < s.world.duration))
    throw py::value_error("at = " + std::to_string(at) + " s is outside the trial (0 <= at < " +
                          std::to_string(s.world.duration) + ")");
  Scenario sc = s;
  for (Object& o : sc.objects) o = advance(o, at, sc.world.gravity);
  sc.world.duration -= at;
  Map m;
  m.planner = std::make_shared<GcmPlanner>(sc.limb, sc.planner);
  const double horizon = sc.planner.horizon > 0 ? sc.planner.horizon : sc.world.duration;
  py::gil_scoped_release release;
  m.plan = m.planner->plan(sc.initial, sc.objects, sc.world.gravity, horizon, sc.world.ground_z);
  return m;
}

py::object run_trial(const Scenario& s, const std::string& controller, const std::string& config, uint64_t seed,
                     double timeout) {
  sim::TrialOptions opt;
  opt.seed = seed;
  opt.config = config;
  opt.wall_timeout = timeout;
  sim::IsolatedTrial t;
  {
    py::gil_scoped_release release;  // the trial runs in a child process; Python threads go on
    t = sim::run_trial_isolated(s, controller, opt);
  }
  if (!t.started) throw py::value_error(t.error);
  return from_json(t.record.dump());
}

py::object bench(const std::vector<std::string>& suites, const std::vector<std::string>& controllers,
                 const std::string& out, std::optional<int> trials, uint64_t seed, std::optional<int> jobs,
                 const std::map<std::string, std::string>& configs, const std::vector<std::string>& sets, bool progress) {
  sim::CampaignArgs a;
  a.suites = suites;
  a.controllers = controllers;
  for (const auto& [k, v] : configs) a.configs.emplace_back(k, v);
  a.trials = trials;
  a.jobs = jobs;
  a.seed = seed;
  a.sets = sets;
  a.out = out;
  a.progress = progress;
  std::ostringstream o, e;
  int rc;
  {
    py::gil_scoped_release release;
    rc = sim::run_campaign(a, o, e);
  }
  if (rc == 2) throw py::value_error(e.str());
  if (rc != 0) throw std::runtime_error("limbwave bench failed (" + std::to_string(rc) + "): " + e.str());
  std::ifstream f(out + "/summary.json");
  std::stringstream text;
  text << f.rdbuf();
  return from_json(text.str());
}

}  // namespace

PYBIND11_MODULE(limbwave, m) {
  m.doc() =
      "limbwave: a planar limb that catches moving balls with a generalized cognitive map (a wave in the limb's "
      "handspace), in a Bullet world. Scenarios, headless trials, maps and catch-rate campaigns from Python.";
  g_scenario_error = PyErr_NewExceptionWithDoc(
      "limbwave.ScenarioError",
      "A scenario or suite file that cannot be used. str(e) is the FILE:LINE:COL report; e.diagnostics lists "
      "(file, line, column, message) tuples (line 0 when the problem has no position).",
      PyExc_ValueError, nullptr);
  m.attr("ScenarioError") = py::handle(g_scenario_error);
  m.attr("__version__") = LIMBWAVE_VERSION;

  py::class_<Scenario>(m, "Scenario", "A loaded, validated scenario (SI units, radians).")
      .def_readonly("name", &Scenario::name)
      .def_property_readonly("duration", [](const Scenario& s) { return s.world.duration; })
      .def_property_readonly("objects", [](const Scenario& s) {
        std::vector<std::string> n;
        for (const Object& o : s.objects) n.push_back(o.name);
        return n;
      }, "Object names, in file order.")
      .def("to_dict", [](const Scenario& s) { return from_json(scenario_to_json_text(s)); },
           "The scenario as the JSON that crosses the controller ABI (SI units, radians).")
      .def("__repr__", [](const Scenario& s) { return "<limbwave.Scenario '" + s.name + "'>"; });

  m.def("load_scenario", &load, py::arg("path"), py::arg("sets") = std::vector<std::string>{},
        "Loads and validates a scenario file; `sets` are `key.path=value` overrides as `--set` takes them. "
        "Raises ScenarioError with every problem.");
  m.def(
      "validate",
      [](const std::string& path, const std::vector<std::string>& sets) {
        py::list out;
        for (const auto& d : sim::load_scenario_file(path, sets).diagnostics)
          out.append(py::make_tuple(d.file, d.line, d.col, d.message));
        return out;
      },
      py::arg("path"), py::arg("sets") = std::vector<std::string>{},
      "The problems of a scenario file as (file, line, column, message) tuples; empty when it is valid.");
  m.def("run_trial", &run_trial, py::arg("scenario"), py::arg("controller"), py::arg("config") = "{}",
        py::arg("seed") = 0, py::arg("timeout") = 0.0,
        "Runs one closed-loop Bullet trial with a controller plugin (a name such as 'gcm-h3', or a path to a .so) in a "
        "child process, as `limbwave run` does, and returns its result record as a dict (outcome, contact, plans, "
        "timing, ...). A crashing controller gives outcome 'controller-error'; `timeout` (wall s, 0 = none) ends a "
        "hung one as 'timeout'. Raises ValueError when the controller or its config cannot be used.");

  m.def(
      "run",
      [](const py::object& scenario, const std::string& controller, const std::string& config, uint64_t seed,
         const std::vector<std::string>& sets) {
        const Scenario s = py::isinstance<py::str>(scenario) ? load(scenario.cast<std::string>(), sets) : scenario.cast<Scenario>();
        return run_trial(s, controller, config, seed, 0.0);
      },
      py::arg("scenario"), py::arg("controller"), py::arg("config") = "{}", py::arg("seed") = 0,
      py::arg("sets") = std::vector<std::string>{},
      "Like `limbwave run`: a scenario file (or a loaded Scenario) and a controller; returns the result record as a dict.");

  py::class_<Map>(m, "Map", "The GCM of a scenario at one instant (its planner's workspace stays alive with it).")
      .def_property_readonly("status", [](const Map& x) { return std::string(plan_status_name(x.plan.status)); })
      .def_property_readonly("reason", [](const Map& x) { return x.plan.reason; })
      .def_property_readonly("ok", [](const Map& x) { return x.plan.ok(); })
      .def_property_readonly("contact_time", [](const Map& x) { return x.plan.ok() ? x.plan.trajectory.contact_time : NAN; })
      .def_property_readonly("space", [](const Map& x) { return std::string(space_name(x.planner->settings().space)); })
      .def_property_readonly("G", &lattice_copy_f,
                             "Arrival time b (mental time τ) per lattice cell, float32 [alpha level, j, i] (H3) or [j, i] "
                             "(H2), i and j from -r to r; +inf never reached, NaN outside the handspace (G.npy of "
                             "`limbwave map`).")
      .def_property_readonly("classes", &lattice_classes,
                             "uint8, same shape as G: 0 reached free, 1 effective target, 2 effective obstacle, 3 never "
                             "reached, 4 outside the handspace.")
      .def_property_readonly("b", &lattice_b_view,
                             "b over the solver's whole padded workspace [nz, ny, nx], a read-only view without a copy.")
      .def_property_readonly("trajectory", &trajectory,
                             "The planned path, float64 [n, 7]: t (s), x1, x2 (m, wrist), alpha, shoulder, elbow, wrist (rad).")
      .def_property_readonly("cell_m", [](const Map& x) { return x.planner->lattice().cell_m(); })
      .def_property_readonly("steps", [](const Map& x) { return x.plan.info.steps; });
  m.def("build_map", &build_map, py::arg("scenario"), py::arg("at") = 0.0,
        "Builds the GCM of the scenario as `limbwave map` does: the limb at its initial pose, the objects where they "
        "are at `at` seconds. No physics.");
  m.def("bench", &bench, py::arg("suites"), py::arg("controllers"), py::arg("out"), py::arg("trials") = py::none(),
        py::arg("seed") = 0, py::arg("jobs") = py::none(), py::arg("configs") = std::map<std::string, std::string>{},
        py::arg("sets") = std::vector<std::string>{}, py::arg("progress") = true,
        "Runs (or resumes) a catch-rate campaign into the folder `out`, as `limbwave bench` does (progress on stderr), "
        "and returns summary.json as a dict. `configs` maps a controller label to its JSON config.");
}
