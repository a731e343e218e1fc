#include "limbwave/sim/trial.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>
#include <sstream>

#include "portable_rng.hpp"

#include "limbwave/extended.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/sim/render.hpp"
#include "limbwave/sim/rollout.hpp"
#include "limbwave/sim/world.hpp"

namespace limbwave::sim {

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::caught: return "caught";
    case Outcome::collided: return "collided";
    case Outcome::missed: return "missed";
    case Outcome::controller_error: return "controller-error";
    case Outcome::physics_error: return "physics-error";
    case Outcome::timeout: return "timeout";
  }
  return "?";
}

namespace {

int32_t abi_role(Role r) { return r == Role::target ? LW_ROLE_TARGET : LW_ROLE_OBSTACLE; }
int32_t abi_shape(ShapeType s) {
  switch (s) {
    case ShapeType::sphere: return LW_SHAPE_SPHERE;
    case ShapeType::box: return LW_SHAPE_BOX;
    case ShapeType::capsule: return LW_SHAPE_CAPSULE;
    case ShapeType::polygon: return LW_SHAPE_POLYGON;
  }
  return LW_SHAPE_SPHERE;
}
int32_t abi_motion(MotionType m) {
  switch (m) {
    case MotionType::dynamic: return LW_MOTION_DYNAMIC;
    case MotionType::fixed: return LW_MOTION_STATIC;
    case MotionType::kinematic: return LW_MOTION_KINEMATIC;
  }
  return LW_MOTION_DYNAMIC;
}

std::string object_name(const Scenario& s, int i) {
  if (i == kGroundObject) return "the ground";
  if (i >= 0 && i < static_cast<int>(s.objects.size())) return "'" + s.objects[i].name + "'";
  return "?";
}

bool finite(const JointVec& v) { return v.allFinite(); }

// The first object whose pose or velocity is not finite, or -1.
int non_finite_object(const World& w, const Scenario& s) {
  for (int i = 0; i < static_cast<int>(s.objects.size()); ++i) {
    const ObjectState o = w.object(i);
    if (!o.position.allFinite() || !o.velocity.allFinite() || !std::isfinite(o.angle) || !std::isfinite(o.angular_velocity))
      return i;
  }
  return -1;
}

// Distance between the limb surface and every object it must not touch (obstacles with any segment,
// targets with the upper arm and forearm), m, clamped at 0.
double clearance(const Scenario& s, const LimbPose& p, const std::vector<ObjectState>& st) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const PlacedShape ps = place(s.objects[i].shape, st[i]);
    for (int k = 0; k < kSegments; ++k) {
      if (s.objects[i].role == Role::target && k == static_cast<int>(Segment::hand)) continue;
      const auto seg = p.segment(Segment(k));
      best = std::min(best, std::max(0.0, segment_shape_distance(seg[0], seg[1], ps) - s.limb.radius));
    }
  }
  return best;
}

// What the trial keeps for its failure class (failure_class below).
struct FailureTrace {
  bool target_plan = false;     // some command carried a planned contact time
  double last_plan_contact = std::nan("");  // the planned contact of the last command, s
  double reach_gap = std::numeric_limits<double>::infinity();  // least (target surface − reach envelope), m
  double hand_gap = std::numeric_limits<double>::infinity();   // least distance hand surface – target, m
  JointVec qd_at_contact = JointVec::Zero(), cmd_qd_at_contact = JointVec::Zero();

  // Once per control tick, from the true states.
  void observe(const Scenario& s, const LimbPose& p, const std::vector<ObjectState>& st, const lw_command& cmd) {
    if (std::isfinite(cmd.plan_contact_time)) target_plan = true;
    last_plan_contact = cmd.plan_contact_time;
    const double envelope = s.limb.workspace_radius() + s.limb.radius;
    for (size_t i = 0; i < s.objects.size(); ++i) {
      if (s.objects[i].role != Role::target) continue;
      const PlacedShape ps = place(s.objects[i].shape, st[i]);
      reach_gap = std::min(reach_gap, st[i].position.norm() - s.objects[i].shape.bounding_radius() - envelope);
      hand_gap = std::min(hand_gap, std::max(0.0, segment_shape_distance(p.wrist, p.tip, ps) - s.limb.radius));
    }
  }
};

