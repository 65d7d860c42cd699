/// @file
/// A sample's CDR bytes exactly as Fast DDS puts them on the wire (XCDR1 with the 4-byte
/// encapsulation header), for recording and for generic tools that decode them with the IDL.
#pragma once

#include <cstdint>
#include <cstring>

#include <fastdds/rtps/common/SerializedPayload.h>

namespace coop::dds {

/// Serializes `sample` with its generated PubSubType. Returns false if it does not fit the
/// type's bounds.
template <class T, class PubSub>
bool serialize_cdr(PubSub& type, const T& sample,
                   eprosima::fastrtps::rtps::SerializedPayload_t& out) {
  T* data = const_cast<T*>(&sample);  // the generated API takes void*; it does not modify it
  const std::uint32_t size = type.getSerializedSizeProvider(data)();
  out.reserve(size);
  // Alignment padding is left untouched by Fast CDR: zero it so that equal samples give equal
  // bytes (and no stale bytes of an earlier sample end up in a file).
  std::memset(out.data, 0, size);
  return type.serialize(data, &out);
}

}  // namespace coop::dds
