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
    for (int k = 0; k < p.segments; ++k) {
      if (s.objects[i].role == Role::target && k >= static_cast<int>(Segment::hand)) continue;
      const auto seg = p.segment(k);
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
  JointVec qd_at_contact = JointVec::Zero(3), cmd_qd_at_contact = JointVec::Zero(3);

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

namespace {

// The host's side of lw_rollout_fn (LW_FLAG_PHYSICS_ROLLOUT): the trial's commands so far, and the
// world to replay them in.
struct RolloutCtx {
  const Scenario* s;
  bool rigid;
  const CommandLog* past;

  static int32_t call(void* ctx, int32_t n, const double* q, const double* qd, lw_rollout_result* out) {
    const auto& c = *static_cast<const RolloutCtx*>(ctx);
    if (n < 1 || !q || !qd || !out) return LW_BAD_INPUT;
    CommandLog future;
    const int J = c.s->limb.segments;  // lw_observation::n_joints: the stride of q and qd
    for (int32_t k = 0; k < n; ++k) {
      const JointVec a = Eigen::Map<const JointVec>(q + J * k, J), b = Eigen::Map<const JointVec>(qd + J * k, J);
      if (!finite(a) || !finite(b)) return LW_BAD_INPUT;
      future.q.push_back(a);
      future.qd.push_back(b);
    }
    *out = play_commands(*c.s, c.rigid, c.s->planner.alpha_star, *c.past, future);
    return LW_OK;
  }
};

// One trial, stage by stage: observe (noise, latency, drops), the controller's tick and what it
// reports, one physics step and what its contacts decide; the recording (trace, video, tracking,
// failure class) beside them. run() is the loop.
class TrialRun {
 public:
  TrialRun(const Scenario& s, const std::string& controller, const TrialOptions& opt)
      : s_(s), opt_(opt), plugin_(ControllerPlugin::load(controller)), rigid_(plugin_->api().dof == 2),
        world_(s, rigid_, s.planner.alpha_star),
        // An oracle may know the future exactly: the objects as the physics will move them.
        ctrl_(plugin_, (plugin_->flags() & LW_FLAG_PHYSICS_FUTURE) ? physics_future(s) : s, opt.config),
        rng_{opt.seed},  // portable_rng.hpp: the same noise with every standard library
        latency_steps_(static_cast<int>(std::llround(s.noise.latency * s.world.physics_rate))),
        obs_objects_(s.objects.size()), cmd_q_(world_.q()),
        frame_every_(std::max(1, static_cast<int>(std::lround(opt.video_slowdown / opt.video_fps * s.world.physics_rate)))),
        rollout_ctx_{&s_, rigid_, &log_}, offer_rollout_((plugin_->flags() & LW_FLAG_PHYSICS_ROLLOUT) != 0) {
    r_.scenario = s.name;
    r_.peak_speed = r_.peak_torque = JointVec::Zero(s.limb.segments);
    r_.config = opt.config;
    r_.overrides = opt.overrides;
    r_.seed = opt.seed;
    r_.controller = plugin_->name();
    r_.controller_path = plugin_->path();
    if (!opt.video.empty()) {
      r_.video = opt.video;
      r_.video_codec = open_video(video_, opt.video, opt.video_fps, render_workspace(s, {}, world_.q(), {}, {}, view_, "").size());
    }
    if (opt.trace) {
      trace_ << "t";
      for (const char* col : {"q", "qd", "cmd_q", "cmd_qd"})
        for (int i = 0; i < s.limb.segments; ++i) trace_ << "," << col << i;
      trace_ << ",wrist_x,wrist_z,tip_x,tip_z,clearance,plan_id,planned,plan_ok,plan_contact_time";
      for (const Object& o : s.objects) trace_ << "," << o.name << "_x," << o.name << "_z," << o.name << "_vx," << o.name << "_vz";
      trace_ << "\n" << std::setprecision(10);
    }
  }

  TrialResult run() {
    const int per_ctrl = s_.steps_per_control();
    const int total = static_cast<int>(std::llround(s_.world.duration * s_.world.physics_rate));
    for (int step = 0; step <= total && !done_; ++step) {
      const std::vector<ObjectState> now = object_states();
      history_.push_back(now);
      while (static_cast<int>(history_.size()) > latency_steps_ + 1) history_.pop_front();
      if (step % per_ctrl == 0 && !control_tick(now)) break;
      if (step % frame_every_ == 0) write_frame("");
      if (step == total) {
        finish(Outcome::missed, "time ran out at t = " + std::to_string(world_.time()) + " s without a catch");
        break;
      }
      // The command holds until the next tick; the world advances its position target by the
      // velocity target every physics step in between (World::set_joint_targets).
      if (step % per_ctrl == 0) world_.set_joint_targets(cmd_q_, cmd_qd_);
      physics_step();
    }
    if (video_.isOpened()) {
      for (int k = 0; k < static_cast<int>(opt_.video_fps); ++k) write_frame(std::string("  ") + outcome_name(r_.outcome));
      video_.release();
    }
    r_.steps = world_.steps();
    r_.sim_time = world_.time();
    r_.final_hash = world_.state_hash();
    r_.rms_tracking_error = track_n_ ? std::sqrt(track_sq_ / track_n_) : 0.0;
    failure_class(r_, failure_);
    r_.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0_).count();
    if (opt_.trace) r_.trace_csv = trace_.str();
    return std::move(r_);
  }

 private:
  void finish(Outcome o, std::string why) {
    r_.outcome = o;
    r_.reason = std::move(why);
    done_ = true;
  }

  std::vector<ObjectState> object_states() const {
    std::vector<ObjectState> v(s_.objects.size());
    for (size_t i = 0; i < s_.objects.size(); ++i) v[i] = world_.object(static_cast<int>(i));
    return v;
  }

  void write_frame(const std::string& extra) {
    if (!video_.isOpened()) return;
    const std::vector<ObjectState> st = object_states();
    cv::Mat img = render_workspace(s_, st, world_.q(), {}, planned_tip_, view_,
                                   s_.name + "  " + r_.controller + "  t = " + std::to_string(world_.time()).substr(0, 5) + " s" + extra);
    for (const Vec2& c : contact_marks_) cv::circle(img, to_pixel(view_, c), 9, colour::obstacle, 2, cv::LINE_AA);
    video_.write(img);
    ++r_.video_frames;
  }

  // The observation: joints exact; objects from `latency` ago with Gaussian noise, some dropped.
  lw_observation observe() {
    const std::vector<ObjectState>& seen = history_.front();
    for (size_t i = 0; i < s_.objects.size(); ++i) {
      lw_object_obs& o = obs_objects_[i];
      const ObjectState& st = seen[i];
      o.id = static_cast<int32_t>(i);
      o.role = abi_role(s_.objects[i].role);
      o.shape = abi_shape(s_.objects[i].shape.type);
      o.motion = abi_motion(s_.objects[i].motion.type);
      const bool drop = s_.noise.drop_probability > 0 && rng_.uniform01() < s_.noise.drop_probability;
      o.visible = !drop;
      if (drop) continue;
      const double pn = s_.noise.position_sigma, vn = s_.noise.velocity_sigma;
      o.position[0] = st.position.x() + (pn > 0 ? pn * rng_.normal() : 0.0);
      o.position[1] = st.position.y() + (pn > 0 ? pn * rng_.normal() : 0.0);
      o.velocity[0] = st.velocity.x() + (vn > 0 ? vn * rng_.normal() : 0.0);
      o.velocity[1] = st.velocity.y() + (vn > 0 ? vn * rng_.normal() : 0.0);
      o.angle = st.angle;
      o.angular_velocity = st.angular_velocity;
    }
    lw_observation obs{};
    obs.t = world_.time();
    const JointVec q = world_.q(), qd = world_.qd();
    for (Eigen::Index i = 0; i < q.size() && i < 3; ++i) {
      obs.q[i] = q[i];
      obs.qd[i] = qd[i];
    }
    obs.n_joints = static_cast<int32_t>(q.size());
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      obs.q_all[i] = q[i];
      obs.qd_all[i] = qd[i];
    }
    obs.n_objects = static_cast<int32_t>(obs_objects_.size());
    obs.objects = obs_objects_.data();
    if (offer_rollout_) {
      obs.rollout = &RolloutCtx::call;
      obs.rollout_ctx = &rollout_ctx_;
    }
    return obs;
  }

  // One control tick: observe, measure the tracking, step the controller and take its command;
  // false when that ended the trial (timeout, controller error).
  bool control_tick(const std::vector<ObjectState>& now) {
    const double t = world_.time();
    if (opt_.wall_timeout > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count() > opt_.wall_timeout) {
      finish(Outcome::timeout, "the trial exceeded its wall-clock limit of " + std::to_string(opt_.wall_timeout) + " s");
      return false;
    }
    const lw_observation obs = observe();
    const JointVec q = world_.q(), qd = world_.qd();
    // Tracking: the wrist against where the previous command put it for this instant.
    if (have_cmd_) {
      const JointVec want = cmd_q_ + cmd_qd_ * (t - cmd_t_);
      const double e = (forward_kinematics(s_.limb, q).wrist - forward_kinematics(s_.limb, want).wrist).norm();
      r_.max_tracking_error = std::max(r_.max_tracking_error, e);
      track_sq_ += e * e;
      ++track_n_;
    }
    std::string err;
    cmd_ = lw_command{};  // a version-1 plugin clears only the fields it knows
    const int32_t rc = ctrl_.step(obs, cmd_, err);
    if (rc != LW_OK) {
      finish(Outcome::controller_error, "controller step failed (status " + std::to_string(rc) + "): " + err);
      return false;
    }
    record_plan(t);
    if (cmd_.use_tau != 0) {
      finish(Outcome::controller_error,
             "controller asked for feed-forward torques (lw_command::use_tau), which this host does not apply: its joint "
             "motors are position/velocity servos");
      return false;
    }
    const int n = s_.limb.segments;
    if (plugin_->abi_version() >= 4 && cmd_.n_joints != 0) {
      if (cmd_.n_joints != n) {
        finish(Outcome::controller_error, "controller commanded " + std::to_string(cmd_.n_joints) + " joints, the limb has " +
                                              std::to_string(n));
        return false;
      }
      cmd_q_ = Eigen::Map<const JointVec>(cmd_.q_all, n);
      cmd_qd_ = Eigen::Map<const JointVec>(cmd_.qd_all, n);
    } else if (n == 3) {
      cmd_q_ = joints({cmd_.q[0], cmd_.q[1], cmd_.q[2]});
      cmd_qd_ = joints({cmd_.qd[0], cmd_.qd[1], cmd_.qd[2]});
    } else {
      finish(Outcome::controller_error, "controller commanded 3 joints (lw_command::q), the limb has " + std::to_string(n) +
                                            ": set lw_command::n_joints and q_all");
      return false;
    }
    if (!finite(cmd_q_) || !finite(cmd_qd_)) {
      finish(Outcome::controller_error, "controller commanded a non-finite joint target");
      return false;
    }
    cmd_t_ = t;
    have_cmd_ = true;
    log_.q.push_back(cmd_q_);
    log_.qd.push_back(cmd_qd_);
    planned_tip_.clear();
    for (int32_t k = 0; k < cmd_.n_path && cmd_.path; ++k) planned_tip_.emplace_back(cmd_.path[2 * k], cmd_.path[2 * k + 1]);
    const LimbPose pose = forward_kinematics(s_.limb, q);
    const double clear_now = clearance(s_, pose, now);
    r_.min_clearance = std::min(r_.min_clearance, clear_now);
    failure_.observe(s_, pose, now, cmd_);
    if (opt_.trace) trace_row(t, q, qd, pose, clear_now, now);
    return true;
  }

  // What the controller said about a plan it made in this tick.
  void record_plan(double t) {
    if (!cmd_.planned) return;
    ++r_.plans;
    r_.plans_ok += cmd_.plan_ok != 0;
    last_plan_ok_ = cmd_.plan_ok != 0;
    r_.plan_times.push_back(t);
    r_.plan_ms.push_back(cmd_.plan_ms);
    const std::string note = cmd_.plan_note ? cmd_.plan_note : "";
    if (!note.empty() && (r_.plan_notes.empty() || r_.plan_notes.back().second != note)) r_.plan_notes.emplace_back(t, note);
  }

  void trace_row(double t, const JointVec& q, const JointVec& qd, const LimbPose& pose, double clear_now,
                 const std::vector<ObjectState>& now) {
    trace_ << t;
    for (const JointVec& v : {q, qd, cmd_q_, cmd_qd_})
      for (Eigen::Index i = 0; i < v.size(); ++i) trace_ << "," << v[i];
    trace_ << "," << pose.wrist.x() << "," << pose.wrist.y() << "," << pose.tip.x() << "," << pose.tip.y() << "," << clear_now;
    trace_ << "," << r_.plans << "," << (cmd_.planned ? 1 : 0) << "," << last_plan_ok_ << ",";
    if (std::isfinite(cmd_.plan_contact_time)) trace_ << cmd_.plan_contact_time;
    else trace_ << "nan";
    for (const ObjectState& o : now) trace_ << "," << o.position.x() << "," << o.position.y() << "," << o.velocity.x() << "," << o.velocity.y();
    trace_ << "\n";
  }

  // One physics step and what it decides: a fault, a contact (rollout.hpp, judge_step), a loss.
  void physics_step() {
    world_.step();
    const JointVec q = world_.q(), qd = world_.qd(), tau = world_.applied_torque();
    if (!finite(q) || !finite(qd)) {
      finish(Outcome::physics_error, "the physics state became non-finite at t = " + std::to_string(world_.time()) + " s");
      return;
    }
    // An object's state too: a NaN ball touches nothing and is never lost, so the trial would
    // only run out of time and pass for an ordinary miss.
    if (const int bad = non_finite_object(world_, s_); bad >= 0) {
      finish(Outcome::physics_error, "the physics state of " + object_name(s_, bad) + " became non-finite at t = " +
                                         std::to_string(world_.time()) + " s (extreme mass, speed or size?)");
      return;
    }
    r_.peak_speed = r_.peak_speed.cwiseMax(qd.cwiseAbs());
    r_.peak_torque = r_.peak_torque.cwiseMax(tau.cwiseAbs());
    // Bullet's contacts decide (a forbidden contact in the same step as a catch wins), then the
    // targets leaving play: ground, loss height, workspace.
    const StepVerdict verdict = judge_step(s_, world_);
    const std::string at = " at t = " + std::to_string(world_.time()) + " s";
    if (verdict.contact) {
      const ContactEvent& c = *verdict.contact;
      failure_.qd_at_contact = qd;
      failure_.cmd_qd_at_contact = cmd_qd_;
      r_.contact_time = world_.time();
      r_.hand_angle = forward_kinematics(s_.limb, q).hand_angle;
      r_.contact_link = c.link;
      r_.contact_object = c.object;
      contact_marks_.push_back(c.point);
      if (verdict.kind == StepVerdict::collided)
        finish(Outcome::collided, std::string("the ") + segment_name(Segment(c.link)) + " touched " + object_name(s_, c.object) + at);
      else
        finish(Outcome::caught, std::string("the ") + segment_name(Segment(c.link)) + " touched " + object_name(s_, c.object) + at);
    } else if (verdict.kind == StepVerdict::missed) {
      finish(Outcome::missed, verdict.lost_why + at);
    }
  }

  const std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  const Scenario& s_;
  const TrialOptions& opt_;
  TrialResult r_;
  std::shared_ptr<const ControllerPlugin> plugin_;
  const bool rigid_;
  World world_;
  ControllerInstance ctrl_;
  Rng rng_;
  const int latency_steps_;
  std::deque<std::vector<ObjectState>> history_;  // true object states, newest last (latency)
  std::vector<lw_object_obs> obs_objects_;
  lw_command cmd_{};
  JointVec cmd_q_, cmd_qd_ = JointVec::Zero(s_.limb.segments);
  double cmd_t_ = 0;
  bool have_cmd_ = false;
  double track_sq_ = 0;
  int track_n_ = 0;
  int last_plan_ok_ = 0;  // of the latest plan (trace column plan_ok)
  FailureTrace failure_;
  std::ostringstream trace_;
  cv::VideoWriter video_;
  const WorkspaceView view_;
  const int frame_every_;
  std::vector<Vec2> planned_tip_;
  std::vector<Vec2> contact_marks_;
  CommandLog log_;  // every command given, for the rollouts
  RolloutCtx rollout_ctx_;
  const bool offer_rollout_;
  bool done_ = false;
};

}  // namespace

TrialResult run_trial(const Scenario& s, const std::string& controller, const TrialOptions& opt) {
  return TrialRun(s, controller, opt).run();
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
  j["peak_joint_speed"] = std::vector<double>(r.peak_speed.data(), r.peak_speed.data() + r.peak_speed.size());
  j["peak_torque"] = std::vector<double>(r.peak_torque.data(), r.peak_torque.data() + r.peak_torque.size());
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
