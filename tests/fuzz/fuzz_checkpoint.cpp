// Checkpoint reader (docs/formats.md): header schema, offsets, checksum, then the metadata fields
// a resume and a policy load read. A mutated file almost never keeps a valid checksum, so every
// input is also tried resealed (its checksum recomputed as documented), which lets the fuzzer
// reach the checks behind the checksum.
#include "agents/checkpoint.hpp"
#include "agents/trainer.hpp"
#include "tests/agents/seal.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  const std::string bytes = fuzz::text(data, size);
  for (const std::string& file : {bytes, ductile_test::sealed(bytes)}) {
    CheckpointData ck;
    bool parsed = false;
    fuzz::refuse_or_accept([&] {
      ck = parse_checkpoint(file, "fuzz.safetensors");
      parsed = true;
    });
    if (!parsed) continue;
    // each field on its own, so that one missing field does not hide the others
    fuzz::refuse_or_accept([&] { metadata_int(ck, "f", "obs_dim", 1, 1 << 20); });
    fuzz::refuse_or_accept([&] { metadata_int(ck, "f", "replay_position", 0, 1000); });
    fuzz::refuse_or_accept([&] { metadata_real(ck, "f", "best", true); });
    fuzz::refuse_or_accept([&] { metadata_reals(ck, "f", "recent_returns"); });
    fuzz::refuse_or_accept([&] { metadata_reals(ck, "f", "stat_sums", 7); });
    const auto config = ck.metadata.find("config");
    if (config != ck.metadata.end())
      fuzz::refuse_or_accept([&] { parse_run_toml(config->second, "f (metadata config)"); });
  }
  return 0;
}
