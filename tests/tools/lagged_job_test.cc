#include "tools/lagged_job.h"

#include <gtest/gtest.h>

#include <thread>

namespace perch::tools {
namespace {

TEST(LaggedJobTest, IsDueAfterItsLagOfTicks) {
  LaggedJob<int> job(2);
  EXPECT_TRUE(job.lagged());
  EXPECT_FALSE(job.Tick());  // nothing pending
  job.Start([] { return 7; });
  EXPECT_TRUE(job.pending());
  EXPECT_FALSE(job.Tick());
  EXPECT_FALSE(job.Tick());
  EXPECT_TRUE(job.Tick());
  EXPECT_EQ(job.Join(), 7);
  EXPECT_FALSE(job.pending());
  EXPECT_EQ(job.Join(), std::nullopt);
}

TEST(LaggedJobTest, WithoutLagRunsOnTheJoiningThread) {
  LaggedJob<std::thread::id> job(0);
  EXPECT_FALSE(job.lagged());
  job.Start([] { return std::this_thread::get_id(); });
  EXPECT_TRUE(job.Tick());  // due at once
  EXPECT_EQ(job.Join(), std::this_thread::get_id());
}

TEST(LaggedJobTest, WithLagRunsOnAnotherThread) {
  LaggedJob<std::thread::id> job(1);
  job.Start([] { return std::this_thread::get_id(); });
  EXPECT_NE(job.Join(), std::this_thread::get_id());
}

}  // namespace
}  // namespace perch::tools
