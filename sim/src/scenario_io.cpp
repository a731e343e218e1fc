// Scenario YAML → limbwave::Scenario. yaml-cpp only parses: its tree is copied into `Tree`, whose
// nodes each remember their file, line and column, because one scenario is assembled from up to
// three sources (the file, an included limb file, --set overrides) and every diagnostic must
// point at the source that wrote the offending value. One table per section (key, expected
// value text, decoder) drives both the decoding and the error messages, so they cannot drift.
#include "limbwave/sim/scenario_io.hpp"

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
#include "limbwave/motion.hpp"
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
using text::join;

// ---------------------------------------------------------------- located YAML tree

struct Where {
  std::string file;
  int line = 0, col = 0;  // 1-based; 0 = no position
};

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

struct Sink {
  std::vector<Diagnostic> out;
  void error(const Where& w, std::string msg) { out.push_back({w.file, w.line, w.col, std::move(msg)}); }
  void refuse(const Where& w, std::string msg) { out.push_back({w.file, w.line, w.col, std::move(msg), true}); }
};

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

std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}
std::string fmt_deg(double rad) { return fmt(rad2deg(rad)); }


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

const Table<Scenario>& initial_fields() {
  static const Table<Scenario> t = {
      field<Scenario>("shoulder", "an angle in degrees", Num{deg2rad}, LW_REF(initial[0])),
      field<Scenario>("elbow", "an angle in degrees", Num{deg2rad}, LW_REF(initial[1])),
      field<Scenario>("wrist", "an angle in degrees", Num{deg2rad}, LW_REF(initial[2])),
  };
  return t;
}

