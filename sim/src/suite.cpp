// Suite files → Suite, and seeded draws of their trials (format and semantics: suite.hpp).
// The suite file is read with yaml-cpp directly (positions from its marks); the scenario itself is
// always assembled by load_scenario_text, so a drawn trial is checked exactly like a file with
// --set overrides, and the loader's --set:N:COL positions are mapped back to the suite line that
// wrote override N.
#include "limbwave/sim/suite.hpp"

#include "portable_rng.hpp"
#include "text.hpp"
#include "yaml_limits.hpp"

#include "limbwave/scenario_json.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace limbwave::sim {

namespace fs = std::filesystem;
using text::join;

std::string LoadSuiteResult::report() const { return sim::report(diagnostics); }

namespace {

// ---------------------------------------------------------------- hashing and the RNG

uint64_t fnv1a(std::string_view s, uint64_t h = 0xcbf29ce484222325ull) {
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

uint64_t mix(uint64_t h, uint64_t v) {
  uint64_t s = h ^ v;
  uint64_t t = splitmix_step(s);
  return splitmix_step(t);
}

// ---------------------------------------------------------------- text helpers

// Shortest text that parses back to the same double.
std::string shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// x rounded to 9 significant digits, then kept inside [lo, hi] (the bounds are exact file values).
double rounded(double x, double lo, double hi) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 9);
  double y = x;
  std::from_chars(buf, r.ptr, y);
  return std::clamp(y, lo, hi);
}


// A node back to YAML flow text that the scenario loader reads as the same value: plain scalars
// stay plain (so numbers stay numbers), quoted ones and ones with flow indicators are re-quoted.
std::string flow(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: {
      const std::string& t = n.Scalar();
      // Numbers (-40, 1e-3, .inf), booleans and names need no quotes; anything else is quoted.
      const bool plain = n.Tag() != "!" && !t.empty() && std::all_of(t.begin(), t.end(), [](char ch) {
        return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' ||
               ch == '.' || ch == '+' || ch == '-';
      });
      if (plain) return t;
      std::string q = "\"";
      for (const char c : t) {
        if (c == '"' || c == '\\') q += '\\';
        if (c == '\n') {
          q += "\\n";
          continue;
        }
        q += c;
      }
      return q + "\"";
    }
    case YAML::NodeType::Sequence: {
      std::vector<std::string> items;
      for (const YAML::Node& i : n) items.push_back(flow(i));
      return "[" + join(items, ",") + "]";
    }
    case YAML::NodeType::Map: {
      std::vector<std::string> items;
      for (const auto& kv : n) items.push_back(flow(kv.first) + ": " + flow(kv.second));
      return "{" + join(items, ", ") + "}";
    }
    default: return "null";
  }
}

std::string list_text(const std::vector<double>& v, bool list) {
  if (!list) return shortest(v.at(0));
  std::vector<std::string> parts;
  for (double x : v) parts.push_back(shortest(x));
  return "[" + join(parts, ", ") + "]";
}

// ---------------------------------------------------------------- the suite parser

struct Parser {
  std::string file;
  std::vector<Diagnostic> out;

  Diagnostic at(const YAML::Node& n, const YAML::Mark* fallback = nullptr) const {
    YAML::Mark m = n.Mark();
    if ((m.is_null() || m.line < 0) && fallback) m = *fallback;
    if (m.is_null() || m.line < 0) return {file, 1, 1, ""};
    return {file, m.line + 1, m.column + 1, ""};
  }
  void error(const YAML::Node& n, std::string msg, const YAML::Mark* fallback = nullptr) {
    Diagnostic d = at(n, fallback);
    d.message = std::move(msg);
    out.push_back(std::move(d));
  }
  void error_at(int line, int col, std::string msg) { out.push_back({file, line, col, std::move(msg)}); }

  // The map's entries in file order; duplicates and non-scalar keys reported.
  std::vector<std::pair<YAML::Node, YAML::Node>> entries(const YAML::Node& map, const std::string& where) {
    std::vector<std::pair<YAML::Node, YAML::Node>> v;
    std::set<std::string> seen;
    for (const auto& kv : map) {
      if (!kv.first.IsScalar()) {
        error(kv.first, "a key must be a plain name " + where);
        continue;
      }
      if (!seen.insert(kv.first.Scalar()).second) {
        error(kv.first, "duplicate key '" + kv.first.Scalar() + "' " + where);
        continue;
      }
      v.emplace_back(kv.first, kv.second);
    }
    return v;
  }
};

