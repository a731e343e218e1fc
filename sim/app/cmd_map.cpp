// limbwave map: the GCM of a scenario as pictures (the paper's Figs. 2–4) and machine-readable
// exports, with no physics.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "commands.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/sim/npy.hpp"
#include "limbwave/sim/render.hpp"
#include "limbwave/sim/campaign.hpp"
#include "limbwave/sim/scenario_io.hpp"

namespace fs = std::filesystem;

namespace limbwave::app {

// A scenario file, or a NAME of assets/scenarios/NAME.yaml in the data folders (campaign.hpp,
// data_dirs); unresolved, the argument itself (the loader then says it cannot be read).
inline std::string scenario_file(const std::string& arg) {
  const std::string f = sim::resolve_data_file("scenarios", arg);
  return f.empty() ? arg : f;
}

namespace {

struct MapArgs {
  std::string scenario, out, space, policy;
  std::vector<std::string> sets;
  std::vector<double> taus, image_at;
  double kick_deg = std::numeric_limits<double>::quiet_NaN();
  double at = 0;
  int scale = 0;
};

bool save_png(const fs::path& p, const cv::Mat& img, std::vector<std::string>& written) {
  if (!cv::imwrite(p.string(), img)) {
    std::cerr << "limbwave map: cannot write " << p << "\n";
    return false;
  }
  written.push_back(p.filename().string());
  return true;
}

std::string fmt(double v, int prec = 3) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

// Lattice-only views of the flat workspace arrays: (levels, 2r+1, 2r+1) — in H4 (finger levels,
// palm levels, 2r+1, 2r+1) — row j from −r (x2 low).
template <class T, class F>
std::vector<T> lattice_view(const Lattice& lat, F value) {
  const int n = 2 * lat.r() + 1;
  const std::vector<size_t> kps = lat.distal_levels();  // lat.index(i, j, kp − 1) is cell (i, j) of level kp (H3 and up)
  std::vector<T> out(kps.size() * n * n);
  size_t o = 0;
  for (const size_t kp : kps)
    for (int j = -lat.r(); j <= lat.r(); ++j)
      for (int i = -lat.r(); i <= lat.r(); ++i) out[o++] = value(lat.index(i, j, static_cast<int>(kp) - (lat.h3() ? 1 : 0)));
  return out;
}

// The H2 map of the same instant beside an H3 one (the paper's Fig. 4B/C): its plan when it has
// one, else the path to where it comes closest to the target.
struct RigidMap {
  Trajectory path;
  double gap = std::numeric_limits<double>::quiet_NaN();  // m; 0: it catches too
  std::string status;
};

RigidMap rigid_map(const Scenario& sc, double horizon) {
  RigidMap r;
  PlannerSettings ps2 = sc.planner;
  ps2.space = Space::H2;
  ps2.r = 0;  // H2's own default resolution
  GcmPlanner h2(sc.limb, ps2);
  JointVec q2 = sc.initial;
  q2[2] = ps2.alpha_star;
  const Plan p2 = h2.plan(q2, sc.objects, sc.world.gravity, horizon, sc.world.ground_z);
  if (p2.ok()) {
    r.path = p2.trajectory;
    r.gap = 0;
    r.status = "ok";
  } else {
    r.path = closest_approach(h2.lattice(), h2.workspace(), p2.info, sc.objects, sc.world.gravity, forward_kinematics(sc.limb, q2).wrist,
                              ps2.alpha_star, r.gap);
    r.status = plan_status_name(p2.status);
  }
  return r;
}

// Everything one `limbwave map` writes, from the scenario (objects advanced to --at) and its plan.
class MapWriter {
 public:
  MapWriter(const MapArgs& a, const Scenario& sc, const fs::path& out) : a_(a), sc_(sc), out_(out) {}

