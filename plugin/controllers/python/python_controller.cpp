// python: a controller written in Python, run in the same Bullet world through the same motors.
//
//   limbwave run --scenario F --controller python --config '{"class": "policies.intercept.Intercept",
//                                                            "path": "benchmarks", "args": {"lookahead": 0.1}}'
//
// config: "class" (required) the Python class as module.Class, imported with "path" (a folder,
// relative to the working directory, or a list of them) put first on sys.path; "args" (an object)
// its keyword arguments. The object gets
//   reset(scene: dict)          once, the scenario as JSON (SI units, radians), before the first step
//   step(obs: dict) -> command  every control tick: obs = {"t", "q": [n], "qd": [n], "objects": [{"id",
//                               "name", "role", "visible", "position": [x, z], "velocity": [vx, vz],
//                               "angle", "angular_velocity"}]} with n the limb's joints (3 for the
//                               default limb: shoulder, elbow, wrist); the command is {"q": [n]}
//                               (joint targets, rad) with optional "qd": [n] (rad/s), or just the n
//                               joint targets as a sequence.
// A Python exception, or a command that is not n finite numbers, ends the trial as controller-error
// with the message (and the traceback's last line). The interpreter starts once per process, with
// Debian's python3 and its site packages (NumPy included); `limbwave bench` runs each trial in its
// own process, so trials never share Python state.
#include <dlfcn.h>
#include <pybind11/embed.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <vector>

#include "limbwave/controller_sdk.hpp"

namespace py = pybind11;

namespace {

const char* const kKeys[] = {"class", "path", "args", nullptr};

// Starts the interpreter once (unless the host is Python itself) and releases the GIL, so that every
// call below takes it with gil_scoped_acquire. libpython is reopened with RTLD_GLOBAL first: the
// host loads plugins with RTLD_LOCAL, and extension modules (NumPy's) resolve Python's symbols
// globally.
void ensure_python() {
  static const bool started = [] {
    if (Py_IsInitialized()) return true;
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&Py_IsInitialized), &info) && info.dli_fname)
      dlopen(info.dli_fname, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
    py::initialize_interpreter(false);  // no signal handlers: the host owns SIGINT
    PyEval_SaveThread();
    return true;
  }();
  (void)started;
}

std::string python_error(const py::error_already_set& e) { return std::string("Python: ") + e.what(); }

std::vector<double> per_joint(const py::handle& v, const char* what, size_t n) {
  std::vector<double> out;
  const std::string want = std::string("the command's ") + what + " must be " + std::to_string(n) + " numbers (one per joint), got ";
  try {
    out = v.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw std::runtime_error(want + std::string(py::str(py::repr(v))));
  }
  if (out.size() != n) throw std::runtime_error(want + std::to_string(out.size()));
  for (double x : out)
    if (!std::isfinite(x)) throw std::runtime_error(std::string("the command's ") + what + " is not finite");
  return out;
}