std::optional<double> number(const YAML::Node& n) {
  if (!n.IsScalar() || n.Tag() == "!") return std::nullopt;
  std::string_view s = n.Scalar();
  bool neg = false;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    neg = s[0] == '-';
    s.remove_prefix(1);
  }
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return neg ? -v : v;
}

// A number or a list of numbers; `list` tells which.
std::optional<std::vector<double>> numbers(const YAML::Node& n, bool& list) {
  if (n.IsSequence()) {
    std::vector<double> v;
    for (const YAML::Node& i : n) {
      const auto x = number(i);
      if (!x) return std::nullopt;
      v.push_back(*x);
    }
    if (v.empty()) return std::nullopt;
    list = true;
    return v;
  }
  const auto x = number(n);
  if (!x) return std::nullopt;
  list = false;
  return std::vector<double>{*x};
}

// [a, b] where a and b are both numbers or both equally long lists of numbers.
bool pair_of(const YAML::Node& n, std::vector<double>& a, std::vector<double>& b, bool& list) {
  if (!n.IsSequence() || n.size() != 2) return false;
  bool la = false, lb = false;
  const auto x = numbers(n[0], la), y = numbers(n[1], lb);
  if (!x || !y || la != lb || x->size() != y->size()) return false;
  a = *x;
  b = *y;
  list = la;
  return true;
}

const char* const kDistHelp =
    "a distribution is {uniform: [lo, hi]}, {normal: [mean, sigma], clip: [lo, hi]}, {choice: [a, b, ...], "
    "weights: [...]} or {const: VALUE}, with lists of numbers for list fields; any other value is a constant";

// The kinds' own checks, after parse_distribution has found which one (kind_node its value).
std::optional<Distribution> parse_uniform(Parser& p, const std::string& label, const YAML::Node& kind_node,
                                          const YAML::Mark& kind_mark, Distribution d) {
  d.kind = Distribution::Kind::uniform;
  if (!pair_of(kind_node, d.lo, d.hi, d.list)) {
    p.error(kind_node, label + ": uniform needs [lo, hi] of two numbers, or of two equally long lists of numbers (per "
                       "component), got " + flow(kind_node), &kind_mark);
    return std::nullopt;
  }
  for (size_t i = 0; i < d.lo.size(); ++i)
    if (d.lo[i] > d.hi[i]) {
      p.error(kind_node, label + ": uniform needs lo <= hi, but component " + std::to_string(i) + " has lo = " +
                             shortest(d.lo[i]) + " > hi = " + shortest(d.hi[i]), &kind_mark);
      return std::nullopt;
    }
  return d;
}

std::optional<Distribution> parse_normal(Parser& p, const std::string& label, const YAML::Node& kind_node,
                                         const YAML::Mark& kind_mark, Distribution d, bool has_clip, const YAML::Node& clip) {
  d.kind = Distribution::Kind::normal;
  if (!pair_of(kind_node, d.mean, d.sigma, d.list)) {
    p.error(kind_node, label + ": normal needs [mean, sigma] of two numbers, or of two equally long lists of numbers, got " +
                           flow(kind_node), &kind_mark);
    return std::nullopt;
  }
  for (size_t i = 0; i < d.sigma.size(); ++i)
    if (d.sigma[i] < 0) {
      p.error(kind_node, label + ": normal needs sigma >= 0 (component " + std::to_string(i) + " has " +
                             shortest(d.sigma[i]) + ")", &kind_mark);
      return std::nullopt;
    }
  if (has_clip) {
    bool cl = false;
    if (!pair_of(clip, d.lo, d.hi, cl) || cl != d.list || d.lo.size() != d.mean.size()) {
      p.error(clip, label + ": clip needs [lo, hi] shaped like the mean (" + list_text(d.mean, d.list) + "), got " + flow(clip));
      return std::nullopt;
    }
    for (size_t i = 0; i < d.lo.size(); ++i)
      if (d.lo[i] > d.hi[i]) {
        p.error(clip, label + ": clip needs lo <= hi (component " + std::to_string(i) + ")");
        return std::nullopt;
      }
  }
  return d;
}

