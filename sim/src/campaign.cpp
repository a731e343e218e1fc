// Campaigns: the fork-per-trial runner, campaign.json, resuming and merging (formats and process
// model: campaign.hpp; the rows are in trials_csv.cpp, the statistics in campaign_summary.cpp, the
// chart in campaign_chart.cpp).
#include "limbwave/sim/campaign.hpp"

#include "campaign_internal.hpp"
#include "text.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "limbwave/sim/plugin_host.hpp"
#include "limbwave/sim/suite.hpp"
#include "limbwave/sim/trial.hpp"

namespace limbwave::sim {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ================================================================ the runner

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

struct SuiteEntry {
  Suite suite;
  std::string file;  // as resolved
  int trials = 0;
  TrialDraw first;  // trial 0: checked up front, and the scene of the controller check
};

struct Manifest {
  uint64_t seed = 0;
  std::vector<std::string> sets;
  std::optional<std::string> shard;
  double timeout = 120;
  struct S {
    std::string name, file;
    uint64_t fingerprint = 0;
    int trials = 0;
  };
  std::vector<S> suites;
  std::vector<ControllerSpec> controllers;
};

nlohmann::ordered_json manifest_json(const Manifest& m) {
  nlohmann::ordered_json j;
  j["format"] = "limbwave-campaign/1";
  j["version"] = LIMBWAVE_VERSION;
  j["seed"] = m.seed;
  j["sets"] = m.sets;
  j["shard"] = m.shard ? nlohmann::ordered_json(*m.shard) : nlohmann::ordered_json();
  j["timeout"] = m.timeout;
  j["suites"] = nlohmann::ordered_json::array();
  for (const auto& s : m.suites)
    j["suites"].push_back({{"name", s.name}, {"file", s.file}, {"fingerprint", hex64(s.fingerprint)}, {"trials", s.trials}});
  j["controllers"] = nlohmann::ordered_json::array();
  for (const auto& c : m.controllers) j["controllers"].push_back({{"label", c.label}, {"plugin", c.plugin}, {"config", c.config}});
  return j;
}

std::optional<Manifest> read_manifest(const fs::path& dir, std::string& why) {
  const fs::path p = dir / "campaign.json";
  const auto text = text::read_file(p.string());
  if (!text) {
    why = p.string() + ": no campaign here (cannot read campaign.json)";
    return std::nullopt;
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(*text);
    if (j.value("format", "") != "limbwave-campaign/1") throw std::runtime_error("unknown format");
    Manifest m;
    m.seed = j.at("seed").get<uint64_t>();
    m.sets = j.at("sets").get<std::vector<std::string>>();
    if (!j.at("shard").is_null()) m.shard = j.at("shard").get<std::string>();
    m.timeout = j.at("timeout").get<double>();
    for (const auto& s : j.at("suites"))
      m.suites.push_back({s.at("name").get<std::string>(), s.at("file").get<std::string>(),
                          std::stoull(s.at("fingerprint").get<std::string>(), nullptr, 16), s.at("trials").get<int>()});
    for (const auto& c : j.at("controllers"))
      m.controllers.push_back({c.at("label").get<std::string>(), c.at("plugin").get<std::string>(), c.at("config").get<std::string>()});
    return m;
  } catch (const std::exception& e) {
    why = p.string() + ": not a limbwave campaign file (" + e.what() + ")";
    return std::nullopt;
  }
}

// Whether `b` describes the same campaign as `a` where they overlap; `why` says how they differ.
bool compatible(const Manifest& a, const Manifest& b, std::string& why) {
  if (a.seed != b.seed) {
    why = "the campaign seed differs (" + std::to_string(a.seed) + " there, " + std::to_string(b.seed) + " here)";
    return false;
  }
  if (a.sets != b.sets) {
    why = "the --set overrides differ";
    return false;
  }
  for (const auto& s : a.suites)
    for (const auto& t : b.suites)
      if (s.name == t.name && s.fingerprint != t.fingerprint) {
        why = "suite '" + s.name + "' changed (its file or base scenario is not the one that campaign ran: " + s.file + ")";
        return false;
      }
  for (const auto& c : a.controllers)
    for (const auto& d : b.controllers)
      if (c.label == d.label && (c.plugin != d.plugin || c.config != d.config)) {
        why = "controller '" + c.label + "' has a different config (" + c.config + " there, " + d.config + " here)";
        return false;
      }
  return true;
}

// `a` extended by what `b` adds (b's values win for per-run settings).
Manifest merged(const Manifest& a, const Manifest& b) {
  Manifest m = a;
  m.timeout = b.timeout;
  m.shard = b.shard;
  for (const auto& t : b.suites) {
    auto it = std::find_if(m.suites.begin(), m.suites.end(), [&](const Manifest::S& s) { return s.name == t.name; });
    if (it == m.suites.end()) m.suites.push_back(t);
    else {
      it->trials = std::max(it->trials, t.trials);
      it->file = t.file;
    }
  }
  for (const auto& d : b.controllers)
    if (std::none_of(m.controllers.begin(), m.controllers.end(), [&](const ControllerSpec& c) { return c.label == d.label; }))
      m.controllers.push_back(d);
  return m;
}

int usable_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
}

std::string signal_text(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  const char* desc = strsignal(sig);
  std::string s = abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
  if (desc) {
    s += " (";
    s += desc;
    s += ")";
  }
  return s;
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600) std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

// The child's side: what a fresh trial process does before anything else.
void child_setup() {
  ::setpgid(0, 0);  // Ctrl-C at a terminal reaches the parent only; it ends the children
  const pid_t parent = ::getppid();
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a parent killed with SIGKILL takes its trials with it
  if (::getppid() != parent) ::_exit(0);
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);  // crashing controllers are expected here; no core files
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) std::signal(s, SIG_DFL);
  const int devnull = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (devnull >= 0) ::dup2(devnull, STDOUT_FILENO);  // a chatty plugin must not write into our stdout
}

