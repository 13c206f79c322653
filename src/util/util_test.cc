#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "util/background_task.h"
#include "util/check.h"
#include "util/job_queue.h"
#include "util/json.h"
#include "util/log.h"
#include "util/ordered_worker.h"
#include "util/output_path.h"
#include "util/windows.h"
#include "util/string_util.h"
#include "util/subprocess.h"

namespace slamdb {
namespace {

TEST(StringUtil, ParseFiniteDoubleIsStrict) {
  EXPECT_EQ(ParseFiniteDouble(" 1.5 "), 1.5);
  EXPECT_EQ(ParseFiniteDouble("-2e-3"), -2e-3);
  EXPECT_FALSE(ParseFiniteDouble("nan"));
  EXPECT_FALSE(ParseFiniteDouble("inf"));
  EXPECT_FALSE(ParseFiniteDouble("1.0x"));
  EXPECT_FALSE(ParseFiniteDouble(""));
  EXPECT_FALSE(ParseFiniteDouble("1e999"));
  EXPECT_EQ(ParseInt("42"), 42);
  EXPECT_FALSE(ParseInt("4.2"));
}

TEST(StringUtil, SplitFieldsSkipsEmpty) {
  const auto f = SplitFields("  a, b\t\tc ");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], "a");
  EXPECT_EQ(f[2], "c");
}

TEST(WindowSpans, CutInOrderAndAShortRemainderJoinsTheLast) {
  auto spans = [](size_t n, size_t w) {
    std::vector<std::pair<size_t, size_t>> out;
    for (const IndexSpan& s : WindowSpans(n, w)) out.emplace_back(s.first, s.count);
    return out;
  };
  using V = std::vector<std::pair<size_t, size_t>>;
  EXPECT_EQ(spans(300, 100), (V{{0, 100}, {100, 100}, {200, 100}}));
  EXPECT_EQ(spans(349, 100), (V{{0, 100}, {100, 100}, {200, 149}}));  // 49 < 50 joins.
  EXPECT_EQ(spans(350, 100), (V{{0, 100}, {100, 100}, {200, 100}, {300, 50}}));
  EXPECT_EQ(spans(40, 100), (V{{0, 40}}));
  EXPECT_TRUE(spans(0, 100).empty());
  EXPECT_TRUE(spans(10, 0).empty());
}

TEST(JobQueue, ProducerConsumerKeepsOrderAndBound) {
  JobQueue<int> q(4);
  std::vector<int> got;
  std::thread consumer([&] {
    while (auto v = q.Pop()) got.push_back(*v);
  });
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(q.Push(i));
    EXPECT_LE(q.Size(), 4u);
  }
  q.WaitUntilEmpty();
  q.Stop();
  consumer.join();
  ASSERT_EQ(got.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(got[i], i);
  EXPECT_FALSE(q.Push(1));
}

TEST(JobQueue, PopForTimesOut) {
  JobQueue<int> q(1);
  EXPECT_FALSE(q.PopFor(std::chrono::milliseconds(5)).has_value());
}

TEST(BackgroundTask, TheResultIsTakenOnceAndWaitWaitsForIt) {
  BackgroundTask<int> task;
  EXPECT_FALSE(task.Take(/*wait=*/true).has_value());  // None started.
  std::atomic<bool> release{false};
  task.Start([&](const std::atomic<bool>&) {
    while (!release.load()) std::this_thread::yield();
    return 7;
  });
  EXPECT_TRUE(task.Pending());
  EXPECT_FALSE(task.Take(/*wait=*/false).has_value());  // Still running.
  release = true;
  EXPECT_EQ(task.Take(/*wait=*/true), 7);
  EXPECT_FALSE(task.Pending());
  EXPECT_FALSE(task.Take(/*wait=*/true).has_value());  // Taken once.
}

// A new task stops the running one (it sees its stop flag and returns) and
// its result is dropped; Cancel drops too; the flag is clear for the next.
TEST(BackgroundTask, ANewTaskStopsAndDropsTheRunningOne) {
  BackgroundTask<int> task;
  std::atomic<bool> first_stopped{false};
  task.Start([&](const std::atomic<bool>& stop) {
    while (!stop.load()) std::this_thread::yield();
    first_stopped = true;
    return 1;
  });
  task.Start([](const std::atomic<bool>& stop) { return stop.load() ? -1 : 2; });
  EXPECT_TRUE(first_stopped);
  EXPECT_EQ(task.Take(/*wait=*/true), 2);

  task.Start([](const std::atomic<bool>& stop) {
    while (!stop.load()) std::this_thread::yield();
    return 3;
  });
  task.Cancel();
  EXPECT_FALSE(task.Pending());
  EXPECT_FALSE(task.Take(/*wait=*/true).has_value());
}

TEST(BackgroundTask, WhatTheTaskThrowsTakeRethrows) {
  BackgroundTask<int> task;
  task.Start([](const std::atomic<bool>&) -> int { throw std::runtime_error("bad job"); });
  EXPECT_THROW(task.Take(/*wait=*/true), std::runtime_error);
  EXPECT_FALSE(task.Pending());
  task.Start([](const std::atomic<bool>&) { return 4; });  // Usable again.
  EXPECT_EQ(task.Take(/*wait=*/true), 4);
}