  int run() {
    GcmPlanner planner(sc_.limb, sc_.planner);
    const Lattice& lat = planner.lattice();
    scale_ = a_.scale > 0 ? a_.scale : std::max(2, 600 / (2 * lat.r() + 1));
    const double horizon = sc_.planner.horizon > 0 ? sc_.planner.horizon : sc_.world.duration;
    ExtendedOptions eo;
    eo.obstacle_margin = sc_.planner.obstacle_margin;
    eo.target_margin = sc_.planner.target_margin;
    eo.ground_z = sc_.world.ground_z;
    ExtendedObjects painter(sc_.limb, sc_.objects, sc_.world.gravity, eo);
    int start_level = lat.h3() ? std::clamp(static_cast<int>((sc_.initial[2] - sc_.limb.wrist().lo) / lat.dalpha()), 0, lat.levels() - 1) : 0;
    if (lat.distal_axes() > 1) {  // H4: the start's level combination (as an index() level, kp − 1)
      const size_t c = lat.nearest(forward_kinematics(sc_.limb, sc_.initial).wrist, JointVec(sc_.initial.tail(lat.distal_axes())));
      start_level = c == Lattice::npos ? 0 : static_cast<int>(c / lat.plane_size()) - 1;
    }

    // Snapshots of the wave at the requested τ (default: four across the run, found after a dry run).
    std::vector<double> taus = a_.taus;
    std::vector<cv::Mat> snaps;
    std::vector<std::string> snap_caps;
    GcmOptions opt;
    size_t next = 0;
    opt.on_step = [&](int, double tau, double t, const float* u, const GcmData&, const ExtendedObjects&) {
      while (next < taus.size() && tau + 1e-9 >= taus[next]) {
        rasterise(lat, painter, t, cls_, obj_);
        snaps.push_back(sim::render_wave_slice(lat, u, cls_, start_level, scale_));
        snap_caps.push_back("tau = " + fmt(taus[next], 1) + " (t = " + fmt(t) + " s)");
        ++next;
      }
    };
    if (taus.empty()) {
      const Plan dry = planner.plan(sc_.initial, sc_.objects, sc_.world.gravity, horizon, sc_.world.ground_z);
      for (double f : {0.125, 0.25, 0.5, 1.0}) taus.push_back(std::round(f * dry.info.tau_end * 10) / 10);
    }
    std::sort(taus.begin(), taus.end());
    const Plan plan = planner.plan(sc_.initial, sc_.objects, sc_.world.gravity, horizon, sc_.world.ground_z, opt);
    if (lat.distal_axes() == 1) rigid_ = rigid_map(sc_, horizon);

    if (!snaps.empty()) {
      for (size_t i = 0; i < snaps.size(); ++i) save(out_ / ("wave_tau" + fmt(taus[i], 1) + ".png"), snaps[i]);
      save(out_ / "wave_snapshots.png", sim::montage(snaps, snap_caps, static_cast<int>(std::min<size_t>(4, snaps.size()))));
    }
    map_pictures(lat, planner.workspace(), plan);
    extended_pictures(lat, painter);
    workspace_picture(plan);
    bool ok = exports(lat, planner.workspace(), plan);
    ok = write_json(lat, planner, plan) && ok;
    print_summary(lat, plan);
    if (!ok) {
      std::cerr << "limbwave map: some exports could not be written to " << out_ << "\n";
      return 1;
    }
    return 0;
  }

 private:
  void save(const fs::path& p, const cv::Mat& img) { save_png(p, img, written_); }