// The failure class of a trial that was not caught (TrialResult::failure): what a researcher reads
// first when a controller loses. Empty for caught trials and for faults (their outcome says it).
void failure_class(TrialResult& r, const FailureTrace& f) {
  char buf[160];
  if (r.outcome == Outcome::collided) {
    // Holding: every joint slower than 0.05 rad/s (a wrist moving < 3 mm/s) and no velocity commanded.
    const bool still = f.qd_at_contact.cwiseAbs().maxCoeff() < 0.05 && f.cmd_qd_at_contact.cwiseAbs().maxCoeff() == 0.0;
    r.failure = still ? "hit-while-holding" : "hit-while-moving";
    std::snprintf(buf, sizeof buf, "fastest joint %.2f rad/s at the contact", f.qd_at_contact.cwiseAbs().maxCoeff());
    r.failure_detail = buf;
    return;
  }
  if (r.outcome != Outcome::missed) return;
  if (f.reach_gap > 0) {
    r.failure = "out-of-reach";
    std::snprintf(buf, sizeof buf, "the target stayed %.0f mm outside the limb's reach", 1e3 * f.reach_gap);
  } else if (r.plans > 0 && r.plans_ok == 0 && !f.target_plan) {
    r.failure = "never-planned";
    std::snprintf(buf, sizeof buf, "%d plan(s), none to a target", r.plans);
  } else if (std::isfinite(f.last_plan_contact) && f.last_plan_contact >= r.sim_time - 1e-9) {
    r.failure = "late";
    std::snprintf(buf, sizeof buf, "the plan's contact came %.0f ms after the target was out of play",
                  1e3 * (f.last_plan_contact - r.sim_time));
  } else if (f.target_plan && !std::isfinite(f.last_plan_contact)) {
    r.failure = "plan-lost";
    std::snprintf(buf, sizeof buf, "had a plan to the target, none at the end; closest %.0f mm", 1e3 * f.hand_gap);
  } else if (f.hand_gap < 0.01) {
    r.failure = "missed-contact";
    std::snprintf(buf, sizeof buf, "the hand came within %.1f mm of the target", 1e3 * f.hand_gap);
  } else {
    r.failure = "no-approach";
    std::snprintf(buf, sizeof buf, "the hand stayed %.0f mm or more from the target", 1e3 * f.hand_gap);
  }
  r.failure_detail = buf;
}

// Opens the trial video, or throws std::invalid_argument saying why it cannot be written. The path
// is checked first (OpenCV only says that no backend could open it, after each backend in turn has
// logged its own failure); OpenCV's logging is silenced while it opens, and FFmpeg is asked for by
// name when present, so a failure does not fall through to the GStreamer and image-sequence backends.
std::string open_video(cv::VideoWriter& video, const std::string& path, double fps, cv::Size size) {
  namespace fs = std::filesystem;
  const auto refuse = [&path](const std::string& why) {
    throw std::invalid_argument("cannot write video '" + path + "': " + why);
  };
  const fs::path p(path);
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".mp4" && ext != ".avi")
    refuse("the name must end in .mp4 or .avi (" + (ext.empty() ? std::string("it has none") : "not " + ext) + ")");
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::error_code ec;
  const fs::file_status ds = fs::status(dir, ec);
  if (!fs::exists(ds)) refuse("the folder " + dir.string() + " does not exist");
  if (!fs::is_directory(ds)) refuse(dir.string() + " is not a folder");
  if (fs::is_directory(fs::status(p, ec))) refuse("it is a folder");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) refuse("the folder " + dir.string() + " is not writable (" + std::strerror(errno) + ")");
  if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0) refuse(std::string("the file is not writable (") + std::strerror(errno) + ")");
  // .mp4 is H.264 (FFmpeg's libx264), which browsers play, with MPEG-4 part 2 (mp4v, which they do
  // not) only when H.264 cannot open; .avi is MJPG. The error names every codec tried.
  const std::vector<std::pair<const char*, int>> codecs =
      ext == ".avi" ? std::vector<std::pair<const char*, int>>{{"MJPG", cv::VideoWriter::fourcc('M', 'J', 'P', 'G')}}
                    : std::vector<std::pair<const char*, int>>{{"avc1", cv::VideoWriter::fourcc('a', 'v', 'c', '1')},
                                                               {"mp4v", cv::VideoWriter::fourcc('m', 'p', '4', 'v')}};
  std::string used;
  const auto backends = cv::videoio_registry::getWriterBackends();
  const bool ffmpeg = std::find(backends.begin(), backends.end(), cv::CAP_FFMPEG) != backends.end();
  const auto level = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::string tried;
  for (const auto& [name, fourcc] : codecs) {
    video.open(path, ffmpeg ? cv::CAP_FFMPEG : cv::CAP_ANY, fourcc, fps, size);
    if (video.isOpened()) {
      used = name;
      break;
    }
    tried += std::string(tried.empty() ? "" : ", ") + (std::string(name) == "avc1" ? "avc1 (H.264)" : name);
  }
  cv::utils::logging::setLogLevel(level);
  if (!video.isOpened())
    refuse(std::string("OpenCV could not open it for writing (") + (ffmpeg ? "FFmpeg" : "any backend") + ", codecs " + tried + ")");
  return used;
}

}  // namespace

