// report.html: one self-contained page per campaign (campaign.hpp, report_html). Everything it
// shows is computed from the rows by the same summarize()/summarize_suites() as summary.md; the
// chart is embedded as a data: URL, so the file can be mailed or attached as it is.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "limbwave/sim/campaign.hpp"

namespace limbwave::sim {

namespace {

std::string esc(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (const char c : s) switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  return o;
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int k = 3; k >= 0; --k) o += t[(v >> (6 * k)) & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16;
    o += t[(v >> 18) & 63];
    o += t[(v >> 12) & 63];
    o += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8);
    o += t[(v >> 18) & 63];
    o += t[(v >> 12) & 63];
    o += t[(v >> 6) & 63];
    o += '=';
  }
  return o;
}

std::string fix(double x, int d) {
  if (!std::isfinite(x)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", d, x);
  return b;
}
std::string pc(double p) { return std::isfinite(p) ? fix(100 * p, 1) + "%" : "–"; }

// A word a POSIX shell passes through unchanged.
std::string sh(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string("@%+=:,./_-").find(c) != std::string::npos;
  });
  if (plain) return s;
  std::string o = "'";
  for (const char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::vector<std::string> split_overrides(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  while (a < s.size()) {
    size_t b = s.find("; ", a);
    if (b == std::string::npos) b = s.size();
    if (b > a) out.push_back(s.substr(a, b - a));
    a = b + 2;
  }
  return out;
}

const char* kStyle = R"(
body{font:14px/1.45 system-ui,-apple-system,"DejaVu Sans",sans-serif;margin:24px auto;max-width:1180px;padding:0 16px;color:#222}
h1{font-size:22px;margin:0 0 4px}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid #ddd;padding-bottom:3px}
h3{font-size:15px;margin:18px 0 6px}.meta{color:#555;margin-bottom:14px}
table{border-collapse:collapse;margin:6px 0 10px;font-variant-numeric:tabular-nums}
th,td{border-bottom:1px solid #e6e6e6;padding:3px 9px;text-align:right;vertical-align:top}
th{background:#f4f4f4;font-weight:600}td.l,th.l{text-align:left}
.bar{display:inline-block;height:10px;background:#4a7fb5;vertical-align:middle;margin-right:6px}
.best{font-weight:700}.sig{background:#fff3c4}.gap{color:#b00020;font-weight:600}.ok{color:#1b7f3b}
code{font:12px ui-monospace,"DejaVu Sans Mono",monospace;word-break:break-all}
details{margin:4px 0}summary{cursor:pointer}img.chart{max-width:100%;border:1px solid #eee}
.note{color:#555;font-size:13px}
)";

}  // namespace

std::string video_file_name(const std::string& suite, const std::string& controller, int trial) {
  std::string n = suite + "__" + controller + "__" + std::to_string(trial);
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '@' && c != '.' && c != '_' && c != '-') c = '_';
  return "videos/" + n + ".mp4";
}

namespace {

// The campaign's manifest as the report needs it: each label's plugin and config, the --set list.
struct ManifestInfo {
  std::map<std::string, std::pair<std::string, std::string>> spec;  // label → (plugin, config)
  std::vector<std::string> sets;
};

ManifestInfo manifest_info(const nlohmann::ordered_json& m) {
  ManifestInfo mi;
  if (!m.is_object()) return mi;
  if (m.contains("controllers") && m["controllers"].is_array())
    for (const auto& c : m["controllers"])
      if (c.is_object() && c.contains("label") && c["label"].is_string())
        mi.spec[c["label"].get<std::string>()] = {c.value("plugin", c["label"].get<std::string>()), c.value("config", "{}")};
  if (m.contains("sets") && m["sets"].is_array())
    for (const auto& s : m["sets"])
      if (s.is_string()) mi.sets.push_back(s.get<std::string>());
  return mi;
}

// Per suite: the rates, the ceiling, the pairs.
void write_rates(std::ostringstream& o, const std::vector<GroupSummary>& groups, const std::vector<SuiteSummary>& suites) {
  o << "<h2>Catch rates</h2>\n";
  for (const SuiteSummary& s : suites) {
    double best = -1;
    for (const GroupSummary& g : groups)
      if (g.suite == s.suite) best = std::max(best, g.catch_rate);
    o << "<h3 id=\"suite-" << esc(s.suite) << "\">" << esc(s.suite) << " <span class=\"note\">(" << s.trials
      << " trials, " << s.feasible << " feasible)</span></h3>\n<table><tr><th class=\"l\">controller</th><th>trials</th>"
         "<th class=\"l\">catch rate [95% CI]</th><th>collided</th><th>missed</th><th>errors</th><th>timeouts</th>"
         "<th>if feasible</th><th>plan ms (median)</th></tr>\n";
    for (const GroupSummary& g : groups) {
      if (g.suite != s.suite) continue;
      const bool top = g.catch_rate == best && best > 0;
      o << "<tr" << (top ? " class=\"best\"" : "") << "><td class=\"l\">" << esc(g.controller) << "</td><td>" << g.trials
        << "</td><td class=\"l\"><span class=\"bar\" style=\"width:" << fix(120 * g.catch_rate, 0) << "px\"></span>"
        << pc(g.catch_rate) << " [" << fix(100 * g.catch_ci.lo, 1) << ", " << fix(100 * g.catch_ci.hi, 1) << "]</td><td>"
        << g.collided << "</td><td>" << g.missed << "</td><td>" << g.controller_error + g.physics_error << "</td><td>"
        << g.timeout << "</td><td>" << pc(g.feasible_catch_rate) << " (" << g.feasible_caught << "/" << g.feasible_trials
        << ")</td><td>" << fix(g.plan_ms_median, 2) << "</td></tr>\n";
    }
    o << "</table>\n";
    if (!s.oracle.empty()) {
      o << "<p>Ceiling: the oracle (<code>" << esc(s.oracle) << "</code>) caught " << s.oracle_caught << " of "
        << s.feasible << " feasible trials; ";
      if (s.oracle_gap.empty()) o << "<span class=\"ok\">gap 0</span> (no trial another controller caught and it missed).";
      else {
        const bool one = s.oracle_gap.size() == 1;
        o << "<span class=\"gap\">gap " << s.oracle_gap.size() << "</span>: " << (one ? "trial " : "trials ");
        for (size_t i = 0; i < s.oracle_gap.size(); ++i) o << (i ? ", " : "") << s.oracle_gap[i];
        o << (one ? " was" : " were") << " caught by another controller and missed by the oracle.";
      }
      o << "</p>\n";
    }
    if (!s.pairs.empty()) {
      o << "<details><summary>Paired comparisons (" << s.pairs.size()
        << " pairs; exact McNemar, highlighted when p &lt; 0.05)</summary>\n<table><tr><th class=\"l\">A</th>"
           "<th class=\"l\">B</th><th>trials</th><th>only A caught</th><th>only B caught</th><th>p</th></tr>\n";
      for (const SuiteSummary::Pair& p : s.pairs) {
        char pv[32];
        std::snprintf(pv, sizeof pv, p.p < 1e-4 ? "%.1e" : "%.4f", p.p);
        o << "<tr" << (p.p < 0.05 ? " class=\"sig\"" : "") << "><td class=\"l\">" << esc(p.a) << "</td><td class=\"l\">"
          << esc(p.b) << "</td><td>" << p.both_ran << "</td><td>" << p.only_a << "</td><td>" << p.only_b << "</td><td>" << pv
          << "</td></tr>\n";
      }
      o << "</table></details>\n";
    }
  }

}

// The failure classes of the missed and collided trials, suite × controller.
void write_failures(std::ostringstream& o, const std::vector<GroupSummary>& groups) {
  std::set<std::string> classes;
  for (const GroupSummary& g : groups)
    for (const auto& [k, n] : g.failures) classes.insert(k);
  if (!classes.empty()) {
    o << "<h2>Why trials were lost</h2>\n<p class=\"note\">Missed and collided trials by failure class.</p>\n"
         "<table><tr><th class=\"l\">suite</th><th class=\"l\">controller</th>";
    for (const std::string& k : classes) o << "<th>" << esc(k) << "</th>";
    o << "</tr>\n";
    for (const GroupSummary& g : groups) {
      o << "<tr><td class=\"l\">" << esc(g.suite) << "</td><td class=\"l\">" << esc(g.controller) << "</td>";
      for (const std::string& k : classes) {
        const auto it = g.failures.find(k);
        const int n = it == g.failures.end() ? 0 : it->second;
        o << "<td>" << (n ? std::to_string(n) : std::string("·")) << "</td>";
      }
      o << "</tr>\n";
    }
    o << "</table>\n";
  }

}

// Every lost trial, with the command that replays it (and its video, when recorded).
void write_lost(std::ostringstream& o, const ReportInputs& in, const std::vector<TrialRow>& rows, const std::vector<GroupSummary>& groups,
                const ManifestInfo& mi) {
  o << "<h2>Lost trials</h2>\n<p class=\"note\">Each row replays with the command shown (the same bytes: a trial "
       "is deterministic). Add <code>--video t.mp4</code> to watch it, <code>--trace t.csv</code> for its ticks.</p>\n";
  for (const GroupSummary& g : groups) {
    std::vector<const TrialRow*> lost;
    for (const TrialRow& r : rows)
      if (r.suite == g.suite && r.controller == g.controller && r.outcome != "caught") lost.push_back(&r);
    if (lost.empty()) continue;
    o << "<details><summary>" << esc(g.suite) << " · " << esc(g.controller) << ": " << lost.size() << " lost</summary>\n"
      << "<table><tr><th>trial</th><th class=\"l\">outcome</th><th class=\"l\">class</th><th class=\"l\">reason</th>"
         "<th class=\"l\">replay</th></tr>\n";
    const auto sp = mi.spec.find(g.controller);
    const std::string plugin = sp != mi.spec.end() ? sp->second.first : g.controller.substr(0, g.controller.find('@'));
    const std::string config = sp != mi.spec.end() ? sp->second.second : "{}";
    for (const TrialRow* r : lost) {
      std::string cmd = "limbwave run --scenario " + sh(r->scenario) + " --controller " + sh(plugin);
      if (config != "{}") cmd += " --config " + sh(config);
      cmd += " --seed " + std::to_string(r->seed);
      for (const std::string& s : split_overrides(r->overrides)) cmd += " --set " + sh(s);
      for (const std::string& s : mi.sets) cmd += " --set " + sh(s);
      o << "<tr><td>" << r->trial << "</td><td class=\"l\">" << esc(r->outcome) << "</td><td class=\"l\">"
        << esc(r->failure) << "</td><td class=\"l\">" << esc(r->reason) << "</td><td class=\"l\"><code>" << esc(cmd)
        << "</code>";
      const auto v = in.videos.find(r->suite + '\n' + r->controller + '\n' + std::to_string(r->trial));
      if (v != in.videos.end()) o << " <a href=\"" << esc(v->second) << "\">video</a>";
      o << "</td></tr>\n";
    }
    o << "</table></details>\n";
  }
  if (!in.videos.empty()) {
    o << "<h2>Videos</h2>\n<p class=\"note\">Recorded with <code>bench --videos</code>, in the campaign folder.</p><ul>\n";
    for (const auto& [key, path] : in.videos) {
      std::string label = key;
      std::replace(label.begin(), label.end(), '\n', ' ');
      o << "<li><a href=\"" << esc(path) << "\">" << esc(label) << "</a></li>\n";
    }
    o << "</ul>\n";
  }
}

}  // namespace

std::string report_html(const ReportInputs& in) {
  std::vector<TrialRow> rows = in.rows;
  sort_rows(rows);
  const std::vector<GroupSummary> groups = summarize(rows);
  const std::vector<SuiteSummary> suites = summarize_suites(rows);
  const ManifestInfo mi = manifest_info(in.manifest);
  std::set<std::string> ctrl_names;
  for (const GroupSummary& g : groups) ctrl_names.insert(g.controller);

  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>limbwave campaign (seed " << in.seed
    << ")</title>\n<style>" << kStyle << "</style></head><body>\n";
  o << "<h1>limbwave campaign, seed " << in.seed << "</h1>\n<div class=\"meta\">" << rows.size() << " trials · "
    << suites.size() << " suite" << (suites.size() == 1 ? "" : "s") << " · " << ctrl_names.size() << " controller"
    << (ctrl_names.size() == 1 ? "" : "s");
  if (in.manifest.is_object() && in.manifest.contains("version") && in.manifest["version"].is_string())
    o << " · limbwave " << esc(in.manifest["version"].get<std::string>());
  o << ". Computed from <code>trials.csv</code> like <code>summary.md</code>; every trial counts (errors and "
       "timeouts are not catches). Intervals: 95% Wilson score. A trial is <i>feasible</i> when any controller "
       "caught it.</div>\n";
  if (!in.chart_png.empty())
    o << "<img class=\"chart\" alt=\"catch rate by suite and controller\" src=\"data:image/png;base64,"
      << base64(in.chart_png) << "\">\n";

  write_rates(o, groups, suites);
  write_failures(o, groups);
  write_lost(o, in, rows, groups, mi);
  o << "</body></html>\n";
  return o.str();
}

}  // namespace limbwave::sim
