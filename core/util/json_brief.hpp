// ductile — a JSON value described for an error message without recursing into it (a dump of a
// value nested 100,000 deep would overflow the stack): scalars as text, containers by type.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "core/util/io.hpp"

namespace ductile {

inline std::string json_brief(const nlohmann::json& v) {
  if (v.is_structured())
    return std::string(v.is_array() ? "an array" : "an object") + " of " + std::to_string(v.size()) + " entries";
  return printable(v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), 40);
}

}  // namespace ductile
