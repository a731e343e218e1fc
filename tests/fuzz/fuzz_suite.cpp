// libFuzzer target: body_suite.hpp (what it feeds and which invariants it checks). A broken invariant
// aborts, so libFuzzer keeps the input as a crash. Build and run: tests/fuzz/README.md.
#include <cstddef>
#include <cstdint>
#include <string>

#include "body_suite.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  limbwave::fuzz::abort_on_violation(limbwave::fuzz::suite_body(std::string(reinterpret_cast<const char*>(data), size)));
  return 0;
}
