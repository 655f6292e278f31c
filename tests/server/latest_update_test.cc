// A slow watcher's mailbox holds one update, the newest, and names the ones it replaced.

#include "server/latest_update.h"

#include <gtest/gtest.h>

#include <string>

namespace tandem::server {
namespace {

struct Update {
  int state = 0;
  std::string text;
  const std::string& description() const { return text; }
  void set_description(std::string value) { text = std::move(value); }
};

TEST(LatestUpdate, KeepsTheNewestAndNamesWhatItSkipped) {
  LatestUpdate<Update> mailbox(32);
  EXPECT_TRUE(mailbox.empty());
  for (int i = 1; i <= 1000; ++i) mailbox.Offer({i, "step " + std::to_string(i)});
  auto taken = mailbox.Take();
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(taken->state, 1000) << "the newest";
  EXPECT_EQ(taken->text.rfind("step 1; step 2", 0), 0u) << taken->text;
  EXPECT_LE(taken->text.size(), 32u) << "the skipped descriptions are capped";
  EXPECT_TRUE(mailbox.empty());
  EXPECT_FALSE(mailbox.Take().has_value());
  mailbox.Offer({7, "alone"});
  EXPECT_EQ(mailbox.Take()->text, "alone");
}

}  // namespace
}  // namespace tandem::server
