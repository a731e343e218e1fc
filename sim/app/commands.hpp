// Subcommands of the `limbwave` command. Each add_* registers one CLI11 subcommand whose callback
// stores its process exit code in `exit_code` (0 ok, 1 trial/job failure, 2 bad input, 3 not built).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace limbwave::app {

/// The check of a --seed value: a decimal integer from 0 to 2^64 - 1. CLI11's own conversion
/// (strtoull, base 0) saturates a longer number to 2^64 - 1, wraps -1 to it and reads 010 as octal
/// 8, all silently; this refuses the first two (a usage error, exit 2) and drops leading zeros so
/// that the value converts as the decimal it was written as.
inline CLI::Validator seed_check() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::string what = "a seed is a decimal integer from 0 to 18446744073709551615";
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) return what + ", got '" + s + "'";
        const std::string written = s;
        const size_t first = s.find_first_not_of('0');
        s = first == std::string::npos ? "0" : s.substr(first);
        if (s.size() > 20 || (s.size() == 20 && s > "18446744073709551615"))
          return written + " is more than 64 bits (" + what + ")";
        return {};
      },
      "", "seed");
}

void add_validate(CLI::App& app, int& exit_code);
void add_run(CLI::App& app, int& exit_code);
void add_map(CLI::App& app, int& exit_code);
void add_bench(CLI::App& app, int& exit_code);
void add_controllers(CLI::App& app, int& exit_code);

}  // namespace limbwave::app
