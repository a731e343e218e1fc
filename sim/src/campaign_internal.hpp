// Internal to the campaign's files (trials_csv.cpp, campaign_summary.cpp, campaign_chart.cpp,
// campaign.cpp): number text as trials.csv and the summaries write it, controller labels, and the
// file writes that survive a kill (fsync, a temporary and a rename, the folder lock).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace limbwave::sim {

// ---------------------------------------------------------------- number text

inline std::string shortest(double x) {
  if (!std::isfinite(x)) return "";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// x with `digits` decimals. The buffer holds any double (up to 309 integer digits): a 64-byte one
// cut 1e63 ms to its first 63 digits, a value a thousand times smaller (found by fuzz_csv).
inline std::string fixed(double x, int digits) {
  if (!std::isfinite(x)) return "";
  char buf[400];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// A number field: empty (not measured) or a finite number; the writer never writes inf or nan
// (shortest() leaves them empty), so such text is not a row of ours.
inline double parse_num(const std::string& s, bool& ok) {
  if (s.empty()) return std::nan("");
  double v = 0;
  const char* b = s.data();
  const auto [end, ec] = std::from_chars(b, b + s.size(), v);
  ok = ok && ec == std::errc() && end == b + s.size() && std::isfinite(v);
  return v;
}

template <class I>
inline I parse_int(const std::string& s, bool& ok) {
  I v{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  ok = ok && !s.empty() && ec == std::errc() && end == s.data() + s.size();
  return v;
}

inline std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

inline std::string hex64(uint64_t v) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

inline double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline nlohmann::ordered_json num(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}

inline std::string pct(double p, int digits = 1) { return std::isfinite(p) ? fixed(100 * p, digits) + "%" : "–"; }

/// The plugin of a campaign label: the label up to an '@' (test-faulty@crash → test-faulty).
inline std::string plugin_of(const std::string& label) { return label.substr(0, label.find('@')); }

// ---------------------------------------------------------------- files

inline bool write_all(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    off += static_cast<size_t>(n);
  }
  return true;
}

inline void fsync_dir(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// The exclusive lock of a campaign folder, held while this process (and its trial children) write
// into it: two campaigns appending to one trials.csv would each rewrite it with only its own rows.
// flock on the folder itself: nothing to clean up, and the kernel drops it with the last holder.
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& dir) {
    fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd_ < 0) {
      why_ = std::strerror(errno);
      return;
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
    why_ = errno == EWOULDBLOCK ? "another limbwave bench is writing into it (one campaign folder has one writer at a time: "
                                  "wait for that one to finish, or use another --out)"
                                : std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  bool held() const { return fd_ >= 0; }
  const std::string& why() const { return why_; }

 private:
  int fd_ = -1;
  std::string why_;
};

// Writes the file through a temporary and a rename, so a reader (or a kill) sees the old or the new.
inline bool write_atomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  const bool ok = write_all(fd, text) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || ::rename(tmp.c_str(), path.c_str()) != 0) return false;
  fsync_dir(path.parent_path());
  return true;
}



}  // namespace limbwave::sim
