#include "server/metrics.h"

#include <cstdio>
#include <cstdlib>

#include "core/common/str_cat.h"

namespace tandem::server {
namespace {

// Method names come from gRPC's table of served methods, but a cap keeps the map bounded whatever arrives.
constexpr std::size_t kMaxMethods = 200;
constexpr char kOtherMethod[] = "other";

// The shortest of 15 to 17 significant digits that reads back as `value` (0.0025, not 0.0025000000000000001).
std::string Number(double value) {
  char text[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  return text;
}

std::string WithLabels(std::string_view labels, std::string_view extra) {
  if (labels.empty()) return StrCat("{", extra, "}");
  return StrCat("{", labels, ",", extra, "}");
}

}  // namespace

std::string LabelValue(std::string_view text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '\\' || c == '"') {
      escaped += '\\';
      escaped += c;
    } else if (c == '\n') {
      escaped += "\\n";
    } else {
      escaped += c;
    }
  }
  return escaped;
}

void Histogram::Observe(double seconds) {
  std::size_t bucket = 0;
  while (bucket < kBounds.size() && seconds > kBounds[bucket]) ++bucket;
  std::lock_guard lock(mutex_);
  if (bucket < kBounds.size()) ++counts_[bucket];
  ++count_;
  sum_ += seconds;
}

std::string Histogram::Exposition(std::string_view name, std::string_view labels) const {
  std::lock_guard lock(mutex_);
  std::string text;
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    cumulative += counts_[i];
    text += StrCat(name, "_bucket", WithLabels(labels, StrCat("le=\"", Number(kBounds[i]), "\"")), " ", cumulative, "\n");
  }
  text += StrCat(name, "_bucket", WithLabels(labels, "le=\"+Inf\""), " ", count_, "\n");
  const std::string plain_labels = labels.empty() ? std::string() : StrCat("{", labels, "}");
  text += StrCat(name, "_sum", plain_labels, " ", Number(sum_), "\n");
  text += StrCat(name, "_count", plain_labels, " ", count_, "\n");
  return text;
}

void Metrics::RecordCall(std::string_view method, std::string_view code, double seconds) {
  std::lock_guard lock(mutex_);
  auto it = methods_.find(method);
  if (it == methods_.end()) {
    const std::string_view key = methods_.size() < kMaxMethods ? method : std::string_view(kOtherMethod);
    it = methods_.try_emplace(std::string(key)).first;
  }
  auto counted = it->second.calls_by_code.find(code);
  if (counted == it->second.calls_by_code.end()) counted = it->second.calls_by_code.emplace(std::string(code), 0).first;
  ++counted->second;
  it->second.latency.Observe(seconds);
}

void Metrics::AddCounter(std::string name, std::string help, std::function<double()> read) {
  std::lock_guard lock(mutex_);
  reads_.push_back({std::move(name), std::move(help), "counter", std::move(read)});
}

void Metrics::AddGauge(std::string name, std::string help, std::function<double()> read) {
  std::lock_guard lock(mutex_);
  reads_.push_back({std::move(name), std::move(help), "gauge", std::move(read)});
}

void Metrics::AddHistogram(std::string name, std::string help, std::string labels, const Histogram* histogram) {
  std::lock_guard lock(mutex_);
  histograms_.push_back({std::move(name), std::move(help), std::move(labels), histogram});
}

std::string Metrics::Exposition() const {
  // The counts are copied under the lock; the values others own are read after it is released, since
  // reading them may take their own locks (an execution's), and every finished call waits for this one.
  std::string text;
  std::vector<OwnedHistogram> histograms;
  std::vector<Read> reads;
  {
    std::lock_guard lock(mutex_);
    text += "# HELP tandem_rpc_calls_total Calls finished, by method and status code.\n";
    text += "# TYPE tandem_rpc_calls_total counter\n";
    for (const auto& [method, stats] : methods_) {
      for (const auto& [code, count] : stats.calls_by_code) {
        text += StrCat("tandem_rpc_calls_total{method=\"", LabelValue(method), "\",code=\"", LabelValue(code), "\"} ",
                       count, "\n");
      }
    }
    text += "# HELP tandem_rpc_latency_seconds Time from a call's start to its status, by method.\n";
    text += "# TYPE tandem_rpc_latency_seconds histogram\n";
    for (const auto& [method, stats] : methods_) {
      text += stats.latency.Exposition("tandem_rpc_latency_seconds", StrCat("method=\"", LabelValue(method), "\""));
    }
    histograms = histograms_;
    reads = reads_;
  }
  std::string described;  // a name's HELP and TYPE go once, before its first series
  for (const OwnedHistogram& histogram : histograms) {
    if (described != histogram.name) {
      text += StrCat("# HELP ", histogram.name, " ", histogram.help, "\n# TYPE ", histogram.name, " histogram\n");
      described = histogram.name;
    }
    text += histogram.histogram->Exposition(histogram.name, histogram.labels);
  }
  for (const Read& read : reads) {
    text += StrCat("# HELP ", read.name, " ", read.help, "\n# TYPE ", read.name, " ", read.type, "\n", read.name, " ",
                   Number(read.read()), "\n");
  }
  return text;
}

}  // namespace tandem::server
