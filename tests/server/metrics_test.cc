#include "server/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <mutex>
#include <string>
#include <thread>

namespace tandem::server {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(Histogram, CountsEachObservationInItsBucketCumulatively) {
  Histogram histogram;
  histogram.Observe(0.0005);  // le 0.001
  histogram.Observe(0.003);   // le 0.005
  histogram.Observe(1000);    // only +Inf
  const std::string text = histogram.Exposition("t_seconds", "method=\"m\"");
  EXPECT_THAT(text, HasSubstr("t_seconds_bucket{method=\"m\",le=\"0.001\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_bucket{method=\"m\",le=\"0.0025\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_bucket{method=\"m\",le=\"0.005\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_bucket{method=\"m\",le=\"300\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_bucket{method=\"m\",le=\"+Inf\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_count{method=\"m\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("t_seconds_sum{method=\"m\"} 1000.0035\n"));
}

TEST(Histogram, AnObservationOnABoundIsInThatBucket) {
  Histogram histogram;
  histogram.Observe(0.1);
  EXPECT_THAT(histogram.Exposition("h", ""), HasSubstr("h_bucket{le=\"0.1\"} 1\n"));
  EXPECT_THAT(histogram.Exposition("h", ""), HasSubstr("h_bucket{le=\"0.05\"} 0\n"));
}

TEST(Metrics, CountsCallsByMethodAndCode) {
  Metrics metrics;
  metrics.RecordCall("/tandem.v1.SceneService/GetScene", "OK", 0.002);
  metrics.RecordCall("/tandem.v1.SceneService/GetScene", "OK", 0.004);
  metrics.RecordCall("/tandem.v1.SceneService/GetScene", "NOT_FOUND", 0.001);
  const std::string text = metrics.Exposition();
  EXPECT_THAT(text, HasSubstr("# TYPE tandem_rpc_calls_total counter\n"));
  EXPECT_THAT(text, HasSubstr("tandem_rpc_calls_total{method=\"/tandem.v1.SceneService/GetScene\",code=\"OK\"} 2\n"));
  EXPECT_THAT(text,
              HasSubstr("tandem_rpc_calls_total{method=\"/tandem.v1.SceneService/GetScene\",code=\"NOT_FOUND\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("tandem_rpc_latency_seconds_count{method=\"/tandem.v1.SceneService/GetScene\"} 3\n"));
}

TEST(Metrics, ReadsOwnedValuesAtEveryScrape) {
  Metrics metrics;
  double watchers = 3;
  metrics.AddGauge("tandem_scene_watchers", "open streams", [&] { return watchers; });
  metrics.AddCounter("tandem_hits_total", "hits", [] { return 7.0; });
  EXPECT_THAT(metrics.Exposition(), HasSubstr("# TYPE tandem_scene_watchers gauge\ntandem_scene_watchers 3\n"));
  watchers = 1;
  EXPECT_THAT(metrics.Exposition(), HasSubstr("tandem_scene_watchers 1\n"));
  EXPECT_THAT(metrics.Exposition(), HasSubstr("# TYPE tandem_hits_total counter\ntandem_hits_total 7\n"));
}

TEST(Metrics, AGaugeThatBlocksBlocksNoCallBeingRecorded) {
  Metrics metrics;
  std::mutex mutex;
  std::condition_variable changed;
  bool reading = false;
  bool released = false;
  // A gauge that waits, as one that takes a busy execution's lock does.
  metrics.AddGauge("tandem_slow", "a gauge that waits", [&] {
    std::unique_lock lock(mutex);
    reading = true;
    changed.notify_all();
    changed.wait(lock, [&] { return released; });
    return 1.0;
  });
  std::thread scrape([&] { (void)metrics.Exposition(); });
  {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return reading; });
  }
  // While the scrape waits in the gauge, a call's completion is recorded. (A generous bound only tells a
  // deadlock from a pass: it is not a timing target.)
  auto recorded =
      std::async(std::launch::async, [&] { metrics.RecordCall("/tandem.v1.SceneService/GetScene", "OK", 0.001); });
  const bool done = recorded.wait_for(std::chrono::seconds(30)) == std::future_status::ready;
  EXPECT_TRUE(done) << "RecordCall waited for the scrape's gauge";
  {
    std::lock_guard lock(mutex);
    released = true;
  }
  changed.notify_all();
  scrape.join();
  recorded.wait();
  EXPECT_THAT(metrics.Exposition(), HasSubstr("tandem_slow 1\n"));
}

TEST(Metrics, HistogramsSharingANameAreDescribedOnce) {
  Metrics metrics;
  Histogram process, action;
  process.Observe(0.2);
  metrics.AddHistogram("tandem_planning_seconds", "planning", "planner=\"process\"", &process);
  metrics.AddHistogram("tandem_planning_seconds", "planning", "planner=\"action\"", &action);
  const std::string text = metrics.Exposition();
  EXPECT_EQ(text.find("# TYPE tandem_planning_seconds histogram"), text.rfind("# TYPE tandem_planning_seconds histogram"));
  EXPECT_THAT(text, HasSubstr("tandem_planning_seconds_count{planner=\"process\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("tandem_planning_seconds_count{planner=\"action\"} 0\n"));
}

TEST(Metrics, MethodNamesAreBoundedAndEscaped) {
  Metrics metrics;
  for (int i = 0; i < 300; ++i) metrics.RecordCall("/m" + std::to_string(i), "OK", 0.001);
  metrics.RecordCall("/evil\"\n", "OK", 0.001);
  const std::string text = metrics.Exposition();
  EXPECT_THAT(text, HasSubstr("method=\"other\""));
  EXPECT_THAT(text, Not(HasSubstr("/m250\"")));
  EXPECT_EQ(LabelValue("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
}

}  // namespace
}  // namespace tandem::server
