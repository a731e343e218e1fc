// Scenario YAML → limbwave::Scenario. yaml-cpp only parses: its tree is copied into `Tree`, whose
// nodes each remember their file, line and column, because one scenario is assembled from up to
// three sources (the file, an included limb file, --set overrides) and every diagnostic must
// point at the source that wrote the offending value. One table per section (key, expected
// value text, decoder) drives both the decoding and the error messages, so they cannot drift.
#include "limbwave/sim/scenario_io.hpp"

#include "scenario_check.hpp"
#include "text.hpp"
#include "yaml_limits.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "limbwave/geometry2d.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/wave.hpp"

namespace limbwave::sim {

std::string Diagnostic::str() const {
  std::string s = file;
  if (line > 0) s += ":" + std::to_string(line) + ":" + std::to_string(col);
  return s + ": " + message;
}

std::string report(const std::vector<Diagnostic>& diagnostics) {
  std::string s;
  for (const Diagnostic& d : diagnostics) s += d.str() + "\n";
  return s;
}

std::string LoadResult::report() const { return sim::report(diagnostics); }

namespace {

namespace fs = std::filesystem;
using namespace scenario_src;  // Where, Sink, fmt, Checker, check_scenario
using text::join;

// ---------------------------------------------------------------- located YAML tree


struct Entry;
struct Tree {
  enum class Kind { null, scalar, seq, map };
  Kind kind = Kind::null;
  std::string text;  // scalar
  bool quoted = false;  // a quoted scalar is a string, never a number
  std::vector<Tree> items;     // seq
  std::vector<Entry> entries;  // map, in file order (duplicates kept so they can be reported)
  Where at;
  const Entry* find(std::string_view key) const;
  Entry* find(std::string_view key);
};

struct Entry {
  std::string key;
  Where at;  // of the key
  Tree value;
};

const Entry* Tree::find(std::string_view key) const {
  for (const Entry& e : entries)
    if (e.key == key) return &e;
  return nullptr;
}
Entry* Tree::find(std::string_view key) {
  return const_cast<Entry*>(static_cast<const Tree*>(this)->find(key));
}


// Where the text handed to yaml-cpp came from. A --set value sits on "line" `line` of the
// --set list, `col_offset` characters into its override string.
struct Origin {
  std::string file;
  int line = 0;        // 0: use yaml-cpp's line; else this fixed line
  int col_offset = 0;  // added to yaml-cpp's column
};

Where where(const YAML::Mark& m, const Origin& o, const Where& fallback) {
  if (m.is_null() || m.line < 0) return fallback;
  return {o.file, o.line ? o.line : m.line + 1, o.col_offset + m.column + 1};
}

Tree convert(const YAML::Node& n, const Origin& o, const Where& fallback, Sink& sink) {
  Tree t;
  t.at = where(n.Mark(), o, fallback);
  switch (n.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null: break;
    case YAML::NodeType::Scalar:
      t.kind = Tree::Kind::scalar;
      t.text = n.Scalar();
      t.quoted = n.Tag() == "!";  // yaml-cpp tags quoted scalars "!" and plain ones "?"
      break;
    case YAML::NodeType::Sequence:
      t.kind = Tree::Kind::seq;
      for (const YAML::Node& item : n) t.items.push_back(convert(item, o, t.at, sink));
      break;
    case YAML::NodeType::Map:
      t.kind = Tree::Kind::map;
      for (const auto& kv : n) {
        const Where kw = where(kv.first.Mark(), o, t.at);
        if (!kv.first.IsScalar()) {
          sink.error(kw, "a key must be a plain name");
          continue;
        }
        Entry e{kv.first.Scalar(), kw, convert(kv.second, o, kw, sink)};
        // yaml-cpp marks an empty value at the start of the next line; the key is clearer.
        if (e.value.kind == Tree::Kind::null) e.value.at = kw;
        t.entries.push_back(std::move(e));
      }
      break;
  }
  return t;
}

// yaml-cpp reports a tab in the indentation as whatever it expected there ("illegal map value"):
// name the tab, the usual cause, when one stands in the leading blanks of a line up to the error.
std::string tab_hint(const std::string& text, const YAML::Mark& m) {
  int line = 1;
  for (size_t i = 0, bol = 0; i <= text.size() && (m.line < 0 || line <= m.line + 1); ++i) {
    if (i < text.size() && text[i] != '\n') continue;
    const size_t lead = text.find_first_not_of(" \t", bol);
    const size_t tab = text.find('\t', bol);
    if (tab < std::min(lead, i)) {
      return " (line " + std::to_string(line) + " has a tab at column " + std::to_string(tab - bol + 1) +
             ": YAML indents with spaces only)";
    }
    bol = i + 1;
    ++line;
  }
  return {};
}

YAML::Mark on_the_text(const std::string& text, YAML::Mark m) {
  if (!m.is_null() && m.line >= 0) text::keep_on_text(text, m.line, m.column);
  return m;
}

std::optional<Tree> parse_yaml(const std::string& text, const Origin& o, Sink& sink) {
  const Where start{o.file, o.line ? o.line : 1, o.col_offset + 1};
  if (const auto bad = text::bad_text_byte(text)) {
    sink.error({o.file, o.line ? o.line : bad->line, o.col_offset + bad->col}, bad->why + text::file_hint(*bad));
    return std::nullopt;
  }
  try {
    const YAML::Node root = YAML::Load(text);
    if (!yaml_limits::within_limits(root)) {
      sink.error(start, yaml_limits::too_big_message());
      return std::nullopt;
    }
    return convert(root, o, start, sink);
  } catch (const YAML::Exception& e) {
    const YAML::Mark m = on_the_text(text, e.mark);
    sink.error(where(m, o, start), "YAML syntax error: " + e.msg + tab_hint(text, m));
    return std::nullopt;
  }
}

// ---------------------------------------------------------------- scalar parsing



std::string describe(const Tree& t) {
  switch (t.kind) {
    case Tree::Kind::null: return "nothing";
    case Tree::Kind::scalar:
      // A long or multi-line value is described, not echoed: it may be a whole file read by mistake.
      if (t.text.size() > 80 || t.text.find('\n') != std::string::npos)
        return std::string(t.quoted ? "a string" : "a text") + " of " + std::to_string(t.text.size()) + " characters";
      return (t.quoted ? "the string '" : "'") + t.text + "'";
    case Tree::Kind::seq: {
      std::vector<std::string> parts;
      for (const Tree& i : t.items) {
        if (i.kind != Tree::Kind::scalar || parts.size() >= 6) return "a list of " + std::to_string(t.items.size()) + " items";
        parts.push_back(i.text);
      }
      return "[" + join(parts) + "]";
    }
    case Tree::Kind::map: return "a map";
  }
  return "?";
}

// YAML 1.2 core-schema floats, parsed with from_chars so no locale or stream state can interfere.
std::optional<double> parse_double(const Tree& t, bool allow_inf) {
  if (t.kind != Tree::Kind::scalar || t.quoted) return std::nullopt;
  std::string_view s = t.text;
  bool neg = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    neg = s[0] == '-';
    s.remove_prefix(1);
  }
  if (s == ".inf" || s == ".Inf" || s == ".INF") {
    if (!allow_inf) return std::nullopt;
    return neg ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  if (s.empty() || s[0] == '+' || s[0] == '-') return std::nullopt;
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return neg ? -v : v;
}

std::optional<int> parse_int(const Tree& t) {
  if (t.kind != Tree::Kind::scalar || t.quoted) return std::nullopt;
  std::string_view s = t.text;
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  int v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<bool> parse_bool(const Tree& t) {
  if (t.kind != Tree::Kind::scalar || t.quoted) return std::nullopt;
  static const std::map<std::string, bool> kWords = {
      {"true", true},  {"True", true},   {"TRUE", true},  {"yes", true}, {"Yes", true}, {"on", true},
      {"false", false}, {"False", false}, {"FALSE", false}, {"no", false}, {"No", false}, {"off", false}};
  const auto it = kWords.find(t.text);
  if (it == kWords.end()) return std::nullopt;
  return it->second;
}

// ---------------------------------------------------------------- decoders (Tree → value)

using Conv = double (*)(double);
double as_is(double x) { return x; }

struct Num {
  Conv conv = as_is;
  bool allow_inf = false;
  bool operator()(const Tree& t, double& out) const {
    const auto v = parse_double(t, allow_inf);
    if (v) out = conv(*v);
    return v.has_value();
  }
};

struct Int {
  bool operator()(const Tree& t, int& out) const {
    const auto v = parse_int(t);
    if (v) out = *v;
    return v.has_value();
  }
};

struct Bool {
  bool operator()(const Tree& t, bool& out) const {
    const auto v = parse_bool(t);
    if (v) out = *v;
    return v.has_value();
  }
};

struct Str {
  bool operator()(const Tree& t, std::string& out) const {
    if (t.kind == Tree::Kind::null) out.clear();
    else if (t.kind == Tree::Kind::scalar) out = t.text;
    else return false;
    return true;
  }
};

// A fixed-size list of numbers: [x, z], [m1, m2, m3].
template <int N>
struct Fixed {
  Conv conv = as_is;
  bool operator()(const Tree& t, Eigen::Matrix<double, N, 1>& out) const {
    if (t.kind != Tree::Kind::seq || t.items.size() != static_cast<size_t>(N)) return false;
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      const auto x = parse_double(t.items[i], false);
      if (!x) return false;
      v[i] = conv(*x);
    }
    out = v;
    return true;
  }
};

struct Range {  // [lo, hi] in degrees
  bool operator()(const Tree& t, JointLimits& out) const {
    Vec2 v;
    if (!Fixed<2>{deg2rad}(t, v)) return false;
    out = {v[0], v[1]};
    return true;
  }
};

struct Points {  // [[x, z], ...] in metres
  bool operator()(const Tree& t, std::vector<Vec2>& out) const {
    if (t.kind != Tree::Kind::seq) return false;
    std::vector<Vec2> v(t.items.size());
    for (size_t i = 0; i < v.size(); ++i)
      if (!Fixed<2>{}(t.items[i], v[i])) return false;
    out = std::move(v);
    return true;
  }
};

// An enum spelled by its name from scenario.hpp's *_name functions.
template <class E>
struct Choice {
  std::vector<E> values;
  const char* (*name)(E);
  bool operator()(const Tree& t, E& out) const {
    if (t.kind != Tree::Kind::scalar) return false;
    for (E v : values)
      if (t.text == name(v)) {
        out = v;
        return true;
      }
    return false;
  }
  std::string expected() const {
    std::vector<std::string> names;
    for (E v : values) names.emplace_back(name(v));
    return "one of " + join(names);
  }
};

const Choice<Role> kRoles{{Role::target, Role::obstacle}, role_name};
const Choice<ShapeType> kShapes{{ShapeType::sphere, ShapeType::box, ShapeType::capsule, ShapeType::polygon},
                                shape_name};
const Choice<MotionType> kMotions{{MotionType::dynamic, MotionType::fixed, MotionType::kinematic}, motion_name};
const Choice<Space> kSpaces{{Space::H2, Space::H3}, space_name};
const Choice<StencilKind> kStencils{{StencilKind::compact, StencilKind::isotropic}, stencil_name};
const Choice<TargetPolicy> kPolicies{
    {TargetPolicy::earliest, TargetPolicy::kick_angle, TargetPolicy::least_effort}, policy_name};
const Choice<PlanMode> kModes{{PlanMode::paper, PlanMode::extended}, plan_mode_name};

// ---------------------------------------------------------------- section tables

struct Decoder {
  Sink& sink;
  std::map<std::string, Where> loc{};  // field path ("objects.0.shape.radius") → where its value is
  std::set<std::string> failed{};      // paths whose value was missing or undecodable
  std::string path{};                  // of the section being read ("" = top level)
  std::string label{};                 // the same for messages, objects by name ("objects.ball.shape")
};

std::string child(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

// Enters a sub-section for the lifetime of the scope.
class Scope {
 public:
  Scope(Decoder& d, const std::string& key, const std::string& label_key = {})
      : d_(d), path_(d.path), label_(d.label) {
    d.path = child(path_, key);
    d.label = child(label_, label_key.empty() ? key : label_key);
  }
  ~Scope() {
    d_.path = path_;
    d_.label = label_;
  }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  Decoder& d_;
  std::string path_, label_;
};

template <class T>
struct Field {
  std::string key;
  std::string expected;  // what the value must be, in words and file units
  std::function<bool(Decoder&, const Tree&, T&)> read;  // false: the value has the wrong type
  std::vector<std::string> only_for = {};  // shape/motion types that use the field; empty = all
};

template <class T>
using Table = std::vector<Field<T>>;

// A field decoded by `dec` into the member that `ref` selects.
template <class T, class Dec, class Ref>
Field<T> field(std::string key, std::string expected, Dec dec, Ref ref, std::vector<std::string> only = {}) {
  return {std::move(key), std::move(expected), [dec, ref](Decoder&, const Tree& t, T& out) { return dec(t, ref(out)); },
          std::move(only)};
}

#define LW_REF(member) [](auto& o) -> auto& { return o.member; }

std::string in(const char* unit) { return std::string("a number in ") + unit; }

template <class T>
std::vector<std::string> keys_of(const Table<T>& t) {
  std::vector<std::string> k;
  for (const Field<T>& f : t) k.push_back(f.key);
  return k;
}

// Keys scenario files once had, and where their setting went.
const char* retired_key(const std::string& section, const std::string& key) {
  if (section == "planner" && (key == "replan_period" || key == "replan_tolerance"))
    return "how often a controller re-plans is its own setting, not the planner's; give it to the controller, "
           "e.g. --config '{\"replan_period\": 0.1}' (gcm-h2, gcm-h3; the oracle takes replan_tolerance)";
  if (section == "planner" && key == "start_acceleration")
    return "a path's start is now timed by the limb's own masses and torque limits (limb.mass, limb.torque_limit); "
           "ask the gcm controllers for it with --config '{\"dynamic_timing\": \"all\"}' (or \"second-map\")";
  return nullptr;
}

template <class T>
void read_map(Decoder& d, const Tree& t, const Table<T>& table, T& out, const std::string& kind = {},
              const std::string& noun = {}) {
  d.loc[d.path] = t.at;
  if (t.kind == Tree::Kind::null) return;  // an empty section keeps every default
  const std::string where_in = d.label.empty() ? "at the top level" : "in " + d.label;
  if (t.kind != Tree::Kind::map) {
    d.sink.error(t.at, (d.label.empty() ? "the file" : d.label) + ": expected a map with keys " +
                           join(keys_of(table)) + ", got " + describe(t));
    d.failed.insert(d.path);
    return;
  }
  std::map<std::string, int> seen;  // key → line of its first occurrence
  for (const Entry& e : t.entries) {
    if (const auto s = seen.find(e.key); s != seen.end()) {
      d.sink.error(e.at, "duplicate key '" + e.key + "' " + where_in + " (first at line " + std::to_string(s->second) + ")");
      continue;
    }
    seen[e.key] = e.at.line;
    const auto f = std::find_if(table.begin(), table.end(), [&](const Field<T>& x) { return x.key == e.key; });
    if (f == table.end()) {
      if (const char* moved = retired_key(d.label, e.key)) {
        d.sink.error(e.at, "'" + d.label + "." + e.key + "' is no longer a scenario key: " + moved);
        continue;
      }
      d.sink.error(e.at, "unknown key '" + e.key + "' " + where_in + " (expected one of " + join(keys_of(table)) + ")");
      continue;
    }
    if (!kind.empty() && !f->only_for.empty() &&
        std::find(f->only_for.begin(), f->only_for.end(), kind) == f->only_for.end()) {
      d.sink.error(e.at, d.label + ": '" + e.key + "' is not used by a " + kind + " " + noun + " (only by " +
                             join(f->only_for, " or ") + ")");
      continue;
    }
    Scope scope(d, e.key);
    d.loc[d.path] = e.value.at;
    if (!f->read(d, e.value, out)) {
      d.sink.error(e.value.at, d.label + ": expected " + f->expected + ", got " + describe(e.value));
      d.failed.insert(d.path);
    }
  }
}

// Reports each of `keys` that the map `t` lacks.
void require(Decoder& d, const Tree& t, std::initializer_list<const char*> keys, const std::string& what = {}) {
  if (t.kind != Tree::Kind::map) {
    if (t.kind == Tree::Kind::null) {
      d.sink.error(t.at, d.label + ": missing required keys " + join(std::vector<std::string>(keys.begin(), keys.end())));
      for (const char* k : keys) d.failed.insert(child(d.path, k));
    }
    return;
  }
  for (const char* k : keys)
    if (!t.find(k)) {
      d.sink.error(t.at, d.label + ": missing required key '" + k + "'" + (what.empty() ? "" : " (" + what + ")"));
      d.failed.insert(child(d.path, k));
    }
}

// A nested section whose fields `table()` lists, read into the member `ref` selects.
template <class T, class U, class Ref>
Field<T> section(std::string key, const Table<U>& (*table)(), Ref ref) {
  std::string expected = "a map with keys " + join(keys_of(table()));
  return {std::move(key), std::move(expected), [table, ref](Decoder& d, const Tree& t, T& out) {
            if (t.kind != Tree::Kind::map && t.kind != Tree::Kind::null) return false;
            read_map(d, t, table(), ref(out));
            return true;
          }};
}

// A section with a required `type` that decides which of its other fields are allowed.
template <class T, class E>
void read_typed(Decoder& d, const Tree& t, const Table<T>& table, T& out, const Choice<E>& choice,
                const std::string& noun) {
  std::string kind;
  if (t.kind == Tree::Kind::map) {
    E v{};
    if (const Entry* e = t.find("type"); e && choice(e->value, v)) kind = choice.name(v);
  }
  read_map(d, t, table, out, kind, noun);
  require(d, t, {"type"}, choice.expected());
}

const Table<Waypoint>& waypoint_fields() {
  static const Table<Waypoint> t = {
      field<Waypoint>("t", in("seconds"), Num{}, LW_REF(t)),
      field<Waypoint>("position", "a list [x, z] in metres", Fixed<2>{}, LW_REF(position)),
      field<Waypoint>("angle", "an angle in degrees", Num{deg2rad}, LW_REF(angle)),
  };
  return t;
}

bool read_waypoints(Decoder& d, const Tree& t, Motion& m) {
  if (t.kind != Tree::Kind::seq) return false;
  std::vector<Waypoint> w;
  for (size_t i = 0; i < t.items.size(); ++i) {
    Scope scope(d, std::to_string(i));
    Waypoint p;
    read_map(d, t.items[i], waypoint_fields(), p);
    require(d, t.items[i], {"t", "position"});
    w.push_back(p);
  }
  m.waypoints = std::move(w);
  return true;
}

const Table<Motion>& motion_fields() {
  static const Table<Motion> t = {
      field<Motion>("type", kMotions.expected(), kMotions, LW_REF(type)),
      field<Motion>("position", "a list [x, z] in metres", Fixed<2>{}, LW_REF(position)),
      field<Motion>("angle", "an angle in degrees", Num{deg2rad}, LW_REF(angle)),
      field<Motion>("velocity", "a list [vx, vz] in m/s", Fixed<2>{}, LW_REF(velocity), {"dynamic", "kinematic"}),
      field<Motion>("angular_velocity", in("deg/s"), Num{deg2rad}, LW_REF(angular_velocity), {"kinematic"}),
      {"waypoints", "a list of {t, position, angle}", read_waypoints, {"kinematic"}},
  };
  return t;
}

bool read_motion(Decoder& d, const Tree& t, Motion& m) {
  if (t.kind != Tree::Kind::map && t.kind != Tree::Kind::null) return false;
  read_typed(d, t, motion_fields(), m, kMotions, "motion");
  if (t.kind == Tree::Kind::map && t.find("waypoints")) {
    // A timed path fully defines the motion; a second description could only disagree with it.
    for (const char* k : {"position", "angle", "velocity", "angular_velocity"})
      if (const Entry* e = t.find(k))
        d.sink.error(e->at, d.label + ": '" + k + "' cannot be combined with waypoints (the path starts at its first waypoint)");
    if (!m.waypoints.empty()) {
      m.position = m.waypoints.front().position;
      m.angle = m.waypoints.front().angle;
    }
  }
  return true;
}

const Table<Shape>& shape_fields() {
  static const Table<Shape> t = {
      field<Shape>("type", kShapes.expected(), kShapes, LW_REF(type)),
      field<Shape>("radius", in("metres"), Num{}, LW_REF(radius), {"sphere", "capsule"}),
      field<Shape>("size", "a list [w, h] in metres", Fixed<2>{}, LW_REF(size), {"box"}),
      field<Shape>("length", in("metres"), Num{}, LW_REF(length), {"capsule"}),
      field<Shape>("vertices", "a list of [x, z] points in metres", Points{}, LW_REF(vertices), {"polygon"}),
      field<Shape>("depth", in("metres"), Num{}, LW_REF(depth), {"box", "polygon"}),
  };
  return t;
}

const Table<Object>& object_fields() {
  static const Table<Object> t = {
      field<Object>("name", "a name", Str{}, LW_REF(name)),
      field<Object>("role", kRoles.expected(), kRoles, LW_REF(role)),
      {"shape", "a map with keys " + join(keys_of(shape_fields())),
       [](Decoder& d, const Tree& v, Object& o) {
         if (v.kind != Tree::Kind::map && v.kind != Tree::Kind::null) return false;
         read_typed(d, v, shape_fields(), o.shape, kShapes, "shape");
         return true;
       }},
      {"motion", "a map with keys " + join(keys_of(motion_fields())),
       [](Decoder& d, const Tree& v, Object& o) { return read_motion(d, v, o.motion); }},
      field<Object>("mass", in("kg"), Num{}, LW_REF(mass)),
      field<Object>("restitution", "a number in [0, 1]", Num{}, LW_REF(restitution)),
      field<Object>("friction", "a number >= 0", Num{}, LW_REF(friction)),
      field<Object>("lost_below", "a height in metres (or -.inf)", Num{as_is, true}, LW_REF(lost_below)),
  };
  return t;
}

bool read_objects(Decoder& d, const Tree& t, Scenario& s) {
  if (t.kind == Tree::Kind::null) return true;
  if (t.kind != Tree::Kind::seq) return false;
  for (size_t i = 0; i < t.items.size(); ++i) {
    const Tree& item = t.items[i];
    std::string name;
    if (const Entry* e = item.kind == Tree::Kind::map ? item.find("name") : nullptr; e && e->value.kind == Tree::Kind::scalar)
      name = e->value.text;
    Scope scope(d, std::to_string(i), name);
    Object o;
    read_map(d, item, object_fields(), o);
    require(d, item, {"name", "role", "shape", "motion"});
    s.objects.push_back(std::move(o));
  }
  return true;
}

// Angles in degrees, one per finger joint: [a, b].
struct Angles {
  bool operator()(const Tree& t, JointVec& out) const {
    if (t.kind != Tree::Kind::seq || t.items.size() > static_cast<size_t>(kMaxSegments - 3)) return false;
    for (size_t i = 0; i < t.items.size(); ++i)
      if (!parse_double(t.items[i], false)) return false;
    const Eigen::Index n = 3 + static_cast<Eigen::Index>(t.items.size());
    if (out.size() < n) out.conservativeResize(n);
    for (size_t i = 0; i < t.items.size(); ++i) out[3 + static_cast<Eigen::Index>(i)] = deg2rad(*parse_double(t.items[i], false));
    return true;
  }
};

const Table<Scenario>& initial_fields() {
  static const Table<Scenario> t = {
      field<Scenario>("shoulder", "an angle in degrees", Num{deg2rad}, LW_REF(initial[0])),
      field<Scenario>("elbow", "an angle in degrees", Num{deg2rad}, LW_REF(initial[1])),
      field<Scenario>("wrist", "an angle in degrees", Num{deg2rad}, LW_REF(initial[2])),
      field<Scenario>("fingers", "a list of angles in degrees, one per finger joint", Angles{}, LW_REF(initial)),
  };
  return t;
}

// One segment beyond the hand (limb.fingers), read into its place in the LimbModel's arrays.
struct Finger {
  double length = std::numeric_limits<double>::quiet_NaN();
  JointLimits limits{-kPi / 2, kPi / 2};
  double gamma0 = 0.05;
  double mass = std::numeric_limits<double>::quiet_NaN();
  double torque_limit = std::numeric_limits<double>::quiet_NaN();
};

const Table<Finger>& finger_fields() {
  static const Table<Finger> t = {
      field<Finger>("length", in("metres"), Num{}, LW_REF(length)),
      field<Finger>("limits", "a list [lo, hi] in degrees (relative to the segment before)", Range{}, LW_REF(limits)),
      field<Finger>("gamma0", in("m²/rad²"), Num{}, LW_REF(gamma0)),
      field<Finger>("mass", in("kg"), Num{}, LW_REF(mass)),
      field<Finger>("torque_limit", in("N·m"), Num{}, LW_REF(torque_limit)),
  };
  return t;
}

bool read_fingers(Decoder& d, const Tree& t, Scenario& s) {
  if (t.kind == Tree::Kind::null) return true;
  if (t.kind != Tree::Kind::seq) return false;
  if (t.items.size() > static_cast<size_t>(kMaxSegments - 3)) {
    d.sink.error(t.at, d.label + ": at most " + std::to_string(kMaxSegments - 3) + " fingers (a limb has at most " +
                           std::to_string(kMaxSegments) + " segments), got " + std::to_string(t.items.size()));
    d.failed.insert(d.path);
    return true;
  }
  for (size_t i = 0; i < t.items.size(); ++i) {
    Scope scope(d, std::to_string(i));
    Finger f;
    read_map(d, t.items[i], finger_fields(), f);
    require(d, t.items[i], {"length", "mass", "torque_limit"});
    const size_t k = 3 + i;
    s.limb.length[k] = f.length;
    s.limb.limits[k] = f.limits;
    s.limb.gamma0[k] = f.gamma0;
    s.limb.mass[k] = f.mass;
    s.limb.torque_limit[k] = f.torque_limit;
  }
  s.limb.segments = 3 + static_cast<int>(t.items.size());
  return true;
}

// A list of 2 or 3 numbers, one per segment up to the hand: [upper arm, forearm(, hand)].
struct BaseList {
  bool operator()(const Tree& t, std::array<double, kMaxSegments>& out) const {
    if (t.kind != Tree::Kind::seq || t.items.size() < 2 || t.items.size() > 3) return false;
    std::array<double, 3> v{};
    for (size_t i = 0; i < t.items.size(); ++i) {
      const auto x = parse_double(t.items[i], false);
      if (!x) return false;
      v[i] = *x;
    }
    for (size_t i = 0; i < 3; ++i) out[i] = i < t.items.size() ? v[i] : std::numeric_limits<double>::quiet_NaN();
    return true;
  }
};

const Table<Scenario>& limb_fields() {
  static const Table<Scenario> t = {
      // Resolved (and removed) before decoding; listed so that it counts as a known key.
      {"include", "a path to a limb file", [](Decoder&, const Tree&, Scenario&) { return true; }},
      field<Scenario>("upper_arm", in("metres"), Num{}, LW_REF(limb.length[0])),
      field<Scenario>("forearm", in("metres"), Num{}, LW_REF(limb.length[1])),
      field<Scenario>("hand", "a number in metres (0: no hand, a 2-segment limb)", Num{}, LW_REF(limb.length[2])),
      {"fingers", "a list of {length, limits, gamma0, mass, torque_limit}, the segments beyond the hand", read_fingers},
      field<Scenario>("radius", in("metres"), Num{}, LW_REF(limb.radius)),
      field<Scenario>("shoulder_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.limits[0])),
      field<Scenario>("shoulder_continuous", "true or false", Bool{}, LW_REF(limb.shoulder_continuous)),
      field<Scenario>("elbow_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.limits[1])),
      field<Scenario>("wrist_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.limits[2])),
      section<Scenario>("initial", initial_fields, [](Scenario& s) -> Scenario& { return s; }),
      field<Scenario>("wrist_speed", in("m/s"), Num{}, LW_REF(limb.c)),
      field<Scenario>("gamma0", in("m²/rad²"), Num{}, LW_REF(limb.gamma0[2])),
      field<Scenario>("mass", "a list [upper arm, forearm, hand] in kg (no hand entry without a hand)", BaseList{},
                      LW_REF(limb.mass)),
      field<Scenario>("torque_limit", "a list [shoulder, elbow, wrist] in N·m (no wrist entry without a hand)",
                      BaseList{}, LW_REF(limb.torque_limit)),
      field<Scenario>("joint_damping", "a number >= 0", Num{}, LW_REF(physics.joint_damping)),
      field<Scenario>("motor_kp", "a number in (0, 1]", Num{}, LW_REF(physics.kp)),
      field<Scenario>("motor_kd", "a number >= 0", Num{}, LW_REF(physics.kd)),
  };
  return t;
}

// The limb section, and the segment count it implies: a hand of length 0 is no hand (2 segments),
// each finger adds one. The initial pose gets one angle per joint (missing finger angles are 0).
bool read_limb(Decoder& d, const Tree& t, Scenario& s) {
  if (t.kind != Tree::Kind::map && t.kind != Tree::Kind::null) return false;
  read_map(d, t, limb_fields(), s);
  if (s.limb.length[2] == 0) {
    if (s.limb.segments > 3) {
      const Entry* e = t.find("fingers");
      d.sink.error(e ? e->at : t.at, d.label + ": fingers need a hand (limb.hand is 0: a 2-segment limb)");
      d.failed.insert(child(d.path, "fingers"));
    }
    s.limb.segments = 2;
    for (const char* key : {"mass", "torque_limit"})
      if (const Entry* e = t.find(key); e && e->value.kind == Tree::Kind::seq && e->value.items.size() == 3) {
        d.sink.error(e->at, d.label + "." + key + ": 3 entries, but the limb has no hand (limb.hand is 0): give 2");
        d.failed.insert(child(d.path, key));
      }
  }
  const Eigen::Index n = s.limb.segments;
  const Entry* init = t.kind == Tree::Kind::map ? t.find("initial") : nullptr;
  if (init && init->value.kind == Tree::Kind::map) {
    const Entry* wrist = init->value.find("wrist");
    if (wrist && n == 2) {
      d.sink.error(wrist->at, d.label + ".initial: a limb without a hand has no wrist angle");
      d.failed.insert(child(d.path, "initial.wrist"));
    }
    const Entry* fingers = init->value.find("fingers");
    if (fingers && fingers->value.kind == Tree::Kind::seq && fingers->value.items.size() != static_cast<size_t>(std::max<Eigen::Index>(0, n - 3))) {
      d.sink.error(fingers->at, d.label + ".initial.fingers: expected one angle per finger joint (" +
                                    std::to_string(std::max<Eigen::Index>(0, n - 3)) + "), got " +
                                    std::to_string(fingers->value.items.size()));
      d.failed.insert(child(d.path, "initial.fingers"));
    }
  }
  const Eigen::Index had = s.initial.size();
  s.initial.conservativeResize(n);
  for (Eigen::Index k = had; k < n; ++k) s.initial[k] = 0.0;
  return true;
}

const Table<World>& world_fields() {
  static const Table<World> t = {
      field<World>("gravity", in("m/s²"), Num{}, LW_REF(gravity)),
      field<World>("ground_z", in("metres"), Num{}, LW_REF(ground_z)),
      field<World>("duration", in("seconds"), Num{}, LW_REF(duration)),
      field<World>("physics_rate", in("Hz"), Num{}, LW_REF(physics_rate)),
      field<World>("control_rate", in("Hz"), Num{}, LW_REF(control_rate)),
      field<World>("workspace_radius", in("metres"), Num{}, LW_REF(workspace_radius)),
  };
  return t;
}

const Table<PlannerSettings>& planner_fields() {
  using P = PlannerSettings;
  static const Table<P> t = {
      field<P>("space", kSpaces.expected(), kSpaces, LW_REF(space)),
      field<P>("r", "an integer (cells across the wrist radius; 0 = default)", Int{}, LW_REF(r)),
      field<P>("K", "an integer (levels across the wrist range)", Int{}, LW_REF(K)),
      field<P>("alpha_star", "an angle in degrees", Num{deg2rad}, LW_REF(alpha_star)),
      field<P>("stencil", kStencils.expected(), kStencils, LW_REF(stencil)),
      field<P>("d0", "a number > 0", Num{}, LW_REF(d0)),
      field<P>("h", "a number > 0", Num{}, LW_REF(h)),
      field<P>("u_th", "a number in (0, 1)", Num{}, LW_REF(u_th)),
      field<P>("start_radius", in("cells"), Num{}, LW_REF(start_radius)),
      field<P>("horizon", in("seconds"), Num{}, LW_REF(horizon)),
      field<P>("policy", kPolicies.expected(), kPolicies, LW_REF(policy)),
      field<P>("mode", kModes.expected(), kModes, LW_REF(mode)),
      field<P>("kick_angle", "an angle in degrees", Num{deg2rad}, LW_REF(kick_angle)),
      field<P>("effort_weights", "a list of 3 weights [shoulder, elbow, wrist]", Fixed<3>{}, LW_REF(effort_weights)),
      field<P>("obstacle_margin", in("metres"), Num{}, LW_REF(obstacle_margin)),
      field<P>("target_margin", in("metres"), Num{}, LW_REF(target_margin)),
      field<P>("time_slack", in("seconds"), Num{}, LW_REF(time_slack)),
      field<P>("threads", "an integer >= 1", Int{}, LW_REF(threads)),
  };
  return t;
}

const Table<ObservationNoise>& observation_fields() {
  using O = ObservationNoise;
  static const Table<O> t = {
      field<O>("position_sigma", in("metres"), Num{}, LW_REF(position_sigma)),
      field<O>("velocity_sigma", in("m/s"), Num{}, LW_REF(velocity_sigma)),
      field<O>("drop_probability", "a probability in [0, 1)", Num{}, LW_REF(drop_probability)),
      field<O>("latency", in("seconds"), Num{}, LW_REF(latency)),
  };
  return t;
}

const Table<Scenario>& scenario_fields() {
  static const Table<Scenario> t = {
      field<Scenario>("name", "a name", Str{}, LW_REF(name)),
      field<Scenario>("description", "a text", Str{}, LW_REF(description)),
      {"limb", "a map with keys " + join(keys_of(limb_fields())), read_limb},
      section<Scenario>("world", world_fields, LW_REF(world)),
      {"objects", "a list of objects", read_objects},
      section<Scenario>("planner", planner_fields, LW_REF(planner)),
      section<Scenario>("observation", observation_fields, LW_REF(noise)),
  };
  return t;
}

#undef LW_REF

// ---------------------------------------------------------------- includes and overrides

// Writes `over` into `base`: maps merge key by key, anything else replaces.
void merge_into(Tree& base, const Tree& over) {
  if (base.kind != Tree::Kind::map || over.kind != Tree::Kind::map) {
    base = over;
    return;
  }
  for (const Entry& e : over.entries) {
    Entry* b = base.find(e.key);
    if (!b) base.entries.push_back(e);
    else if (b->value.kind == Tree::Kind::map && e.value.kind == Tree::Kind::map) merge_into(b->value, e.value);
    else *b = e;
  }
}

// Replaces `include: PATH` in a limb section by the file's contents, overridden by the section.
void resolve_include(Tree& section, const fs::path& base_dir, Sink& sink, int depth) {
  if (section.kind != Tree::Kind::map) return;
  const auto it = std::find_if(section.entries.begin(), section.entries.end(), [](const Entry& e) { return e.key == "include"; });
  if (it == section.entries.end()) return;
  const Tree inc = it->value;
  section.entries.erase(it);
  if (inc.kind != Tree::Kind::scalar || inc.text.empty()) {
    sink.error(inc.at, "limb.include: expected a path to a limb file, got " + describe(inc));
    return;
  }
  if (depth >= 8) {
    sink.error(inc.at, "limb.include: includes nested more than 8 deep (an include cycle?)");
    return;
  }
  const fs::path file = (base_dir / inc.text).lexically_normal();
  std::string why;
  const auto text = text::read_input_file(file.string(), why);
  if (!text) {
    sink.error(inc.at, why.rfind("cannot", 0) == 0 ? "limb.include: cannot read limb file '" + file.string() + "'"
                                                   : "limb.include: the limb file '" + file.string() + "' " + why);
    return;
  }
  const size_t before = sink.out.size();
  auto included = parse_yaml(*text, Origin{file.string()}, sink);
  if (!included || sink.out.size() != before) return;
  if (included->kind == Tree::Kind::null) included->kind = Tree::Kind::map;
  if (included->kind != Tree::Kind::map) {
    // Not describe(): the file may be any file (/etc/passwd), whose text has no place in a message.
    sink.error(included->at, std::string("a limb file must be a map of limb fields, got ") +
                                 (included->kind == Tree::Kind::seq ? "a list" : "a single value"));
    return;
  }
  resolve_include(*included, file.parent_path(), sink, depth + 1);
  const Where at = section.at;
  merge_into(*included, section);
  section = std::move(*included);
  section.at = at;  // the section is still where the including file wrote it
}

// Applies one "key.path=value" override (the n-th, 1-based) to the tree.
void apply_override(Tree& root, const std::string& text, int n, Sink& sink) {
  const std::string file = "--set";
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    sink.error({file, n, 1}, "expected key.path=value, got '" + text + "'");
    return;
  }
  struct Step {
    std::string key;
    int col;
  };
  std::vector<Step> steps;
  for (size_t b = 0, i = 0; i <= eq; ++i) {
    if (i != eq && text[i] != '.') continue;
    if (i == b) {
      sink.error({file, n, static_cast<int>(b) + 1}, "empty element in key path '" + text.substr(0, eq) + "'");
      return;
    }
    steps.push_back({text.substr(b, i - b), static_cast<int>(b) + 1});
    b = i + 1;
  }
  auto value = parse_yaml(text.substr(eq + 1), Origin{file, n, static_cast<int>(eq) + 1}, sink);
  if (!value) return;
  if (value->kind == Tree::Kind::null) value->at = {file, n, static_cast<int>(eq) + 2};

  Tree* cur = &root;
  std::string walked;
  for (size_t k = 0; k < steps.size(); ++k) {
    const Step& st = steps[k];
    const Where sw{file, n, st.col};
    const bool last = k + 1 == steps.size();
    if (cur->kind == Tree::Kind::null) cur->kind = Tree::Kind::map;  // an empty section: give it keys
    Tree* next = nullptr;
    if (cur->kind == Tree::Kind::map) {
      Entry* e = cur->find(st.key);
      if (!e) {
        // A new key: the decoder judges it like any key, and reports it at this column.
        cur->entries.push_back({st.key, sw, Tree{}});
        e = &cur->entries.back();
        e->value.at = sw;
      }
      next = &e->value;
    } else if (cur->kind == Tree::Kind::seq) {
      const bool numeric = std::all_of(st.key.begin(), st.key.end(), [](char c) { return c >= '0' && c <= '9'; });
      std::vector<std::string> names;
      for (size_t i = 0; i < cur->items.size() && !next; ++i) {
        const Tree& item = cur->items[i];
        const Entry* ne = item.kind == Tree::Kind::map ? item.find("name") : nullptr;
        if (ne && ne->value.kind == Tree::Kind::scalar) names.push_back(ne->value.text);
        if (numeric ? std::to_string(i) == st.key : (ne && ne->value.text == st.key)) next = &cur->items[i];
      }
      if (!next) {
        sink.error(sw, "no element '" + st.key + "' in " + walked + " (it has " + std::to_string(cur->items.size()) +
                           " element(s); give an index or one of the names: " + join(names) + ")");
        return;
      }
    } else {
      sink.error(sw, "'" + walked + "' is a single value, it has no key '" + st.key + "'");
      return;
    }
    if (last) *next = *value;
    cur = next;
    walked = child(walked, st.key);
  }
}

// Reads like the files: files in order of first mention, then by line and column.
void sort_diagnostics(std::vector<Diagnostic>& v) {
  std::vector<std::string> files;
  for (const Diagnostic& d : v)
    if (std::find(files.begin(), files.end(), d.file) == files.end()) files.push_back(d.file);
  const auto rank = [&files](const Diagnostic& d) { return std::find(files.begin(), files.end(), d.file) - files.begin(); };
  std::stable_sort(v.begin(), v.end(), [&rank](const Diagnostic& a, const Diagnostic& b) {
    return std::tuple(rank(a), a.line, a.col) < std::tuple(rank(b), b.line, b.col);
  });
}

}  // namespace

LoadResult load_scenario_text(const std::string& yaml, const std::string& display_name,
                              const std::vector<std::string>& overrides, const std::string& base_dir) {
  LoadResult result;
  Sink sink;
  auto root = parse_yaml(yaml, Origin{display_name}, sink);
  if (root && root->kind == Tree::Kind::null && overrides.empty()) {
    sink.error(root->at, "the file is empty (a scenario needs at least an object with role target)");
    root.reset();
  }
  if (root) {
    // Overrides go first so that they may also replace `limb.include`; the include merge keeps
    // them because keys beside an include win over the included file.
    for (size_t i = 0; i < overrides.size(); ++i) apply_override(*root, overrides[i], static_cast<int>(i) + 1, sink);
    if (root->kind == Tree::Kind::map)
      if (Entry* limb = root->find("limb")) resolve_include(limb->value, fs::path(base_dir), sink, 0);
    Decoder d{sink};
    Scenario s;
    read_map(d, *root, scenario_fields(), s);
    Checker c(&d.loc, &d.failed, Where{display_name, 1, 1}, sink);
    check_scenario(s, c);
    if (sink.out.empty()) result.scenario = std::move(s);
  }
  sort_diagnostics(sink.out);
  result.diagnostics = std::move(sink.out);
  return result;
}

LoadResult load_scenario_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::string why;
  const auto text = text::read_input_file(path, why);
  if (!text) {
    LoadResult r;
    r.diagnostics.push_back({path, 0, 0, why});
    return r;
  }
  std::string base = fs::path(path).parent_path().string();
  return load_scenario_text(*text, path, overrides, base.empty() ? "." : base);
}

std::vector<Diagnostic> validate_scenario(const Scenario& s) {
  Sink sink;
  Checker c(nullptr, nullptr, Where{"scenario", 0, 0}, sink);
  check_scenario(s, c);
  return std::move(sink.out);
}

}  // namespace limbwave::sim
