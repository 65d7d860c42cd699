#include "coop/dds/topics.hpp"

namespace coop::dds {

const TopicInfo* find_topic(std::string_view name) {
  for (const TopicInfo& info : all_topics()) {
    if (info.name == name) {
      return &info;
    }
  }
  return nullptr;
}

}  // namespace coop::dds