// One trial in this (child) process, as one JSON line.
// `video`: a path to record the trial into ("" none); `lost_only`: only when it is not caught, by
// running it again with the video (the same trial, bit for bit, so the same outcome).
std::string run_in_child(const Scenario& s, const ControllerSpec& c, uint64_t seed, const std::string& video, bool lost_only) {
  nlohmann::json j;
  try {
    TrialOptions o;
    o.seed = seed;
    o.config = c.config;
    if (!lost_only) o.video = video;
    const TrialResult r = run_trial(s, c.plugin, o);
    if (lost_only && !video.empty() && r.outcome != Outcome::caught) {
      o.video = video;
      try {
        (void)run_trial(s, c.plugin, o);
      } catch (const std::exception& e) {
        j["video_error"] = e.what();
      }
    }
    std::vector<double> ms = r.plan_ms;
    std::sort(ms.begin(), ms.end());
    j["outcome"] = outcome_name(r.outcome);
    j["reason"] = r.reason;
    j["contact_time"] = num(r.contact_time);
    j["hand_angle"] = num(r.hand_angle);
    j["min_clearance"] = num(r.min_clearance);
    j["plans"] = r.plans;
    j["plan_ms_median"] = ms.empty() ? nlohmann::json() : nlohmann::json(ms[ms.size() / 2]);
    j["plan_ms_max"] = ms.empty() ? nlohmann::json() : nlohmann::json(ms.back());
    j["wall_ms"] = r.wall_ms;
    j["state_hash"] = hex64(r.final_hash);
    j["failure"] = r.failure;
  } catch (const std::exception& e) {
    j = nlohmann::json();
    j["outcome"] = "controller-error";
    j["reason"] = std::string("the trial could not start: ") + e.what();
  }
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

double jnum(const nlohmann::json& j, const char* k) {
  return j.contains(k) && j[k].is_number() ? j[k].get<double>() : std::nan("");
}

struct Task {
  int suite = 0, trial = 0, ctrl = 0;
};

struct Child {
  pid_t pid = -1;
  int fd = -1;
  Task task;
  std::string buf;
  Clock::time_point start;
  bool eof = false;
};

// Forks a child running `fn` (returning the text to send); the parent gets the pid and read end.
template <class Fn>
std::optional<Child> spawn(Fn&& fn) {
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) return std::nullopt;
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(p[0]);
    ::close(p[1]);
    return std::nullopt;
  }
  if (pid == 0) {
    ::close(p[0]);
    child_setup();
    std::string text;
    try {
      text = fn();
    } catch (...) {
      ::_exit(3);
    }
    write_all(p[1], text);
    ::_exit(0);
  }
  ::close(p[1]);
  Child c;
  c.pid = pid;
  c.fd = p[0];
  c.start = Clock::now();
  return c;
}

// Reads what is available; true at end of file.
bool drain(Child& c) {
  char buf[8192];
  while (true) {
    const ssize_t n = ::read(c.fd, buf, sizeof buf);
    if (n > 0) {
      c.buf.append(buf, static_cast<size_t>(n));
      continue;
    }
    if (n == 0) return true;
    if (errno == EINTR) continue;
    return errno != EAGAIN && errno != EWOULDBLOCK;
  }
}

class Progress {
 public:
  Progress(std::ostream& err, size_t total, bool enabled)
      : err_(err), total_(total), enabled_(enabled && total > 0), tty_(::isatty(STDERR_FILENO) == 1),
        start_(Clock::now()), last_(start_) {}
  void tick(size_t done, bool force = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.2 : 5.0)) return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = el > 0 ? done / el : 0;
    const std::string eta = rate > 0 ? duration_text((total_ - done) / rate) : "?";
    char stats[160];
    std::snprintf(stats, sizeof stats, "%zu/%zu trials  %.2f trials/s  elapsed %s  ETA %s", done, total_, rate,
                  duration_text(el).c_str(), done == total_ ? "0:00" : eta.c_str());
    if (tty_) {
      const int width = 28;
      const int fill = total_ ? static_cast<int>(width * done / total_) : width;
      err_ << "\r[" << std::string(fill, '#') << std::string(width - fill, '-') << "] " << stats << "   " << std::flush;
      drawn_ = true;
    } else {
      err_ << "limbwave bench: " << stats << "\n" << std::flush;
    }
  }
  void end(size_t done) {
    if (!enabled_) return;
    tick(done, true);
    if (tty_ && drawn_) err_ << "\n" << std::flush;
    drawn_ = false;
  }
  /// Clears the bar before another message.
  void clear() {
    if (tty_ && drawn_) err_ << "\r" << std::string(100, ' ') << "\r" << std::flush;
    drawn_ = false;
  }

 private:
  std::ostream& err_;
  size_t total_;
  bool enabled_, tty_, drawn_ = false;
  Clock::time_point start_, last_;
};

std::optional<std::pair<int, int>> parse_shard(const std::string& s) {
  const size_t slash = s.find('/');
  if (slash == std::string::npos) return std::nullopt;
  bool ok = true;
  const int i = parse_int<int>(s.substr(0, slash), ok), n = parse_int<int>(s.substr(slash + 1), ok);
  if (!ok || n < 1 || i < 1 || i > n) return std::nullopt;
  return std::pair(i, n);
}

}  // namespace

// Where a suite or scenario NAME is looked for, in order: the current folder's assets/KIND (a
// checkout), KIND/ under each folder of $LIMBWAVE_DATA_PATH (':'-separated), the assets installed
// next to this executable (PREFIX/share/limbwave), the install prefix it was built for, and the
// source tree it was built from.
std::vector<std::string> data_dirs(const std::string& kind) {
  std::vector<std::string> d = {"assets/" + kind};
  if (const char* env = std::getenv("LIMBWAVE_DATA_PATH"); env && *env) {
    std::stringstream ss(env);
    for (std::string part; std::getline(ss, part, ':');)
      if (!part.empty()) d.push_back(part + "/" + kind);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) d.push_back((exe.parent_path() / ".." / "share" / "limbwave" / "assets" / kind).lexically_normal().string());
  d.push_back(LIMBWAVE_ASSETS_INSTALL_DIR "/" + kind);
  d.push_back(LIMBWAVE_ASSETS_SOURCE_DIR "/" + kind);
  return d;
}

