// Scenario <-> JSON. Each struct's members are listed once, in a `fields` function shared by the
// writer and the reader, so a member added to scenario.hpp needs one line here and cannot be
// written without also being read.
#include "limbwave/scenario_json.hpp"

#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <type_traits>

namespace limbwave {
namespace {

using nlohmann::json;

template <class S, class T>
concept Is = std::same_as<std::remove_const_t<S>, T>;

template <class V, Is<JointLimits> S>
void fields(V& v, S& x) {
  v("lo", x.lo);
  v("hi", x.hi);
}

// Entries [offset, offset + count) of a per-segment array (LimbModel): the JSON array has exactly
// those, one per segment (or per distal joint).
template <class A>
struct Part {
  A& a;
  int offset, count;
};
template <class A>
Part<A> part(A& a, int offset, int count) {
  return {a, offset, count};
}

template <class V, Is<LimbModel> S>
void fields(V& v, S& x) {
  // "segments" first: the reader knows n before it reads the per-segment arrays.
  v("segments", x.segments);
  const int n = x.segments;
  v("length", part(x.length, 0, n));
  v("radius", x.radius);
  v("limits", part(x.limits, 0, n));
  v("shoulder_continuous", x.shoulder_continuous);
  v("c", x.c);
  v("gamma0", part(x.gamma0, 2, n - 2));
  v("mass", part(x.mass, 0, n));
  v("torque_limit", part(x.torque_limit, 0, n));
}

template <class V, Is<LimbPhysics> S>
void fields(V& v, S& x) {
  v("joint_damping", x.joint_damping);
  v("kp", x.kp);
  v("kd", x.kd);
}

template <class V, Is<World> S>
void fields(V& v, S& x) {
  v("gravity", x.gravity);
  v("ground_z", x.ground_z);
  v("duration", x.duration);
  v("physics_rate", x.physics_rate);
  v("control_rate", x.control_rate);
  v("workspace_radius", x.workspace_radius);
}

template <class V, Is<Shape> S>
void fields(V& v, S& x) {
  v("type", x.type);
  v("radius", x.radius);
  v("size", x.size);
  v("length", x.length);
  v("vertices", x.vertices);
  v("depth", x.depth);
}

template <class V, Is<Waypoint> S>
void fields(V& v, S& x) {
  v("t", x.t);
  v("position", x.position);
  v("angle", x.angle);
}

template <class V, Is<Motion> S>
void fields(V& v, S& x) {
  v("type", x.type);
  v("position", x.position);
  v("angle", x.angle);
  v("velocity", x.velocity);
  v("angular_velocity", x.angular_velocity);
  v("waypoints", x.waypoints);
}

template <class V, Is<Object> S>
void fields(V& v, S& x) {
  v("name", x.name);
  v("role", x.role);
  v("shape", x.shape);
  v("motion", x.motion);
  v("mass", x.mass);
  v("restitution", x.restitution);
  v("friction", x.friction);
  v("lost_below", x.lost_below);
  v("lost_at", x.lost_at);
}

template <class V, Is<PlannerSettings> S>
void fields(V& v, S& x) {
  v("space", x.space);
  v("r", x.r);
  v("K", x.K);
  v("alpha_star", x.alpha_star);
  v("stencil", x.stencil);
  v("d0", x.d0);
  v("h", x.h);
  v("u_th", x.u_th);
  v("start_radius", x.start_radius);
  v("horizon", x.horizon);
  v("policy", x.policy);
  v("mode", x.mode);
  v("kick_angle", x.kick_angle);
  v("effort_weights", x.effort_weights);
  v("obstacle_margin", x.obstacle_margin);
  v("target_margin", x.target_margin);
  v("time_slack", x.time_slack);
  v("threads", x.threads);
}

template <class V, Is<ObservationNoise> S>
void fields(V& v, S& x) {
  v("position_sigma", x.position_sigma);
  v("velocity_sigma", x.velocity_sigma);
  v("drop_probability", x.drop_probability);
  v("latency", x.latency);
}

template <class V, Is<Scenario> S>
void fields(V& v, S& x) {
  v("name", x.name);
  v("description", x.description);
  v("limb", x.limb);
  v("physics", x.physics);
  v("initial", x.initial);
  v("world", x.world);
  v("objects", x.objects);
  v("planner", x.planner);
  v("noise", x.noise);
}

// ---- enums: every value with its name from scenario.hpp

const char* name_of(Role e) { return role_name(e); }
const char* name_of(ShapeType e) { return shape_name(e); }
const char* name_of(MotionType e) { return motion_name(e); }
const char* name_of(Space e) { return space_name(e); }
const char* name_of(StencilKind e) { return stencil_name(e); }
const char* name_of(TargetPolicy e) { return policy_name(e); }
const char* name_of(PlanMode e) { return plan_mode_name(e); }

template <class E>
constexpr auto values_of() {
  if constexpr (std::is_same_v<E, Role>) return std::array{Role::target, Role::obstacle};
  else if constexpr (std::is_same_v<E, ShapeType>)
    return std::array{ShapeType::sphere, ShapeType::box, ShapeType::capsule, ShapeType::polygon};
  else if constexpr (std::is_same_v<E, MotionType>)
    return std::array{MotionType::dynamic, MotionType::fixed, MotionType::kinematic};
  else if constexpr (std::is_same_v<E, Space>) return std::array{Space::H2, Space::H3};
  else if constexpr (std::is_same_v<E, StencilKind>) return std::array{StencilKind::compact, StencilKind::isotropic};
  else if constexpr (std::is_same_v<E, PlanMode>) return std::array{PlanMode::paper, PlanMode::extended};
  else return std::array{TargetPolicy::earliest, TargetPolicy::kick_angle, TargetPolicy::least_effort};
}

// ---- type traits for the value kinds

template <class T>
constexpr bool kIsVec = false;
template <int R, int O, int MR, int MC>
constexpr bool kIsVec<Eigen::Matrix<double, R, 1, O, MR, MC>> = R > 0;

template <class T>
constexpr bool kIsDynVec = false;
template <int O, int MR, int MC>
constexpr bool kIsDynVec<Eigen::Matrix<double, Eigen::Dynamic, 1, O, MR, MC>> = true;

template <class T>
constexpr bool kIsVector = false;
template <class T, class A>
constexpr bool kIsVector<std::vector<T, A>> = true;

// ---- writer

json put_double(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

struct Writer {
  json& out;

  template <class T>
  static json put(const T& x) {
    if constexpr (std::is_same_v<T, double>) return put_double(x);
    else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, bool> || std::is_same_v<T, std::string>) return x;
    else if constexpr (std::is_enum_v<T>) return name_of(x);
    else if constexpr (kIsVec<T>) {
      json a = json::array();
      for (int i = 0; i < T::RowsAtCompileTime; ++i) a.push_back(put_double(x[i]));
      return a;
    } else if constexpr (kIsDynVec<T>) {
      json a = json::array();
      for (Eigen::Index i = 0; i < x.size(); ++i) a.push_back(put_double(x[i]));
      return a;
    } else if constexpr (kIsVector<T>) {
      json a = json::array();
      for (const auto& e : x) a.push_back(put(e));
      return a;
    } else {
      json o = json::object();
      Writer w{o};
      fields(w, x);
      return o;
    }
  }

  template <class T>
  void operator()(const char* key, const T& x) {
    out[key] = put(x);
  }
  template <class A>
  void operator()(const char* key, Part<A> x) {
    json a = json::array();
    for (int i = 0; i < x.count; ++i) a.push_back(put(x.a[x.offset + i]));
    out[key] = a;
  }
};

// ---- reader

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("scenario JSON at " + (path.empty() ? std::string("/") : path) + ": " + what);
}

std::string got(const json& j) { return std::string("got ") + j.type_name(); }

double get_double(const json& j, const std::string& path) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  }
  fail(path, "expected a number (or \"inf\", \"-inf\", \"nan\"), " + (j.is_string() ? "got \"" + j.get<std::string>() + "\"" : got(j)));
}