TrialResult run_trial(const Scenario& s, const std::string& controller, const TrialOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  TrialResult r;
  r.scenario = s.name;
  r.config = opt.config;
  r.overrides = opt.overrides;
  r.seed = opt.seed;
  auto plugin = ControllerPlugin::load(controller);
  r.controller = plugin->name();
  r.controller_path = plugin->path();
  const bool rigid = plugin->api().dof == 2;
  World world(s, rigid, s.planner.alpha_star);
  // An oracle may know the future exactly: the objects as the physics will move them.
  ControllerInstance ctrl(plugin, (plugin->flags() & LW_FLAG_PHYSICS_FUTURE) ? physics_future(s) : s, opt.config);

  const int per_ctrl = s.steps_per_control();
  const int total = static_cast<int>(std::llround(s.world.duration * s.world.physics_rate));
  Rng rng{opt.seed};  // portable_rng.hpp: the same noise with every standard library
  const int latency_steps = static_cast<int>(std::llround(s.noise.latency * s.world.physics_rate));
  std::deque<std::vector<ObjectState>> history;  // true object states, newest last (latency)

  std::vector<lw_object_obs> obs_objects(s.objects.size());
  lw_command cmd{};
  JointVec cmd_q = world.q(), cmd_qd = JointVec::Zero();
  double cmd_t = 0;
  bool have_cmd = false;
  double track_sq = 0;
  int track_n = 0;

  cv::VideoWriter video;
  const WorkspaceView view;
  std::vector<Vec2> planned_tip;
  std::vector<Vec2> contact_marks;
  const int frame_every = std::max(1, static_cast<int>(std::lround(opt.video_slowdown / opt.video_fps * s.world.physics_rate)));
  if (!opt.video.empty()) {
    r.video = opt.video;
    r.video_codec = open_video(video, opt.video, opt.video_fps, render_workspace(s, {}, world.q(), {}, {}, view, "").size());
  }
  auto object_states = [&]() {
    std::vector<ObjectState> v(s.objects.size());
    for (size_t i = 0; i < s.objects.size(); ++i) v[i] = world.object(static_cast<int>(i));
    return v;
  };
  auto write_frame = [&](const std::string& extra) {
    if (!video.isOpened()) return;
    std::vector<ObjectState> st = object_states();
    cv::Mat img = render_workspace(s, st, world.q(), {}, planned_tip, view,
                                   s.name + "  " + r.controller + "  t = " + std::to_string(world.time()).substr(0, 5) + " s" + extra);
    for (const Vec2& c : contact_marks) cv::circle(img, to_pixel(view, c), 9, colour::obstacle, 2, cv::LINE_AA);
    video.write(img);
    ++r.video_frames;
  };

  FailureTrace trace;
  std::ostringstream tick_trace;
  int last_plan_ok = 0;  // of the latest plan (trace column plan_ok)
  if (opt.trace) {
    tick_trace << "t,q0,q1,q2,qd0,qd1,qd2,cmd_q0,cmd_q1,cmd_q2,cmd_qd0,cmd_qd1,cmd_qd2,wrist_x,wrist_z,tip_x,tip_z,clearance,"
                  "plan_id,planned,plan_ok,plan_contact_time";
    for (const Object& o : s.objects) tick_trace << "," << o.name << "_x," << o.name << "_z," << o.name << "_vx," << o.name << "_vz";
    tick_trace << "\n" << std::setprecision(10);
  }
  bool done = false;
  auto finish = [&](Outcome o, std::string why) {
    r.outcome = o;
    r.reason = std::move(why);
    done = true;
  };
  for (int step = 0; step <= total && !done; ++step) {
    const double t = world.time();
    std::vector<ObjectState> now = object_states();
    history.push_back(now);
    while (static_cast<int>(history.size()) > latency_steps + 1) history.pop_front();
    if (step % per_ctrl == 0) {
      if (opt.wall_timeout > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() > opt.wall_timeout) {
        finish(Outcome::timeout, "the trial exceeded its wall-clock limit of " + std::to_string(opt.wall_timeout) + " s");
        break;
      }
      // The observation: joints exact; objects from `latency` ago with Gaussian noise, some dropped.
      const std::vector<ObjectState>& seen = history.front();
      for (size_t i = 0; i < s.objects.size(); ++i) {
        lw_object_obs& o = obs_objects[i];
        const ObjectState& st = seen[i];
        o.id = static_cast<int32_t>(i);
        o.role = abi_role(s.objects[i].role);
        o.shape = abi_shape(s.objects[i].shape.type);
        o.motion = abi_motion(s.objects[i].motion.type);
        const bool drop = s.noise.drop_probability > 0 && rng.uniform01() < s.noise.drop_probability;
        o.visible = !drop;
        if (drop) continue;
        const double pn = s.noise.position_sigma, vn = s.noise.velocity_sigma;
        o.position[0] = st.position.x() + (pn > 0 ? pn * rng.normal() : 0.0);
        o.position[1] = st.position.y() + (pn > 0 ? pn * rng.normal() : 0.0);
        o.velocity[0] = st.velocity.x() + (vn > 0 ? vn * rng.normal() : 0.0);
        o.velocity[1] = st.velocity.y() + (vn > 0 ? vn * rng.normal() : 0.0);
        o.angle = st.angle;
        o.angular_velocity = st.angular_velocity;
      }
      lw_observation obs{};
      obs.t = t;
      const JointVec q = world.q(), qd = world.qd();
      for (int i = 0; i < 3; ++i) {
        obs.q[i] = q[i];
        obs.qd[i] = qd[i];
      }
      obs.n_objects = static_cast<int32_t>(obs_objects.size());
      obs.objects = obs_objects.data();
      // Tracking: the wrist against where the previous command put it for this instant.
      if (have_cmd) {
        const JointVec want = cmd_q + cmd_qd * (t - cmd_t);
        const double e = (forward_kinematics(s.limb, q).wrist - forward_kinematics(s.limb, want).wrist).norm();
        r.max_tracking_error = std::max(r.max_tracking_error, e);
        track_sq += e * e;
        ++track_n;
      }
      std::string err;
      cmd = lw_command{};  // a version-1 plugin clears only the fields it knows
      const int32_t rc = ctrl.step(obs, cmd, err);
      if (rc != LW_OK) {
        finish(Outcome::controller_error, "controller step failed (status " + std::to_string(rc) + "): " + err);
        break;
      }
      if (cmd.planned) {
        ++r.plans;
        r.plans_ok += cmd.plan_ok != 0;
        last_plan_ok = cmd.plan_ok != 0;
        r.plan_times.push_back(t);
        r.plan_ms.push_back(cmd.plan_ms);
        const std::string note = cmd.plan_note ? cmd.plan_note : "";
        if (!note.empty() && (r.plan_notes.empty() || r.plan_notes.back().second != note)) r.plan_notes.emplace_back(t, note);
      }
      cmd_q = JointVec(cmd.q[0], cmd.q[1], cmd.q[2]);
      cmd_qd = JointVec(cmd.qd[0], cmd.qd[1], cmd.qd[2]);
      if (!finite(cmd_q) || !finite(cmd_qd)) {
        finish(Outcome::controller_error, "controller commanded a non-finite joint target");
        break;
      }
      cmd_t = t;
      have_cmd = true;
      planned_tip.clear();
      for (int32_t k = 0; k < cmd.n_path && cmd.path; ++k) planned_tip.emplace_back(cmd.path[2 * k], cmd.path[2 * k + 1]);
      const LimbPose pose = forward_kinematics(s.limb, q);
      const double clear_now = clearance(s, pose, now);
      r.min_clearance = std::min(r.min_clearance, clear_now);
      trace.observe(s, pose, now, cmd);
      if (opt.trace) {
        tick_trace << t;
        for (const JointVec& v : {q, qd, cmd_q, cmd_qd})
          for (int i = 0; i < 3; ++i) tick_trace << "," << v[i];
        tick_trace << "," << pose.wrist.x() << "," << pose.wrist.y() << "," << pose.tip.x() << "," << pose.tip.y() << "," << clear_now;
        tick_trace << "," << r.plans << "," << (cmd.planned ? 1 : 0) << "," << last_plan_ok << ",";
        if (std::isfinite(cmd.plan_contact_time)) tick_trace << cmd.plan_contact_time;
        else tick_trace << "nan";
        for (const ObjectState& o : now)
          tick_trace << "," << o.position.x() << "," << o.position.y() << "," << o.velocity.x() << "," << o.velocity.y();
        tick_trace << "\n";
      }
    }
    if (step % frame_every == 0) write_frame("");
    if (step == total) {
      finish(Outcome::missed, "time ran out at t = " + std::to_string(t) + " s without a catch");
      break;
    }
    // The command holds until the next tick; the world advances its position target by the velocity
    // target every physics step in between (World::set_joint_targets).
    if (step % per_ctrl == 0) world.set_joint_targets(cmd_q, cmd_qd);
    world.step();
    const JointVec q = world.q(), qd = world.qd(), tau = world.applied_torque();
    if (!finite(q) || !finite(qd)) {
      finish(Outcome::physics_error, "the physics state became non-finite at t = " + std::to_string(world.time()) + " s");
      break;
    }
    // An object's state too: a NaN ball touches nothing and is never lost, so the trial would
    // only run out of time and pass for an ordinary miss.
    if (const int bad = non_finite_object(world, s); bad >= 0) {
      finish(Outcome::physics_error, "the physics state of " + object_name(s, bad) + " became non-finite at t = " +
                                         std::to_string(world.time()) + " s (extreme mass, speed or size?)");
      break;
    }
    r.peak_speed = r.peak_speed.cwiseMax(qd.cwiseAbs());
    r.peak_torque = r.peak_torque.cwiseMax(tau.cwiseAbs());
    // Outcome from Bullet's contacts: a forbidden contact in the same step as a catch wins.
    const ContactEvent* caught = nullptr;
    const ContactEvent* forbidden = nullptr;
    for (const ContactEvent& c : world.contacts()) {
      if (c.link < 0) continue;  // target–ground: a loss, judged below
      const bool tgt = c.object >= 0 && s.objects[c.object].role == Role::target;
      if (tgt && c.link == static_cast<int>(Segment::hand)) {
        if (!caught) caught = &c;
      } else if (!forbidden) {
        forbidden = &c;
      }
    }
    const ContactEvent* decisive = forbidden ? forbidden : caught;
    if (decisive) {
      trace.qd_at_contact = qd;
      trace.cmd_qd_at_contact = cmd_qd;
      const LimbPose p = forward_kinematics(s.limb, q);
      r.contact_time = world.time();
      r.hand_angle = p.hand_angle;
      r.contact_link = decisive->link;
      r.contact_object = decisive->object;
      contact_marks.push_back(decisive->point);
      if (forbidden)
        finish(Outcome::collided, std::string("the ") + segment_name(Segment(decisive->link)) + " touched " +
                                      object_name(s, decisive->object) + " at t = " + std::to_string(world.time()) + " s");
      else
        finish(Outcome::caught, "the hand touched " + object_name(s, decisive->object) + " at t = " +
                                    std::to_string(world.time()) + " s");
      break;
    }
    // The target leaves play: ground, loss height, workspace.
    bool any_target = false, all_lost = true;
    std::string lost_why;
    for (size_t i = 0; i < s.objects.size(); ++i) {
      if (s.objects[i].role != Role::target) continue;
      any_target = true;
      const std::string why = target_out_of_play(s, world, static_cast<int>(i));
      if (why.empty()) all_lost = false;
      else lost_why = why;
    }
    if (any_target && all_lost) finish(Outcome::missed, lost_why + " at t = " + std::to_string(world.time()) + " s");
  }
  if (video.isOpened()) {
    for (int k = 0; k < static_cast<int>(opt.video_fps); ++k) write_frame(std::string("  ") + outcome_name(r.outcome));
    video.release();
  }
  r.steps = world.steps();
  r.sim_time = world.time();
  r.final_hash = world.state_hash();
  r.rms_tracking_error = track_n ? std::sqrt(track_sq / track_n) : 0.0;
  failure_class(r, trace);
  r.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  if (opt.trace) r.trace_csv = tick_trace.str();
  return r;
}

