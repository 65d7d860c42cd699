// truth_dump: a test agent that writes every coop/sim/ground_truth sample to a file, one line
// per sample at full double precision. With --time-mode lockstep it takes part in the lockstep
// protocol, so no sample can be missed and two runs can be compared byte for byte.
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("truth_dump", "recorder", "Writes ground truth to a text file.");
  std::string out_path;
  double rate_hz = 100.0;
  runner.options().add("out", "output file", &out_path);
  runner.options().add("rate", "step rate of the lockstep driver, Hz", &rate_hz);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    std::unique_ptr<FILE, int (*)(FILE*)> out(std::fopen(out_path.c_str(), "w"), &std::fclose);
    if (!out) {
      throw std::runtime_error("cannot write " + out_path);
    }
    std::mutex mutex;
    coop::dds::Reader<coop::GroundTruth> reader(
        ctx.participant(), coop::dds::topics::kGroundTruth,
        [&](const coop::GroundTruth& g, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          const auto& u = g.uav();
          std::fprintf(out.get(), "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g",
                       g.header().sim_time_s(), u.position_m().x(), u.position_m().y(),
                       u.position_m().z(), u.attitude().w(), u.attitude().x(), u.attitude().y(),
                       u.attitude().z());
          for (const auto& v : g.ugvs()) {
            std::fprintf(out.get(), " %u %.17g %.17g %.17g", v.robot_id(), v.position_m().x(),
                         v.position_m().y(), v.heading_rad());
          }
          std::fprintf(out.get(), "\n");
        });
    coop::dds::StepDriver driver(ctx, rate_hz);
    driver.input(reader);
    ctx.set_state(coop::AGENT_RUNNING);
    driver.run([](double) {}, false);
    return 0;
  });
}
