// test-abi3: a plugin as built against controller ABI version 3 (before limbs of n joints): it holds
// the scenario's initial pose through lw_command::q alone and never sets n_joints. The host must
// still drive a 3-segment limb with it and refuse it, with a reason, for any other limb.
#include <cstring>

#include "limbwave/controller_abi.h"

namespace {

struct Abi3Hold {
  double q[3] = {0, 0, 0};
  bool have = false;
};

void* create(const char*, const char*, char*, size_t) { return new Abi3Hold(); }

int32_t step(void* self, const lw_observation* obs, lw_command* cmd) {
  auto* h = static_cast<Abi3Hold*>(self);
  // A version-3 plugin knows lw_observation up to rollout_ctx and lw_command up to plan_note.
  if (!h->have) {
    std::memcpy(h->q, obs->q, sizeof h->q);
    h->have = true;
  }
  std::memcpy(cmd->q, h->q, sizeof h->q);
  std::memset(cmd->qd, 0, sizeof cmd->qd);
  return LW_OK;
}

const char* last_error(void*) { return ""; }
void destroy(void* self) { delete static_cast<Abi3Hold*>(self); }

}  // namespace

extern "C" __attribute__((visibility("default"))) const lw_controller_api* limbwave_controller_api(void) {
  static const lw_controller_api api = {3u, "test-abi3", "Test controller built for ABI version 3: holds its first pose",
                                        3, &create, &step, &last_error, &destroy, 0u};
  return &api;
}