std::string resolve_data_file(const std::string& kind, const std::string& arg) {
  std::error_code ec;
  if (fs::is_regular_file(arg, ec)) return arg;
  if (arg.find('/') == std::string::npos) {
    const std::string name = arg + (fs::path(arg).extension() == ".yaml" ? "" : ".yaml");
    for (const std::string& dir : data_dirs(kind))
      if (const std::string p = dir + "/" + name; fs::is_regular_file(p, ec)) return p;
  }
  return {};
}

namespace {
std::vector<std::string> suite_dirs() { return data_dirs("suites"); }
std::string resolve_suite(const std::string& arg) { return resolve_data_file("suites", arg); }

// The summary files of a set of rows; false (with a message) if one cannot be written.
bool write_summary(const fs::path& dir, const std::vector<TrialRow>& rows, uint64_t seed, std::ostream& out,
                   std::ostream& err) {
  const auto groups = summarize(rows);
  const auto suites = summarize_suites(rows);
  bool ok = write_atomic(dir / "summary.json", json_text(summary_json(groups, suites, seed), 2));
  const std::string md = summary_markdown(groups, suites, seed);
  ok = write_atomic(dir / "summary.md", md) && ok;
  ok = write_catch_rate_chart(groups, (dir / "catch_rates.png").string()) && ok;
  ReportInputs rep;
  rep.rows = rows;
  rep.seed = seed;
  {
    std::ifstream png(dir / "catch_rates.png", std::ios::binary);
    rep.chart_png.assign(std::istreambuf_iterator<char>(png), std::istreambuf_iterator<char>());
    std::ifstream man(dir / "campaign.json");
    rep.manifest = nlohmann::ordered_json::parse(man, nullptr, false);
    if (rep.manifest.is_discarded()) rep.manifest = nullptr;
  }
  std::error_code ec;
  for (const TrialRow& r : rows)
    if (const std::string v = video_file_name(r.suite, r.controller, r.trial); fs::is_regular_file(dir / v, ec))
      rep.videos[r.suite + '\n' + r.controller + '\n' + std::to_string(r.trial)] = v;
  ok = write_atomic(dir / "report.html", report_html(rep)) && ok;
  if (!ok) err << "limbwave bench: cannot write the summary files in " << dir.string() << "\n";
  out << md << "\n"
      << "rows: " << (dir / "trials.csv").string() << "\nsummary: " << (dir / "summary.json").string() << ", "
      << (dir / "summary.md").string() << "\nchart: " << (dir / "catch_rates.png").string()
      << "\nreport: " << (dir / "report.html").string() << "\n";
  return ok;
}

std::string row_key(const TrialRow& r) { return r.suite + '\n' + r.controller + '\n' + std::to_string(r.trial); }

// The row without its timing columns (what two runs of one trial must agree on).
std::string row_identity(TrialRow r) {
  r.plan_ms_median = r.plan_ms_max = r.wall_ms = std::nan("");
  return csv_line(r);
}

bool write_sorted_csv(const fs::path& path, std::vector<TrialRow> rows) {
  sort_rows(rows);
  std::string text = csv_header_line();
  for (const TrialRow& r : rows) text += csv_line(r);
  return write_atomic(path, text);
}

}  // namespace

std::optional<std::string> normalise_config(const std::string& text, std::string& why) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object()) {
      why = "must be a JSON object, e.g. {\"replan_period\": 0.05}";
      return std::nullopt;
    }
    if (const std::string dup = duplicate_json_key(text); !dup.empty()) {
      why = "names the key '" + dup + "' twice (JSON keeps only the last; say it once)";
      return std::nullopt;
    }
    return j.dump();
  } catch (const std::exception& e) {
    why = std::string("is not valid JSON: ") + e.what();
    return std::nullopt;
  }
}