struct Reader {
  const json& in;
  std::string path;
  std::set<std::string> known;

  template <class T>
  static void get(const json& j, T& x, const std::string& path) {
    if constexpr (std::is_same_v<T, double>) {
      x = get_double(j, path);
    } else if constexpr (std::is_same_v<T, int>) {
      if (!j.is_number_integer()) fail(path, "expected an integer, " + got(j));
      // An unsigned one past 2^63 would wrap when read as int64 (2^64 - 1 to -1): compare it unsigned.
      const bool big = j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max());
      const auto v = big ? std::int64_t{0} : j.get<std::int64_t>();
      if (big || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) fail(path, "integer out of range");
      x = static_cast<int>(v);
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!j.is_boolean()) fail(path, "expected true or false, " + got(j));
      x = j.get<bool>();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!j.is_string()) fail(path, "expected a string, " + got(j));
      x = j.get<std::string>();
    } else if constexpr (std::is_enum_v<T>) {
      std::string names;
      for (T v : values_of<T>()) {
        if (j.is_string() && j.get_ref<const std::string&>() == name_of(v)) {
          x = v;
          return;
        }
        names += std::string(names.empty() ? "" : ", ") + name_of(v);
      }
      fail(path, "expected one of " + names + ", " + (j.is_string() ? "got \"" + j.get<std::string>() + "\"" : got(j)));
    } else if constexpr (kIsVec<T>) {
      constexpr int n = T::RowsAtCompileTime;
      if (!j.is_array() || j.size() != static_cast<size_t>(n))
        fail(path, "expected an array of " + std::to_string(n) + " numbers, " + got(j) +
                       (j.is_array() ? " of " + std::to_string(j.size()) : ""));
      for (int i = 0; i < n; ++i) x[i] = get_double(j[i], path + "/" + std::to_string(i));
    } else if constexpr (kIsDynVec<T>) {
      constexpr int n = T::MaxRowsAtCompileTime;
      if (!j.is_array() || j.size() > static_cast<size_t>(n))
        fail(path, "expected an array of at most " + std::to_string(n) + " numbers, " + got(j) +
                       (j.is_array() ? " of " + std::to_string(j.size()) : ""));
      x.resize(static_cast<Eigen::Index>(j.size()));
      for (size_t i = 0; i < j.size(); ++i) x[static_cast<Eigen::Index>(i)] = get_double(j[i], path + "/" + std::to_string(i));
    } else if constexpr (kIsVector<T>) {
      if (!j.is_array()) fail(path, "expected an array, " + got(j));
      T v(j.size());
      for (size_t i = 0; i < j.size(); ++i) get(j[i], v[i], path + "/" + std::to_string(i));
      x = std::move(v);
    } else {
      if (!j.is_object()) fail(path, "expected an object, " + got(j));
      Reader r{j, path, {}};
      fields(r, x);
      for (const auto& [key, value] : j.items())
        if (!r.known.count(key)) fail(path + "/" + key, "unknown key");
    }
  }

  template <class T>
  void operator()(const char* key, T& x) {
    known.insert(key);
    if (const auto it = in.find(key); it != in.end()) get(*it, x, path + "/" + key);
  }
  template <class A>
  void operator()(const char* key, Part<A> x) {
    known.insert(key);
    const std::string at = path + "/" + key;
    // offset + count is the number of segments (the distal joints' arrays start at 2).
    if (x.count < 0 || x.offset + x.count > static_cast<int>(x.a.size()))
      fail(path + "/segments", "expected 2 to " + std::to_string(kMaxSegments) + " segments, got " +
                                   std::to_string(x.offset + x.count));
    const auto it = in.find(key);
    if (it == in.end()) return;  // the defaults (LimbModel::check() says whether they fit the count)
    if (!it->is_array() || it->size() != static_cast<size_t>(x.count))
      fail(at, "expected an array of " + std::to_string(x.count) + " (one per " +
                   (x.offset == 0 ? "segment" : "distal joint") + "), " + got(*it) +
                   (it->is_array() ? " of " + std::to_string(it->size()) : ""));
    for (int i = 0; i < x.count; ++i) get((*it)[i], x.a[x.offset + i], at + "/" + std::to_string(i));
  }
};

}  // namespace

nlohmann::json to_json(const Scenario& s) { return Writer::put(s); }

Scenario scenario_from_json(const nlohmann::json& j) {
  Scenario s;
  Reader::get(j, s, "");
  if (s.initial.size() != s.limb.segments)
    fail("/initial", "expected an array of " + std::to_string(s.limb.segments) + " numbers (one per joint of the limb), got " +
                         std::to_string(s.initial.size()));
  return s;
}

std::string scenario_to_json_text(const Scenario& s) { return to_json(s).dump(); }

std::string controller_scene_json_text(const Scenario& s) {
  nlohmann::json j = to_json(s);
  j.erase("physics");
  return j.dump();
}

Scenario scenario_from_json_text(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number past a double's range
    throw std::runtime_error(std::string("scenario JSON: ") + e.what());
  }
  return scenario_from_json(j);
}

}  // namespace limbwave
