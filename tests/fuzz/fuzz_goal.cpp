// Goal file reader (docs/formats.md): the JSON schema, the full configuration, lengths and ranges.
#include "core/task/goal.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  static const Config current;
  return fuzz::refuse_or_accept([&] { parse_goal(fuzz::text(data, size), "fuzz.json", current); });
}