  // G with the path over it: slices through α and the oblique view (H3), or the plane (H2).
  void map_pictures(const Lattice& lat, const GcmData& ws, const Plan& plan) {
    if (lat.distal_axes() > 1) {
      save(out_ / "gcm_slices.png", sim::montage(hn_slices(lat, [&](int kp1, int sc) {
                                                   cv::Mat img = sim::render_gcm_slice(lat, ws, kp1, sc);
                                                   if (plan.ok()) sim::draw_path(img, lat, plan.trajectory, sc);
                                                   return img;
                                                 }),
                                                 hn_captions(lat), 4));
      return;
    }
    if (!lat.h3()) {
      cv::Mat img = sim::render_gcm_slice(lat, ws, 0, scale_);
      if (plan.ok()) sim::draw_path(img, lat, plan.trajectory, scale_);
      save(out_ / "gcm.png", img);
      return;
    }
    std::vector<cv::Mat> sl;
    std::vector<std::string> caps;
    const int n = std::min(8, lat.levels());
    for (int s = 0; s < n; ++s) {
      const int k = static_cast<int>(std::lround(s * (lat.levels() - 1.0) / std::max(1, n - 1)));
      cv::Mat img = sim::render_gcm_slice(lat, ws, k, std::max(2, scale_ / 2));
      if (plan.ok()) sim::draw_path(img, lat, plan.trajectory, std::max(2, scale_ / 2));
      sl.push_back(img);
      caps.push_back("alpha = " + fmt(rad2deg(lat.alpha_of_level(k)), 1) + " deg");
    }
    save(out_ / "gcm_slices.png", sim::montage(sl, caps, 4));
    save(out_ / "gcm_oblique.png", sim::render_oblique(lat, ws, plan.ok() ? &plan.trajectory : nullptr, sc_.planner.alpha_star,
                                                       rigid_.path.points.empty() ? nullptr : &rigid_.path));
  }

  // The extended image of every object at each --image-at time.
  void extended_pictures(const Lattice& lat, ExtendedObjects& painter) {
    for (double t : a_.image_at) {
      rasterise(lat, painter, t, cls_, obj_);
      if (lat.distal_axes() > 1) {
        save(out_ / ("extended_t" + fmt(t) + ".png"),
             sim::montage(hn_slices(lat, [&](int kp1, int sc) { return sim::render_image_slice(lat, cls_, kp1, sc); }), hn_captions(lat), 4));
        continue;
      }
      if (!lat.h3()) {
        save(out_ / ("extended_t" + fmt(t) + ".png"), sim::render_image_slice(lat, cls_, 0, scale_));
        continue;
      }
      std::vector<cv::Mat> sl;
      std::vector<std::string> caps;
      for (int s = 0; s < 8; ++s) {
        const int k = static_cast<int>(std::lround(s * (lat.levels() - 1.0) / 7));
        sl.push_back(sim::render_image_slice(lat, cls_, k, std::max(2, scale_ / 2)));
        caps.push_back("alpha = " + fmt(rad2deg(lat.alpha_of_level(k)), 1) + " deg");
      }
      save(out_ / ("extended_t" + fmt(t) + ".png"), sim::montage(sl, caps, 4));
    }
  }

  // H4: 16 slices through the handspace, four palm levels × four finger levels spread over their
  // ranges (the xy plane of each combination); `draw(kp − 1, scale)` renders one.
  static std::vector<std::pair<int, int>> hn_levels(const Lattice& lat) {
    std::vector<std::pair<int, int>> out;
    for (int s1 = 0; s1 < 4; ++s1)
      for (int s0 = 0; s0 < 4; ++s0)
        out.push_back({static_cast<int>(std::lround(s0 * (lat.levels(0) - 1.0) / 3)), static_cast<int>(std::lround(s1 * (lat.levels(1) - 1.0) / 3))});
    return out;
  }
  template <class F>
  std::vector<cv::Mat> hn_slices(const Lattice& lat, F&& draw) const {
    std::vector<cv::Mat> out;
    for (const auto& [k0, k1] : hn_levels(lat)) {
      const int k[3] = {k0, k1, 0};
      out.push_back(draw(static_cast<int>(lat.padded_level(k)) - 1, std::max(2, scale_ / 2)));
    }
    return out;
  }
  static std::vector<std::string> hn_captions(const Lattice& lat) {
    std::vector<std::string> caps;
    for (const auto& [k0, k1] : hn_levels(lat))
      caps.push_back("palm " + fmt(rad2deg(lat.distal_of_level(0, k0)), 0) + ", finger " + fmt(rad2deg(lat.distal_of_level(1, k1)), 0) + " deg");
    return caps;
  }

