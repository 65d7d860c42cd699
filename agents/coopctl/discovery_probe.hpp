/// @file
/// `coopctl discovery-probe` (discovery_probe.cpp).
#pragma once

namespace coop::coopctl {

int discovery_probe_command(int argc, char** argv);

}  // namespace coop::coopctl