namespace {

constexpr const char* kMe = "limbwave bench: ";

// What a campaign runs: the command line, completed from campaign.json on --resume.
struct CampaignDef {
  fs::path dir;
  std::optional<Manifest> old;  // campaign.json of an earlier run into dir
  std::vector<std::string> suite_args, sets;
  std::vector<ControllerSpec> ctrls;
  std::vector<SuiteEntry> suites;
  uint64_t seed = 0;
  double timeout = 120;
  std::optional<std::string> shard_text;
  int shard_i = 1, shard_n = 1, jobs = 1;
  std::string videos;  // "", "lost" or "all"
};

// The stages below return 0 to go on, else the exit status, with the message written to err.

// The arguments, the earlier campaign.json and the controllers with their configs.
int read_definition(const CampaignArgs& a, CampaignDef& d, std::ostream& err) {
  if (a.out.empty()) {
    err << kMe << "--out DIR is required\n";
    return 2;
  }
  d.dir = a.out;
  std::error_code ec;
  if (fs::exists(d.dir / "campaign.json", ec)) {
    std::string why;
    d.old = read_manifest(d.dir, why);
    if (!d.old) {
      err << kMe << why << "\n";
      return 2;
    }
  } else if (a.resume) {
    err << kMe << "--resume: " << (d.dir / "campaign.json").string()
        << " does not exist (nothing to resume; run the campaign with --suite and --controllers first)\n";
    return 2;
  }
  d.suite_args = a.suites;
  std::vector<std::string> labels = a.controllers;
  std::map<std::string, std::string> configs;  // label → normalised JSON
  d.sets = a.sets;
  if (a.resume) {
    if (d.suite_args.empty())
      for (const auto& s : d.old->suites) d.suite_args.push_back(s.file);
    if (labels.empty())
      for (const auto& c : d.old->controllers) {
        labels.push_back(c.label);
        configs[c.label] = c.config;
      }
    if (d.sets.empty()) d.sets = d.old->sets;
  }
  if (d.suite_args.empty() || labels.empty()) {
    err << kMe << "give --suite and --controllers (or --resume with --out of an existing campaign)\n";
    return 2;
  }
  d.seed = a.seed ? *a.seed : (a.resume ? d.old->seed : 0);
  d.timeout = a.timeout ? *a.timeout : (a.resume ? d.old->timeout : 120.0);
  if (!(d.timeout > 0)) {
    err << kMe << "--timeout must be > 0 s\n";
    return 2;
  }
  d.shard_text = a.shard ? a.shard : (a.resume ? d.old->shard : std::nullopt);
  if (d.shard_text) {
    const auto sh = parse_shard(*d.shard_text);
    if (!sh) {
      err << kMe << "--shard must be k/n with 1 <= k <= n (e.g. 3/8), got '" << *d.shard_text << "'\n";
      return 2;
    }
    std::tie(d.shard_i, d.shard_n) = *sh;
    if (d.shard_n == 1) d.shard_text.reset();
  }
  d.jobs = a.jobs ? *a.jobs : usable_cores();
  d.videos = a.videos == "none" ? std::string() : a.videos;
  if (!d.videos.empty() && d.videos != "lost" && d.videos != "all") {
    err << kMe << "--videos must be none, lost or all (not '" << a.videos << "')\n";
    return 2;
  }
  if (d.jobs < 1) {
    err << kMe << "--jobs must be >= 1\n";
    return 2;
  }
  if (a.trials && *a.trials < 0) {
    err << kMe << "--trials must be >= 0\n";
    return 2;
  }
  for (const std::string& l : labels) {
    if (const auto bad = text::bad_text_byte(l)) {
      err << kMe << "bad controller '" << l << "': " << bad->why << " at byte " << bad->offset + 1
          << " (a label names rows, campaign.json and the summaries, which are UTF-8 text)\n";
      return 2;
    }
    if (l.empty() || l.find_first_of(", \t\"=") != std::string::npos || plugin_of(l).empty()) {
      err << kMe << "bad controller '" << l << "' (a plugin name or path, optionally with @tag: gcm-h2, test-faulty@crash)\n";
      return 2;
    }
    if (std::any_of(d.ctrls.begin(), d.ctrls.end(), [&](const ControllerSpec& c) { return c.label == l; })) {
      err << kMe << "controller '" << l << "' is listed twice (give a second config a tag: " << l << "@b)\n";
      return 2;
    }
    d.ctrls.push_back({l, plugin_of(l), configs.count(l) ? configs[l] : "{}"});
  }
  for (const auto& [label_, text] : a.configs) {
    const std::string& label = label_;  // a reference the lambda may capture (clang 14 cannot capture bindings)
    auto it = std::find_if(d.ctrls.begin(), d.ctrls.end(), [&](const ControllerSpec& c) { return c.label == label; });
    if (it == d.ctrls.end()) {
      err << kMe << "a config is given for '" << label << "', which is not in --controllers\n";
      return 2;
    }
    std::string why;
    const auto norm = normalise_config(text, why);
    if (!norm) {
      err << kMe << "the config of '" << label << "' " << why << "\n";
      return 2;
    }
    it->config = *norm;
  }
  return 0;
}

// The suites: loaded, and trial 0 of each drawn (a suite that cannot draw is bad input).
int load_suites(const CampaignArgs& a, CampaignDef& d, std::ostream& err) {
  for (const std::string& arg : d.suite_args) {
    const std::string file = resolve_suite(arg);
    if (file.empty()) {
      err << kMe << "unknown suite '" << arg << "': no such file";
      if (arg.find('/') == std::string::npos) {
        err << ", nor " << arg << (fs::path(arg).extension() == ".yaml" ? "" : ".yaml") << " in";
        for (const std::string& dir : suite_dirs()) err << " " << dir;
      }
      err << "\n";
      return 2;
    }
    LoadSuiteResult r = load_suite_file(file, d.sets);
    if (!r.ok()) {
      err << r.report() << kMe << "suite file " << file << " is invalid (see above; `limbwave validate " << file << "` checks it)\n";
      return 2;
    }
    SuiteEntry e;
    e.file = file;
    e.suite = std::move(*r.suite);
    if (std::any_of(d.suites.begin(), d.suites.end(), [&](const SuiteEntry& x) { return x.suite.name == e.suite.name; })) {
      err << kMe << "two suites are named '" << e.suite.name << "' (" << file << ")\n";
      return 2;
    }
    e.trials = a.trials ? *a.trials : e.suite.trials;
    if (!a.trials && a.resume)
      for (const auto& s : d.old->suites)
        if (s.name == e.suite.name) e.trials = s.trials;
    try {
      e.first = draw(e.suite, 0, d.seed);
    } catch (const SuiteError& x) {
      err << kMe << x.what() << "\n";
      return 2;
    }
    d.suites.push_back(std::move(e));
  }
  return 0;
}

// The controllers: loaded and created once each on every suite's trial 0, in a child (the parent
// stays fork-clean, and a controller that crashes or hangs when created is reported, not fatal).
int check_controllers(const CampaignDef& d, std::ostream& err) {
  auto check = spawn([&]() {
    std::string lines;
    for (const ControllerSpec& c : d.ctrls) {
      nlohmann::json j;
      try {
        ControllerPlugin::load(c.plugin);
      } catch (const std::exception& e) {
        j["error"] = "unknown controller '" + c.plugin + "': " + e.what();
        lines += j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
        continue;
      }
      for (const SuiteEntry& s : d.suites) try {
          ControllerInstance inst(ControllerPlugin::load(c.plugin), s.first.scenario, c.config);
        } catch (const std::exception& e) {
          j["error"] = "controller '" + c.label + "' with config " + c.config + " cannot run suite '" + s.suite.name + "': " + e.what();
          lines += j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
          break;
        }
    }
    return lines;
  });
  if (!check) {
    err << kMe << "cannot fork: " << std::strerror(errno) << "\n";
    return 1;
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(std::max(d.timeout, 30.0));
  bool done = false;
  while (!done) {
    pollfd p{check->fd, POLLIN, 0};
    ::poll(&p, 1, 100);
    done = drain(*check);
    if (!done && Clock::now() > deadline) {
      ::kill(check->pid, SIGKILL);
      break;
    }
  }
  ::close(check->fd);
  int status = 0;
  ::waitpid(check->pid, &status, 0);
  std::istringstream in(check->buf);
  std::string line;
  bool bad = false;
  while (std::getline(in, line)) {
    try {
      err << kMe << nlohmann::json::parse(line).at("error").get<std::string>() << "\n";
    } catch (const std::exception&) {
      err << kMe << "garbled controller check: " << line << "\n";
    }
    bad = true;
  }
  if (!bad && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    err << kMe << "checking the controllers failed: the check process "
        << (WIFSIGNALED(status) ? "was killed by " + signal_text(WTERMSIG(status)) : "exited with status " + std::to_string(WEXITSTATUS(status)))
        << " (a controller crashes or hangs when it loads or is created)\n";
    bad = true;
  }
  return bad ? 2 : 0;
}

// The campaign's files in its (locked) directory: campaign.json, checked against an earlier run
// and merged with it; trials.csv read (the rows already done) and opened for appending.
struct CampaignFiles {
  fs::path csv;
  int fd = -1;
  std::vector<TrialRow> rows;
  std::set<std::string> done;  // row_key of every row already recorded
};

int open_files(CampaignDef& d, CampaignFiles& f, std::ostream& err) {
  std::error_code ec;
  if (!d.old && fs::exists(d.dir / "campaign.json", ec)) {
    // Written by a campaign that finished between our first look and the lock: judge it as well.
    std::string why;
    d.old = read_manifest(d.dir, why);
    if (!d.old) {
      err << kMe << why << "\n";
      return 2;
    }
  }
  Manifest now;
  now.seed = d.seed;
  now.sets = d.sets;
  now.shard = d.shard_text;
  now.timeout = d.timeout;
  for (const SuiteEntry& s : d.suites)
    now.suites.push_back({s.suite.name, fs::absolute(s.file).lexically_normal().string(), s.suite.fingerprint, s.trials});
  now.controllers = d.ctrls;
  if (d.old) {
    std::string why;
    if (!compatible(*d.old, now, why)) {
      err << kMe << d.dir.string() << " holds a different campaign: " << why
          << ". Use another --out, or the arguments of that campaign (--resume takes them from its campaign.json).\n";
      return 2;
    }
    now = merged(*d.old, now);
  }
  if (!write_atomic(d.dir / "campaign.json", json_text(manifest_json(now), 2))) {
    err << kMe << "cannot write " << (d.dir / "campaign.json").string() << "\n";
    return 1;
  }
  if (!d.videos.empty() && (fs::create_directories(d.dir / "videos", ec), !fs::is_directory(d.dir / "videos", ec))) {
    err << kMe << "cannot create " << (d.dir / "videos").string() << " for --videos" << (ec ? ": " + ec.message() : "") << "\n";
    return 1;
  }
  f.csv = d.dir / "trials.csv";
  TrialsFile tf = read_trials_csv(f.csv.string(), true);
  if (!tf.errors.empty()) {
    for (const std::string& e : tf.errors) err << kMe << e << "\n";
    err << kMe << f.csv.string() << " is damaged beyond a truncated last line; move it away to start over\n";
    return 2;
  }
  if (tf.dropped_bytes)
    err << kMe << "dropped a truncated last line (" << tf.dropped_bytes << " bytes) of " << f.csv.string() << ": that trial runs again\n";
  for (TrialRow& r : tf.rows)
    if (f.done.insert(row_key(r)).second) f.rows.push_back(std::move(r));
  f.fd = ::open(f.csv.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (f.fd < 0) {
    err << kMe << "cannot open " << f.csv.string() << ": " << std::strerror(errno) << "\n";
    return 1;
  }
  struct stat st{};
  if (::fstat(f.fd, &st) == 0 && st.st_size == 0 && !(write_all(f.fd, csv_header_line()) && ::fdatasync(f.fd) == 0)) {
    err << kMe << "cannot write " << f.csv.string() << "\n";
    ::close(f.fd);
    f.fd = -1;
    return 1;
  }
  return 0;
}

// The tasks not yet recorded, trial-major, so a campaign stopped early is balanced over suites and
// controllers; `skipped` counts the recorded ones.
std::vector<Task> make_tasks(const CampaignDef& d, const std::set<std::string>& done, size_t& skipped) {
  std::vector<Task> tasks;
  int max_trials = 0;
  for (const SuiteEntry& s : d.suites) max_trials = std::max(max_trials, s.trials);
  skipped = 0;
  for (int i = 0; i < max_trials; ++i) {
    if (i % d.shard_n != d.shard_i - 1) continue;
    for (int s = 0; s < static_cast<int>(d.suites.size()); ++s) {
      if (i >= d.suites[s].trials) continue;
      for (int c = 0; c < static_cast<int>(d.ctrls.size()); ++c) {
        TrialRow probe;
        probe.suite = d.suites[s].suite.name;
        probe.controller = d.ctrls[c].label;
        probe.trial = i;
        if (done.count(row_key(probe))) ++skipped;
        else tasks.push_back({s, i, c});
      }
    }
  }
  return tasks;
}

// The row of a trial child that ended: its JSON line, or what killed it. The seed, scenario and
// overrides are the parent's (it drew them). `warning`: a message about the row that stands (its
// video could not be written).
TrialRow row_of_child(const Child& c, int status, bool timed_out, double timeout, std::string& warning) {
  TrialRow r;
  const double wall = std::chrono::duration<double, std::milli>(Clock::now() - c.start).count();
  r.wall_ms = wall;
  const auto line_end = c.buf.find('\n');
  if (timed_out) {
    r.outcome = "timeout";
    std::ostringstream why;
    why << "no result after the --timeout of " << timeout << " s of wall time: the trial process was killed (the controller or the simulation hangs)";
    r.reason = why.str();
  } else if (WIFSIGNALED(status)) {
    r.outcome = "controller-error";
    r.reason = "the trial process was killed by " + signal_text(WTERMSIG(status)) + ": a crash in the controller (or in the simulation)";
  } else if (line_end == std::string::npos || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    r.outcome = "controller-error";
    r.reason = "the trial process exited with status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
               " without a result (a controller that calls exit()?)";
  } else {
    try {
      const nlohmann::json j = nlohmann::json::parse(c.buf.substr(0, line_end));
      r.outcome = j.at("outcome").get<std::string>();
      r.reason = j.at("reason").get<std::string>();
      r.contact_time = jnum(j, "contact_time");
      r.hand_angle = jnum(j, "hand_angle");
      r.min_clearance = jnum(j, "min_clearance");
      r.plans = j.contains("plans") && j["plans"].is_number() ? j["plans"].get<int>() : -1;
      r.plan_ms_median = jnum(j, "plan_ms_median");
      r.plan_ms_max = jnum(j, "plan_ms_max");
      if (j.contains("wall_ms") && j["wall_ms"].is_number()) r.wall_ms = j["wall_ms"].get<double>();
      r.state_hash = j.value("state_hash", "");
      r.failure = j.value("failure", "");
      if (j.contains("video_error")) warning = j.value("video_error", "");  // the row stands; only its video is missing
    } catch (const std::exception& e) {
      r = TrialRow{};
      r.wall_ms = wall;
      r.outcome = "controller-error";
      r.reason = std::string("the trial process sent a garbled result: ") + e.what();
    }
  }
  return r;
}

// The run: up to `jobs` trial children at once, each row appended (and fsynced) as its child ends,
// interrupted cleanly on SIGINT/SIGTERM/SIGHUP (the signal handlers are installed for its life).
class TaskPool {
 public:
  TaskPool(const CampaignDef& d, CampaignFiles& f, const std::vector<Task>& tasks, bool progress, std::ostream& err)
      : d_(d), f_(f), tasks_(tasks), err_(err), progress_(err, tasks.size(), progress) {
    struct sigaction sa{};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    g_interrupted = 0;
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
    ::sigaction(SIGHUP, &sa, &old_hup_);
  }
  ~TaskPool() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
    ::sigaction(SIGHUP, &old_hup_, nullptr);
  }
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  void run() {
    while (true) {
      start_children();
      if (running_.empty()) break;
      if (g_interrupted) {
        kill_all();
        break;
      }
      wait_for_children();
      reap();
      progress_.tick(finished_);
    }
    progress_.end(finished_);
  }
  int rc() const { return rc_; }
  size_t finished() const { return finished_; }
  bool complete() const { return !g_interrupted && !stop_ && finished_ == tasks_.size(); }

 private:
  // Draws are per (suite, trial) and the tasks of one trial are consecutive: one cached draw; each
  // child's seed, scenario name and overrides are kept by pid for its row.
  void start_children() {
    while (!stop_ && !g_interrupted && running_.size() < static_cast<size_t>(d_.jobs) && next_ < tasks_.size()) {
      const Task t = tasks_[next_];
      if (draw_key_ != std::pair(t.suite, t.trial)) {
        try {
          current_ = t.trial == 0 ? d_.suites[t.suite].first : draw(d_.suites[t.suite].suite, t.trial, d_.seed);
          draw_key_ = {t.suite, t.trial};
        } catch (const SuiteError& e) {
          fail(e.what(), 2);
          return;
        }
      }
      const ControllerSpec& cs = d_.ctrls[t.ctrl];
      const std::string video =
          d_.videos.empty() ? std::string() : (d_.dir / video_file_name(d_.suites[t.suite].suite.name, cs.label, t.trial)).string();
      const bool lost_only = d_.videos == "lost";
      auto child = spawn([&]() { return run_in_child(current_.scenario, cs, current_.noise_seed, video, lost_only); });
      if (!child) {
        fail(std::string("cannot fork: ") + std::strerror(errno), 1);
        return;
      }
      child->task = t;
      ::fcntl(child->fd, F_SETFL, O_NONBLOCK);
      drawn_[child->pid] = {current_.noise_seed, current_.scenario.name, current_.overrides_text()};
      running_.push_back(std::move(*child));
      ++next_;
    }
  }

  void fail(const std::string& why, int rc) {
    progress_.clear();
    err_ << kMe << why << "\n";
    rc_ = rc;
    stop_ = true;
  }

  void kill_all() {
    for (Child& c : running_) ::kill(c.pid, SIGKILL);
    for (Child& c : running_) {
      ::waitpid(c.pid, nullptr, 0);
      if (c.fd >= 0) ::close(c.fd);
    }
    running_.clear();
  }

  // Sleeps until output, a deadline, or the next progress tick.
  void wait_for_children() {
    const auto now = Clock::now();
    double wait_ms = 1000;
    std::vector<pollfd> fds;
    for (const Child& c : running_) {
      const double left = d_.timeout * 1000 - std::chrono::duration<double, std::milli>(now - c.start).count();
      wait_ms = std::min(wait_ms, std::max(0.0, left));
      if (c.eof) wait_ms = std::min(wait_ms, 5.0);
      else fds.push_back({c.fd, POLLIN, 0});
    }
    ::poll(fds.data(), fds.size(), static_cast<int>(std::ceil(wait_ms)));
  }

  // Reads what the children sent; records each one that ended or ran out of time.
  void reap() {
    for (size_t k = 0; k < running_.size();) {
      Child& c = running_[k];
      if (!c.eof && drain(c)) {
        c.eof = true;
        ::close(c.fd);
        c.fd = -1;
      }
      int status = 0;
      bool ended = false, timed_out = false;
      if (c.eof && ::waitpid(c.pid, &status, WNOHANG) == c.pid) ended = true;
      if (!ended && std::chrono::duration<double>(Clock::now() - c.start).count() > d_.timeout) {
        ::kill(c.pid, SIGKILL);
        ::waitpid(c.pid, &status, 0);
        if (c.fd >= 0) ::close(c.fd);
        ended = timed_out = true;
      }
      if (!ended) {
        ++k;
        continue;
      }
      std::string warning;
      TrialRow r = row_of_child(c, status, timed_out, d_.timeout, warning);
      if (!warning.empty()) {
        progress_.clear();
        err_ << kMe << "no video of " << d_.suites[c.task.suite].suite.name << " trial " << c.task.trial << " with "
             << d_.ctrls[c.task.ctrl].label << ": " << warning << "\n";
      }
      const auto& [nseed, scen, ovr] = drawn_[c.pid];
      r.seed = nseed;
      r.scenario = scen;
      r.overrides = ovr;
      drawn_.erase(c.pid);
      if (rc_ != 1) record(c, std::move(r));  // after a failed write, stop writing
      running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }

  void record(const Child& c, TrialRow r) {
    r.suite = d_.suites[c.task.suite].suite.name;
    r.controller = d_.ctrls[c.task.ctrl].label;
    r.trial = c.task.trial;
    if (!write_all(f_.fd, csv_line(r)) || ::fdatasync(f_.fd) != 0) fail("cannot append to " + f_.csv.string() + ": " + std::strerror(errno), 1);
    f_.rows.push_back(std::move(r));
    ++finished_;
  }

  const CampaignDef& d_;
  CampaignFiles& f_;
  const std::vector<Task>& tasks_;
  std::ostream& err_;
  Progress progress_;
  struct sigaction old_int_{}, old_term_{}, old_hup_{};
  std::vector<Child> running_;
  size_t next_ = 0, finished_ = 0;
  int rc_ = 0;
  bool stop_ = false;
  std::pair<int, int> draw_key_{-1, -1};
  TrialDraw current_;
  std::map<pid_t, std::tuple<uint64_t, std::string, std::string>> drawn_;  // pid → seed, scenario, overrides
};

}  // namespace

int run_campaign(const CampaignArgs& a, std::ostream& out, std::ostream& err) {
  CampaignDef d;
  if (const int rc = read_definition(a, d, err)) return rc;
  if (const int rc = load_suites(a, d, err)) return rc;
  if (const int rc = check_controllers(d, err)) return rc;
  std::error_code ec;
  fs::create_directories(d.dir, ec);
  if (ec) {
    err << kMe << "cannot create " << d.dir.string() << ": " << ec.message() << "\n";
    return 2;
  }
  const FolderLock lock(d.dir);
  if (!lock.held()) {
    err << kMe << "cannot use " << d.dir.string() << ": " << lock.why() << "\n";
    return 2;
  }
  CampaignFiles f;
  if (const int rc = open_files(d, f, err)) return rc;
  size_t skipped = 0;
  const std::vector<Task> tasks = make_tasks(d, f.done, skipped);
  if (a.progress)
    err << kMe << tasks.size() << " trial(s) to run" << (skipped ? " (" + std::to_string(skipped) + " already in " + f.csv.string() + ")" : "")
        << ", " << d.jobs << " job(s), timeout " << d.timeout << " s" << (d.shard_text ? ", shard " + *d.shard_text : "") << "\n";
  int rc = 0;
  bool complete = false;
  size_t finished = 0;
  {
    TaskPool pool(d, f, tasks, a.progress, err);
    pool.run();
    rc = pool.rc();
    complete = pool.complete();
    finished = pool.finished();
  }
  ::close(f.fd);
  if (complete && !write_sorted_csv(f.csv, f.rows)) {
    err << kMe << "cannot rewrite " << f.csv.string() << " sorted (the unsorted rows are intact)\n";
    rc = 1;
  }
  if (!write_summary(d.dir, f.rows, d.seed, out, err) && rc == 0) rc = 1;
  if (g_interrupted) {
    err << kMe << "interrupted: " << finished << " of " << tasks.size()
        << " trial(s) recorded; run the same command again (or with --resume) to continue\n";
    return 1;
  }
  return rc;
}

int merge_campaigns(const std::vector<std::string>& dirs, const std::string& out_dir, std::ostream& out,
                    std::ostream& err) {
  const char* me = "limbwave bench merge: ";
  if (dirs.empty() || out_dir.empty()) {
    err << me << "give the shard directories and --out DIR\n";
    return 2;
  }
  std::optional<Manifest> all;
  std::map<std::string, TrialRow> rows;
  for (const std::string& d : dirs) {
    std::string why;
    const auto m = read_manifest(d, why);
    if (!m) {
      err << me << why << "\n";
      return 2;
    }
    if (all && !compatible(*all, *m, why)) {
      err << me << d << " is not a shard of the same campaign as " << dirs.front() << ": " << why << "\n";
      return 2;
    }
    all = all ? merged(*all, *m) : *m;
    const TrialsFile t = read_trials_csv((fs::path(d) / "trials.csv").string(), false);
    if (!t.errors.empty()) {
      for (const std::string& e : t.errors) err << me << e << "\n";
      return 2;
    }
    if (t.dropped_bytes)
      err << me << "ignoring a truncated last line of " << (fs::path(d) / "trials.csv").string()
          << " (resume that shard to complete it)\n";
    for (const TrialRow& r : t.rows) {
      const auto [it, fresh] = rows.emplace(row_key(r), r);
      if (!fresh && row_identity(it->second) != row_identity(r)) {
        err << me << "conflicting rows for suite " << r.suite << ", controller " << r.controller << ", trial " << r.trial
            << " (" << it->second.outcome << " vs " << r.outcome << "): these directories disagree on one trial\n";
        return 2;
      }
    }
  }
  all->shard.reset();
  std::vector<TrialRow> v;
  for (auto& [k, r] : rows) v.push_back(r);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    err << me << "cannot create " << out_dir << ": " << ec.message() << "\n";
    return 2;
  }
  const FolderLock lock(out_dir);
  if (!lock.held()) {
    err << me << "cannot use " << out_dir << ": " << lock.why() << "\n";
    return 2;
  }
  const fs::path o = out_dir;
  if (!write_atomic(o / "campaign.json", json_text(manifest_json(*all), 2)) || !write_sorted_csv(o / "trials.csv", v)) {
    err << me << "cannot write into " << out_dir << "\n";
    return 1;
  }
  size_t expected = 0;
  for (const auto& s : all->suites) expected += static_cast<size_t>(s.trials) * all->controllers.size();
  if (v.size() < expected)
    err << me << "note: " << v.size() << " of " << expected << " trials present (a shard is missing or unfinished)\n";
  return write_summary(o, v, all->seed, out, err) ? 0 : 1;
}

// ---------------------------------------------------------------- one trial, isolated (limbwave run)

std::string duplicate_json_key(const std::string& text) {
  std::vector<std::set<std::string>> open;  // the keys of each object being parsed, innermost last
  std::string dup;
  try {
    const nlohmann::json parsed = nlohmann::json::parse(text, [&](int, nlohmann::json::parse_event_t ev, nlohmann::json& v) {
      if (ev == nlohmann::json::parse_event_t::object_start) open.emplace_back();
      else if (ev == nlohmann::json::parse_event_t::object_end && !open.empty()) open.pop_back();
      else if (ev == nlohmann::json::parse_event_t::key && !open.empty() && !open.back().insert(v.get<std::string>()).second &&
               dup.empty())
        dup = v.get<std::string>();
      return true;
    });
    (void)parsed;  // only the keys mattered
  } catch (const std::exception&) {
    return {};  // not JSON: the caller's parse says so
  }
  return dup;
}

bool write_file_checked(const std::string& path, const std::string& text, std::string& why) {
  struct stat st{};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) {
    why = "is a directory";
    return false;
  }
  if (exists && !S_ISREG(st.st_mode)) {
    // A device or a FIFO cannot be replaced by a rename (nor should it be, as root): write into it.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    const bool ok = fd >= 0 && write_all(fd, text);
    why = std::strerror(errno);
    if (fd >= 0 && ::close(fd) != 0 && ok) {
      why = std::strerror(errno);
      return false;
    }
    return ok;
  }
  // The temporary is this process's own, so two runs writing the same file cannot mix their bytes.
  const fs::path tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    why = std::strerror(errno);
    return false;
  }
  bool ok = write_all(fd, text) && ::fsync(fd) == 0;
  if (!ok) why = std::strerror(errno);
  if (::close(fd) != 0 && ok) {
    ok = false;
    why = std::strerror(errno);
  }
  if (ok && ::rename(tmp.c_str(), path.c_str()) != 0) {
    ok = false;
    why = std::strerror(errno);
  }
  if (!ok) {
    ::unlink(tmp.c_str());
    return false;
  }
  fsync_dir(fs::path(path).parent_path());
  return true;
}