  // The workspace along the trajectory (Figs. 3C/4C): ghosts at a few instants, objects at contact.
  void workspace_picture(const Plan& plan) {
    const double tc = plan.ok() ? plan.trajectory.contact_time : 0.0;
    std::vector<ObjectState> at;
    for (const Object& o : sc_.objects) at.push_back(predict(o, tc, sc_.world.gravity));
    std::vector<JointVec> ghosts;
    std::vector<Vec2> tips;
    JointVec q = sc_.initial, qd;
    if (plan.ok()) {
      for (int g = 0; g <= 5; ++g) {
        plan.trajectory.sample(tc * g / 6.0, q, qd);
        ghosts.push_back(q);
      }
      for (const PathPoint& p : plan.trajectory.points) tips.push_back(forward_kinematics(sc_.limb, p.q).tip);
      plan.trajectory.sample(tc, q, qd);
    }
    const std::string cap = sc_.name + " " + space_name(sc_.planner.space) + (a_.at > 0 ? " (map of t = " + fmt(a_.at, 2) + " s)" : "") + ": " +
                            (plan.ok() ? "contact at t = " + fmt(tc + a_.at) + " s, hand angle " + fmt(rad2deg(plan.trajectory.hand_angle), 1) + " deg"
                                       : std::string(plan_status_name(plan.status)));
    const Trajectory& rigid = rigid_.path;
    std::vector<Vec2> rigid_tips;
    JointVec rq = sc_.initial;
    for (const PathPoint& p : rigid.points) rigid_tips.push_back(forward_kinematics(sc_.limb, p.q).tip);
    if (!rigid.points.empty()) rq = rigid.points.back().q;
    const std::string rcap =
        rigid.points.empty() ? std::string()
                             : "\nrigid wrist, H2 (blue): " + (rigid_.gap == 0 ? std::string("catches too")
                                                                               : "no target; closest " + fmt(1e3 * rigid_.gap, 0) +
                                                                                     " mm at t = " + fmt(rigid.points.back().t + a_.at) + " s");
    save(out_ / "workspace.png",
         sim::render_workspace(sc_, at, q, ghosts, tips, {}, cap + rcap, rigid_tips, rigid.points.empty() ? nullptr : &rq));
  }

  bool write_trajectory(const fs::path& p, const Trajectory& tr) {
    std::ofstream f(p);
    f << "t,x1,x2,alpha,shoulder,elbow,wrist" << (sc_.limb.segments > 3 ? ",finger" : "") << "\n" << std::setprecision(10);
    for (const PathPoint& pt : tr.points) {
      f << pt.t << "," << pt.xh.x() << "," << pt.xh.y() << "," << pt.alpha;
      for (int k = 0; k < pt.q.size(); ++k) f << "," << pt.q[k];
      f << "\n";
    }
    written_.push_back(p.filename().string());
    return static_cast<bool>(f);
  }

  // G.npy, classes.npy and the trajectories as CSV.
  bool exports(const Lattice& lat, const GcmData& ws, const Plan& plan) {
    const float nanf = std::numeric_limits<float>::quiet_NaN();
    const auto G = lattice_view<float>(lat, [&](size_t i) { return lat.open()[i] ? ws.b[i] : nanf; });
    // classes: 0 reached free, 1 effective target, 2 effective obstacle, 3 never reached, 4 outside H.
    const auto C = lattice_view<uint8_t>(lat, [&](size_t i) -> uint8_t {
      if (!lat.open()[i]) return 4;
      if (ws.flag[i] & kCellFrozen) return ws.cls[i];
      return std::isfinite(ws.b[i]) ? 0 : 3;
    });
    const std::vector<size_t> shape = npy_shape(lat);
    bool ok = sim::write_npy(out_.string() + "/G.npy", shape, G.data()) && sim::write_npy(out_.string() + "/classes.npy", shape, C.data());
    if (ok) {
      written_.push_back("G.npy");
      written_.push_back("classes.npy");
    }
    ok &= write_trajectory(out_ / "trajectory.csv", plan.trajectory);
    if (!rigid_.path.points.empty()) ok &= write_trajectory(out_ / "trajectory_h2.csv", rigid_.path);
    return ok;
  }

