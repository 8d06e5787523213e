// GUI scripts (`gui --script`): one event per line, checked whole.
#include "app/gui/gui_script.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  return fuzz::refuse_or_accept([&] {
    for (const auto& [frame, e] : parse_gui_script_text(fuzz::text(data, size), "fuzz.script"))
      if (frame < 0 || frame > kMaxScriptFrame || e.argument.size() > kMaxScriptPath) std::abort();
  });
}
