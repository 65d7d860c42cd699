#include "recorder.hpp"

#include <sstream>

#include "coop/mcap/omgidl.hpp"

namespace coop::recorder {

namespace {
std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

Recorder::Recorder(const std::string& path, std::vector<TopicSpec> topics,
                   const std::map<std::string, std::string>& idl_files, RecorderOptions options)
    : path_(path), topics_(std::move(topics)) {
  writer_ = std::make_unique<mcap::Writer>(path, options.writer);
  std::map<std::string, std::uint16_t> schema_of;
  for (const TopicSpec& t : topics_) {
    auto it = schema_of.find(t.type_name);
    if (it == schema_of.end()) {
      const std::uint16_t id = writer_->add_schema(t.type_name, mcap::kOmgIdl,
                                                   mcap::omgidl_schema(t.idl_file, idl_files));
      it = schema_of.emplace(t.type_name, id).first;
    }
    channel_of_.push_back(writer_->add_channel(it->second, t.topic, "cdr",
                                               {{"type", t.type_name},
                                                {"idl_file", t.idl_file},
                                                {"qos", t.qos},
                                                {"rate_hz", number(t.rate_hz)},
                                                {"keyed", t.keyed ? "true" : "false"}}));
    counts_.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
  }
  if (!options.run_metadata.empty()) {
    writer_->add_metadata("coop_recording", options.run_metadata);
  }
}

void Recorder::record(std::size_t topic, std::uint32_t sequence, std::uint64_t log_time_ns,
                      std::uint64_t publish_time_ns, const std::uint8_t* cdr, std::size_t size) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_.empty() || writer_->closed() || topic >= channel_of_.size()) {
    return;
  }
  try {
    writer_->write(channel_of_[topic], sequence, log_time_ns, publish_time_ns, cdr, size);
  } catch (const std::exception& e) {
    error_ = e.what();
    return;
  }
  counts_[topic]->fetch_add(1);
  total_.fetch_add(1);
}

void Recorder::tick(std::uint64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_.empty() || writer_->closed()) {
    return;
  }
  try {
    writer_->close_chunk_if_older(now_ns);
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

void Recorder::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  writer_->close();
}

std::string Recorder::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

std::uint64_t Recorder::bytes_written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writer_->bytes_written();
}

}  // namespace coop::recorder
