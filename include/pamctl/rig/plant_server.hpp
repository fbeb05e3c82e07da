#pragma once
/// @file plant_server.hpp
/// `pamctl plant-server SCENARIO`: the session of hw::PlantServer (hw/plant_server.hpp: the
/// wire, the clock, the watchdog, the link faults) for a scenario: its plant (make_plant), its
/// `simulation` settings and its `hardware.udp` link. The rig room reads the scenario so that
/// hw/ needs none.

#include "pamctl/hw/plant_server.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::rig {

class PlantServer : public hw::PlantServer {
 public:
  /// Builds the scenario's plant and binds the socket (throws InputError naming the address /
  /// the scenario key).
  PlantServer(const Scenario& s, hw::PlantServerOptions opt);
};

}  // namespace pamctl::rig
