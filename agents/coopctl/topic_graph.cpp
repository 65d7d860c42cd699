#include "topic_graph.hpp"

#include <algorithm>
#include <map>
#include <set>

namespace coop::coopctl {

TopicGraph topic_graph(std::vector<GraphEndpoint> endpoints, const std::string& only_topic) {
  std::sort(endpoints.begin(), endpoints.end(), [](const GraphEndpoint& a, const GraphEndpoint& b) {
    if (a.topic != b.topic) return a.topic < b.topic;
    if (a.writer != b.writer) return a.writer;
    return a.who < b.who;
  });
  std::map<std::string, std::vector<const GraphEndpoint*>> by_topic;
  for (const GraphEndpoint& e : endpoints) {
    if (only_topic.empty() || e.topic == only_topic) {
      by_topic[e.topic].push_back(&e);
    }
  }
  TopicGraph g;
  for (const auto& [topic, list] : by_topic) {
    std::set<std::string> types;
    std::size_t writers = 0;
    for (const GraphEndpoint* e : list) {
      types.insert(e->type);
      writers += e->writer ? 1 : 0;
    }
    std::string type_text;
    for (const std::string& t : types) {
      type_text += (type_text.empty() ? "" : ", ") + t;
    }
    g.lines.push_back(topic + " (" + type_text + "): " + std::to_string(writers) + " writer(s), " +
                      std::to_string(list.size() - writers) + " reader(s)");
    for (const GraphEndpoint* e : list) {
      std::string line = std::string(e->writer ? "  writer " : "  reader ") + e->who;
      if (types.size() > 1) {
        line += " [" + e->type + "]";
      }
      g.lines.push_back(line + ": " + runtime::describe(e->qos));
    }
    for (const GraphEndpoint* w : list) {
      if (!w->writer) continue;
      for (const GraphEndpoint* r : list) {
        if (r->writer) continue;
        std::string why;
        if (w->type != r->type) {
          why = "types: the writer's " + w->type + ", the reader's " + r->type;
        } else {
          for (const std::string& c : runtime::qos_conflicts(w->qos, r->qos)) {
            why += (why.empty() ? "" : "; ") + c;
          }
        }
        if (!why.empty()) {
          ++g.mismatches;
          g.lines.push_back("  MISMATCH writer " + w->who + " -> reader " + r->who + ": " + why);
        }
      }
    }
    ++g.topics;
    g.endpoints += list.size();
  }
  return g;
}

}  // namespace coop::coopctl
