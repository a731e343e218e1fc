// A controller written outside limbwave: holds the scenario's initial pose.
#include <limbwave/controller_sdk.hpp>

namespace {

const char* const kKeys[] = {nullptr};

class ConsumerHold : public limbwave::sdk::Controller {
 public:
  ConsumerHold(const limbwave::Scenario& s, const char* config) : q_(s.initial) { limbwave::sdk::parse_config(config, kKeys); }
  void step(const lw_observation&, lw_command& cmd) override {
    limbwave::sdk::set_targets(cmd, q_);
  }

 private:
  limbwave::JointVec q_;
};

}  // namespace

LIMBWAVE_EXPORT_CONTROLLER(ConsumerHold, "consumer-hold", "Built outside limbwave: holds the initial pose", 3)
