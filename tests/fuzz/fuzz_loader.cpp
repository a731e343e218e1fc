// libFuzzer target for the scenario and suite loaders and the validator: any bytes must give a
// scenario or diagnostics (FILE:LINE:COL), never a crash, hang, leak or undefined behaviour.
// Build and run: tests/fuzz/README.md.
#include <cstddef>
#include <cstdint>

#include "fuzz_body.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  limbwave::fuzz::run_one(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