  static std::vector<size_t> npy_shape(const Lattice& lat) {
    const size_t n = static_cast<size_t>(2 * lat.r() + 1);
    if (lat.distal_axes() > 1) return {static_cast<size_t>(lat.levels(1)), static_cast<size_t>(lat.levels(0)), n, n};
    return lat.h3() ? std::vector<size_t>{static_cast<size_t>(lat.levels()), n, n} : std::vector<size_t>{n, n};
  }

  // gcm.json: the lattice geometry, the wave's parameters and τ → t map, the build, the plan.
  bool write_json(const Lattice& lat, const GcmPlanner& planner, const Plan& plan) {
    const FrontCalibration& cal = planner.calibration();
    nlohmann::ordered_json j;
    j["scenario"] = sc_.name;
    j["at"] = a_.at;
    j["space"] = space_name(sc_.planner.space);
    j["status"] = plan_status_name(plan.status);
    j["reason"] = plan.reason;
    j["lattice"] = {{"r", lat.r()},
                    {"K", lat.levels()},
                    {"shape", npy_shape(lat)},
                    {"layout", "[k][j][i] (H3), [k_finger][k][j][i] (H4) or [j][i] (H2); i, j in [-r, r] along x1, x2; cell centre (i, j) * cell_m "
                               "relative to the shoulder; alpha_k = alpha_min + (k + 0.5) * dalpha; finger_k = finger_min + (k + 0.5) * dfinger"},
                    {"cell_m", lat.cell_m()},
                    {"cell_au", lat.cell_au()},
                    {"alpha_min", sc_.limb.wrist().lo},
                    {"alpha_max", sc_.limb.wrist().hi},
                    {"dalpha", lat.dalpha()},
                    {"alpha_star", lat.h3() ? nlohmann::ordered_json() : nlohmann::ordered_json(lat.spec().alpha_star)},
                    {"K_finger", lat.distal_axes() > 1 ? nlohmann::ordered_json(lat.levels(1)) : nlohmann::ordered_json()},
                    {"finger_min", lat.distal_axes() > 1 ? nlohmann::ordered_json(sc_.limb.limits[3].lo) : nlohmann::ordered_json()},
                    {"dfinger", lat.distal_axes() > 1 ? nlohmann::ordered_json(lat.dalpha(1)) : nlohmann::ordered_json()},
                    {"origin", {0.0, 0.0}},
                    {"open_cells", lat.count_open()}};
    j["wave"] = {{"stencil", stencil_name(sc_.planner.stencil)},
                 {"d0", sc_.planner.d0},
                 {"h", sc_.planner.h},
                 {"u_th", sc_.planner.u_th},
                 {"snap", planner.config().snap},
                 {"gamma", lat.gamma()},
                 {"gamma_eff", cal.gamma_eff},
                 {"front_speed_cells_per_tau", cal.v_radial},
                 {"front_speed_planar_axial", cal.v_axial},
                 {"front_speed_planar_diagonal", cal.v_diagonal},
                 {"tau_offset", cal.tau_offset},
                 {"seconds_per_tau", plan.info.map.seconds_per_tau()},
                 {"time_map", "t = max(0, tau - tau_offset) * front_speed * cell_m / c"},
                 {"c", sc_.limb.c},
                 {"gamma0", sc_.limb.wrist_gamma0()}};
    j["build"] = {{"steps", plan.info.steps},
                  {"tau_end", plan.info.tau_end},
                  {"t_end", plan.info.map.t(plan.info.tau_end)},
                  {"stop", stop_reason_name(plan.info.stop)},
                  {"reached", plan.info.reached},
                  {"effective_target_cells", plan.info.n_target},
                  {"effective_obstacle_cells", plan.info.n_obstacle},
                  {"front_queries", plan.info.queries},
                  {"cell_updates", plan.info.cell_updates},
                  {"build_ms", plan.info.build_ms},
                  {"descend_ms", plan.descend_ms},
                  {"late_target_ms", plan.late_ms},
                  {"refuge_ms", plan.refuge_ms},
                  {"obstacle_margin_m", plan.margin_used}};
    if (plan.ok())
      j["trajectory"] = {{"contact_time", plan.trajectory.contact_time},
                         {"hand_angle", plan.trajectory.hand_angle},
                         {"target_object", sc_.objects[plan.trajectory.target_object].name},
                         {"points", plan.trajectory.points.size()},
                         {"policy", policy_name(sc_.planner.policy)},
                         {"mode", plan_mode_name(sc_.planner.mode)},
                         {"late_target", plan.late},
                         {"wait_from", plan.late ? nlohmann::ordered_json(plan.wait_from) : nlohmann::ordered_json()}};
    else if (plan.status == PlanStatus::refuge)
      j["refuge"] = {{"points", plan.trajectory.points.size()},
                     {"arrival", plan.trajectory.points.empty() ? 0.0 : plan.trajectory.points.back().t},
                     {"clear_until", plan.clear_until}};
    if (lat.distal_axes() == 1)
      j["h2"] = {{"status", rigid_.status},
                 {"closest_gap_m", std::isfinite(rigid_.gap) ? nlohmann::ordered_json(rigid_.gap) : nlohmann::ordered_json()},
                 {"time", rigid_.path.points.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(rigid_.path.points.back().t)},
                 {"points", rigid_.path.points.size()},
                 {"meaning", "the rigid wrist's map of the same instant: its plan (gap 0), or the path to the reached cell "
                             "whose hand comes closest to a target in play when the front gets there (trajectory_h2.csv)"}};
    std::ofstream f(out_ / "gcm.json");
    f << j.dump(2) << "\n";
    written_.push_back("gcm.json");
    return static_cast<bool>(f);
  }

