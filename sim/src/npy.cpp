#include "limbwave/sim/npy.hpp"

#include <cstdio>
#include <string>

namespace limbwave::sim {

namespace {
template <class T>
const char* descr();
template <> const char* descr<float>() { return "<f4"; }
template <> const char* descr<double>() { return "<f8"; }
template <> const char* descr<uint8_t>() { return "|u1"; }
template <> const char* descr<int16_t>() { return "<i2"; }
template <> const char* descr<int32_t>() { return "<i4"; }
}  // namespace

template <class T>
bool write_npy(const std::string& path, const std::vector<size_t>& shape, const T* data) {
  std::string sh = "(";
  size_t n = 1;
  for (size_t d : shape) {
    sh += std::to_string(d) + ",";
    n *= d;
  }
  if (shape.size() > 1) sh.pop_back();
  sh += ")";
  std::string header = std::string("{'descr': '") + descr<T>() + "', 'fortran_order': False, 'shape': " + sh + ", }";
  // Magic (6) + version (2) + length (2) + header + '\n' must be a multiple of 64.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const unsigned char magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  const uint16_t hl = static_cast<uint16_t>(header.size());
  const unsigned char len[2] = {static_cast<unsigned char>(hl & 0xff), static_cast<unsigned char>(hl >> 8)};
  bool ok = std::fwrite(magic, 1, 8, f) == 8 && std::fwrite(len, 1, 2, f) == 2 &&
            std::fwrite(header.data(), 1, header.size(), f) == header.size() &&
            std::fwrite(data, sizeof(T), n, f) == n;  // x86-64 is little-endian, as the descr says
  ok &= std::fclose(f) == 0;
  return ok;
}

template bool write_npy<float>(const std::string&, const std::vector<size_t>&, const float*);
template bool write_npy<double>(const std::string&, const std::vector<size_t>&, const double*);
template bool write_npy<uint8_t>(const std::string&, const std::vector<size_t>&, const uint8_t*);
template bool write_npy<int16_t>(const std::string&, const std::vector<size_t>&, const int16_t*);
template bool write_npy<int32_t>(const std::string&, const std::vector<size_t>&, const int32_t*);

}  // namespace limbwave::sim