std::optional<Distribution> parse_choice(Parser& p, const std::string& label, const YAML::Node& kind_node,
                                         const YAML::Mark& kind_mark, Distribution d, bool has_weights, const YAML::Node& weights) {
  d.kind = Distribution::Kind::choice;
  if (!kind_node.IsSequence() || kind_node.size() == 0) {
    p.error(kind_node, label + ": choice needs a non-empty list of values, got " + flow(kind_node), &kind_mark);
    return std::nullopt;
  }
  for (const YAML::Node& o : kind_node) d.options.push_back(flow(o));
  d.weights.assign(d.options.size(), 1.0);
  if (has_weights) {
    bool wl = false;
    const auto w = numbers(weights, wl);
    double sum = 0;
    bool good = w && wl && w->size() == d.options.size();
    if (good)
      for (double x : *w) {
        good = good && x >= 0;
        sum += x;
      }
    if (!good || !(sum > 0)) {
      p.error(weights, label + ": weights needs " + std::to_string(d.options.size()) +
                           " numbers >= 0 (one per option) with a positive sum, got " + flow(weights));
      return std::nullopt;
    }
    d.weights = *w;
  }
  return d;
}

std::optional<Distribution> parse_distribution(Parser& p, const std::string& key, const YAML::Node& v,
                                               const YAML::Mark& key_mark) {
  const std::string label = "vary '" + key + "'";
  Distribution d;
  if (!v || v.IsNull()) {
    p.error(v, label + ": no value (write a constant or a distribution; " + kDistHelp + ")", &key_mark);
    return std::nullopt;
  }
  if (!v.IsMap()) {
    d.kind = Distribution::Kind::constant;
    d.options = {flow(v)};
    return d;
  }
  const auto es = p.entries(v, "in " + label);
  // A default YAML::Node is a defined null, so "was it given" is tracked by these flags.
  YAML::Node kind_node, clip, weights;
  bool has_clip = false, has_weights = false;
  std::string kind;
  bool ok = true;
  for (const auto& [k, val] : es) {
    const std::string name = k.Scalar();
    if (name == "uniform" || name == "normal" || name == "choice" || name == "const") {
      if (!kind.empty()) {
        p.error(k, label + ": '" + name + "' and '" + kind + "' given; a distribution has exactly one kind");
        ok = false;
        continue;
      }
      kind = name;
      kind_node = val;
    } else if (name == "clip") {
      clip = val;
      has_clip = true;
    } else if (name == "weights") {
      weights = val;
      has_weights = true;
    } else {
      p.error(k, label + ": unknown key '" + name + "' (" + kDistHelp + ")");
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  if (kind.empty()) {
    p.error(v, label + ": a map must name its distribution (" + kDistHelp + ")", &key_mark);
    return std::nullopt;
  }
  const YAML::Mark kind_mark = kind_node.Mark();
  if (has_clip && kind != "normal") {
    p.error(clip, label + ": 'clip' applies only to a normal distribution");
    return std::nullopt;
  }
  if (has_weights && kind != "choice") {
    p.error(weights, label + ": 'weights' applies only to a choice");
    return std::nullopt;
  }
  if (kind == "const") {
    d.kind = Distribution::Kind::constant;
    d.options = {flow(kind_node)};
    return d;
  }
  if (kind == "uniform") return parse_uniform(p, label, kind_node, kind_mark, std::move(d));
  if (kind == "normal") return parse_normal(p, label, kind_node, kind_mark, std::move(d), has_clip, clip);
  return parse_choice(p, label, kind_node, kind_mark, std::move(d), has_weights, weights);
}

bool valid_key(const std::string& k) {
  if (k.empty() || k.find_first_of("= \t") != std::string::npos) return false;
  if (k.front() == '.' || k.back() == '.' || k.find("..") != std::string::npos) return false;
  return true;
}

void parse_vary(Parser& p, const YAML::Node& v, const YAML::Mark& key_mark, SuiteComponent& c) {
  if (!v || v.IsNull()) return;  // nothing varies: every trial is the base (still a valid suite)
  if (!v.IsMap()) {
    p.error(v, "vary: expected a map from --set paths (e.g. objects.ball.motion.position) to distributions", &key_mark);
    return;
  }
  for (const auto& [k, val] : p.entries(v, "in vary")) {
    const std::string key = k.Scalar();
    if (!valid_key(key)) {
      p.error(k, "vary: '" + key + "' is not a --set path (dot-separated keys of the base scenario, no '=' or spaces)");
      continue;
    }
    const YAML::Mark km = k.Mark();
    auto d = parse_distribution(p, key, val, km);
    if (!d) continue;
    Variation var;
    var.key = key;
    var.dist = std::move(*d);
    var.line = km.line + 1;
    var.col = km.column + 1;
    const Diagnostic vd = p.at(val, &km);
    var.value_line = vd.line;
    var.value_col = vd.col;
    c.vary.push_back(std::move(var));
  }
}

std::optional<std::string> resolve_base(Parser& p, const YAML::Node& b, const YAML::Mark& key_mark, const fs::path& dir,
                                        std::string& text) {
  if (!b || !b.IsScalar() || b.Scalar().empty()) {
    p.error(b, "base: expected the path of a scenario file (relative to the suite file)", &key_mark);
    return std::nullopt;
  }
  const fs::path path = (dir / b.Scalar()).lexically_normal();
  std::string why;
  const auto t = text::read_input_file(path.string(), why);
  if (!t) {
    if (why.rfind("cannot", 0) == 0)
      p.error(b, "base: cannot read the scenario file '" + path.string() + "' (paths are relative to the suite file)");
    else
      p.error(b, "base: the scenario file '" + path.string() + "' " + why);
    return std::nullopt;
  }
  if (is_suite_file(path.string())) {
    p.error(b, "base: '" + path.string() + "' is a suite, not a scenario (a suite cannot be the base of another)");
    return std::nullopt;
  }
  text = *t;
  return path.string();
}

// Representative value of an entry for the format check (its first choice option, etc.).
std::string probe_value(const Distribution& d, size_t option = 0) {
  switch (d.kind) {
    case Distribution::Kind::constant: return d.options[0];
    case Distribution::Kind::choice: return d.options[option];
    case Distribution::Kind::uniform: return list_text(d.lo, d.list);
    case Distribution::Kind::normal: {
      std::vector<double> m = d.mean;
      for (size_t i = 0; i < m.size() && !d.lo.empty(); ++i) m[i] = std::clamp(m[i], d.lo[i], d.hi[i]);
      return list_text(m, d.list);
    }
  }
  return "null";
}

// A loader diagnostic rewritten to point into the suite: --set:N:COL with N <= the component's
// variations is that variation's line in the suite file; later N are the user's --set.
Diagnostic map_diagnostic(const Diagnostic& d, const Suite& s, const SuiteComponent& c) {
  if (d.file != "--set" || d.line <= 0) return d;
  const size_t n = static_cast<size_t>(d.line);
  if (n > c.vary.size()) {
    Diagnostic u = d;
    u.line = static_cast<int>(n - c.vary.size());
    return u;
  }
  const Variation& v = c.vary[n - 1];
  Diagnostic m = d;
  m.file = s.file;
  if (d.col <= static_cast<int>(v.key.size()) + 1) {
    m.line = v.line;
    m.col = v.col + std::max(0, d.col - 1);
  } else {
    m.line = v.value_line;
    m.col = v.value_col;
  }
  // Appended piecewise: GCC 12's -Wrestrict misfires on "literal" + std::string in Release.
  std::string msg = "vary '";
  msg += v.key;
  msg += "': ";
  msg += d.message;
  m.message = std::move(msg);
  return m;
}

LoadResult load_component(const SuiteComponent& c, const std::vector<std::string>& overrides) {
  std::string dir = fs::path(c.base).parent_path().string();
  return load_scenario_text(c.base_text, c.base, overrides, dir.empty() ? "." : dir);
}

// Loads the base with representative values (every choice option in turn) and reports the format
// problems; physical refusals of these particular values are the draws' business.
void check_format(Parser& p, const Suite& s, const SuiteComponent& c, const YAML::Node& base_node) {
  std::vector<std::string> probe;
  for (const Variation& v : c.vary) probe.push_back(v.key + "=" + probe_value(v.dist));
  std::vector<std::vector<std::string>> sets;
  sets.push_back(probe);
  for (size_t k = 0; k < c.vary.size(); ++k)
    if (c.vary[k].dist.kind == Distribution::Kind::choice)
      for (size_t o = 1; o < c.vary[k].dist.options.size(); ++o) {
        std::vector<std::string> q = probe;
        q[k] = c.vary[k].key + "=" + probe_value(c.vary[k].dist, o);
        sets.push_back(std::move(q));
      }
  std::set<std::string> seen;
  int base_problems = 0;
  for (std::vector<std::string> set : sets) {
    set.insert(set.end(), s.overrides.begin(), s.overrides.end());
    const LoadResult r = load_component(c, set);
    for (const Diagnostic& d : r.diagnostics) {
      if (d.physical) continue;
      const Diagnostic m = map_diagnostic(d, s, c);
      if (!seen.insert(m.str()).second) continue;
      if (m.file != s.file && m.file != "--set") ++base_problems;
      p.out.push_back(m);
    }
  }
  if (base_problems)
    p.error(base_node, "base: the scenario has " + std::to_string(base_problems) +
                           " problem(s) of its own (listed under its file name)");
}

bool valid_name(const std::string& n) {
  return !n.empty() && std::all_of(n.begin(), n.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_' ||
           ch == '.';
  });
}

std::string sample(const Distribution& d, Rng& rng) {
  switch (d.kind) {
    case Distribution::Kind::constant: return d.options[0];
    case Distribution::Kind::uniform: {
      std::vector<double> v(d.lo.size());
      for (size_t i = 0; i < v.size(); ++i)
        v[i] = rounded(d.lo[i] + (d.hi[i] - d.lo[i]) * rng.uniform01(), d.lo[i], d.hi[i]);
      return list_text(v, d.list);
    }
    case Distribution::Kind::normal: {
      std::vector<double> v(d.mean.size());
      const double inf = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < v.size(); ++i) {
        const double lo = d.lo.empty() ? -inf : d.lo[i], hi = d.hi.empty() ? inf : d.hi[i];
        v[i] = rounded(std::clamp(d.mean[i] + d.sigma[i] * rng.normal(), lo, hi), lo, hi);
      }
      return list_text(v, d.list);
    }
    case Distribution::Kind::choice: {
      double total = 0;
      for (double w : d.weights) total += w;
      const double u = rng.uniform01() * total;
      double acc = 0;
      for (size_t i = 0; i < d.options.size(); ++i) {
        acc += d.weights[i];
        if (u < acc && d.weights[i] > 0) return d.options[i];
      }
      for (size_t i = d.options.size(); i-- > 0;)  // u rounded up to the total: the last positive weight
        if (d.weights[i] > 0) return d.options[i];
      return d.options.back();
    }
  }
  return "null";
}