  void print_summary(const Lattice& lat, const Plan& plan) const {
    std::cout << sc_.name << " " << space_name(sc_.planner.space) << " r=" << lat.r() << (lat.h3() ? " K=" + std::to_string(lat.levels()) : "")
              << ": " << plan_status_name(plan.status);
    if (plan.ok()) {
      std::cout << ", contact at t = " << fmt(plan.trajectory.contact_time + a_.at) << " s, hand angle "
                << fmt(rad2deg(plan.trajectory.hand_angle), 1) << " deg";
      if (plan.late) std::cout << " (a late target: waits there from t = " << fmt(plan.wait_from + a_.at) << " s)";
    } else {
      std::cout << " (" << plan.reason << ")";
    }
    std::cout << "; " << plan.info.steps << " steps, " << plan.info.n_target << " target / " << plan.info.n_obstacle
              << " obstacle cells, build " << fmt(plan.info.build_ms, 1) << " ms";
    if (sc_.planner.mode == PlanMode::extended)
      std::cout << " (+ descent " << fmt(plan.descend_ms, 1) << ", late targets " << fmt(plan.late_ms, 1) << ", refuge "
                << fmt(plan.refuge_ms, 1) << " ms)";
    std::cout << "\n  wrote " << out_.string() << "/: ";
    for (size_t i = 0; i < written_.size(); ++i) std::cout << (i ? ", " : "") << written_[i];
    std::cout << "\n";
  }

