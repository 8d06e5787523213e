// ductile — the algorithms by name and their configuration keys (ddpg.*, td3.*, sac.*).
#pragma once

#include "agents/ddpg.hpp"
#include "agents/sac.hpp"
#include "agents/td3.hpp"

namespace ductile {

/// All algorithms' configurations; only the chosen one is used.
struct AgentConfigs {
  DdpgConfig ddpg;
  Td3Config td3;
  SacConfig sac;
};

/// Registers the keys of every algorithm's configuration.
void bind(Settings& s, AgentConfigs& c);

}  // namespace ductile
