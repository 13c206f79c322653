#include "app/recovery_scheduler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

namespace slamdb {
namespace {

using std::chrono::milliseconds;

void WaitUntil(const std::atomic<bool>& flag) {
  while (!flag.load()) std::this_thread::yield();
}

// The worker's keyframes reach local mapping only between live frames, at
// most one per live frame with keyframes_per_frame 1, and all once lifted.
TEST(RecoveryScheduler, BoundedKeyframesOnlyBetweenLiveFrames) {
  RecoveryScheduler scheduler(1);
  ASSERT_TRUE(scheduler.bounded());
  std::atomic<int> mapped{0};
  std::thread worker([&] {
    for (int i = 0; i < 6; ++i) {
      scheduler.TakeKeyframeAllowance();
      ++mapped;
      scheduler.ReleaseKeyframeAllowance();
    }
  });
  std::this_thread::sleep_for(milliseconds(30));
  EXPECT_EQ(mapped.load(), 0) << "a keyframe without a grant";
  for (int frame = 1; frame <= 4; ++frame) {
    scheduler.AfterLiveFrame();
    scheduler.CloseKeyframeWindow();
    const int at_frame = mapped.load();
    EXPECT_LE(at_frame, frame);
    std::this_thread::sleep_for(milliseconds(10));  // The live frame is tracked.
    EXPECT_EQ(mapped.load(), at_frame) << "a keyframe while tracking frame " << frame;
  }
  scheduler.Lift();
  worker.join();
  EXPECT_EQ(mapped.load(), 6);
}

TEST(RecoveryScheduler, TheNextLiveFrameWaitsForTheKeyframeInFlight) {
  RecoveryScheduler scheduler(1);
  std::atomic<bool> taken{false}, released{false};
  std::thread worker([&] {
    scheduler.TakeKeyframeAllowance();
    taken = true;
    std::this_thread::sleep_for(milliseconds(30));  // Local mapping at work.
    released = true;
    scheduler.ReleaseKeyframeAllowance();
  });
  scheduler.AfterLiveFrame();
  WaitUntil(taken);
  scheduler.CloseKeyframeWindow();
  EXPECT_TRUE(released.load());
  worker.join();
}

TEST(RecoveryScheduler, UnlimitedWaitsForEveryTriggerSent) {
  RecoveryScheduler scheduler(0);
  ASSERT_FALSE(scheduler.bounded());
  scheduler.TakeKeyframeAllowance();  // No grants to wait for.
  scheduler.ReleaseKeyframeAllowance();
  scheduler.TriggerSent();
  scheduler.TriggerSent();
  std::atomic<bool> second_done{false};
  std::thread worker([&] {
    std::this_thread::sleep_for(milliseconds(20));
    scheduler.TriggerDone();
    std::this_thread::sleep_for(milliseconds(20));
    second_done = true;
    scheduler.TriggerDone();
  });
  scheduler.AfterLiveFrame();
  EXPECT_TRUE(second_done.load());
  worker.join();
  EXPECT_EQ(scheduler.error(), nullptr);
}

TEST(RecoveryScheduler, AFailedWorkerWakesTheTrackerAndKeepsTheFirstError) {
  RecoveryScheduler scheduler(0);
  scheduler.TriggerSent();
  std::thread worker([&] {
    std::this_thread::sleep_for(milliseconds(20));
    scheduler.WorkerFailed(std::make_exception_ptr(std::runtime_error("first")));
    scheduler.WorkerFailed(std::make_exception_ptr(std::runtime_error("second")));
  });
  scheduler.AfterLiveFrame();  // Returns although the trigger is not done.
  worker.join();
  ASSERT_NE(scheduler.error(), nullptr);
  try {
    std::rethrow_exception(scheduler.error());
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first");
  }
}

}  // namespace
}  // namespace slamdb
