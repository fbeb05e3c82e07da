#include "pamctl/rig/plant_server.hpp"

#include <utility>

namespace pamctl::rig {

PlantServer::PlantServer(const Scenario& s, hw::PlantServerOptions opt)
    : hw::PlantServer(make_plant(s), s.simulation, s.hardware.udp, std::move(opt)) {}

}  // namespace pamctl::rig
