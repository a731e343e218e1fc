// test-wrong-abi: claims an ABI version this host does not speak; the host must refuse it.
#include "limbwave/controller_abi.h"

extern "C" __attribute__((visibility("default"))) const lw_controller_api* limbwave_controller_api(void) {
  static const lw_controller_api api = {42u, "test-wrong-abi", "Test plugin with a wrong ABI version",
                                        3, nullptr, nullptr, nullptr, nullptr, 0u};
  return &api;
}
