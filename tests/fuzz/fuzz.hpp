// ductile — the contract every fuzz target checks: a reader given any bytes either returns or
// refuses them with one of the documented errors (InputError, ConfigError, std::invalid_argument:
// exit code 2 on the command line). Any other exception is a finding (abort); crashes, leaks,
// undefined behaviour and hangs are found by the sanitizers and libFuzzer themselves.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "core/util/config.hpp"
#include "core/util/io.hpp"

namespace ductile::fuzz {

// a refusal names what is wrong: never empty, and short enough for one line once printable()
inline void check_message(const char* what) {
  const std::string m = what;
  if (m.empty() || m.size() > 100000) {
    std::fprintf(stderr, "refusal with a message of %zu bytes\n", m.size());
    std::abort();
  }
}

inline std::string text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

template <class F>
int refuse_or_accept(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    check_message(e.what());
  } catch (const ConfigError& e) {
    check_message(e.what());
  } catch (const std::invalid_argument& e) {
    check_message(e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "undocumented exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}

}  // namespace ductile::fuzz