const Table<Scenario>& limb_fields() {
  static const Table<Scenario> t = {
      // Resolved (and removed) before decoding; listed so that it counts as a known key.
      {"include", "a path to a limb file", [](Decoder&, const Tree&, Scenario&) { return true; }},
      field<Scenario>("upper_arm", in("metres"), Num{}, LW_REF(limb.upper_arm)),
      field<Scenario>("forearm", in("metres"), Num{}, LW_REF(limb.forearm)),
      field<Scenario>("hand", in("metres"), Num{}, LW_REF(limb.hand)),
      field<Scenario>("radius", in("metres"), Num{}, LW_REF(limb.radius)),
      field<Scenario>("shoulder_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.shoulder)),
      field<Scenario>("shoulder_continuous", "true or false", Bool{}, LW_REF(limb.shoulder_continuous)),
      field<Scenario>("elbow_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.elbow)),
      field<Scenario>("wrist_limits", "a list [lo, hi] in degrees", Range{}, LW_REF(limb.wrist)),
      section<Scenario>("initial", initial_fields, [](Scenario& s) -> Scenario& { return s; }),
      field<Scenario>("wrist_speed", in("m/s"), Num{}, LW_REF(limb.c)),
      field<Scenario>("gamma0", in("m²/rad²"), Num{}, LW_REF(limb.gamma0)),
      field<Scenario>("mass", "a list [upper arm, forearm, hand] in kg", Fixed<3>{}, LW_REF(physics.mass)),
      field<Scenario>("torque_limit", "a list [shoulder, elbow, wrist] in N·m", Fixed<3>{}, LW_REF(physics.torque_limit)),
      field<Scenario>("joint_damping", "a number >= 0", Num{}, LW_REF(physics.joint_damping)),
      field<Scenario>("motor_kp", "a number in (0, 1]", Num{}, LW_REF(physics.kp)),
      field<Scenario>("motor_kd", "a number >= 0", Num{}, LW_REF(physics.kd)),
  };
  return t;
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
      field<P>("replan_period", in("seconds"), Num{}, LW_REF(replan_period)),
      field<P>("replan_tolerance", in("metres"), Num{}, LW_REF(replan_tolerance)),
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
      section<Scenario>("limb", limb_fields, [](Scenario& s) -> Scenario& { return s; }),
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

// ---------------------------------------------------------------- physical validation

class Checker {
 public:
  Checker(const Decoder* d, Where fallback, Sink& sink) : d_(d), fallback_(std::move(fallback)), sink_(sink) {}

  // Where the first of `paths` that the file wrote is (else the file's start).
  Where at(const std::vector<std::string>& paths) const {
    if (d_)
      for (const std::string& p : paths)
        if (const auto it = d_->loc.find(p); it != d_->loc.end()) return it->second;
    return fallback_;
  }
  // Whether nothing at, above or under `path` failed to decode (checks on it would only echo that).
  // Looked up in the sorted set (a few searches), not by a walk over it: a file with thousands of
  // undecodable objects asks this for each of them.
  bool decoded(const std::string& path) const {
    if (!d_) return true;
    const std::set<std::string>& f = d_->failed;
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
  const Decoder* d_;
  Where fallback_;
  Sink& sink_;
};

constexpr double kAngleTol = 1e-12;  // rad: degrees converted to radians may round by an ulp

std::string range_deg(const JointLimits& j) {
  // Appended piecewise: GCC 12 warns (-Wrestrict, a known false positive) on "[" + std::string.
  std::string s = "[";
  s += fmt_deg(j.lo);
  s += ", ";
  s += fmt_deg(j.hi);
  s += "]";
  return s;
}

void check_limb(const Scenario& s, Checker& c) {
  const LimbModel& m = s.limb;
  const size_t before = c.count();
  const struct {
    const char* key;
    double value;
  } lengths[] = {{"upper_arm", m.upper_arm}, {"forearm", m.forearm}, {"hand", m.hand}, {"radius", m.radius}};
  for (const auto& l : lengths)
    c.expect(l.value > 0, {std::string("limb.") + l.key, "limb"},
             std::string("limb.") + l.key + " must be > 0 m (got " + fmt(l.value) + ")");
  c.expect(m.shoulder.lo >= -kPi - kAngleTol && m.shoulder.hi <= kPi + kAngleTol && m.shoulder.lo < m.shoulder.hi,
           {"limb.shoulder_limits", "limb"},
           "limb.shoulder_limits must lie inside [-180, 180] deg with lo < hi (got " + range_deg(m.shoulder) + ")");
  // Continuity only makes sense when the shoulder can actually go all the way round.
  c.expect(!m.shoulder_continuous || (m.shoulder.lo <= -kPi + kAngleTol && m.shoulder.hi >= kPi - kAngleTol),
           {"limb.shoulder_continuous", "limb.shoulder_limits", "limb"},
           "limb.shoulder_continuous needs limb.shoulder_limits [-180, 180] (got " + range_deg(m.shoulder) + ")");
  c.expect(m.elbow.lo >= -kAngleTol && m.elbow.hi <= kPi + kAngleTol && m.elbow.lo < m.elbow.hi,
           {"limb.elbow_limits", "limb"},
           "limb.elbow_limits must lie inside [0, 180] deg with lo < hi (got " + range_deg(m.elbow) + ")");
  c.expect(m.wrist.lo > -kPi && m.wrist.hi < kPi && m.wrist.lo <= m.wrist.hi, {"limb.wrist_limits", "limb"},
           "limb.wrist_limits must lie inside (-180, 180) deg with lo <= hi (got " + range_deg(m.wrist) + ")");
  c.expect(m.c > 0, {"limb.wrist_speed", "limb"}, "limb.wrist_speed must be > 0 m/s (got " + fmt(m.c) + ")");
  c.expect(m.gamma0 > 0, {"limb.gamma0", "limb"}, "limb.gamma0 must be > 0 m²/rad² (got " + fmt(m.gamma0) + ")");
  const struct {
    const char* key;
    const JointLimits& lim;
    const char* limits_key;
  } joints[] = {{"shoulder", m.shoulder, "shoulder_limits"}, {"elbow", m.elbow, "elbow_limits"}, {"wrist", m.wrist, "wrist_limits"}};
  for (int j = 0; j < 3; ++j) {
    const std::string key = std::string("limb.initial.") + joints[j].key;
    c.expect(joints[j].lim.contains(s.initial[j], kAngleTol), {key, "limb.initial", "limb"},
             key + " = " + fmt_deg(s.initial[j]) + " deg is outside limb." + joints[j].limits_key + " " +
                 range_deg(joints[j].lim));
  }
  for (int i = 0; i < 3; ++i) {
    c.expect(s.physics.mass[i] > 0, {"limb.mass", "limb"}, "limb.mass must be > 0 kg for every segment (got " + fmt(s.physics.mass[i]) + ")");
    c.expect(s.physics.torque_limit[i] > 0, {"limb.torque_limit", "limb"},
             "limb.torque_limit must be > 0 N·m for every joint (got " + fmt(s.physics.torque_limit[i]) + ")");
  }
  c.expect(s.physics.joint_damping >= 0, {"limb.joint_damping", "limb"}, "limb.joint_damping must be >= 0 (got " + fmt(s.physics.joint_damping) + ")");
  c.expect(s.physics.kp > 0 && s.physics.kp <= 1, {"limb.motor_kp", "limb"},
           "limb.motor_kp is the fraction of the position error removed per physics step: it must lie in (0, 1] (got " + fmt(s.physics.kp) + ")");
  c.expect(s.physics.kd >= 0, {"limb.motor_kd", "limb"}, "limb.motor_kd must be >= 0 (got " + fmt(s.physics.kd) + ")");
  // LimbModel::check() is the model's own word; say it only if the rules above missed something.
  if (c.count() == before) {
    const std::string why = m.check();
    c.expect(why.empty(), {"limb"}, "limb: " + why);
  }
  if (c.count() == before) {
    const LimbPose pose = forward_kinematics(m, s.initial);
    for (int k = 0; k < kSegments; ++k) {
      const auto seg = pose.segment(static_cast<Segment>(k));
      const double low = std::min(seg[0].y(), seg[1].y()) - m.radius;
      c.expect(low >= s.world.ground_z, {"limb.initial", "limb", "world.ground_z"},
               std::string("the limb's ") + segment_name(static_cast<Segment>(k)) + " reaches below world.ground_z = " +
                   fmt(s.world.ground_z) + " m at its initial pose (down to z = " + fmt(low) + " m)");
    }
  }
}

constexpr int kMaxSteps = std::numeric_limits<int>::max() - 1;  // steps of a trial (run_trial counts in int)

void check_world(const World& w, Checker& c) {
  c.expect(w.duration > 0, {"world.duration", "world"}, "world.duration must be > 0 s (got " + fmt(w.duration) + ")");
  c.expect(w.physics_rate > 0, {"world.physics_rate", "world"}, "world.physics_rate must be > 0 Hz (got " + fmt(w.physics_rate) + ")");
  c.expect(w.control_rate > 0, {"world.control_rate", "world"}, "world.control_rate must be > 0 Hz (got " + fmt(w.control_rate) + ")");
  if (w.physics_rate > 0 && w.control_rate > 0) {
    const double ratio = w.physics_rate / w.control_rate;
    c.expect(ratio >= 1 - 1e-9 && std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio, {"world.control_rate", "world"},
             "world.control_rate = " + fmt(w.control_rate) + " Hz must divide world.physics_rate = " + fmt(w.physics_rate) +
                 " Hz (a whole number of physics steps per control step; the ratio is " + fmt(ratio) + ")");
  }
  c.expect(w.workspace_radius > 0, {"world.workspace_radius", "world"},
           "world.workspace_radius must be > 0 m (got " + fmt(w.workspace_radius) + ")");
  // A trial counts its physics steps in an int: a longer one would wrap to a trial of no steps.
  const double steps = w.duration * w.physics_rate;
  c.expect(!(steps > kMaxSteps), {"world.duration", "world.physics_rate", "world"},
           "world.duration x world.physics_rate = " + fmt(steps) + " physics steps, more than the " +
               std::to_string(kMaxSteps) + " a trial can count (shorten world.duration or lower world.physics_rate)");
}

// Convex, counter-clockwise and winding once: every turn is left and the turns add up to 360°.
std::string polygon_problem(const std::vector<Vec2>& v) {
  if (v.size() < 3) return "needs at least 3 vertices (got " + std::to_string(v.size()) + ")";
  double turning = 0;
  const size_t n = v.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = v[(i + 1) % n] - v[i], b = v[(i + 2) % n] - v[(i + 1) % n];
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (a.norm() == 0) return "has two equal consecutive vertices (" + std::to_string(i) + " and " + std::to_string((i + 1) % n) + ")";
    if (cross <= 0) {
      return "must be convex and counter-clockwise, but turns " + std::string(cross < 0 ? "clockwise" : "by 0") +
             " at vertex " + std::to_string((i + 1) % n);
    }
    turning += std::atan2(cross, a.dot(b));
  }
  if (std::abs(turning - 2 * kPi) > 1e-6) return "winds around more than once (a star, not a convex polygon)";
  return {};
}

// Checks one object's own fields; returns whether its shape and motion are sound enough to place.
bool check_object(const Scenario& s, size_t i, const std::string& p, const std::string& label, Checker& c) {
  const Object& o = s.objects[i];
  const Shape& sh = o.shape;
  const size_t before = c.count();
  const auto pos = [&](const char* key, double v) {
    c.expect(v > 0, {p + ".shape." + key, p + ".shape", p}, label + ".shape." + key + " must be > 0 m (got " + fmt(v) + ")");
  };
  switch (sh.type) {
    case ShapeType::sphere: pos("radius", sh.radius); break;
    case ShapeType::capsule:
      pos("radius", sh.radius);
      pos("length", sh.length);
      break;
    case ShapeType::box:
      pos("size", std::min(sh.size.x(), sh.size.y()));
      pos("depth", sh.depth);
      break;
    case ShapeType::polygon: {
      const std::string why = polygon_problem(sh.vertices);
      c.expect(why.empty(), {p + ".shape.vertices", p + ".shape", p}, label + ".shape.vertices: the polygon " + why);
      pos("depth", sh.depth);
      break;
    }
  }
  if (o.motion.type == MotionType::dynamic)
    c.expect(o.mass > 0, {p + ".mass", p}, label + ".mass must be > 0 kg for a dynamic body (got " + fmt(o.mass) + ")");
  c.expect(o.restitution >= 0 && o.restitution <= 1, {p + ".restitution", p},
           label + ".restitution must lie in [0, 1] (got " + fmt(o.restitution) + ")");
  c.expect(o.friction >= 0, {p + ".friction", p}, label + ".friction must be >= 0 (got " + fmt(o.friction) + ")");
  const auto& w = o.motion.waypoints;
  if (o.motion.type == MotionType::kinematic && !w.empty()) {
    c.expect(w.size() >= 2, {p + ".motion.waypoints", p + ".motion"},
             label + ".motion.waypoints: a path needs at least 2 waypoints (use motion type static for a body that stays put)");
    c.expect(w.front().t >= 0, {p + ".motion.waypoints.0.t", p + ".motion.waypoints"},
             label + ".motion.waypoints: times must be >= 0 s (the first is " + fmt(w.front().t) + ")");
    for (size_t k = 1; k < w.size(); ++k) {
      const std::string wk = p + ".motion.waypoints." + std::to_string(k);
      c.expect(w[k].t > w[k - 1].t, {wk + ".t", wk, p + ".motion.waypoints"},
               label + ".motion.waypoints: times must increase strictly (waypoint " + std::to_string(k) + " has t = " +
                   fmt(w[k].t) + " s after t = " + fmt(w[k - 1].t) + " s)");
    }
  }
  return c.count() == before && c.decoded(p + ".shape") && c.decoded(p + ".motion");
}

// Where the object's start is written (for messages about its initial placement).
std::vector<std::string> start_paths(const std::string& p) {
  return {p + ".motion.position", p + ".motion.waypoints", p + ".motion", p};
}

// How far two placed shapes are apart (< 0: they overlap by that much; 0 for overlapping polygons,
// whose depth the geometry does not measure), m. A round shape is its core segment (a point for a
// sphere) grown by its radius.
double shape_gap(const PlacedShape& a, const PlacedShape& b) {
  const auto round = [](const PlacedShape& p) { return p.type == ShapeType::sphere || p.type == ShapeType::capsule; };
  const auto core = [](const PlacedShape& p) {
    return p.type == ShapeType::capsule ? std::pair(p.cap_a, p.cap_b) : std::pair(p.center, p.center);
  };
  if (round(a) && round(b)) {
    const auto [a0, a1] = core(a);
    const auto [b0, b1] = core(b);
    return segment_segment_distance(a0, a1, b0, b1) - a.radius - b.radius;
  }
  if (round(a) || round(b)) {
    const PlacedShape& r = round(a) ? a : b;
    const auto [r0, r1] = core(r);
    return segment_polygon_distance(r0, r1, (round(a) ? b : a).polygon) - r.radius;
  }
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = a.polygon.size(); i < n; ++i)
    d = std::min(d, segment_polygon_distance(a.polygon[i], a.polygon[(i + 1) % n], b.polygon));
  return d;
}

struct Placed {
  size_t index;
  PlacedShape shape;
};

// Candidates of the overlap test: a uniform grid over the objects' boxes, its cells as wide as the
// median object (and at least 2^-20 of the scene's extent, so that a cell index fits in 21 bits);
// an object that would cover more than kMaxCells cells is on a list every query visits instead.
class OverlapGrid {
 public:
  explicit OverlapGrid(const std::vector<Placed>& placed) : p_(placed), seen_(placed.size(), kNone) {
    if (p_.empty()) return;
    std::vector<double> extent;
    Vec2 lo = p_[0].shape.box.lo, hi = p_[0].shape.box.hi;
    for (const Placed& q : p_) {
      extent.push_back((q.shape.box.hi - q.shape.box.lo).maxCoeff());
      lo = lo.cwiseMin(q.shape.box.lo);
      hi = hi.cwiseMax(q.shape.box.hi);
    }
    std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2), extent.end());
    origin_ = lo;
    cell_ = std::max({extent[extent.size() / 2], (hi - lo).maxCoeff() / kAxisCells, 1e-12});
    for (size_t k = 0; k < p_.size(); ++k) {
      const auto [x0, y0, x1, y1] = range(k);
      if ((x1 - x0 + 1.0) * (y1 - y0 + 1.0) > kMaxCells) {
        big_.push_back(k);
        continue;
      }
      for (uint64_t x = x0; x <= x1; ++x)
        for (uint64_t y = y0; y <= y1; ++y) cells_[x << 32 | y].push_back(k);
    }
  }

  // Calls f(j) once for every other object j whose box may meet object k's, until f returns true;
  // returns whether it did.
  template <class F>
  bool any(size_t k, F&& f) {
    seen_[k] = k;
    const auto visit = [&](size_t j) {
      if (seen_[j] == k) return false;
      seen_[j] = k;
      return f(j);
    };
    for (size_t j : big_)
      if (visit(j)) return true;
    const auto [x0, y0, x1, y1] = range(k);
    if ((x1 - x0 + 1.0) * (y1 - y0 + 1.0) > kMaxCells) {  // a big one itself: every object
      for (size_t j = 0; j < p_.size(); ++j)
        if (visit(j)) return true;
      return false;
    }
    for (uint64_t x = x0; x <= x1; ++x)
      for (uint64_t y = y0; y <= y1; ++y)
        if (const auto it = cells_.find(x << 32 | y); it != cells_.end())
          for (size_t j : it->second)
            if (visit(j)) return true;
    return false;
  }

 private:
  static constexpr double kAxisCells = 1 << 20, kMaxCells = 64;
  static constexpr size_t kNone = std::numeric_limits<size_t>::max();
  // The cell index of a coordinate (NaN and overflow land on the edge cells: still correct, only slower).
  uint64_t index(double v, double o) const {
    const double u = std::floor((v - o) / cell_);
    return static_cast<uint64_t>(u >= 0 ? std::min(u, kAxisCells) : 0.0);
  }
  std::array<uint64_t, 4> range(size_t k) const {
    const Aabb2& b = p_[k].shape.box;
    return {index(b.lo.x(), origin_.x()), index(b.lo.y(), origin_.y()), index(b.hi.x(), origin_.x()),
            index(b.hi.y(), origin_.y())};
  }
  const std::vector<Placed>& p_;
  std::vector<size_t> seen_;  // per object: the last query that visited it
  Vec2 origin_{0, 0};
  double cell_ = 1;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
  std::vector<size_t> big_;
};

