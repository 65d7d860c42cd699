/// @file
/// The recorder's behaviour without DDS: CDR samples of every topic into one MCAP file, one
/// channel per topic (message encoding "cdr"), one omgidl schema per IDL type.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "coop/mcap/writer.hpp"

namespace coop::recorder {

/// One recorded topic, as described by the topic table.
struct TopicSpec {
  std::string topic;      ///< DDS topic name, e.g. "coop/uav/imu" (the channel topic)
  std::string type_name;  ///< fully scoped IDL type, e.g. "coop::Imu" (the schema name)
  std::string idl_file;   ///< file that declares the type, e.g. "sensors.idl"
  std::string qos;        ///< endpoint profile name
  double rate_hz = 0.0;   ///< nominal rate (0 = aperiodic)
  bool keyed = false;
};

struct RecorderOptions {
  mcap::WriterOptions writer;
  /// Written once at the start as the Metadata record "coop_recording".
  std::map<std::string, std::string> run_metadata;
};

/// Thread-safe recording: record() may be called from any thread (Fast DDS callbacks); one
/// mutex serializes the writes, and each record reaches the file before record() returns.
class Recorder {
 public:
  /// Creates `path` with a schema per type (the IDL text of its file and of every file that
  /// file includes, from `idl_files`) and a channel per topic. Throws mcap::Error.
  Recorder(const std::string& path, std::vector<TopicSpec> topics,
           const std::map<std::string, std::string>& idl_files, RecorderOptions options = {});

  /// Records one serialized sample of topics()[topic]. Never throws: the first write failure
  /// is kept (error()) and later samples are dropped.
  void record(std::size_t topic, std::uint32_t sequence, std::uint64_t log_time_ns,
              std::uint64_t publish_time_ns, const std::uint8_t* cdr, std::size_t size);
  /// Closes a chunk that has been open for the writer's chunk duration (call periodically).
  void tick(std::uint64_t now_ns);
  /// Finishes the file (summary and footer). Throws mcap::Error.
  void close();

  /// The first write failure, or "".
  std::string error() const;
  const std::vector<TopicSpec>& topics() const { return topics_; }
  std::uint64_t messages() const { return total_.load(); }
  std::uint64_t messages(std::size_t topic) const { return counts_.at(topic)->load(); }
  std::uint64_t bytes_written() const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<TopicSpec> topics_;
  std::vector<std::uint16_t> channel_of_;
  std::vector<std::unique_ptr<std::atomic<std::uint64_t>>> counts_;
  std::atomic<std::uint64_t> total_{0};
  mutable std::mutex mutex_;
  std::unique_ptr<mcap::Writer> writer_;
  std::string error_;
};

}  // namespace coop::recorder
