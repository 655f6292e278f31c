#pragma once
// The server's metrics in Prometheus' text exposition format (version 0.0.4), served by MetricsEndpoint on
// `--metrics-listen`: per-RPC call counts by status code and latency histograms, planning times, cache
// hits, watchers and executions. Counts are kept here; values that others own (a cache's hits, the number
// of running executions) are read from them when scraped.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tandem::server {

// A latency histogram with fixed buckets (seconds, 1 ms to 5 min): cumulative counts, sum, count.
class Histogram {
 public:
  static constexpr std::array<double, 16> kBounds = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                                     0.5,   1,      2.5,   5,    10,    30,    60,  300};
  void Observe(double seconds);
  // Prometheus lines for `name` with `labels` (e.g. `method="/a.B/C"`, or empty).
  std::string Exposition(std::string_view name, std::string_view labels) const;

 private:
  mutable std::mutex mutex_;
  std::array<std::uint64_t, kBounds.size()> counts_{};  // per bucket, not cumulative
  std::uint64_t count_ = 0;
  double sum_ = 0;
};

class Metrics {
 public:
  // One finished call: `method` (the full gRPC name), its status code's canonical name, its latency.
  void RecordCall(std::string_view method, std::string_view code, double seconds);

  // A value another part of the server owns, read at every scrape: a counter only grows, a gauge goes up
  // and down. `name` must be a valid Prometheus metric name; `help` one line.
  void AddCounter(std::string name, std::string help, std::function<double()> read);
  void AddGauge(std::string name, std::string help, std::function<double()> read);
  // A histogram another part owns, with its label set (e.g. `planner="process"`); several may share a name.
  void AddHistogram(std::string name, std::string help, std::string labels, const Histogram* histogram);

  // Everything, in the text format.
  std::string Exposition() const;

 private:
  struct Read {
    std::string name, help, type;
    std::function<double()> read;
  };
  struct OwnedHistogram {
    std::string name, help, labels;
    const Histogram* histogram;
  };
  struct MethodStats {
    std::map<std::string, std::uint64_t, std::less<>> calls_by_code;
    Histogram latency;
  };

  mutable std::mutex mutex_;
  std::map<std::string, MethodStats, std::less<>> methods_;
  std::vector<Read> reads_;
  std::vector<OwnedHistogram> histograms_;
};

// `text` as a Prometheus label value: backslash, quote and newline escaped.
std::string LabelValue(std::string_view text);

}  // namespace tandem::server