int pick_component(const Suite& s, Rng& rng) {
  if (s.components.size() == 1) return 0;  // plain suites consume no number for it
  double total = 0;
  for (const SuiteComponent& c : s.components) total += c.weight;
  const double u = rng.uniform01() * total;
  double acc = 0;
  for (size_t i = 0; i < s.components.size(); ++i) {
    acc += s.components[i].weight;
    if (u < acc && s.components[i].weight > 0) return static_cast<int>(i);
  }
  for (size_t i = s.components.size(); i-- > 0;)
    if (s.components[i].weight > 0) return static_cast<int>(i);
  return 0;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

}  // namespace

uint64_t suite_stream_seed(const std::string& name, uint64_t seed, int trial, int attempt, uint64_t purpose) {
  uint64_t h = fnv1a(name);
  h = mix(h, seed);
  h = mix(h, static_cast<uint64_t>(static_cast<uint32_t>(trial)));
  h = mix(h, static_cast<uint64_t>(static_cast<uint32_t>(attempt)));
  return mix(h, purpose);
}

bool is_suite_file(const std::string& path) {
  std::string why;
  const auto text = text::read_input_file(path, why);
  if (!text) return false;
  try {
    const YAML::Node n = YAML::Load(*text);
    return n.IsMap() && n["suite"].IsDefined();
  } catch (const YAML::Exception&) {
    return false;
  }
}