// Objects that start inside each other: Bullet would throw them apart in the first steps (a ball
// inside a bar falls through it), which no scene means. Only a dynamic body is thrown (static and
// kinematic bodies are never pushed), so each dynamic body that starts inside another object gets
// one diagnostic, naming one object it is inside: a static or kinematic one, or an earlier dynamic
// one (of two dynamic bodies the later is named first, and pointed at). The search for a body
// stops at its first overlap, so bodies piled up at one point cost one short search each instead of
// a test and a diagnostic for each of the N²/2 pairs (2 000 of them took 13 s to validate).
void check_overlaps(const Scenario& s, const std::vector<Placed>& placed, Checker& c) {
  OverlapGrid grid(placed);
  const auto label = [&s](size_t i) { return "objects." + s.objects[i].name; };
  const auto dynamic = [&s](size_t i) { return s.objects[i].motion.type == MotionType::dynamic; };
  for (size_t k = 0; k < placed.size(); ++k) {
    const size_t mover = placed[k].index;
    if (!dynamic(mover)) continue;
    const PlacedShape& a = placed[k].shape;
    grid.any(k, [&](size_t j) {
      const size_t other = placed[j].index;
      if (dynamic(other) && other > mover) return false;  // that pair is the other's to report
      const PlacedShape& b = placed[j].shape;
      if (b.box.lo.x() > a.box.hi.x() || a.box.lo.x() > b.box.hi.x() || b.box.lo.y() > a.box.hi.y() ||
          a.box.lo.y() > b.box.hi.y())
        return false;
      const double gap = shape_gap(a, b);
      const auto round = [](const PlacedShape& p) { return p.type == ShapeType::sphere || p.type == ShapeType::capsule; };
      const bool polygons = !round(a) && !round(b);
      if (polygons ? gap > 0 : gap >= -1e-9) return false;
      c.expect(false, start_paths("objects." + std::to_string(mover)),
               label(mover) + " starts inside " + label(other) + (polygons ? "" : " (overlap " + fmt(-gap * 1000) + " mm)") +
                   ": the physics would throw them apart at the first step; move one of them");
      return true;
    });
  }
}

