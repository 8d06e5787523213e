// ductile — checkpoints in the safetensors layout (docs/formats.md): an 8-byte little-endian header
// length, a JSON header naming each tensor's dtype, shape and byte range, then raw little-endian
// tensors. Python reads them with `safetensors.numpy.load_file` or twenty lines of numpy.
// "__metadata__" holds the algorithm, sizes, configuration and an FNV-1a 64 checksum of the whole
// file (its own 16 hex digits read as zeros), so that an edit anywhere is detected.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "agents/nn.hpp"

namespace ductile {

/// A tensor read from a checkpoint.
struct StoredTensor {
  std::string dtype;  ///< "F32" or "F64"
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;
};

struct CheckpointData {
  std::map<std::string, std::string> metadata;
  std::map<std::string, StoredTensor> tensors;
};

/// Extra tensors that are not ParamRefs (float64 state, replay buffers).
struct RawTensor {
  std::string name, dtype;  ///< "F32", "F64" or "U8"
  std::vector<int64_t> shape;
  const void* data;
  size_t bytes;
};

constexpr const char* kCheckpointFormat = "ductile-checkpoint";
constexpr int kCheckpointVersion = 2;  ///< 1: the checksum covered the data only (still read)

/// Writes atomically. Throws std::runtime_error.
void save_checkpoint(const std::string& path, std::map<std::string, std::string> metadata,
                     const std::vector<nn::ParamRef>& tensors, const std::vector<RawTensor>& raw = {});
/// Reads and validates (header, sizes, offsets, checksum). Throws InputError naming the problem.
/// A version-1 file is read with a warning on stderr (its checksum does not cover its header).
CheckpointData load_checkpoint(const std::string& path);
/// Rewrites a checkpoint of any version this build reads as the current version: the same
/// metadata and tensors (in name order), a checksum over the whole file. `out` may be `in`.
void upgrade_checkpoint(const std::string& in, const std::string& out);
/// The same on a file's bytes; `name` is used in the messages.
CheckpointData parse_checkpoint(const std::string& bytes, const std::string& name);
/// A metadata field as a comma-separated list of finite numbers (`count` of them, or any number
/// when `count` < 0), else InputError naming the field.
std::vector<double> metadata_reals(const CheckpointData& ck, const std::string& path, const std::string& key,
                                   int count = -1);
/// A metadata field as an integer in [lo, hi]: the whole text a decimal integer, else InputError
/// naming the file, the field and the range (a missing field too).
int64_t metadata_int(const CheckpointData& ck, const std::string& path, const std::string& key, int64_t lo, int64_t hi);
/// A metadata field as a finite number (or -inf where `allow_minus_inf`), else InputError.
double metadata_real(const CheckpointData& ck, const std::string& path, const std::string& key,
                     bool allow_minus_inf = false);

/// Copies stored tensors into `tensors` by name; throws InputError for a missing tensor or a shape
/// mismatch.
void restore_tensors(const CheckpointData& ck, const std::vector<nn::ParamRef>& tensors, const std::string& path);

}  // namespace ductile