namespace {

// The suite file's text as YAML, or nothing with a diagnostic: unreadable, not text, a syntax
// error, beyond the size limits.
std::optional<YAML::Node> read_suite_yaml(const std::string& path, std::string& text_out, std::vector<Diagnostic>& out) {
  std::string why;
  const auto text = text::read_input_file(path, why);
  if (!text) {
    out.push_back({path, 0, 0, why.rfind("cannot", 0) == 0 ? "cannot read the suite file" : why});
    return std::nullopt;
  }
  if (const auto bad = text::bad_text_byte(*text)) {
    out.push_back({path, bad->line, bad->col, bad->why + text::file_hint(*bad)});
    return std::nullopt;
  }
  YAML::Node root;
  try {
    root = YAML::Load(*text);
  } catch (const YAML::Exception& e) {
    int line = 0, col = 0;  // yaml-cpp gives some errors no position: the file's start then
    if (!e.mark.is_null() && e.mark.line >= 0) {
      line = e.mark.line;
      col = e.mark.column;
      text::keep_on_text(*text, line, col);
    }
    out.push_back({path, line + 1, col + 1, "YAML syntax error: " + e.msg});
    return std::nullopt;
  }
  if (!yaml_limits::within_limits(root)) {
    out.push_back({path, 1, 1, yaml_limits::too_big_message()});
    return std::nullopt;
  }
  text_out = *text;
  return root;
}

// The top level's keys: name, description and trials read into s; base, vary and components kept
// (with the marks of their keys) for the components below.
struct TopLevel {
  YAML::Node base, vary, comps;  // each valid only if its has_ flag is set
  bool has_suite = false, has_base = false, has_vary = false, has_comps = false;
  YAML::Mark base_mark, vary_mark, comps_mark;
};

TopLevel read_top_level(Parser& p, const YAML::Node& root, Suite& s) {
  TopLevel t;
  for (const auto& [k, v] : p.entries(root, "at the top level")) {
    const std::string key = k.Scalar();
    const YAML::Mark km = k.Mark();
    if (key == "suite") {
      t.has_suite = true;
      if (!v.IsScalar() || !valid_name(v.Scalar()))
        p.error(v, "suite: the name must be non-empty letters, digits, '-', '_' or '.' (it names rows and seeds draws), got " + flow(v), &km);
      else s.name = v.Scalar();
    } else if (key == "description") {
      if (v.IsNull()) continue;
      if (!v.IsScalar()) p.error(v, "description: expected one line of text", &km);
      else s.description = v.Scalar();
    } else if (key == "base") {
      t.base = v;
      t.base_mark = km;
      t.has_base = true;
    } else if (key == "trials") {
      const auto n = number(v);
      if (!n || *n < 1 || *n != std::floor(*n) || *n > 1e9)
        p.error(v, "trials: expected a whole number >= 1 (the default trial count of a campaign), got " + flow(v), &km);
      else s.trials = static_cast<int>(*n);
    } else if (key == "vary") {
      t.vary = v;
      t.vary_mark = km;
      t.has_vary = true;
    } else if (key == "components") {
      t.comps = v;
      t.comps_mark = km;
      t.has_comps = true;
    } else {
      p.error(k, "unknown key '" + key + "' at the top level (expected one of suite, description, base, trials, vary, components)");
    }
  }
  if (!t.has_suite) p.error_at(1, 1, "missing required key 'suite' (the suite's name)");
  return t;
}

// One component of a mixture suite, {name, weight, base, vary}, appended to s (with the node of
// its base, for messages about it) unless its base cannot be used.
void read_component(Parser& p, const YAML::Node& item, const YAML::Mark& comps_mark, const fs::path& dir, std::set<std::string>& names,
                    Suite& s, std::vector<YAML::Node>& base_nodes) {
  if (!item.IsMap()) {
    p.error(item, "components: each component is a map {name, weight, base, vary}", &comps_mark);
    return;
  }
  SuiteComponent c;
  YAML::Node cb, cv;
  YAML::Mark cbm = item.Mark(), cvm = item.Mark();
  bool named = false, has_cb = false;
  for (const auto& [k, v] : p.entries(item, "in a component")) {
    const std::string key = k.Scalar();
    if (key == "name") {
      named = true;
      if (!v.IsScalar() || !valid_name(v.Scalar())) p.error(v, "components: name must be letters, digits, '-', '_' or '.'", &cbm);
      else if (!names.insert(v.Scalar()).second) p.error(v, "components: duplicate component name '" + v.Scalar() + "'");
      else c.name = v.Scalar();
    } else if (key == "weight") {
      const auto w = number(v);
      if (!w || *w < 0) p.error(v, "components: weight must be a number >= 0, got " + flow(v), &cbm);
      else c.weight = *w;
    } else if (key == "base") {
      cb = v;
      cbm = k.Mark();
      has_cb = true;
    } else if (key == "vary") {
      cv = v;
      cvm = k.Mark();
    } else {
      p.error(k, "unknown key '" + key + "' in a component (expected one of name, weight, base, vary)");
    }
  }
  if (!named) p.error(item, "components: missing required key 'name'");
  if (!has_cb) {
    p.error(item, "components: missing required key 'base'");
    return;
  }
  const auto b = resolve_base(p, cb, cbm, dir, c.base_text);
  if (!b) return;
  c.base = *b;
  parse_vary(p, cv, cvm, c);
  s.components.push_back(std::move(c));
  base_nodes.push_back(cb);
}

// The components: a mixture's list, or the one {base, vary} of the top level.
void read_components(Parser& p, const TopLevel& t, const fs::path& dir, Suite& s, std::vector<YAML::Node>& base_nodes) {
  if (t.has_comps) {
    if (t.has_base || t.has_vary)
      p.error(t.has_base ? t.base : t.vary,
              "a mixture suite lists 'components' (each with its own base and vary); top-level 'base' and 'vary' are not "
              "allowed beside it",
              t.has_base ? &t.base_mark : &t.vary_mark);
    if (!t.comps.IsSequence() || t.comps.size() == 0) {
      p.error(t.comps, "components: expected a non-empty list of {name, weight, base, vary}", &t.comps_mark);
      return;
    }
    std::set<std::string> names;
    for (const YAML::Node& item : t.comps) read_component(p, item, t.comps_mark, dir, names, s, base_nodes);
    double total = 0;
    for (const SuiteComponent& c : s.components) total += c.weight;
    if (!s.components.empty() && !(total > 0)) p.error(t.comps, "components: the weights must have a positive sum", &t.comps_mark);
  } else if (!t.has_base) {
    p.error_at(1, 1, "missing required key 'base' (the scenario file the suite varies; or 'components' for a mixture)");
  } else {
    SuiteComponent c;
    if (const auto b = resolve_base(p, t.base, t.base_mark, dir, c.base_text)) {
      c.base = *b;
      parse_vary(p, t.vary, t.vary_mark, c);
      s.components.push_back(std::move(c));
      base_nodes.push_back(t.base);
    }
  }
}

// The fingerprint is of what the files mean, not of their bytes: the suite re-emitted from its
// parsed YAML (comments and layout dropped) and each base as its loaded scenario's canonical JSON
// (includes resolved), so editing a comment does not orphan a campaign's trials.
uint64_t suite_fingerprint(const std::string& text, const Suite& s, const std::vector<std::string>& overrides) {
  std::string canon = text;
  try {
    canon = YAML::Dump(YAML::Load(text));
  } catch (const std::exception&) {
  }
  uint64_t fp = fnv1a(canon);
  for (const SuiteComponent& c : s.components) {
    const std::string bdir = fs::path(c.base).parent_path().string();
    const LoadResult base = load_scenario_text(c.base_text, c.base, {}, bdir.empty() ? "." : bdir);
    fp = fnv1a(base.ok() ? scenario_to_json_text(*base.scenario) : c.base_text, mix(fp, 1));
  }
  for (const std::string& o : overrides) fp = fnv1a(o, mix(fp, 2));
  return fp;
}

}  // namespace

