// `--set section.key=value` overrides (the command line's and Python's `config=`): the input is
// one override, or several separated by NUL bytes. An accepted set of overrides must give a run
// whose config.toml reads back to the same config.toml (no value the writer cannot write).
#include "agents/trainer.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  const std::string t = fuzz::text(data, size);
  std::vector<std::string> overrides;
  for (size_t at = 0;;) {
    const size_t nul = t.find('\0', at);
    overrides.push_back(t.substr(at, nul == std::string::npos ? std::string::npos : nul - at));
    if (nul == std::string::npos) break;
    at = nul + 1;
  }
  return fuzz::refuse_or_accept([&] {
    RunSpec spec;
    apply_configuration(spec, {}, {}, overrides, ConfigKeys::all);
    const std::string written = run_toml(spec);
    std::string again;
    try {
      again = run_toml(parse_run_toml(written, "config.toml"));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "an accepted --set wrote a config.toml that is refused: %s\n", e.what());
      std::abort();
    }
    if (again != written) {
      std::fprintf(stderr, "config.toml of an accepted --set does not read back to itself\n");
      std::abort();
    }
  });
}