void check_objects(const Scenario& s, bool limb_ok, Checker& c) {
  std::vector<Placed> placed_all;
  std::map<std::string, size_t> names;
  bool roles_known = true;
  int targets = 0;
  const LimbPose pose = forward_kinematics(s.limb, s.initial);
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const Object& o = s.objects[i];
    const std::string p = "objects." + std::to_string(i);
    const std::string label = "objects." + (o.name.empty() ? std::to_string(i) : o.name);
    if (c.decoded(p + ".name")) {
      const bool digits = !o.name.empty() && std::all_of(o.name.begin(), o.name.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
      c.expect(!o.name.empty() && !digits && o.name.find_first_of(".= \t") == std::string::npos, {p + ".name", p},
               label + ".name '" + o.name + "' must be non-empty, not all digits, and free of '.', '=' and spaces "
                       "(it names the object in --set paths)");
      if (const auto it = names.find(o.name); it != names.end())
        c.expect(false, {p + ".name", p},
                 "duplicate object name '" + o.name + "' (also object " + std::to_string(it->second) + ", line " +
                     std::to_string(c.at({"objects." + std::to_string(it->second) + ".name"}).line) + ")");
      else names[o.name] = i;
    }
    roles_known = roles_known && c.decoded(p + ".role");
    targets += o.role == Role::target;
    if (!check_object(s, i, p, label, c)) continue;

    const ObjectState st = predict(o, 0.0, s.world.gravity);
    const PlacedShape placed = place(o.shape, st);
    placed_all.push_back({i, placed});
    c.expect(placed.box.lo.y() >= s.world.ground_z, start_paths(p),
             label + " starts below the ground: its lowest point is at z = " + fmt(placed.box.lo.y()) +
                 " m, under world.ground_z = " + fmt(s.world.ground_z) + " m");
    if (o.role == Role::target)
      c.expect(!(st.position.y() < o.lost_below), {p + ".lost_below", p},
               label + " starts below its lost_below height (z = " + fmt(st.position.y()) + " m < " + fmt(o.lost_below) +
                   " m): it would be lost at once");
    if (!limb_ok) continue;
    std::vector<std::string> touching;
    double clearance = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kSegments; ++k) {
      const auto seg = pose.segment(static_cast<Segment>(k));
      const double gap = segment_shape_distance(seg[0], seg[1], placed) - s.limb.radius;
      clearance = std::min(clearance, gap);
      if (gap <= 0) touching.emplace_back(segment_name(static_cast<Segment>(k)));
    }
    c.expect(touching.empty(), start_paths(p),
             label + " starts inside the limb: at the initial pose it touches the " + join(touching, " and ") +
                 " (penetration " + fmt(-clearance * 1000) + " mm, capsule radius " + fmt(s.limb.radius * 1000) + " mm)");
  }
  check_overlaps(s, placed_all, c);
  if (roles_known)
    c.expect(targets > 0, {"objects", ""}, "no object has role target (a scenario needs at least one target)");
}

