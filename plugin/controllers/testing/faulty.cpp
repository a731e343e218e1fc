// test-faulty: a controller that misbehaves on purpose from a given time (config "mode": error |
// nan | crash | hang | limit | tau, "at": s). Campaigns must record the fault and go on.
#include <csignal>
#include <thread>

#include "limbwave/controller_sdk.hpp"

namespace {

const char* const kKeys[] = {"mode", "at", nullptr};

class Faulty : public limbwave::sdk::Controller {
 public:
  Faulty(const limbwave::Scenario& s, const char* config) : q_(s.initial), lim_(s.limb.elbow().hi) {
    const nlohmann::json cfg = limbwave::sdk::parse_config(config, kKeys);
    mode_ = cfg.value("mode", std::string("error"));
    at_ = limbwave::sdk::config_number(cfg, "at", 0.05);
    if (mode_ != "error" && mode_ != "nan" && mode_ != "crash" && mode_ != "hang" && mode_ != "limit" && mode_ != "tau")
      throw limbwave::sdk::BadInput("config 'mode' must be error, nan, crash, hang, limit or tau (got '" + mode_ + "')");
  }
  void step(const lw_observation& obs, lw_command& cmd) override {
    limbwave::JointVec q = q_;
    if (obs.t >= at_) {
      if (mode_ == "error") throw std::runtime_error("test-faulty: failing on purpose at t = " + std::to_string(obs.t));
      if (mode_ == "nan") q[0] = std::nan("");
      if (mode_ == "crash") std::raise(SIGSEGV);
      if (mode_ == "hang")
        for (;;) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (mode_ == "limit") q[1] = lim_ + 1.0;  // far past the elbow limit
    }
    limbwave::sdk::set_targets(cmd, q);
    if (obs.t >= at_ && mode_ == "tau") cmd.use_tau = 1;  // torques the host does not apply
  }

 private:
  limbwave::JointVec q_;
  double lim_;
  std::string mode_;
  double at_ = 0.05;
};

}  // namespace

LIMBWAVE_EXPORT_CONTROLLER(Faulty, "test-faulty", "Test controller that fails on purpose (error, nan, crash, hang, limit)", 3)
