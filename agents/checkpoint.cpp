#include "agents/checkpoint.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/util/io.hpp"
#include "core/util/json_brief.hpp"

namespace ductile {

using nlohmann::json;

namespace {
constexpr uint64_t kFnvBasis = 14695981039346656037ULL;         // FNV-1a 64, as published
constexpr uint64_t kFnvBasisVersion1 = 1469598103934665603ULL;  // what version 1 files used
constexpr size_t kMaxHeaderBytes = size_t{100} << 20;           // safetensors' own limit
constexpr size_t kMaxCheckpointBytes = size_t{1} << 36;

uint64_t fnv1a(const uint8_t* p, size_t n, uint64_t h) {
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}
uint64_t fnv1a(const std::string& s, uint64_t h = kFnvBasis) {
  return fnv1a(reinterpret_cast<const uint8_t*>(s.data()), s.size(), h);
}
size_t dtype_size(const std::string& d) { return d == "F64" ? 8 : d == "F32" ? 4 : d == "U8" ? 1 : 0; }

std::string hex16(uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[static_cast<size_t>(i)] = digits[v & 15];
  return s;
}

// the checksum's 16 digits: right after the only `"checksum":"` of the header
constexpr const char* kChecksumKey = "\"checksum\":\"";
constexpr const char* kZeroChecksum = "0000000000000000";
}  // namespace

void save_checkpoint(const std::string& path, std::map<std::string, std::string> metadata,
                     const std::vector<nn::ParamRef>& tensors, const std::vector<RawTensor>& raw) {
  static_assert(sizeof(float) == 4, "float32 expected");
  std::string data;
  json header = json::object();
  auto put = [&](const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape, const void* p,
                 size_t bytes) {
    if (header.contains(name) || name == "__metadata__") throw std::runtime_error("duplicate tensor name " + name);
    const size_t begin = data.size();
    data.append(static_cast<const char*>(p), bytes);  // x86-64 and ARM64 are little-endian
    header[name] = {{"dtype", dtype}, {"shape", shape}, {"data_offsets", {begin, data.size()}}};
  };
  for (const auto& t : tensors) put(t.name, "F32", t.shape, t.value, static_cast<size_t>(t.size) * 4);
  for (const auto& t : raw) put(t.name, t.dtype, t.shape, t.data, t.bytes);
  metadata["format"] = kCheckpointFormat;
  metadata["version"] = std::to_string(kCheckpointVersion);
  metadata["checksum"] = kZeroChecksum;
  header["__metadata__"] = metadata;
  std::string h = header.dump(-1, ' ', false, json::error_handler_t::replace);  // a path need not be UTF-8
  while ((h.size() + 8) % 8) h += ' ';                                          // align the data to 8 bytes
  std::string file(8, '\0');
  const uint64_t n = h.size();
  for (int i = 0; i < 8; ++i) file[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  file += h;
  file += data;
  // the checksum covers every byte of the file, its own 16 digits taken as zeros
  const size_t at = file.find(kChecksumKey) + std::strlen(kChecksumKey);
  file.replace(at, 16, hex16(fnv1a(file)));
  write_file_atomic(path, file);
}

namespace {

[[noreturn]] void corrupted(const std::string& name, const std::string& why) {
  throw InputError(name + ": corrupted checkpoint (" + why + ")");
}

uint64_t unsigned_field(const json& v, const std::string& name, const std::string& what) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    corrupted(name, what + " is " + json_brief(v) + ", expected a non-negative integer");
  return v.get<uint64_t>();
}

}  // namespace

CheckpointData load_checkpoint(const std::string& path) {
  const std::string name = printable(path, 200);
  // A large file's header is read and checked first: one whose header does not describe the file
  // (a sparse or foreign file of gigabytes) is refused before its data section is read. Smaller
  // files are read whole and checked in the order parse_checkpoint checks them.
  constexpr uintmax_t kReadWholeBelow = uintmax_t{64} << 20;
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (!ec && in && size > kReadWholeBelow && size <= kMaxCheckpointBytes) {
    unsigned char len[8];
    in.read(reinterpret_cast<char*>(len), 8);
    uint64_t n = 0;
    for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(len[i]) << (8 * i);
    if (n > size - 8) throw InputError(name + ": truncated checkpoint (header runs past the end of the file)");
    if (n > kMaxHeaderBytes) corrupted(name, "header of " + std::to_string(n) + " bytes, at most 100 MiB");
    std::string header_text(n, '\0');
    in.read(header_text.data(), static_cast<std::streamsize>(n));
    if (!in) throw InputError(name + ": cannot read the checkpoint header");
    const json header = json::parse(header_text, nullptr, false);
    if (header.is_discarded()) corrupted(name, "the header is not valid JSON");
    if (!header.is_object()) corrupted(name, "the header is not a JSON object");
    uint64_t end = 0;  // the data section the header describes ends at its last tensor's end
    for (const auto& [tname, t] : header.items()) {
      if (tname == "__metadata__" || !t.is_object() || !t.contains("data_offsets")) continue;
      const json& off = t["data_offsets"];
      if (off.is_array() && off.size() == 2 && off[1].is_number_unsigned()) end = std::max(end, off[1].get<uint64_t>());
    }
    if (end != size - 8 - n)
      corrupted(name, "its header describes " + std::to_string(end) + " bytes of tensors, the file holds " +
                          std::to_string(size - 8 - n));
  }
  CheckpointData ck = parse_checkpoint(read_text_file(path, kMaxCheckpointBytes), name);
  if (ck.metadata["version"] == "1")
    std::fprintf(stderr,
                 "ductile: warning: %s is a version-1 checkpoint, read as legacy input: its checksum covers the data "
                 "only, so an edit of its header would go unnoticed (`ductile upgrade-checkpoint` rewrites it as "
                 "version 2)\n",
                 name.c_str());
  return ck;
}

void upgrade_checkpoint(const std::string& in, const std::string& out) {
  const CheckpointData ck = parse_checkpoint(read_text_file(in, kMaxCheckpointBytes), printable(in, 200));
  std::map<std::string, std::string> md = ck.metadata;
  for (const char* k : {"format", "version", "checksum"}) md.erase(k);
  std::vector<RawTensor> raw;
  for (const auto& [tname, t] : ck.tensors) raw.push_back({tname, t.dtype, t.shape, t.bytes.data(), t.bytes.size()});
  save_checkpoint(out, md, {}, raw);
}

CheckpointData parse_checkpoint(const std::string& file, const std::string& name) {
  if (file.size() < 8) throw InputError(name + ": truncated checkpoint (" + std::to_string(file.size()) + " bytes)");
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<uint8_t>(file[i])) << (8 * i);
  if (n > file.size() - 8) throw InputError(name + ": truncated checkpoint (header runs past the end of the file)");
  if (n > kMaxHeaderBytes) corrupted(name, "header of " + std::to_string(n) + " bytes, at most 100 MiB");
  const std::string header_text = file.substr(8, n);
  json header;
  try {
    header = json::parse(header_text);
  } catch (const json::exception&) {
    corrupted(name, "the header is not valid JSON");
  }
  if (!header.is_object()) corrupted(name, "the header is not a JSON object");
  CheckpointData ck;
  const size_t base = 8 + n;
  const uint64_t data_size = file.size() - base;
  const auto md = header.find("__metadata__");
  if (md == header.end() || !md->is_object()) throw InputError(name + ": not a ductile checkpoint (no __metadata__)");
  for (const auto& [k, v] : md->items()) {
    if (!v.is_string()) corrupted(name, "metadata '" + printable(k, 40) + "' is not a string");
    ck.metadata[k] = v.get<std::string>();
  }
  if (ck.metadata["format"] != kCheckpointFormat) throw InputError(name + ": not a ductile checkpoint");
  const std::string& version = ck.metadata["version"];
  if (version != "1" && version != std::to_string(kCheckpointVersion))
    throw InputError(name + ": unsupported checkpoint version '" + printable(version, 20) +
                     "' (this build reads 1 and " + std::to_string(kCheckpointVersion) + ")");
  // tensors: known dtype, integer shape and offsets, sizes that agree, byte ranges that tile the
  // data section exactly (in order, no gap, no overlap), as safetensors requires
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (const auto& [tname, t] : header.items()) {
    if (tname == "__metadata__") continue;
    const std::string what = "tensor " + printable(tname, 60);
    if (!t.is_object() || t.size() != 3 || !t.contains("dtype") || !t.contains("shape") || !t.contains("data_offsets"))
      corrupted(name, what + " is not {dtype, shape, data_offsets}");
    StoredTensor st;
    if (!t["dtype"].is_string() || dtype_size(t["dtype"].get<std::string>()) == 0)
      corrupted(name, what + " has dtype " + json_brief(t["dtype"]) + ", expected \"F32\", \"F64\" or \"U8\"");
    st.dtype = t["dtype"].get<std::string>();
    if (!t["shape"].is_array() || t["shape"].size() > 8) corrupted(name, what + " has no shape of at most 8 sizes");
    uint64_t count = 1;
    for (const auto& d : t["shape"]) {
      const uint64_t v = unsigned_field(d, name, what + " shape entry");
      if (v > data_size || (v > 0 && count > data_size / v)) corrupted(name, what + " is larger than the data section");
      count *= v;
      st.shape.push_back(static_cast<int64_t>(v));
    }
    const json& off = t["data_offsets"];
    if (!off.is_array() || off.size() != 2) corrupted(name, what + " data_offsets is not [begin, end]");
    const uint64_t b = unsigned_field(off[0], name, what + " data_offsets[0]");
    const uint64_t e = unsigned_field(off[1], name, what + " data_offsets[1]");
    if (e > data_size) throw InputError(name + ": truncated checkpoint (" + what + " ends past the file)");
    if (b > e || e - b != count * dtype_size(st.dtype))
      corrupted(name, what + " data_offsets [" + std::to_string(b) + ", " + std::to_string(e) + "] do not hold its " +
                          std::to_string(count) + " values");
    ranges.emplace_back(b, e);
    st.bytes.assign(file.begin() + static_cast<std::ptrdiff_t>(base + b),
                    file.begin() + static_cast<std::ptrdiff_t>(base + e));
    ck.tensors[tname] = std::move(st);
  }
  std::sort(ranges.begin(), ranges.end());
  uint64_t at = 0;
  for (const auto& [b, e] : ranges) {
    if (b != at) corrupted(name, b < at ? "tensors overlap" : "a gap between tensors");
    at = e;
  }
  if (at != data_size) corrupted(name, "unexpected trailing data");
  const std::string& stored = ck.metadata["checksum"];
  if (version == "1") {  // decimal, of the data section only
    if (stored !=
        std::to_string(fnv1a(reinterpret_cast<const uint8_t*>(file.data()) + base, data_size, kFnvBasisVersion1)))
      corrupted(name, "checksum mismatch");
    return ck;
  }
  const size_t key = header_text.find(kChecksumKey);
  const size_t digits = key + std::strlen(kChecksumKey);
  if (stored.size() != 16 || key == std::string::npos || header_text.compare(digits, 16, stored) != 0 ||
      header_text.find(kChecksumKey, digits) != std::string::npos)
    corrupted(name, "no 16-digit checksum in the header");
  const auto* bytes = reinterpret_cast<const uint8_t*>(file.data());
  uint64_t h = fnv1a(bytes, 8 + digits, kFnvBasis);
  h = fnv1a(reinterpret_cast<const uint8_t*>(kZeroChecksum), 16, h);
  h = fnv1a(bytes + 8 + digits + 16, file.size() - (8 + digits + 16), h);
  if (stored != hex16(h)) corrupted(name, "checksum mismatch");
  return ck;
}