TEST(OrderedWorker, RunsInTicketOrderAndWaitsForEachTicket) {
  std::vector<int> ran;  // Written by the worker only; read after the waits.
  std::atomic<bool> hold{true};
  OrderedWorker<int> worker(4, [&](int job) {
    while (hold.load()) std::this_thread::yield();
    ran.push_back(job);
  });
  EXPECT_EQ(worker.Send(10), 1);
  EXPECT_EQ(worker.Send(20), 2);
  EXPECT_FALSE(worker.Idle());
  hold = false;
  worker.WaitFor(1);
  worker.WaitForAll();
  EXPECT_TRUE(worker.Idle());
  EXPECT_EQ(ran, (std::vector<int>{10, 20}));
}

TEST(OrderedWorker, APublishedJobReleasesItsWaiterBeforeItEnds) {
  std::atomic<bool> finish{false}, ended{false};
  std::unique_ptr<OrderedWorker<int>> worker;
  worker = std::make_unique<OrderedWorker<int>>(2, [&](int) {
    worker->MarkPublished();
    while (!finish.load()) std::this_thread::yield();
    ended = true;
  });
  const int64_t ticket = worker->Send(1);
  worker->WaitForPublished(ticket);  // Returns while the job still runs.
  EXPECT_FALSE(ended.load());
  finish = true;
  worker->WaitFor(ticket);
  EXPECT_TRUE(ended.load());
}

TEST(OrderedWorker, TheFirstErrorStopsItAndReachesTheSenders) {
  std::atomic<int> runs{0};
  OrderedWorker<int> worker(8, [&](int job) {
    ++runs;
    if (job == 2) throw InputError("job 2 failed");
  });
  worker.Send(1);
  const int64_t failing = worker.Send(2);
  EXPECT_THROW(worker.WaitFor(failing), InputError);
  EXPECT_THROW(worker.RethrowError(), InputError);
  EXPECT_THROW(worker.Send(3), InputError);
  EXPECT_THROW(worker.WaitForAll(), InputError);
  EXPECT_EQ(runs.load(), 2);
}

TEST(Check, ThrowsWithCondition) {
  try {
    THROW_CHECK_EQ(1 + 1, 3);
    FAIL();
  } catch (const CheckError& e) {
    EXPECT_NE(std::string(e.what()).find("1 + 1 == 3"), std::string::npos);
  }
}

TEST(JsonWriter, WritesNestedDocument) {
  JsonWriter w(0);
  w.BeginObject()
      .Field("a", 1)
      .Field("b", std::optional<double>())
      .Field("c", std::nan(""))
      .Field("s", "x\"y");
  w.Key("list").BeginArray().Value(1.5).Value(true).EndArray();
  w.EndObject();
  EXPECT_EQ(w.str(),
            "{\"a\":1,\"b\":null,\"c\":null,\"s\":\"x\\\"y\",\"list\":[1.5,true]}");
}

TEST(ScopedOutput, LeavesNothingBehindUnlessCommitted) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("slamdb_util_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string final_path = (dir / "out.txt").string();
  {
    ScopedOutput out(final_path, ScopedOutput::Kind::kFile, false);
    std::ofstream(out.temp_path()) << "partial";
  }
  EXPECT_FALSE(PathExists(final_path));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  {
    ScopedOutput out(final_path, ScopedOutput::Kind::kFile, false);
    std::ofstream(out.temp_path()) << "done";
    out.Commit();
  }
  EXPECT_EQ(ReadFileToString(final_path), "done");
  EXPECT_THROW(ScopedOutput(final_path, ScopedOutput::Kind::kFile, false),
               InputError);
  EXPECT_THROW(ScopedOutput((dir / "missing" / "x").string(),
                            ScopedOutput::Kind::kDirectory, false),
               InputError);
  std::filesystem::remove_all(dir);
}

TEST(RunLoggedCommand, LogsOutputAndNamesTheFailure) {
  const auto log = std::filesystem::temp_directory_path() /
                   ("slamdb_subprocess_test_" + std::to_string(::getpid()) + ".log");
  std::filesystem::remove(log);
  RunLoggedCommand({"/bin/true"}, log.string(), "true");
  try {
    RunLoggedCommand({"/bin/sh", "-c", "echo hi; echo err >&2; exit 3"}, log.string(), "the shell");
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "the shell failed (exit code 3); see " + log.string());
  }
  const std::string text = ReadFileToString(log.string());
  EXPECT_NE(text.find("$ /bin/true\n"), std::string::npos) << text;
  EXPECT_NE(text.find("hi\nerr\n"), std::string::npos) << text;
  try {
    RunLoggedCommand({"/nonexistent/slamdb_run"}, log.string(), "x");
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/slamdb_run: cannot run"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(log);
}

TEST(Log, LevelsParseAndFilter) {
  for (LogLevel l : {LogLevel::kError, LogLevel::kWarning, LogLevel::kInfo,
                     LogLevel::kDebug}) {
    LogLevel parsed = LogLevel::kError;
    EXPECT_TRUE(ParseLogLevel(ToString(l), &parsed));
    EXPECT_EQ(parsed, l);
  }
  LogLevel untouched = LogLevel::kInfo;
  EXPECT_FALSE(ParseLogLevel("verbose", &untouched));
  EXPECT_FALSE(ParseLogLevel("INFO", &untouched));
  EXPECT_EQ(untouched, LogLevel::kInfo);
  EXPECT_TRUE(LogEnabled(LogLevel::kWarning));  // The default level.
  EXPECT_FALSE(LogEnabled(LogLevel::kInfo));
  SetLogLevel(LogLevel::kDebug);
  EXPECT_TRUE(LogEnabled(LogLevel::kDebug));
  SetLogLevel(LogLevel::kError);
  EXPECT_FALSE(LogEnabled(LogLevel::kWarning));
  SetLogLevel(LogLevel::kWarning);
}

}  // namespace
}  // namespace slamdb
