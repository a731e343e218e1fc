// Small text helpers shared by the sim sources (not installed).
#pragma once

#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace limbwave::sim::text {

/// The whole file, byte for byte; nullopt when it cannot be opened.
inline std::optional<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Input files (scenarios, limb files, suites) are small; a bigger file is a mistake, and reading
/// one whole would cost the memory first and report nothing.
constexpr uintmax_t kMaxInputBytes = 16u << 20;

/// Like read_file, for an input file: refuses a path that is not a regular file (a directory
/// would read as empty and give defaults; a FIFO or a device would block or never end) and one
/// larger than `max_bytes`, saying why in `why`.
inline std::optional<std::string> read_input_file(const std::string& path, std::string& why,
                                                  uintmax_t max_bytes = kMaxInputBytes) {
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) {
    why = "cannot read the file";
    return std::nullopt;
  }
  if (!S_ISREG(st.st_mode)) {
    why = S_ISDIR(st.st_mode) ? "is a directory, not a file" : "is not a regular file (a device, FIFO or socket)";
    return std::nullopt;
  }
  if (static_cast<uintmax_t>(st.st_size) > max_bytes) {
    why = "is " + std::to_string(st.st_size) + " bytes, more than the limit of " + std::to_string(max_bytes >> 20) +
          " MB for an input file";
    return std::nullopt;
  }
  auto text = read_file(path);
  if (!text) why = "cannot read the file";
  else if (text->size() > max_bytes) {  // it grew since the stat
    why = "is more than the limit of " + std::to_string(max_bytes >> 20) + " MB for an input file";
    return std::nullopt;
  }
  return text;
}

/// A byte that no YAML stream (nor a name written into JSON) may hold, and why.
struct BadByte {
  size_t offset = 0;      ///< 0-based, in the text
  int line = 1, col = 1;  ///< 1-based; the column counts bytes, as yaml-cpp's marks do
  bool encoding = false;  ///< not UTF-8 (else a control character)
  std::string why;        ///< e.g. "byte 0xE9 is not UTF-8"
};

/// The hint for a file with a BadByte: how to fix it.
inline std::string file_hint(const BadByte& b) {
  return b.encoding ? " (YAML files are UTF-8: save it as UTF-8, e.g. iconv -f latin1 -t utf-8)"
                    : " (YAML text holds no control characters but tab, LF and CR)";
}

/// The first byte that makes `text` no YAML stream: YAML 1.2 text is UTF-8 (here; yaml-cpp does not
/// check, and a Latin-1 'é' would reach the scene's JSON, whose writer refuses it long after the
/// file was called valid), and holds no control characters but tab, LF and CR (c-printable). The
/// same test keeps names that end up in JSON (controller labels) writable.
inline std::optional<BadByte> bad_text_byte(std::string_view text) {
  const auto at = [&text](size_t i, bool encoding, std::string why) {
    BadByte b{i, 1, 1, encoding, std::move(why)};
    for (size_t k = 0; k < i; ++k) {
      if (text[k] == '\n') {
        ++b.line;
        b.col = 1;
      } else {
        ++b.col;
      }
    }
    return b;
  };
  const auto hex = [](unsigned char c) {
    char h[8];
    std::snprintf(h, sizeof h, "0x%02X", c);
    return std::string(h);
  };
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F)
        return at(i, false, "a control character (byte " + hex(c) + ")");
      ++i;
      continue;
    }
    // Well-formed UTF-8 (Unicode table 3-7): no overlong forms, surrogates or code points past U+10FFFF.
    const size_t n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
    bool ok = n > 0 && i + n <= text.size();
    for (size_t k = 1; ok && k < n; ++k) {
      const auto d = static_cast<unsigned char>(text[i + k]);
      ok = k == 1 ? d >= lo && d <= hi : d >= 0x80 && d <= 0xBF;
    }
    if (!ok)
      return at(i, true, "the text is not UTF-8 (byte " + hex(c) + " starts no UTF-8 character here)");
    i += n;
  }
  return std::nullopt;
}

/// Moves a 0-based (line, column) onto `text`: yaml-cpp may place an error past the end of its line
/// (an escape cut off by the end of the text is reported two columns beyond it), and FILE:LINE:COL
/// should point at the text, at most just past a line's end.
inline void keep_on_text(std::string_view text, int& line, int& col) {
  size_t b = 0;
  int l = 0;
  for (size_t nl; l < line && (nl = text.find('\n', b)) != std::string_view::npos; ++l) b = nl + 1;
  line = l;
  const size_t end = std::min(text.find('\n', b), text.size());
  col = std::clamp(col, 0, static_cast<int>(end - b));
}

/// The items with `sep` between them.
inline std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace limbwave::sim::text
