// Scratch files for the tests that run the limbwave binary or write campaign folders.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace limbwave::testing_files {

/// limbwave_<test binary>_<pid> in the system's temporary folder.
inline std::filesystem::path temp_path() {
  return std::filesystem::temp_directory_path() /
         ("limbwave_" + std::string(program_invocation_short_name) + "_" + std::to_string(::getpid()));
}

/// This process's scratch folder, emptied and created on first use.
inline std::filesystem::path temp_dir() {
  static const std::filesystem::path d = [] {
    const std::filesystem::path p = temp_path();
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
  }();
  return d;
}

/// Removes this process's files when every test passed (they are kept for a look otherwise).
class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Failed()) {
      std::error_code ec;
      std::filesystem::remove_all(temp_path(), ec);
    }
  }
};
inline ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

/// The whole file (empty when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace limbwave::testing_files