constexpr int kMaxThreads = 64;
constexpr double kMaxLatticeBytes = 4.0 * (1u << 30);  // the planner's memory, for any scenario on any host

// The lattice's size and the wave's step: what the planner will allocate (the lattice, its
// workspace and the per-thread planes, about the bytes counted by GcmWorkspace::bytes), and the
// monotone bound on h (wave.hpp, max_monotone_h) above which u leaves [0, 1] and the fronts lie.
void check_lattice(const Scenario& s, Checker& c) {
  const PlannerSettings& p = s.planner;
  const bool h3 = p.space == Space::H3;
  if (h3 && (p.K < 2 || !(s.limb.wrist.width() > 0))) return;  // said above
  const double r = p.r ? p.r : default_r(p.space);
  const double nx = std::ceil((2 * r + 3) / 8) * 8, ny = 2 * r + 3, nz = h3 ? p.K + 2.0 : 1.0;
  const double plane = nx * ny, cells = plane * nz;
  const double bytes = cells * 60 + plane * (80 + 14.0 * std::max(1, p.threads));
  const auto gb = [](double b) {
    char t[32];
    std::snprintf(t, sizeof t, "%.1f GB", b / (1u << 30));
    return std::string(t);
  };
  c.expect(cells < 4294967296.0 && bytes <= kMaxLatticeBytes, {"planner.r", "planner.K", "planner"},
           "the lattice (r = " + fmt(r) + (h3 ? ", K = " + std::to_string(p.K) : std::string()) + ") has " + fmt(cells) +
               " cells and needs about " + gb(bytes) + " of memory, the limit is " + gb(kMaxLatticeBytes) +
               " (lower planner.r" + (h3 ? " or planner.K" : std::string()) + ")");
  if (!(p.d0 > 0 && p.h > 0)) return;
  double gamma = 0;
  if (h3) {
    const double cell = (s.limb.upper_arm + s.limb.forearm) / r, dalpha = s.limb.wrist.width() / p.K;
    gamma = cell * cell / (s.limb.gamma0 * dalpha * dalpha);  // Lattice::gamma()
  }
  const double h_max = max_monotone_h(p.stencil, p.d0, gamma, h3);
  c.expect(p.h <= h_max * (1 + 1e-12), {"planner.h", "planner"},
           "planner.h = " + fmt(p.h) + " is above the monotone bound 1/(d0 x sum of the stencil weights + 1) = " +
               fmt(h_max) + " (" + stencil_name(p.stencil) + " stencil, d0 = " + fmt(p.d0) +
               (h3 ? ", gamma = " + fmt(gamma) : std::string()) +
               "): the wave would leave [0, 1] and its fronts would arrive at the wrong times; use planner.h <= " + fmt(h_max));
}

