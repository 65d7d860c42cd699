/// @file
/// Unicast over shared memory only, for a participant profile that carries both a shared-memory
/// and a UDPv4 transport (coop_local). Fast DDS 2.9 announces a unicast locator of every
/// transport and sends each sample to all of them: a peer on the same machine then receives
/// every sample twice, once per transport (measured: a 940 Hz stream also arrived as 930 UDP
/// datagrams/s beside the shared-memory copy). With the participant property
/// `coop.unicast = shm` in the profile, the metatraffic and user unicast locators are shared
/// memory only; UDPv4 (127.0.0.1) keeps the multicast participant discovery. Each sample is then
/// delivered once, and the two idle UDP unicast receive threads are gone.
#pragma once

#include <memory>
#include <string>

#include <fastdds/rtps/transport/TransportInterface.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "coop/dds/participant.hpp"

namespace coop::dds {

/// The default unicast locators of a profile's shared-memory transport (port 0: Fast DDS fills in
/// the participant's well-known ports), or an empty list if the profile has none.
inline eprosima::fastdds::rtps::LocatorList shm_unicast_locators(
    const eprosima::fastdds::dds::DomainParticipantQos& qos, bool metatraffic) {
  eprosima::fastdds::rtps::LocatorList locators;
  for (const auto& t : qos.transport().user_transports) {
    if (auto d =
            std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) {
      const std::unique_ptr<eprosima::fastdds::rtps::TransportInterface> transport(
          d->create_transport());
      if (transport != nullptr) {
        if (metatraffic) {
          transport->getDefaultMetatrafficUnicastLocators(locators, 0);
        } else {
          transport->getDefaultUnicastLocators(locators, 0);
        }
      }
      break;
    }
  }
  return locators;
}

/// The property a participant profile sets (in <rtps><propertiesPolicy>) to ask for it.
inline constexpr const char* kUnicastProperty = "coop.unicast";

/// Applies `coop.unicast` if the profile sets it: "shm" replaces the (empty) metatraffic and
/// default unicast locator lists by one shared-memory locator each (port 0: Fast DDS fills in
/// the well-known port of the participant id) and keeps the UDPv4 discovery multicast locator.
/// Returns true when applied. Throws DdsError for
/// another value, a profile without a shared-memory transport, or explicit unicast lists.
inline bool apply_unicast_property(eprosima::fastdds::dds::DomainParticipantQos& qos,
                                   const std::string& profile) {
  const std::string* value = nullptr;
  for (const auto& p : qos.properties().properties()) {
    if (p.name() == kUnicastProperty) {
      value = &p.value();
    }
  }
  if (value == nullptr) {
    return false;
  }
  if (*value != "shm") {
    throw DdsError("participant profile '" + profile + "': property " + kUnicastProperty + " is '" +
                   *value + "', not shm");
  }
  auto& wire = qos.wire_protocol();
  if (!wire.default_unicast_locator_list.empty() ||
      !wire.builtin.metatrafficUnicastLocatorList.empty()) {
    throw DdsError("participant profile '" + profile + "': " + kUnicastProperty +
                   "=shm cannot be combined with unicast locator lists of the profile's own");
  }
  const eprosima::fastdds::rtps::LocatorList meta = shm_unicast_locators(qos, true);
  const eprosima::fastdds::rtps::LocatorList user = shm_unicast_locators(qos, false);
  if (meta.empty() || user.empty()) {
    throw DdsError("participant profile '" + profile + "': " + kUnicastProperty +
                   "=shm needs a shared-memory transport");
  }
  wire.builtin.metatrafficUnicastLocatorList = meta;
  wire.default_unicast_locator_list = user;
  // Explicit unicast lists disable Fast DDS's default multicast list: put the UDPv4 discovery
  // multicast back (239.255.0.1, port 0 = the domain's well-known port), unless the profile
  // has its own.
  if (wire.builtin.metatrafficMulticastLocatorList.empty()) {
    eprosima::fastrtps::rtps::Locator_t multicast;
    multicast.kind = LOCATOR_KIND_UDPv4;
    multicast.port = 0;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(multicast, 239, 255, 0, 1);
    wire.builtin.metatrafficMulticastLocatorList.push_back(multicast);
  }
  return true;
}

}  // namespace coop::dds