LoadSuiteResult load_suite_file(const std::string& path, const std::vector<std::string>& overrides) {
  LoadSuiteResult result;
  Parser p{path, {}};
  std::string text;
  const std::optional<YAML::Node> root = read_suite_yaml(path, text, result.diagnostics);
  if (!root) return result;
  if (!root->IsMap()) {
    p.error(*root, "a suite file must be a map with keys suite, description, base, trials, vary (or components)");
    result.diagnostics = std::move(p.out);
    return result;
  }
  Suite s;
  s.file = path;
  s.overrides = overrides;
  const TopLevel top = read_top_level(p, *root, s);
  std::vector<YAML::Node> base_nodes;  // per component, for messages about its base
  read_components(p, top, fs::path(path).parent_path(), s, base_nodes);
  // The format check needs a sound suite around it (else it only repeats the problems above).
  if (p.out.empty())
    for (size_t i = 0; i < s.components.size(); ++i) check_format(p, s, s.components[i], base_nodes[i]);
  s.fingerprint = suite_fingerprint(text, s, overrides);
  // Diagnostics in reading order: the suite file by line, then the others (base, --set) as found.
  std::stable_sort(p.out.begin(), p.out.end(), [&path](const Diagnostic& a, const Diagnostic& b) {
    const bool fa = a.file == path, fb = b.file == path;
    if (fa != fb) return fa;
    if (fa) return std::pair(a.line, a.col) < std::pair(b.line, b.col);
    return false;
  });
  result.diagnostics = std::move(p.out);
  if (result.diagnostics.empty()) result.suite = std::move(s);
  return result;
}

