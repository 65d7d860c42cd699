/// @file
/// A content filter "one robot's samples" for the keyed per-robot topics whose every sample
/// starts with `Header header; @key unsigned long robot_id;` (coop/ugv/encoders, coop/ugv/scan,
/// coop/ugv/velocity_cmd). A UGV agent reads these topics through it, so a team of N UGVs no
/// longer delivers every robot's samples to every UGV (N^2 messages): the writer applies the
/// filter itself when it can (Fast DDS 2.9 writer-side filtering: a writer with an infinite
/// liveliness lease, e.g. the simulator's sensors, sends each UGV only its own samples), and the
/// reader drops the others otherwise (commands: their writers assert liveliness by topic).
///
/// Filter class kRobotFilterClass, expression "robot_id = %0", one parameter: the robot id.
/// Every coop participant registers the factory (Participant's writers and readers do it
/// before their first endpoint), since a writer filters only for the classes it knows.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include "common.h"

namespace coop::dds {

inline constexpr const char* kRobotFilterClass = "COOP_ROBOT_ID";
inline constexpr const char* kRobotFilterExpression = "robot_id = %0";

/// Reads the robot id of a serialized sample (encapsulation, Header, then the u32 robot id).
/// False if the payload is too short or malformed.
inline bool robot_id_of(const eprosima::fastrtps::rtps::SerializedPayload_t& payload,
                        std::uint32_t* id) {
  try {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.length);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    coop::Header header;
    header.deserialize(cdr);
    cdr >> *id;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

class RobotIdFilter final : public eprosima::fastdds::dds::IContentFilter {
 public:
  explicit RobotIdFilter(std::uint32_t id) : id_(id) {}
  virtual ~RobotIdFilter() = default;
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&,
                const GUID_t&) const override {
    std::uint32_t id = 0;
    return robot_id_of(payload, &id) && id == id_;
  }
  void set_id(std::uint32_t id) { id_ = id; }

 private:
  std::uint32_t id_;
};

class RobotIdFilterFactory : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char*, const char*,
                                     const eprosima::fastdds::dds::TopicDataType*,
                                     const char* expression, const ParameterSeq& parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter) override {
    // expression is nullptr when only the parameters change.
    if ((expression != nullptr && std::strcmp(expression, kRobotFilterExpression) != 0) ||
        parameters.length() != 1) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    std::uint32_t id = 0;
    try {
      std::size_t used = 0;
      const std::string text = parameters[0];
      const unsigned long v = std::stoul(text, &used);
      if (used != text.size() || v > 0xFFFFFFFFUL) {
        return ReturnCode_t::RETCODE_BAD_PARAMETER;
      }
      id = static_cast<std::uint32_t>(v);
    } catch (const std::exception&) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    if (filter == nullptr) {
      filter = new RobotIdFilter(id);
    } else {
      static_cast<RobotIdFilter*>(filter)->set_id(id);
    }
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*,
                                     eprosima::fastdds::dds::IContentFilter* filter) override {
    delete static_cast<RobotIdFilter*>(filter);
    return ReturnCode_t::RETCODE_OK;
  }

  static RobotIdFilterFactory& instance() {
    static RobotIdFilterFactory factory;
    return factory;
  }
};

/// Registers the factory on the participant once (later calls find it registered).
inline void register_robot_filter(eprosima::fastdds::dds::DomainParticipant* participant) {
  if (participant->lookup_content_filter_factory(kRobotFilterClass) == nullptr) {
    participant->register_content_filter_factory(kRobotFilterClass,
                                                 &RobotIdFilterFactory::instance());
  }
}

}  // namespace coop::dds
