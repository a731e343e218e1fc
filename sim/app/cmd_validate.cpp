// `limbwave validate FILE... [--set key.path=value]... [--quiet]`: check files, print every problem
// as FILE:LINE:COL on stderr and a short summary of each valid file on stdout.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/suite.hpp"

namespace limbwave::app {
namespace {

struct Options {
  std::vector<std::string> files;
  std::vector<std::string> sets;
  bool quiet = false;
};

std::string deg(double rad) {
  std::ostringstream o;
  o << rad2deg(rad);
  return o.str();
}
std::string pt(const Vec2& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ")";
  return o.str();
}
std::string range(const JointLimits& j) { return "[" + deg(j.lo) + ", " + deg(j.hi) + "] deg"; }

std::string shape_text(const Shape& s) {
  std::ostringstream o;
  o << shape_name(s.type);
  switch (s.type) {
    case ShapeType::sphere: o << " radius " << s.radius << " m"; break;
    case ShapeType::box: o << " " << s.size.x() << " x " << s.size.y() << " m"; break;
    case ShapeType::capsule: o << " radius " << s.radius << " m, length " << s.length << " m"; break;
    case ShapeType::polygon: o << " of " << s.vertices.size() << " vertices"; break;
  }
  return o.str();
}

std::string motion_text(const Object& obj, double g) {
  const Motion& m = obj.motion;
  std::ostringstream o;
  o << motion_name(m.type);
  if (m.type == MotionType::kinematic && !m.waypoints.empty()) {
    o << " through " << m.waypoints.size() << " waypoints from " << pt(m.waypoints.front().position) << " m, t = "
      << m.waypoints.front().t << ".." << m.waypoints.back().t << " s";
  } else {
    o << " at " << pt(m.position) << " m";
    if (m.angle != 0) o << ", angle " << deg(m.angle) << " deg";
    if (m.type != MotionType::fixed) o << ", velocity " << pt(m.velocity) << " m/s";
    if (m.type == MotionType::kinematic && m.angular_velocity != 0) o << ", spin " << deg(m.angular_velocity) << " deg/s";
  }
  if (obj.role == Role::target && m.type == MotionType::dynamic) {
    const double t = lost_time(obj, g);
    if (std::isfinite(t)) o << "; lost at t = " << t << " s (below z = " << obj.lost_below << " m)";
    else o << "; lost only when it reaches the ground";
  }
  return o.str();
}

void print_summary(std::ostream& out, const std::string& file, const Scenario& s) {
  const LimbModel& l = s.limb;
  const World& w = s.world;
  const PlannerSettings& p = s.planner;
  out << file << ": valid scenario '" << s.name << "'\n";
  if (!s.description.empty()) out << "  " << s.description << "\n";
  out << "  limb:    " << l.segments << " segments:";
  for (int k = 0; k < l.segments; ++k)
    out << (k ? ", " : " ") << segment_name(static_cast<Segment>(k)) << " " << l.length[static_cast<size_t>(k)] << " m";
  out << "; radius " << l.radius << " m\n          ";
  for (int k = 0; k < l.segments; ++k)
    out << (k ? ", " : " ") << joint_name(k) << " " << range(l.limits[static_cast<size_t>(k)])
        << (k == 0 && l.shoulder_continuous ? " (continuous)" : "");
  out << "\n           start (";
  for (int k = 0; k < l.segments && k < s.initial.size(); ++k) out << (k ? ", " : "") << joint_name(k) << " " << deg(s.initial[k]);
  out << ") deg; wrist speed " << l.c << " m/s\n";
  out << "  world:   " << w.duration << " s, physics " << w.physics_rate << " Hz, control " << w.control_rate
      << " Hz (" << s.steps_per_control() << " steps), gravity " << w.gravity << " m/s², ground z = " << w.ground_z
      << " m\n";
  for (const Object& o : s.objects)
    out << "  object:  " << o.name << ": " << role_name(o.role) << ", " << shape_text(o.shape) << ", "
        << motion_text(o, w.gravity) << "\n";
  const int r = p.r ? p.r : default_r(p.space);
  if (l.segments == 4) {
    // gcm-h4's own lattice (gcm_controller.cpp): r = 48, 12 levels per distal joint unless its config says otherwise.
    const int r4 = default_r(Space::H4);
    out << "  planner: gcm-h4 in H4, r = " << r4 << " (default), 12 x 12 levels (palm, finger; config levels, finger_levels), cell "
        << (l.upper_arm() + l.forearm()) / r4 * 1000 << " mm; gcm-h2, gcm-h3 and the oracle plan for 3 segments\n";
    return;
  }
  if (l.segments != 3) {
    // The planner section is for the GCM controllers and the oracle, which plan for 3 or 4 segments.
    out << "  planner: none for a limb of " << l.segments
        << " segments yet (gcm-h4 plans for 4, gcm-h2, gcm-h3 and the oracle for 3; the potential fields and Python controllers drive any limb)\n";
    return;
  }
  out << "  planner: " << space_name(p.space) << ", r = " << r << (p.r ? "" : " (default)");
  if (p.space == Space::H3) out << ", K = " << p.K;
  else out << ", rigid wrist at " << deg(p.alpha_star) << " deg";
  out << ", cell " << (l.upper_arm() + l.forearm()) / r * 1000 << " mm, policy " << policy_name(p.policy) << "\n";
}

// Returns whether the scenario file is valid.
bool validate_scenario_file(const std::string& path, const Options& opt) {
  const sim::LoadResult r = sim::load_scenario_file(path, opt.sets);
  std::cerr << r.report();
  if (!r.ok()) return false;
  if (!opt.quiet) print_summary(std::cout, path, *r.scenario);
  return true;
}

// A suite: every problem of the file (and of its base scenarios) with FILE:LINE:COL, then the first
// few draws, each loaded and validated like a scenario file, and a summary of the distributions.
bool validate_suite(const std::string& path, const Options& opt) {
  const sim::LoadSuiteResult r = sim::load_suite_file(path, opt.sets);
  std::cerr << r.report();
  if (!r.ok()) return false;
  const sim::Suite& s = *r.suite;
  constexpr int kDraws = 5;
  std::ostringstream draws;
  int attempts = 0, n = 0;
  bool ok = true;
  for (int i = 0; i < std::min(kDraws, s.trials); ++i) {
    try {
      const sim::TrialDraw d = sim::draw(s, i, 0);
      attempts += d.attempts;
      ++n;
      draws << "  trial " << i << " (seed 0): " << d.attempts << " draw(s)";
      if (s.components.size() > 1) draws << ", component " << s.components[d.component].name;
      draws << ": " << (d.overrides.empty() ? "the base scenario" : d.overrides_text()) << "\n";
    } catch (const sim::SuiteError& e) {
      std::cerr << path << ": " << e.what() << "\n";
      ok = false;
    }
  }
  if (!ok) return false;
  if (!opt.quiet) {
    std::cout << path << ": valid suite '" << s.name << "' (" << s.trials << " trials by default)\n";
    if (!s.description.empty()) std::cout << "  " << s.description << "\n";
    std::cout << sim::describe_suite(s) << draws.str();
    std::cout << "  " << n << " trial(s) drawn in " << attempts << " draw(s): " << (attempts ? 100 * n / attempts : 0)
              << "% of the draws accepted by the scenario validator\n";
  }
  return true;
}

// The kinds of file `validate` understands, tried in order: a suite is recognised by its
// top-level `suite:` key; anything else is read as a scenario.
struct FileKind {
  const char* name;
  bool (*accepts)(const std::string& path);
  bool (*validate)(const std::string& path, const Options& opt);
};
const FileKind kKinds[] = {
    {"suite", sim::is_suite_file, validate_suite},
    {"scenario", [](const std::string&) { return true; }, validate_scenario_file},
};

int run(const Options& opt) {
  int invalid = 0;
  for (const std::string& f : opt.files)
    for (const FileKind& k : kKinds)
      if (k.accepts(f)) {
        invalid += !k.validate(f, opt);
        break;
      }
  if (invalid) std::cerr << "limbwave validate: " << invalid << " of " << opt.files.size() << " file(s) invalid\n";
  return invalid ? 2 : 0;
}

}  // namespace

void add_validate(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "validate", "check scenario and suite files and say what is wrong, as FILE:LINE:COL: message");
  sub->add_option("files", opt->files, "scenario or suite YAML files (units m, s, kg, degrees)")->required();
  sub->add_option("--set", opt->sets,
                  "override a field before checking, as key.path=value with a YAML value, e.g. planner.r=100 or "
                  "objects.ball.motion.position=[0.5,0.6] (objects by name or index); repeatable, applies to every FILE")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
  sub->add_flag("-q,--quiet", opt->quiet, "print only the problems, not the summary of each valid file");
  sub->footer(
      "Every problem goes to stderr as FILE:LINE:COL: message (a --set problem as --set:N:COL, N counting the --set "
      "options). Each valid file gets a summary on stdout.\nExit status: 0 if every file is valid, 2 otherwise.\n");
  sub->callback([opt, &exit_code] { exit_code = run(*opt); });
}

}  // namespace limbwave::app