class PythonController : public limbwave::sdk::Controller {
 public:
  PythonController(const limbwave::Scenario& s, const char* config) : n_(static_cast<size_t>(s.limb.segments)) {
    const nlohmann::json cfg = limbwave::sdk::parse_config(config, kKeys);
    if (!cfg.contains("class") || !cfg["class"].is_string())
      throw limbwave::sdk::BadInput("config needs \"class\": the Python class as module.Class, e.g. {\"class\": \"policies.intercept.Intercept\", \"path\": \"benchmarks\"}");
    const std::string cls = cfg["class"];
    const size_t dot = cls.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == cls.size())
      throw limbwave::sdk::BadInput("config \"class\" must be module.Class (got '" + cls + "')");
    for (const limbwave::Object& o : s.objects) names_.push_back(o.name);
    ensure_python();
    py::gil_scoped_acquire gil;
    try {
      py::module_ sys = py::module_::import("sys");
      if (cfg.contains("path")) {
        const nlohmann::json p = cfg["path"].is_array() ? cfg["path"] : nlohmann::json::array({cfg["path"]});
        for (auto it = p.rbegin(); it != p.rend(); ++it) {
          if (!it->is_string()) throw limbwave::sdk::BadInput("config \"path\" must be a folder or a list of folders");
          sys.attr("path").attr("insert")(0, it->get<std::string>());
        }
      }
      py::module_ json = py::module_::import("json");
      py::object type = py::module_::import(cls.substr(0, dot).c_str()).attr(cls.substr(dot + 1).c_str());
      py::dict kwargs;
      if (cfg.contains("args")) {
        if (!cfg["args"].is_object()) throw limbwave::sdk::BadInput("config \"args\" must be an object of keyword arguments");
        kwargs = json.attr("loads")(cfg["args"].dump());
      }
      obj_ = std::make_unique<py::object>(type(**kwargs));
      step_ = std::make_unique<py::object>(obj_->attr("step"));
      if (py::hasattr(*obj_, "reset")) obj_->attr("reset")(json.attr("loads")(limbwave::controller_scene_json_text(s)));
    } catch (const py::error_already_set& e) {
      // The Python objects go now, with the GIL held: a constructor that throws never runs the
      // destructor, and members destroyed during the unwinding without the GIL crashed the process
      // (a policy whose reset() raised ended the trial with SIGSEGV instead of its message).
      step_.reset();
      obj_.reset();
      throw limbwave::sdk::BadInput(python_error(e));
    } catch (...) {
      step_.reset();
      obj_.reset();
      throw;
    }
  }
  ~PythonController() override {
    py::gil_scoped_acquire gil;
    step_.reset();
    obj_.reset();
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    py::gil_scoped_acquire gil;
    try {
      py::dict o;
      o["t"] = obs.t;
      const limbwave::JointVec q_obs = limbwave::sdk::observed_q(obs), qd_obs = limbwave::sdk::observed_qd(obs);
      o["q"] = std::vector<double>(q_obs.data(), q_obs.data() + q_obs.size());
      o["qd"] = std::vector<double>(qd_obs.data(), qd_obs.data() + qd_obs.size());
      py::list objects;
      for (int i = 0; i < obs.n_objects; ++i) {
        const lw_object_obs& b = obs.objects[i];
        py::dict d;
        d["id"] = b.id;
        d["name"] = b.id >= 0 && b.id < static_cast<int>(names_.size()) ? names_[b.id] : std::string();
        d["role"] = b.role == LW_ROLE_TARGET ? "target" : "obstacle";
        d["visible"] = b.visible != 0;
        d["position"] = std::vector<double>(b.position, b.position + 2);
        d["velocity"] = std::vector<double>(b.velocity, b.velocity + 2);
        d["angle"] = b.angle;
        d["angular_velocity"] = b.angular_velocity;
        objects.append(d);
      }
      o["objects"] = objects;
      const py::object r = (*step_)(o);
      if (py::isinstance<py::dict>(r)) {
        const py::dict d = r.cast<py::dict>();
        for (const auto& [key, value] : d) {
          const std::string k = py::str(key);
          if (k != "q" && k != "qd")
            throw std::runtime_error("the command dict has key \"" + k + "\"; it takes \"q\" and \"qd\" only" +
                                     (k == "tau" ? " (the joint motors are position/velocity servos: no feed-forward torque)" : ""));
        }
        if (!d.contains("q")) throw std::runtime_error("the command dict needs \"q\" (" + std::to_string(n_) + " joint targets, rad)");
        const auto q = per_joint(d["q"], "q", n_);
        const auto qd = d.contains("qd") ? per_joint(d["qd"], "qd", n_) : std::vector<double>(n_, 0.0);
        limbwave::sdk::set_targets(cmd, Eigen::Map<const limbwave::JointVec>(q.data(), static_cast<Eigen::Index>(n_)),
                                   Eigen::Map<const limbwave::JointVec>(qd.data(), static_cast<Eigen::Index>(n_)));
      } else {
        const auto q = per_joint(r, "q", n_);
        limbwave::sdk::set_targets(cmd, Eigen::Map<const limbwave::JointVec>(q.data(), static_cast<Eigen::Index>(n_)));
      }
    } catch (const py::error_already_set& e) {
      throw std::runtime_error(python_error(e));
    }
  }

 private:
  std::vector<std::string> names_;
  size_t n_ = 3;  // the limb's joints
  std::unique_ptr<py::object> obj_, step_;
};

}  // namespace

LIMBWAVE_EXPORT_CONTROLLER(PythonController, "python",
                           "A Python policy: config {\"class\": \"module.Class\", \"path\": folder}, reset(scene) and step(obs) -> command", 3)