IsolatedTrial run_trial_isolated(const Scenario& s, const std::string& controller, const TrialOptions& opt) {
  // The child's message: {"record": …, "video_frames": n} or {"error": "…"} for a trial that
  // could not start (a bad controller name or config: bad input, not an outcome).
  auto child = spawn([&]() {
    nlohmann::ordered_json m;
    try {
      const TrialResult r = run_trial(s, controller, opt);
      m["record"] = result_json(r, true);
      m["video_frames"] = r.video_frames;
      if (opt.trace) m["trace"] = r.trace_csv;
    } catch (const std::exception& e) {
      m = nlohmann::ordered_json();
      m["error"] = e.what();
    }
    return m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  });
  IsolatedTrial out;
  if (!child) {
    out.error = std::string("cannot fork: ") + std::strerror(errno);
    return out;
  }
  // The child checks the timeout itself between steps (and then reports a proper timeout with
  // what it measured); this deadline is for a step that never returns.
  const double deadline = opt.wall_timeout > 0 ? opt.wall_timeout + 1.0 : 0.0;
  int status = 0;
  bool timed_out = false;
  ::fcntl(child->fd, F_SETFL, O_NONBLOCK);
  while (!child->eof) {
    double wait_ms = 1000;
    if (deadline > 0) {
      const double left = deadline - std::chrono::duration<double>(Clock::now() - child->start).count();
      if (left <= 0) {
        timed_out = true;
        break;
      }
      wait_ms = std::min(wait_ms, left * 1000);
    }
    pollfd pfd{child->fd, POLLIN, 0};
    ::poll(&pfd, 1, static_cast<int>(std::ceil(wait_ms)));
    child->eof = drain(*child);
  }
  if (timed_out) ::kill(child->pid, SIGKILL);
  ::close(child->fd);
  ::waitpid(child->pid, &status, 0);

  TrialResult fault;  // the record of a trial whose process gave none
  fault.scenario = s.name;
  fault.controller = controller;
  fault.config = opt.config;
  fault.seed = opt.seed;
  fault.overrides = opt.overrides;
  fault.outcome = Outcome::controller_error;
  fault.wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - child->start).count();
  const auto line_end = child->buf.find('\n');
  if (timed_out) {
    fault.outcome = Outcome::timeout;
    std::ostringstream why;
    why << "no result after the timeout of " << opt.wall_timeout
        << " s of wall time: the trial process was killed (the controller or the simulation hangs inside a step)";
    fault.reason = why.str();
  } else if (WIFSIGNALED(status)) {
    fault.reason = "the trial process was killed by " + signal_text(WTERMSIG(status)) +
                   ": a crash in the controller (or in the simulation)";
  } else if (line_end == std::string::npos || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fault.reason = "the trial process exited with status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                   " without a result (a controller that calls exit()?)";
  } else {
    try {
      const nlohmann::ordered_json m = nlohmann::ordered_json::parse(child->buf.substr(0, line_end));
      if (m.contains("error")) {
        out.error = m["error"].get<std::string>();
        return out;
      }
      out.started = true;
      out.record = m.at("record");
      out.video_frames = m.value("video_frames", 0);
      out.trace_csv = m.value("trace", "");
      return out;
    } catch (const std::exception& e) {
      fault.reason = std::string("the trial process sent a garbled result: ") + e.what();
    }
  }
  out.started = true;
  out.record = result_json(fault, true);
  out.record["steps"] = nullptr;  // unknown: the process that counted them is gone
  out.record["sim_time"] = nullptr;
  out.record["final_state_hash"] = nullptr;
  return out;
}

}  // namespace limbwave::sim