std::string TrialDraw::overrides_text() const { return join(overrides, "; "); }

std::string TrialDraw::run_arguments() const {
  std::string a = "--scenario " + shell_quote(base) + " --seed " + std::to_string(noise_seed);
  for (const std::string& o : overrides) a += " --set " + shell_quote(o);
  return a;
}

TrialDraw draw(const Suite& suite, int trial, uint64_t seed) {
  if (suite.components.empty()) throw SuiteError("suite '" + suite.name + "' has no base scenario");
  std::vector<Diagnostic> last;
  const SuiteComponent* last_c = nullptr;
  for (int attempt = 0; attempt < kMaxDrawAttempts; ++attempt) {
    Rng rng{suite_stream_seed(suite.name, seed, trial, attempt, 0)};
    const int ci = pick_component(suite, rng);
    const SuiteComponent& c = suite.components[ci];
    TrialDraw d;
    d.component = ci;
    d.attempts = attempt + 1;
    d.base = c.base;
    for (const Variation& v : c.vary) d.overrides.push_back(v.key + "=" + sample(v.dist, rng));
    d.overrides.insert(d.overrides.end(), suite.overrides.begin(), suite.overrides.end());
    LoadResult r = load_component(c, d.overrides);
    if (r.ok()) {
      d.scenario = std::move(*r.scenario);
      d.noise_seed = suite_stream_seed(suite.name, seed, trial, 0, 1);
      return d;
    }
    last = std::move(r.diagnostics);
    last_c = &c;
    // A format problem does not go away by drawing again (load_suite_file should have caught it).
    if (std::any_of(last.begin(), last.end(), [](const Diagnostic& x) { return !x.physical; })) break;
  }
  std::string msg = "suite '" + suite.name + "' (" + suite.file + "), trial " + std::to_string(trial) + ", seed " +
                    std::to_string(seed) + ": ";
  const bool format = std::any_of(last.begin(), last.end(), [](const Diagnostic& x) { return !x.physical; });
  msg += format ? "a drawn value is not a valid scenario field value:"
                : "the scenario validator refused all " + std::to_string(kMaxDrawAttempts) +
                      " draws (widen or move the distributions); the last refusal:";
  for (const Diagnostic& x : last) msg += "\n  " + map_diagnostic(x, suite, *last_c).str();
  throw SuiteError(msg);
}

