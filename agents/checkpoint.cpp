#include "agents/checkpoint.hpp"

#include <cmath>
#include <charconv>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/io.hpp"

namespace ductile {

using nlohmann::json;

namespace {
uint64_t fnv1a(const uint8_t* p, size_t n, uint64_t h = 1469598103934665603ULL) {
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}
size_t dtype_size(const std::string& d) { return d == "F64" ? 8 : d == "F32" ? 4 : d == "U8" ? 1 : 0; }
}  // namespace

void save_checkpoint(const std::string& path, std::map<std::string, std::string> metadata,
                     const std::vector<nn::ParamRef>& tensors, const std::vector<RawTensor>& raw) {
  static_assert(sizeof(float) == 4, "float32 expected");
  std::string data;
  json header = json::object();
  auto put = [&](const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape, const void* p,
                 size_t bytes) {
    if (header.contains(name)) throw std::runtime_error("duplicate tensor name " + name);
    const size_t begin = data.size();
    data.append(static_cast<const char*>(p), bytes);  // x86-64 and ARM64 are little-endian
    header[name] = {{"dtype", dtype}, {"shape", shape}, {"data_offsets", {begin, data.size()}}};
  };
  for (const auto& t : tensors) put(t.name, "F32", t.shape, t.value, static_cast<size_t>(t.size) * 4);
  for (const auto& t : raw) put(t.name, t.dtype, t.shape, t.data, t.bytes);
  metadata["format"] = kCheckpointFormat;
  metadata["version"] = std::to_string(kCheckpointVersion);
  metadata["checksum"] = std::to_string(fnv1a(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
  header["__metadata__"] = metadata;
  std::string h = header.dump();
  while ((h.size() + 8) % 8) h += ' ';  // align the data to 8 bytes
  std::string file(8, '\0');
  const uint64_t n = h.size();
  for (int i = 0; i < 8; ++i) file[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  file += h;
  file += data;
  write_file_atomic(path, file);
}

CheckpointData load_checkpoint(const std::string& path) {
  const std::string file = read_text_file(path);
  if (file.size() < 8) throw InputError(path + ": truncated checkpoint (" + std::to_string(file.size()) + " bytes)");
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<uint8_t>(file[i])) << (8 * i);
  if (n > file.size() - 8) throw InputError(path + ": truncated checkpoint (header runs past the end of the file)");
  json header;
  try {
    header = json::parse(file.substr(8, n));
  } catch (const json::exception&) {
    throw InputError(path + ": corrupted checkpoint (the header is not valid JSON)");
  }
  CheckpointData ck;
  const size_t base = 8 + n;
  const size_t data_size = file.size() - base;
  try {
    if (!header.contains("__metadata__")) throw InputError(path + ": not a ductile checkpoint (no __metadata__)");
    for (const auto& [k, v] : header["__metadata__"].items()) ck.metadata[k] = v.get<std::string>();
    if (ck.metadata["format"] != kCheckpointFormat) throw InputError(path + ": not a ductile checkpoint");
    if (ck.metadata["version"] != std::to_string(kCheckpointVersion))
      throw InputError(path + ": unsupported checkpoint version " + ck.metadata["version"]);
    size_t end_max = 0;
    for (const auto& [name, t] : header.items()) {
      if (name == "__metadata__") continue;
      StoredTensor st;
      st.dtype = t.at("dtype").get<std::string>();
      st.shape = t.at("shape").get<std::vector<int64_t>>();
      const auto off = t.at("data_offsets").get<std::vector<size_t>>();
      size_t count = 1;
      for (int64_t d : st.shape) count *= static_cast<size_t>(d);
      if (off.size() != 2 || off[0] > off[1] || off[1] > data_size || dtype_size(st.dtype) == 0 ||
          off[1] - off[0] != count * dtype_size(st.dtype))
        throw InputError(path + ": " + (off.size() == 2 && off[1] > data_size ? "truncated" : "corrupted") +
                         " checkpoint (tensor " + name + ")");
      st.bytes.assign(file.begin() + static_cast<std::ptrdiff_t>(base + off[0]),
                      file.begin() + static_cast<std::ptrdiff_t>(base + off[1]));
      end_max = std::max(end_max, off[1]);
      ck.tensors[name] = std::move(st);
    }
    if (end_max != data_size) throw InputError(path + ": corrupted checkpoint (unexpected trailing data)");
  } catch (const json::exception& e) {
    throw InputError(path + ": corrupted checkpoint (" + std::string(e.what()) + ")");
  }
  const uint64_t sum = fnv1a(reinterpret_cast<const uint8_t*>(file.data()) + base, data_size);
  if (ck.metadata["checksum"] != std::to_string(sum))
    throw InputError(path + ": corrupted checkpoint (checksum mismatch)");
  return ck;
}

void restore_tensors(const CheckpointData& ck, const std::vector<nn::ParamRef>& tensors, const std::string& path) {
  for (const auto& t : tensors) {
    const auto it = ck.tensors.find(t.name);
    if (it == ck.tensors.end()) throw InputError(path + ": checkpoint lacks tensor " + t.name);
    if (it->second.dtype != "F32" || it->second.shape != t.shape)
      throw InputError(path + ": tensor " + t.name + " has a different shape than this agent's");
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
    throw InputError(path + ": checkpoint metadata '" + key + "' = \"" + t.substr(0, 40) + "\" is not an integer in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

double metadata_real(const CheckpointData& ck, const std::string& path, const std::string& key, bool allow_minus_inf) {
  const std::string& t = metadata_text(ck, path, key);
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  const bool minus_inf = allow_minus_inf && t == "-inf";
  if (!minus_inf && (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)))
    throw InputError(path + ": checkpoint metadata '" + key + "' = \"" + t.substr(0, 40) + "\" is not a finite number");
  return minus_inf ? -INFINITY : v;
}

}  // namespace ductile
