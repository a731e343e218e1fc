// Internal to the scenario loader (scenario_io.cpp reads the YAML, scenario_checks.cpp checks
// the physics of what it read): where a value was written, the diagnostics sink, and the checker
// that reports each problem at the value the file wrote.
#pragma once

#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "limbwave/scenario.hpp"
#include "limbwave/sim/scenario_io.hpp"

namespace limbwave::sim::scenario_src {

struct Where {
  std::string file;
  int line = 0, col = 0;  // 1-based; 0 = no position
};

struct Sink {
  std::vector<Diagnostic> out;
  void error(const Where& w, std::string msg) { out.push_back({w.file, w.line, w.col, std::move(msg)}); }
  void refuse(const Where& w, std::string msg) { out.push_back({w.file, w.line, w.col, std::move(msg), true}); }
};

inline std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}
inline std::string fmt_deg(double rad) { return fmt(rad2deg(rad)); }

class Checker {
 public:
  // loc, failed: where each decoded field path's value is, and the paths that failed to decode (the
  // decoder's); null when checking a Scenario built in code.
  Checker(const std::map<std::string, Where>* loc, const std::set<std::string>* failed, Where fallback, Sink& sink)
      : loc_(loc), failed_(failed), fallback_(std::move(fallback)), sink_(sink) {}

  // Where the first of `paths` that the file wrote is (else the file's start).
  Where at(const std::vector<std::string>& paths) const {
    if (loc_)
      for (const std::string& p : paths)
        if (const auto it = loc_->find(p); it != loc_->end()) return it->second;
    return fallback_;
  }
  // Whether nothing at, above or under `path` failed to decode (checks on it would only echo that).
  // Looked up in the sorted set (a few searches), not by a walk over it: a file with thousands of
  // undecodable objects asks this for each of them.
  bool decoded(const std::string& path) const {
    if (!failed_) return true;
    const std::set<std::string>& f = *failed_;
    for (size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.', dot + 1))
      if (f.count(path.substr(0, dot))) return false;  // above it
    if (f.count(path)) return false;
    const auto below = f.lower_bound(path + ".");
    return below == f.end() || below->rfind(path + ".", 0) != 0;
  }
  void expect(bool ok, const std::vector<std::string>& paths, const std::string& msg) {
    if (!ok) sink_.refuse(at(paths), msg);
  }
  size_t count() const { return sink_.out.size(); }

 private:
  const std::map<std::string, Where>* loc_;
  const std::set<std::string>* failed_;
  Where fallback_;
  Sink& sink_;
};

/// The physical checks of a decoded scenario: limb, world, objects (shapes, starts, overlaps),
/// planner (lattice, wave), noise.
void check_scenario(const Scenario& s, Checker& c);

}  // namespace limbwave::sim::scenario_src