  const MapArgs& a_;
  const Scenario& sc_;
  const fs::path out_;
  int scale_ = 2;
  RigidMap rigid_;
  std::vector<uint8_t> cls_;
  std::vector<int16_t> obj_;
  std::vector<std::string> written_;
};

int run_map(const MapArgs& a) {
  std::vector<std::string> overrides = a.sets;
  if (!a.space.empty()) overrides.push_back("planner.space=" + a.space);
  if (!a.policy.empty()) overrides.push_back("planner.policy=" + a.policy);
  if (!std::isnan(a.kick_deg)) overrides.push_back("planner.kick_angle=" + std::to_string(a.kick_deg));
  const sim::LoadResult lr = sim::load_scenario_file(scenario_file(a.scenario), overrides);
  if (!lr.ok()) {
    std::cerr << lr.report();
    return 2;
  }
  Scenario sc = *lr.scenario;
  if (sc.limb.segments == 4) {
    // gcm-h4's handspace and lattice (r = 48, 12 × 12 distal levels; --set planner.r changes r).
    if (!a.space.empty() && a.space != "H4") {
      std::cerr << "limbwave map: --space " << a.space << " is for a limb of 3 segments; '" << a.scenario << "' has 4 (its handspace is H4)\n";
      return 2;
    }
    sc.planner.space = Space::H4;
    sc.planner.K = sc.planner.K_distal = 12;
  } else if (sc.limb.segments != 3) {
    std::cerr << "limbwave map: the GCM's maps are of H2 and H3 (a limb of 3 segments: upper arm, forearm, hand) and H4 (4 "
                 "segments); '"
              << a.scenario << "' has a limb of " << sc.limb.segments << " segments\n";
    return 2;
  }
  if (a.out.empty()) {
    std::cerr << "limbwave map: --out needs a folder name (got an empty one)\n";
    return 2;
  }
  if (!(a.at >= 0 && a.at < sc.world.duration)) {  // written so that NaN fails too
    std::cerr << "limbwave map: --at " << a.at << " is outside the trial (expected 0 <= at < " << sc.world.duration << " s)\n";
    return 2;
  }
  // A map started at `at`: the limb still at its initial pose, the objects where they are then.
  for (Object& o : sc.objects) o = advance(o, a.at, sc.world.gravity);
  sc.world.duration -= a.at;
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) {
    std::cerr << "limbwave map: cannot create output folder '" << a.out << "': " << ec.message() << "\n";
    return 1;
  }
  return MapWriter(a, sc, fs::path(a.out)).run();
}

}  // namespace

void add_map(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<MapArgs>();
  CLI::App* sub = app.add_subcommand("map", "The GCM of a scenario as pictures (paper Figs. 2-4) and exports, no physics");
  sub->add_option("--scenario", a->scenario, "Scenario YAML file, or a NAME: NAME.yaml in ./assets/scenarios, $LIMBWAVE_DATA_PATH/scenarios, the installed and the source assets")->required();
  sub->add_option("--out", a->out, "Output folder (created): PNGs, G.npy, classes.npy, trajectory.csv, gcm.json")->required();
  sub->add_option("--space", a->space, "Override planner.space")->check(CLI::IsMember({"H2", "H3"}));
  sub->add_option("--policy", a->policy, "Override planner.policy")->check(CLI::IsMember({"earliest", "kick_angle", "least_effort"}));
  sub->add_option("--kick-angle", a->kick_deg, "Wanted absolute hand angle at contact, deg (with --policy kick_angle)");
  sub->add_option("--tau", a->taus, "Mental times of the wave snapshots (default: four across the run)")->delimiter(',');
  sub->add_option("--image-at", a->image_at, "Also write the extended image of every object at these real times, s")->delimiter(',');
  sub->add_option("--scale", a->scale, "Pixels per lattice cell (default: about 600 px across)");
  sub->add_option("--at", a->at, "Build the map this many seconds into the trial (limb still at its start, objects advanced); "
                                 "times in the outputs are then relative to it");
  sub->add_option("--set", a->sets, "Override a scenario field, key.path=value (repeatable)");
  sub->footer("G.npy holds b_I in mental time tau (+inf never reached, NaN outside the handspace); classes.npy "
              "holds 0 reached, 1 effective target, 2 effective obstacle, 3 never reached, 4 outside; gcm.json "
              "has the lattice geometry and the tau -> t map. In H3 the rigid wrist's map of the same instant is "
              "drawn too (blue, in the alpha* plane and in workspace.png): its plan, or the path to where it comes "
              "closest to the target (trajectory_h2.csv; gcm.json \"h2\").");
  sub->callback([a, &exit_code] { exit_code = run_map(*a); });
}

}  // namespace limbwave::app