Scenario draw_trial(const Suite& suite, int trial, uint64_t seed, uint64_t* noise_seed, std::string* overrides_text) {
  TrialDraw d = draw(suite, trial, seed);
  if (noise_seed) *noise_seed = d.noise_seed;
  if (overrides_text) *overrides_text = d.overrides_text();
  return std::move(d.scenario);
}

std::string describe(const Distribution& d) {
  switch (d.kind) {
    case Distribution::Kind::constant: return "= " + d.options[0];
    case Distribution::Kind::uniform: return "uniform " + list_text(d.lo, d.list) + " .. " + list_text(d.hi, d.list);
    case Distribution::Kind::normal: {
      std::string s = "normal mean " + list_text(d.mean, d.list) + ", sigma " + list_text(d.sigma, d.list);
      if (!d.lo.empty()) s += ", clipped to " + list_text(d.lo, d.list) + " .. " + list_text(d.hi, d.list);
      return s;
    }
    case Distribution::Kind::choice: {
      bool equal = std::all_of(d.weights.begin(), d.weights.end(), [&](double w) { return w == d.weights[0]; });
      std::string s = "one of " + join(d.options, ", ");
      if (!equal) {
        std::vector<std::string> w;
        for (double x : d.weights) w.push_back(shortest(x));
        s += " (weights " + join(w, ", ") + ")";
      }
      return s;
    }
  }
  return "?";
}

std::string describe_suite(const Suite& s) {
  std::ostringstream o;
  double total = 0;
  for (const SuiteComponent& c : s.components) total += c.weight;
  for (const SuiteComponent& c : s.components) {
    if (s.components.size() > 1)
      o << "  component " << c.name << " (weight " << c.weight << ", " << std::lround(100 * c.weight / total) << "%)\n";
    const char* in = s.components.size() > 1 ? "    " : "  ";
    o << in << "base: " << c.base << "\n";
    size_t w = 0;
    for (const Variation& v : c.vary) w = std::max(w, v.key.size());
    for (const Variation& v : c.vary)
      o << in << "vary: " << v.key << std::string(w - v.key.size() + 2, ' ') << describe(v.dist) << "\n";
    if (c.vary.empty()) o << in << "vary: nothing (every trial is the base scenario)\n";
  }
  for (const std::string& x : s.overrides) o << "  --set " << x << " (after the draws)\n";
  return o.str();
}

}  // namespace limbwave::sim