void check_planner(const Scenario& s, bool limb_ok, Checker& c) {
  const PlannerSettings& p = s.planner;
  c.expect(p.r == 0 || p.r >= 2, {"planner.r", "planner"}, "planner.r must be >= 2 (or 0 for the default), got " + std::to_string(p.r));
  if (p.space == Space::H3) {
    c.expect(p.K >= 2, {"planner.K", "planner"}, "planner.K must be >= 2 in the H3 space (got " + std::to_string(p.K) + ")");
    c.expect(s.limb.wrist.width() > 0, {"planner.space", "limb.wrist_limits", "planner"},
             "the H3 space needs a wrist range of positive width, but limb.wrist_limits is " + range_deg(s.limb.wrist) +
                 " (use space H2 for a rigid wrist)");
  } else {
    c.expect(s.limb.wrist.contains(p.alpha_star, kAngleTol), {"planner.alpha_star", "planner.space", "planner"},
             "planner.alpha_star = " + fmt_deg(p.alpha_star) + " deg (the rigid wrist of H2) is outside limb.wrist_limits " +
                 range_deg(s.limb.wrist));
  }
  c.expect(p.d0 > 0, {"planner.d0", "planner"}, "planner.d0 must be > 0 (got " + fmt(p.d0) + ")");
  c.expect(p.h > 0, {"planner.h", "planner"}, "planner.h must be > 0 (got " + fmt(p.h) + ")");
  c.expect(p.u_th > 0 && p.u_th < 1, {"planner.u_th", "planner"}, "planner.u_th must lie in (0, 1) (got " + fmt(p.u_th) + ")");
  c.expect(p.start_radius > 0, {"planner.start_radius", "planner"}, "planner.start_radius must be > 0 cells (got " + fmt(p.start_radius) + ")");
  c.expect(p.horizon >= 0, {"planner.horizon", "planner"}, "planner.horizon must be >= 0 s (0 = world duration; got " + fmt(p.horizon) + ")");
  c.expect(p.effort_weights.minCoeff() >= 0, {"planner.effort_weights", "planner"}, "planner.effort_weights must all be >= 0");
  c.expect(p.obstacle_margin >= 0, {"planner.obstacle_margin", "planner"}, "planner.obstacle_margin must be >= 0 m (got " + fmt(p.obstacle_margin) + ")");
  c.expect(p.time_slack >= 0, {"planner.time_slack", "planner"}, "planner.time_slack must be >= 0 s (got " + fmt(p.time_slack) + ")");
  c.expect(p.target_margin >= 0, {"planner.target_margin", "planner"}, "planner.target_margin must be >= 0 m (got " + fmt(p.target_margin) + ")");
  c.expect(p.replan_period >= 0, {"planner.replan_period", "planner"}, "planner.replan_period must be >= 0 s (0 = never; got " + fmt(p.replan_period) + ")");
  c.expect(p.replan_tolerance >= 0, {"planner.replan_tolerance", "planner"}, "planner.replan_tolerance must be >= 0 m (got " + fmt(p.replan_tolerance) + ")");
  c.expect(p.threads >= 1 && p.threads <= kMaxThreads, {"planner.threads", "planner"},
           "planner.threads must lie in [1, " + std::to_string(kMaxThreads) + "] (got " + std::to_string(p.threads) +
               "; the planner's team splits one lattice, and more threads than that only wait on each other)");
  if (limb_ok && (p.r == 0 || p.r >= 2)) check_lattice(s, c);
  if (limb_ok && (p.r == 0 || p.r >= 2)) {
    const int r = p.r ? p.r : default_r(p.space);
    const double span = s.limb.upper_arm + s.limb.forearm;
    const double cell = span / r;
    const int r_min = static_cast<int>(std::ceil(span / (8 * s.limb.radius) - 1e-9));
    c.expect(cell <= 8 * s.limb.radius * (1 + 1e-12), {"planner.r", "limb.radius", "planner"},
             "the lattice is too coarse for the limb: a cell is " + fmt(cell * 1000) + " mm ((upper_arm + forearm) / r with r = " +
                 std::to_string(r) + ") but may be at most 4 capsule diameters (8 x limb.radius = " +
                 fmt(8 * s.limb.radius * 1000) + " mm); use planner.r >= " + std::to_string(r_min));
  }
}