nlohmann::ordered_json result_json(const TrialResult& r, bool with_timing) {
  auto num = [](double v) -> nlohmann::ordered_json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  nlohmann::ordered_json j;
  j["version"] = LIMBWAVE_VERSION;
  j["scenario"] = r.scenario;
  j["controller"] = r.controller;
  j["config"] = r.config;
  j["overrides"] = r.overrides;
  j["seed"] = r.seed;
  j["outcome"] = outcome_name(r.outcome);
  j["reason"] = r.reason;
  j["failure"] = r.failure.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json({{"class", r.failure}, {"detail", r.failure_detail}});
  j["contact"] = {{"time", num(r.contact_time)},
                  {"hand_angle", num(r.hand_angle)},
                  {"link", r.contact_link >= 0 ? nlohmann::ordered_json(segment_name(Segment(r.contact_link))) : nullptr},
                  {"object", r.contact_object}};
  j["min_clearance"] = num(r.min_clearance);
  nlohmann::ordered_json notes = nlohmann::ordered_json::array();
  for (const auto& [t, note] : r.plan_notes) notes.push_back({{"t", t}, {"note", note}});
  j["plans"] = {{"count", r.plans}, {"ok", r.plans_ok}, {"times", r.plan_times}, {"notes", notes}};
  j["peak_joint_speed"] = {r.peak_speed[0], r.peak_speed[1], r.peak_speed[2]};
  j["peak_torque"] = {r.peak_torque[0], r.peak_torque[1], r.peak_torque[2]};
  j["tracking"] = {{"max_wrist_error", r.max_tracking_error}, {"rms_wrist_error", r.rms_tracking_error}};
  j["steps"] = r.steps;
  j["sim_time"] = r.sim_time;
  char hash[20];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.final_hash));
  j["final_state_hash"] = hash;
  // Only when a video was asked for, so that records without one stay as they were. The codec is
  // "avc1" (H.264, plays in browsers), "mp4v" (MPEG-4 part 2: OpenCV's FFmpeg could not open H.264;
  // browsers do not play it) or "MJPG" (.avi).
  if (!r.video.empty())
    j["video"] = {{"file", r.video}, {"codec", r.video_codec}, {"frames", r.video_frames},
                  {"plays_in_browsers", r.video_codec == "avc1"}};
  if (with_timing) {
    std::vector<double> sorted = r.plan_ms;
    std::sort(sorted.begin(), sorted.end());
    j["timing"] = {{"wall_ms", r.wall_ms},
                   {"plan_ms", r.plan_ms},
                   {"plan_ms_median", sorted.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(sorted[sorted.size() / 2])},
                   {"plan_ms_max", sorted.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(sorted.back())}};
  }
  return j;
}

}  // namespace limbwave::sim
