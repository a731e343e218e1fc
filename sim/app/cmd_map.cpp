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
#include "limbwave/motion.hpp"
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

// Lattice-only views of the flat workspace arrays: (levels, 2r+1, 2r+1), row j from −r (x2 low).
template <class T, class F>
std::vector<T> lattice_view(const Lattice& lat, F value) {
  const int n = 2 * lat.r() + 1;
  std::vector<T> out(static_cast<size_t>(lat.levels()) * n * n);
  size_t o = 0;
  for (int k = 0; k < lat.levels(); ++k)
    for (int j = -lat.r(); j <= lat.r(); ++j)
      for (int i = -lat.r(); i <= lat.r(); ++i) out[o++] = value(lat.index(i, j, k));
  return out;
}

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
  const fs::path out(a.out);
  std::vector<std::string> written;

  GcmPlanner planner(sc.limb, sc.planner);
  const Lattice& lat = planner.lattice();
  const int scale = a.scale > 0 ? a.scale : std::max(2, 600 / (2 * lat.r() + 1));
  const double horizon = sc.planner.horizon > 0 ? sc.planner.horizon : sc.world.duration;
  ExtendedOptions eo;
  eo.obstacle_margin = sc.planner.obstacle_margin;
  eo.target_margin = sc.planner.target_margin;
  eo.ground_z = sc.world.ground_z;
  ExtendedObjects painter(sc.limb, sc.objects, sc.world.gravity, eo);
  const int start_level = lat.h3() ? std::clamp(static_cast<int>((sc.initial[2] - sc.limb.wrist.lo) / lat.dalpha()), 0, lat.levels() - 1) : 0;

  // Snapshots of the wave at the requested τ (default: four across the run, found after a dry run).
  std::vector<double> taus = a.taus;
  std::vector<cv::Mat> snaps;
  std::vector<std::string> snap_caps;
  GcmOptions opt;
  size_t next = 0;
  std::vector<uint8_t> cls;
  std::vector<int16_t> obj;
  opt.on_step = [&](int, double tau, double t, const float* u, const GcmWorkspace&, const ExtendedObjects&) {
    while (next < taus.size() && tau + 1e-9 >= taus[next]) {
      rasterise(lat, painter, t, cls, obj);
      snaps.push_back(sim::render_wave_slice(lat, u, cls, start_level, scale));
      snap_caps.push_back("tau = " + fmt(taus[next], 1) + " (t = " + fmt(t) + " s)");
      ++next;
    }
  };
  if (taus.empty()) {
    const Plan dry = planner.plan(sc.initial, sc.objects, sc.world.gravity, horizon, sc.world.ground_z);
    for (double f : {0.125, 0.25, 0.5, 1.0}) taus.push_back(std::round(f * dry.info.tau_end * 10) / 10);
  }
  std::sort(taus.begin(), taus.end());
  const Plan plan = planner.plan(sc.initial, sc.objects, sc.world.gravity, horizon, sc.world.ground_z, opt);
  const GcmWorkspace& ws = planner.workspace();
  const FrontCalibration& cal = planner.calibration();

  // The rigid wrist next to the bending one (the paper's Fig. 4B/C): in H3, the H2 map of the same
  // instant — its plan when it has one, else the path to where it comes closest to the target.
  Trajectory rigid;
  double rigid_gap = std::numeric_limits<double>::quiet_NaN();
  std::string rigid_status;
  if (lat.h3()) {
    PlannerSettings ps2 = sc.planner;
    ps2.space = Space::H2;
    ps2.r = 0;  // H2's own default resolution
    GcmPlanner h2(sc.limb, ps2);
    JointVec q2 = sc.initial;
    q2[2] = ps2.alpha_star;
    const Plan p2 = h2.plan(q2, sc.objects, sc.world.gravity, horizon, sc.world.ground_z);
    if (p2.ok()) {
      rigid = p2.trajectory;
      rigid_gap = 0;
      rigid_status = "ok";
    } else {
      rigid = closest_approach(h2.lattice(), h2.workspace(), p2.info, sc.objects, sc.world.gravity,
                               forward_kinematics(sc.limb, q2).wrist, ps2.alpha_star, rigid_gap);
      rigid_status = plan_status_name(p2.status);
    }
  }

  // Pictures.
  if (!snaps.empty()) {
    for (size_t i = 0; i < snaps.size(); ++i) save_png(out / ("wave_tau" + fmt(taus[i], 1) + ".png"), snaps[i], written);
    save_png(out / "wave_snapshots.png", sim::montage(snaps, snap_caps, static_cast<int>(std::min<size_t>(4, snaps.size()))), written);
  }
  if (lat.h3()) {
    std::vector<cv::Mat> sl;
    std::vector<std::string> caps;
    const int n = std::min(8, lat.levels());
    for (int s = 0; s < n; ++s) {
      const int k = static_cast<int>(std::lround(s * (lat.levels() - 1.0) / std::max(1, n - 1)));
      cv::Mat img = sim::render_gcm_slice(lat, ws, k, std::max(2, scale / 2));
      if (plan.ok()) sim::draw_path(img, lat, plan.trajectory, std::max(2, scale / 2));
      sl.push_back(img);
      caps.push_back("alpha = " + fmt(rad2deg(lat.alpha_of_level(k)), 1) + " deg");
    }
    save_png(out / "gcm_slices.png", sim::montage(sl, caps, 4), written);
    save_png(out / "gcm_oblique.png",
             sim::render_oblique(lat, ws, plan.ok() ? &plan.trajectory : nullptr, sc.planner.alpha_star,
                                 rigid.points.empty() ? nullptr : &rigid),
             written);
  } else {
    cv::Mat img = sim::render_gcm_slice(lat, ws, 0, scale);
    if (plan.ok()) sim::draw_path(img, lat, plan.trajectory, scale);
    save_png(out / "gcm.png", img, written);
  }
  for (double t : a.image_at) {
    rasterise(lat, painter, t, cls, obj);
    if (lat.h3()) {
      std::vector<cv::Mat> sl;
      std::vector<std::string> caps;
      for (int s = 0; s < 8; ++s) {
        const int k = static_cast<int>(std::lround(s * (lat.levels() - 1.0) / 7));
        sl.push_back(sim::render_image_slice(lat, cls, k, std::max(2, scale / 2)));
        caps.push_back("alpha = " + fmt(rad2deg(lat.alpha_of_level(k)), 1) + " deg");
      }
      save_png(out / ("extended_t" + fmt(t) + ".png"), sim::montage(sl, caps, 4), written);
    } else {
      save_png(out / ("extended_t" + fmt(t) + ".png"), sim::render_image_slice(lat, cls, 0, scale), written);
    }
  }
  {
    // The workspace along the trajectory (Figs. 3C/4C): ghosts at a few instants, objects at contact.
    const double tc = plan.ok() ? plan.trajectory.contact_time : 0.0;
    std::vector<ObjectState> at;
    for (const Object& o : sc.objects) at.push_back(predict(o, tc, sc.world.gravity));
    std::vector<JointVec> ghosts;
    std::vector<Vec2> tips;
    JointVec q = sc.initial, qd;
    if (plan.ok()) {
      for (int g = 0; g <= 5; ++g) {
        plan.trajectory.sample(tc * g / 6.0, q, qd);
        ghosts.push_back(q);
      }
      for (const PathPoint& p : plan.trajectory.points) tips.push_back(forward_kinematics(sc.limb, p.q).tip);
      plan.trajectory.sample(tc, q, qd);
    }
    const std::string cap = sc.name + " " + space_name(sc.planner.space) + (a.at > 0 ? " (map of t = " + fmt(a.at, 2) + " s)" : "") + ": " +
                            (plan.ok() ? "contact at t = " + fmt(tc + a.at) + " s, hand angle " +
                                             fmt(rad2deg(plan.trajectory.hand_angle), 1) + " deg"
                                       : std::string(plan_status_name(plan.status)));
    std::vector<Vec2> rigid_tips;
    JointVec rq = sc.initial;
    for (const PathPoint& p : rigid.points) rigid_tips.push_back(forward_kinematics(sc.limb, p.q).tip);
    if (!rigid.points.empty()) rq = rigid.points.back().q;
    const std::string rcap =
        rigid.points.empty() ? std::string()
                             : "\nrigid wrist, H2 (blue): " + (rigid_gap == 0 ? std::string("catches too")
                                                                             : "no target; closest " + fmt(1e3 * rigid_gap, 0) +
                                                                                   " mm at t = " + fmt(rigid.points.back().t + a.at) + " s");
    save_png(out / "workspace.png",
             sim::render_workspace(sc, at, q, ghosts, tips, {}, cap + rcap, rigid_tips, rigid.points.empty() ? nullptr : &rq),
             written);
  }

  // Exports.
  const int n = 2 * lat.r() + 1;
  std::vector<size_t> shape = lat.h3() ? std::vector<size_t>{static_cast<size_t>(lat.levels()), size_t(n), size_t(n)}
                                       : std::vector<size_t>{size_t(n), size_t(n)};
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  const auto G = lattice_view<float>(lat, [&](size_t i) { return lat.open()[i] ? ws.b[i] : nanf; });
  // classes: 0 reached free, 1 effective target, 2 effective obstacle, 3 never reached, 4 outside H.
  const auto C = lattice_view<uint8_t>(lat, [&](size_t i) -> uint8_t {
    if (!lat.open()[i]) return 4;
    if (ws.flag[i] & kCellFrozen) return ws.cls[i];
    return std::isfinite(ws.b[i]) ? 0 : 3;
  });
  bool ok = sim::write_npy(out.string() + "/G.npy", shape, G.data()) &&
            sim::write_npy(out.string() + "/classes.npy", shape, C.data());
  if (ok) {
    written.push_back("G.npy");
    written.push_back("classes.npy");
  }
  {
    std::ofstream f(out / "trajectory.csv");
    f << "t,x1,x2,alpha,shoulder,elbow,wrist\n" << std::setprecision(10);
    for (const PathPoint& p : plan.trajectory.points)
      f << p.t << "," << p.xh.x() << "," << p.xh.y() << "," << p.alpha << "," << p.q[0] << "," << p.q[1] << ","
        << p.q[2] << "\n";
    ok &= static_cast<bool>(f);
    written.push_back("trajectory.csv");
  }
  if (!rigid.points.empty()) {
    std::ofstream f(out / "trajectory_h2.csv");
    f << "t,x1,x2,alpha,shoulder,elbow,wrist\n" << std::setprecision(10);
    for (const PathPoint& p : rigid.points)
      f << p.t << "," << p.xh.x() << "," << p.xh.y() << "," << p.alpha << "," << p.q[0] << "," << p.q[1] << ","
        << p.q[2] << "\n";
    ok &= static_cast<bool>(f);
    written.push_back("trajectory_h2.csv");
  }
  nlohmann::ordered_json j;
  j["scenario"] = sc.name;
  j["at"] = a.at;
  j["space"] = space_name(sc.planner.space);
  j["status"] = plan_status_name(plan.status);
  j["reason"] = plan.reason;
  j["lattice"] = {{"r", lat.r()},
                  {"K", lat.levels()},
                  {"shape", shape},
                  {"layout", "[k][j][i] (H3) or [j][i] (H2); i, j in [-r, r] along x1, x2; cell centre (i, j) * cell_m "
                             "relative to the shoulder; alpha_k = alpha_min + (k + 0.5) * dalpha"},
                  {"cell_m", lat.cell_m()},
                  {"cell_au", lat.cell_au()},
                  {"alpha_min", sc.limb.wrist.lo},
                  {"alpha_max", sc.limb.wrist.hi},
                  {"dalpha", lat.dalpha()},
                  {"alpha_star", lat.h3() ? nlohmann::ordered_json() : nlohmann::ordered_json(lat.spec().alpha_star)},
                  {"origin", {0.0, 0.0}},
                  {"open_cells", lat.count_open()}};
  j["wave"] = {{"stencil", stencil_name(sc.planner.stencil)},
               {"d0", sc.planner.d0},
               {"h", sc.planner.h},
               {"u_th", sc.planner.u_th},
               {"snap", planner.config().snap},
               {"gamma", lat.gamma()},
               {"gamma_eff", cal.gamma_eff},
               {"front_speed_cells_per_tau", cal.v_radial},
               {"front_speed_planar_axial", cal.v_axial},
               {"front_speed_planar_diagonal", cal.v_diagonal},
               {"tau_offset", cal.tau_offset},
               {"seconds_per_tau", plan.info.map.seconds_per_tau()},
               {"time_map", "t = max(0, tau - tau_offset) * front_speed * cell_m / c"},
               {"c", sc.limb.c},
               {"gamma0", sc.limb.gamma0}};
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
                       {"target_object", sc.objects[plan.trajectory.target_object].name},
                       {"points", plan.trajectory.points.size()},
                       {"policy", policy_name(sc.planner.policy)},
                       {"mode", plan_mode_name(sc.planner.mode)},
                       {"late_target", plan.late},
                       {"wait_from", plan.late ? nlohmann::ordered_json(plan.wait_from) : nlohmann::ordered_json()}};
  else if (plan.status == PlanStatus::refuge)
    j["refuge"] = {{"points", plan.trajectory.points.size()},
                   {"arrival", plan.trajectory.points.empty() ? 0.0 : plan.trajectory.points.back().t},
                   {"clear_until", plan.clear_until}};
  if (lat.h3())
    j["h2"] = {{"status", rigid_status},
               {"closest_gap_m", std::isfinite(rigid_gap) ? nlohmann::ordered_json(rigid_gap) : nlohmann::ordered_json()},
               {"time", rigid.points.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(rigid.points.back().t)},
               {"points", rigid.points.size()},
               {"meaning", "the rigid wrist's map of the same instant: its plan (gap 0), or the path to the reached cell "
                           "whose hand comes closest to a target in play when the front gets there (trajectory_h2.csv)"}};
  {
    std::ofstream f(out / "gcm.json");
    f << j.dump(2) << "\n";
    ok &= static_cast<bool>(f);
    written.push_back("gcm.json");
  }
  std::cout << sc.name << " " << space_name(sc.planner.space) << " r=" << lat.r() << (lat.h3() ? " K=" + std::to_string(lat.levels()) : "")
            << ": " << plan_status_name(plan.status);
  if (plan.ok()) {
    std::cout << ", contact at t = " << fmt(plan.trajectory.contact_time + a.at) << " s, hand angle "
              << fmt(rad2deg(plan.trajectory.hand_angle), 1) << " deg";
    if (plan.late) std::cout << " (a late target: waits there from t = " << fmt(plan.wait_from + a.at) << " s)";
  } else
    std::cout << " (" << plan.reason << ")";
  std::cout << "; " << plan.info.steps << " steps, " << plan.info.n_target << " target / " << plan.info.n_obstacle
            << " obstacle cells, build " << fmt(plan.info.build_ms, 1) << " ms";
  if (sc.planner.mode == PlanMode::extended)
    std::cout << " (+ descent " << fmt(plan.descend_ms, 1) << ", late targets " << fmt(plan.late_ms, 1) << ", refuge "
              << fmt(plan.refuge_ms, 1) << " ms)";
  std::cout << "\n  wrote " << out.string() << "/: ";
  for (size_t i = 0; i < written.size(); ++i) std::cout << (i ? ", " : "") << written[i];
  std::cout << "\n";
  if (!ok) {
    std::cerr << "limbwave map: some exports could not be written to " << out << "\n";
    return 1;
  }
  return 0;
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