void check_noise(const ObservationNoise& n, double physics_rate, Checker& c) {
  c.expect(n.position_sigma >= 0, {"observation.position_sigma", "observation"}, "observation.position_sigma must be >= 0 m (got " + fmt(n.position_sigma) + ")");
  c.expect(n.velocity_sigma >= 0, {"observation.velocity_sigma", "observation"}, "observation.velocity_sigma must be >= 0 m/s (got " + fmt(n.velocity_sigma) + ")");
  c.expect(n.drop_probability >= 0 && n.drop_probability < 1, {"observation.drop_probability", "observation"},
           "observation.drop_probability must lie in [0, 1) (got " + fmt(n.drop_probability) + ")");
  c.expect(n.latency >= 0, {"observation.latency", "observation"}, "observation.latency must be >= 0 s (got " + fmt(n.latency) + ")");
  c.expect(!(n.latency * physics_rate > kMaxSteps), {"observation.latency", "observation"},
           "observation.latency = " + fmt(n.latency) + " s is more physics steps than a trial can count");
}

void check_scenario(const Scenario& s, Checker& c) {
  const size_t before = c.count();
  check_limb(s, c);
  const bool limb_ok = c.count() == before && c.decoded("limb");
  check_world(s.world, c);
  check_objects(s, limb_ok, c);
  check_planner(s, limb_ok, c);
  check_noise(s.noise, s.world.physics_rate, c);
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
    Checker c(&d, Where{display_name, 1, 1}, sink);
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
  Checker c(nullptr, Where{"scenario", 0, 0}, sink);
  check_scenario(s, c);
  return std::move(sink.out);
}

}  // namespace limbwave::sim
