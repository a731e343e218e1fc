// test-hold: a scripted controller with no planner. It holds a joint pose (config "q": [deg ×3],
// default the scenario's initial pose), so tests decide contacts by where they drop the balls.
#include "limbwave/controller_sdk.hpp"

namespace {

const char* const kKeys[] = {"q", nullptr};

class Hold : public limbwave::sdk::Controller {
 public:
  Hold(const limbwave::Scenario& s, const char* config) : q_(s.initial) {
    const nlohmann::json cfg = limbwave::sdk::parse_config(config, kKeys);
    if (cfg.contains("q")) {
      const size_t n = static_cast<size_t>(q_.size());
      if (!cfg["q"].is_array() || cfg["q"].size() != n)
        throw limbwave::sdk::BadInput("config 'q' must be a list of " + std::to_string(n) +
                                      " angles in degrees, one per joint [shoulder, elbow, wrist, ...]");
      for (size_t i = 0; i < n; ++i) q_[static_cast<Eigen::Index>(i)] = limbwave::deg2rad(cfg["q"][i].get<double>());
    }
  }
  void step(const lw_observation&, lw_command& cmd) override {
    limbwave::sdk::set_targets(cmd, q_);
  }

 private:
  limbwave::JointVec q_;
};

}  // namespace

LIMBWAVE_EXPORT_CONTROLLER(Hold, "test-hold", "Test controller: holds a fixed joint pose (no planner)", 3)
