// Small text helpers shared by the sim sources (not installed).
#pragma once

#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace limbwave::sim::text {

/// The whole file, byte for byte; nullopt when it cannot be opened.
inline std::optional<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Input files (scenarios, limb files, suites) are small; a bigger file is a mistake, and reading
/// one whole would cost the memory first and report nothing.
constexpr uintmax_t kMaxInputBytes = 16u << 20;

/// Like read_file, for an input file: refuses a path that is not a regular file (a directory
/// would read as empty and give defaults; a FIFO or a device would block or never end) and one
/// larger than `max_bytes`, saying why in `why`.
inline std::optional<std::string> read_input_file(const std::string& path, std::string& why,
                                                  uintmax_t max_bytes = kMaxInputBytes) {
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) {
    why = "cannot read the file";
    return std::nullopt;
  }
  if (!S_ISREG(st.st_mode)) {
    why = S_ISDIR(st.st_mode) ? "is a directory, not a file" : "is not a regular file (a device, FIFO or socket)";
    return std::nullopt;
  }
  if (static_cast<uintmax_t>(st.st_size) > max_bytes) {
    why = "is " + std::to_string(st.st_size) + " bytes, more than the limit of " + std::to_string(max_bytes >> 20) +
          " MB for an input file";
    return std::nullopt;
  }
  auto text = read_file(path);
  if (!text) why = "cannot read the file";
  else if (text->size() > max_bytes) {  // it grew since the stat
    why = "is more than the limit of " + std::to_string(max_bytes >> 20) + " MB for an input file";
    return std::nullopt;
  }
  return text;
}

/// The items with `sep` between them.
inline std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace limbwave::sim::text
