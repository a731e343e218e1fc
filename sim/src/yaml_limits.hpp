// Limits of the YAML loaders (not installed): a few kilobytes of anchors and aliases can stand for
// billions of nodes, which every reader that walks the tree would copy or visit.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>

namespace limbwave::sim::yaml_limits {

/// Nodes a file may expand to, aliases followed: a scenario of 20 000 objects has about 400 000.
constexpr size_t kMaxNodes = 1'000'000;

/// The node count of `n` with every alias expanded, counting no further than `cap` (so a bomb costs
/// `cap` visits, not its size).
inline size_t expanded_nodes(const YAML::Node& n, size_t cap = kMaxNodes, size_t count = 0) {
  if (++count >= cap) return count;
  if (n.IsSequence()) {
    for (const YAML::Node& item : n)
      if ((count = expanded_nodes(item, cap, count)) >= cap) return count;
  } else if (n.IsMap()) {
    for (const auto& kv : n) {
      if ((count = expanded_nodes(kv.first, cap, count)) >= cap) return count;
      if ((count = expanded_nodes(kv.second, cap, count)) >= cap) return count;
    }
  }
  return count;
}

/// Whether `n` stays under the limit.
inline bool within_limits(const YAML::Node& n) { return expanded_nodes(n) < kMaxNodes; }

/// The message for a tree over the limit.
inline const char* too_big_message() {
  return "the YAML expands to more than 1000000 nodes (aliases repeated inside aliases?); "
         "the limit keeps a small file from taking all the memory";
}

}  // namespace limbwave::sim::yaml_limits