void restore_tensors(const CheckpointData& ck, const std::vector<nn::ParamRef>& tensors, const std::string& path) {
  for (const auto& t : tensors) {
    const auto it = ck.tensors.find(t.name);
    if (it == ck.tensors.end()) throw InputError(path + ": checkpoint lacks tensor " + t.name);
    if (it->second.dtype != "F32" || it->second.shape != t.shape)
      throw InputError(path + ": tensor " + t.name + " has a different shape than this agent's");
    // a network's weights, Adam's moments and the like are finite in any run that could save them
    for (size_t i = 0; i < it->second.bytes.size() / 4; ++i) {
      float v;
      std::memcpy(&v, it->second.bytes.data() + 4 * i, 4);
      if (!std::isfinite(v))
        throw InputError(path + ": tensor " + t.name + " holds a non-finite value (element " + std::to_string(i) + ")");
    }
    std::memcpy(t.value, it->second.bytes.data(), it->second.bytes.size());
  }
}

namespace {
const std::string& metadata_text(const CheckpointData& ck, const std::string& path, const std::string& key) {
  const auto it = ck.metadata.find(key);
  if (it == ck.metadata.end()) throw InputError(path + ": checkpoint metadata lacks '" + key + "'");
  return it->second;
}
}  // namespace

int64_t metadata_int(const CheckpointData& ck, const std::string& path, const std::string& key, int64_t lo,
                     int64_t hi) {
  const std::string& t = metadata_text(ck, path, key);
  int64_t v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || v < lo || v > hi)
    throw InputError(path + ": checkpoint metadata '" + key + "' = \"" + printable(t, 40) +
                     "\" is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::vector<double> metadata_reals(const CheckpointData& ck, const std::string& path, const std::string& key,
                                   int count) {
  const std::string& t = metadata_text(ck, path, key);
  std::vector<double> out;
  size_t at = 0;
  while (!t.empty() && at <= t.size()) {
    const size_t comma = std::min(t.find(',', at), t.size());
    double v = 0;
    const auto r = std::from_chars(t.data() + at, t.data() + comma, v);
    if (comma == at || r.ec != std::errc() || r.ptr != t.data() + comma || !std::isfinite(v))
      throw InputError(path + ": checkpoint metadata '" + key + "' holds \"" + printable(t.substr(at, comma - at), 40) +
                       "\", not a finite number");
    out.push_back(v);
    at = comma + 1;
    if (out.size() > (size_t{1} << 20))
      throw InputError(path + ": checkpoint metadata '" + key + "' holds more than 2^20 numbers");
  }
  if (count >= 0 && out.size() != static_cast<size_t>(count))
    throw InputError(path + ": checkpoint metadata '" + key + "' holds " + std::to_string(out.size()) +
                     " numbers, expected " + std::to_string(count));
  return out;
}

double metadata_real(const CheckpointData& ck, const std::string& path, const std::string& key, bool allow_minus_inf) {
  const std::string& t = metadata_text(ck, path, key);
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  const bool minus_inf = allow_minus_inf && t == "-inf";
  if (!minus_inf && (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)))
    throw InputError(path + ": checkpoint metadata '" + key + "' = \"" + printable(t, 40) +
                     "\" is not a finite number");
  return minus_inf ? -INFINITY : v;
}

}  // namespace ductile
