// The checkpoint checksum as docs/formats.md states it, written apart from agents/checkpoint.cpp:
// FNV-1a 64 (basis 14695981039346656037, prime 1099511628211) of the whole file with the 16 hex
// digits after `"checksum":"` read as '0', written back as lowercase hex. Tests and the checkpoint
// fuzz target use it to seal files they build or edit.
#pragma once

#include <cstdint>
#include <string>

namespace ductile_test {

inline std::string sealed(std::string file) {
  const std::string key = "\"checksum\":\"";
  const size_t at = file.find(key);
  if (at == std::string::npos || at + key.size() + 16 > file.size()) return file;
  file.replace(at + key.size(), 16, "0000000000000000");
  uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : file) h = (h ^ c) * 1099511628211ULL;
  static const char* hex = "0123456789abcdef";
  for (int i = 15; i >= 0; --i, h >>= 4) file[at + key.size() + static_cast<size_t>(i)] = hex[h & 15];
  return file;
}

}  // namespace ductile_test
