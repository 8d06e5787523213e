// TOML configuration: a wire configuration (`--config`) and a run's config.toml (`train --resume`).
#include "agents/trainer.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  const std::string t = fuzz::text(data, size);
  fuzz::refuse_or_accept([&] {
    Config c;
    apply_toml(c, t, "fuzz.toml");
    validate(c);
  });
  return fuzz::refuse_or_accept([&] { parse_run_toml(t, "fuzz.toml"); });
}
