// NumPy .npy writer (format version 1.0): a small header and the raw little-endian data.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace limbwave::sim {

/// Writes a C-ordered array of `shape` to `path`; returns false (errno intact) if the file cannot
/// be written. T is float, double, uint8_t, int16_t or int32_t.
template <class T>
bool write_npy(const std::string& path, const std::vector<size_t>& shape, const T* data);

}  // namespace limbwave::sim
