// The driver's 1 kHz loop (robot_driver/driver_loop.h) tick by tick with a
// scripted backend and an injected clock: commands from the mailbox are
// applied, the watchdog holds and faults, the fault resets on a HOLD
// command at rest, backend faults and lost readings fault, each tick's state
// reaches the publisher's mailbox; with the MuJoCo twin, a tick allocates
// nothing (run under the allocation counter); and Run() ticks in real time
// and holds the arm to rest when stopped.
#include "robot_driver/driver_loop.h"

#include <gtest/gtest.h>

#include <atomic>
#include <array>
#include <chrono>
#include <memory>
#include <thread>

#include "common/rt/periodic_ticker.h"
#include "common/rt/realtime.h"
#include "robot_driver/mujoco_twin.h"

namespace ddpgfd::robot_driver {
namespace {

constexpr int64_t kMs = 1'000'000;

JointArray Filled(double v) {
  JointArray a{};
  a.fill(v);
  return a;
}

// A perfect servo: the measured velocity is the last one written.
class ScriptedBackend final : public RobotBackend {
 public:
  std::string name() const override { return "scripted"; }
  void Open() override {}
  bool Read(int64_t now_ns, RobotReading* out) override {
    last_read_ns = now_ns;
    if (!readable) return false;
    *out = RobotReading{};
    out->qd = written;
    out->fault = fault;
    return true;
  }
  void Write(const JointArray& qd) override {
    written = qd;
    ++writes;
  }
  bool ClearFault() override {
    ++clear_calls;
    if (clears) fault = false;
    return clears;
  }
  void Close() override {}
  std::string Summary() const override { return "scripted"; }

  JointArray written{};
  int writes = 0, clear_calls = 0;
  bool readable = true, fault = false, clears = true;
  int64_t last_read_ns = 0;
};

class DriverLoopTest : public ::testing::Test {
 protected:
  DriverMode TickAt(int64_t t) { return loop_.Tick(t, t, 1'700'000'000'000'000 + t / 1000); }
  void Command(int64_t received_ns, DriverMode mode, double qd) {
    ReceivedCommand c;
    c.received_ns = received_ns;
    c.mode = mode;
    c.qd = Filled(qd);
    c.seq = ++seq_;
    commands_.Publish(c);
  }

  ScriptedBackend backend_;
  rt::LatestValue<ReceivedCommand> commands_;
  rt::LatestValue<StateSample> states_;
  rt::Wakeup wakeup_;
  DriverLoop loop_{WatchdogConfig{}, backend_, commands_, states_, &wakeup_};
  int64_t seq_ = 0;
};

TEST_F(DriverLoopTest, StartsInHoldAndPublishesEveryTick) {
  EXPECT_EQ(TickAt(1 * kMs), DriverMode::kHold);
  EXPECT_EQ(backend_.written, Filled(0.0));
  StateSample s;
  ASSERT_TRUE(states_.TakeNewest(&s));
  EXPECT_EQ(s.mode, DriverMode::kHold);
  EXPECT_EQ(s.tick, 1);
  EXPECT_TRUE(wakeup_.Wait(0));  // the publisher thread was woken
  // Never commanded: it holds for as long as it runs, without faulting.
  for (int t = 2; t < 1000; ++t) ASSERT_EQ(TickAt(t * kMs), DriverMode::kHold);
  EXPECT_EQ(loop_.counters().timeout_faults.load(), 0);
}

TEST_F(DriverLoopTest, VelocityCommandThenSilenceHoldsThenFaults) {
  Command(10 * kMs, DriverMode::kVelocity, 0.5);
  EXPECT_EQ(TickAt(10 * kMs + 100'000), DriverMode::kVelocity);
  EXPECT_EQ(backend_.written, Filled(0.5));
  EXPECT_EQ(loop_.counters().commands_taken.load(), 1);
  StateSample s;
  ASSERT_TRUE(states_.TakeNewest(&s));
  EXPECT_EQ(s.mode, DriverMode::kVelocity);
  EXPECT_EQ(s.reading.qd, Filled(0.0));  // measured before this tick's write
  EXPECT_EQ(TickAt(14 * kMs), DriverMode::kVelocity);  // 4 ms old
  EXPECT_EQ(TickAt(15 * kMs), DriverMode::kHold);      // 5 ms
  EXPECT_NEAR(backend_.written[0], 0.48, 1e-12);
  EXPECT_EQ(loop_.counters().silence_holds.load(), 1);
  for (int64_t t = 16; t < 30; ++t) ASSERT_EQ(TickAt(t * kMs), DriverMode::kHold) << t;
  EXPECT_EQ(TickAt(30 * kMs), DriverMode::kFault);  // 20 ms
  EXPECT_EQ(loop_.counters().timeout_faults.load(), 1);
  // A new VELOCITY command does not clear it; the arm keeps decelerating.
  Command(31 * kMs, DriverMode::kVelocity, 0.5);
  EXPECT_EQ(TickAt(31 * kMs), DriverMode::kFault);
  EXPECT_LT(backend_.written[0], 0.48);
  for (int64_t t = 32; t < 60; ++t) {
    Command(t * kMs, DriverMode::kVelocity, 0.5);
    TickAt(t * kMs);
  }
  EXPECT_EQ(loop_.mode(), DriverMode::kFault);
  EXPECT_EQ(backend_.written, Filled(0.0));
  // A HOLD command at rest resets it; VELOCITY works again.
  Command(60 * kMs, DriverMode::kHold, 0.0);
  EXPECT_EQ(TickAt(60 * kMs), DriverMode::kHold);
  EXPECT_EQ(loop_.counters().fault_resets.load(), 1);
  Command(61 * kMs, DriverMode::kVelocity, 0.1);
  EXPECT_EQ(TickAt(61 * kMs), DriverMode::kVelocity);
  EXPECT_EQ(backend_.written, Filled(0.1));
}

TEST_F(DriverLoopTest, BackendFaultLatchesUntilTheBackendClears) {
  Command(1 * kMs, DriverMode::kVelocity, 0.02);
  TickAt(1 * kMs);
  backend_.fault = true;
  Command(2 * kMs, DriverMode::kVelocity, 0.02);
  EXPECT_EQ(TickAt(2 * kMs), DriverMode::kFault);
  EXPECT_EQ(loop_.counters().backend_faults.load(), 1);
  EXPECT_EQ(backend_.written, Filled(0.0));  // 0.02 is within one ramp step
  // The gate asks for HOLD at rest, but the backend cannot clear its fault.
  backend_.clears = false;
  Command(3 * kMs, DriverMode::kHold, 0.0);
  EXPECT_EQ(TickAt(3 * kMs), DriverMode::kFault);
  EXPECT_EQ(backend_.clear_calls, 1);
  EXPECT_EQ(loop_.counters().backend_reset_refusals.load(), 1);
  // Now it can.
  backend_.clears = true;
  Command(4 * kMs, DriverMode::kHold, 0.0);
  EXPECT_EQ(TickAt(4 * kMs), DriverMode::kHold);
  EXPECT_FALSE(backend_.fault);
  EXPECT_EQ(loop_.counters().fault_resets.load(), 1);
}

TEST_F(DriverLoopTest, NoReadingFaultsAndPublishesNothing) {
  TickAt(1 * kMs);
  StateSample s;
  ASSERT_TRUE(states_.TakeNewest(&s));
  backend_.readable = false;
  Command(2 * kMs, DriverMode::kVelocity, 0.3);
  EXPECT_EQ(TickAt(2 * kMs), DriverMode::kFault);
  EXPECT_EQ(backend_.written, Filled(0.0));
  EXPECT_FALSE(states_.TakeNewest(&s));  // an old reading is never sent as new
  EXPECT_EQ(loop_.counters().read_failures.load(), 1);
  // Readings again: still FAULT until a HOLD at rest.
  backend_.readable = true;
  Command(3 * kMs, DriverMode::kVelocity, 0.3);
  EXPECT_EQ(TickAt(3 * kMs), DriverMode::kFault);
  Command(4 * kMs, DriverMode::kHold, 0.0);
  EXPECT_EQ(TickAt(4 * kMs), DriverMode::kHold);
}

TEST_F(DriverLoopTest, StoppingHoldsWhateverIsCommanded) {
  Command(1 * kMs, DriverMode::kVelocity, 1.0);
  TickAt(1 * kMs);
  loop_.BeginStopping();
  int ticks = 0;
  for (int64_t t = 2; !loop_.AtRestNow(); ++t) {
    Command(t * kMs, DriverMode::kVelocity, 1.0);
    EXPECT_EQ(TickAt(t * kMs), DriverMode::kHold);
    ASSERT_LT(++ticks, 100);
  }
  EXPECT_EQ(ticks, 51);  // 50 ramp ticks, then the measured velocity is zero too
}

// The no-allocation rule of the loop, checked with the allocation counter
// (the test runs with LD_PRELOAD=libddpgfd_malloc_counter.so; without it the
// check is skipped).
TEST(DriverLoopRealtime, TickWithTheTwinAllocatesNothing) {
  rt::ResolveAllocationCounter();
  if (rt::ThreadAllocations() < 0) GTEST_SKIP() << "allocation counter not preloaded";
  MujocoTwin twin(TwinConfig{});
  twin.Open();
  rt::LatestValue<ReceivedCommand> commands;
  rt::LatestValue<StateSample> states;
  rt::Wakeup wakeup;
  DriverLoop loop(WatchdogConfig{}, twin, commands, states, &wakeup);
  int64_t t = 1000 * kMs;
  loop.Tick(t, t, 1);  // the first tick starts the twin's clock
  ReceivedCommand c;
  c.mode = DriverMode::kVelocity;
  c.qd = Filled(0.05);
  StateSample s;
  const int64_t before = rt::ThreadAllocations();
  for (int i = 0; i < 2000; ++i) {
    t += kMs;
    if (i % 2 == 0 && i < 1500) {  // commands, then silence: VELOCITY, HOLD and FAULT all run
      c.received_ns = t;
      commands.Publish(c);
    }
    loop.Tick(t, t, i);
    (void)states.TakeNewest(&s);
  }
  const int64_t allocations = rt::ThreadAllocations() - before;
  EXPECT_EQ(allocations, 0);
  // The counter does see this thread's allocations (the zero is not vacuous).
  auto probe = std::make_unique<std::array<char, 64>>();
  EXPECT_EQ(rt::ThreadAllocations() - before, 1);
  EXPECT_EQ(loop.mode(), DriverMode::kFault);
  EXPECT_EQ(twin.counters().steps.load(), 2000);
}

TEST(DriverLoopRealtime, RunTicksInRealTimeAndStopsAtRest) {
  ScriptedBackend backend;
  rt::LatestValue<ReceivedCommand> commands;
  rt::LatestValue<StateSample> states;
  rt::Wakeup wakeup;
  DriverLoop loop(WatchdogConfig{}, backend, commands, states, &wakeup);
  std::atomic<bool> stop{false};
  std::thread thread([&] { loop.Run(stop, 2'000 * kMs); });
  // A gate at ~1 kHz for 200 ms, commanding 1 rad/s.
  const int64_t start = rt::MonotonicNs();
  while (rt::MonotonicNs() - start < 200 * kMs) {
    ReceivedCommand c;
    c.received_ns = rt::MonotonicNs();
    c.mode = DriverMode::kVelocity;
    c.qd = Filled(1.0);
    commands.Publish(c);
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  const int64_t ticks_running = loop.counters().ticks.load();
  stop = true;
  thread.join();
  const int64_t ticks = loop.counters().ticks.load() + loop.counters().missed_ticks.load();
  EXPECT_GE(ticks_running, 100);  // ~200; the bound tolerates a loaded machine
  EXPECT_TRUE(loop.AtRestNow());
  EXPECT_EQ(backend.written, Filled(0.0));
  // Deceleration from 1 rad/s takes 50 ticks; stopping took at least that.
  EXPECT_GE(ticks - ticks_running, 50);
}

}  // namespace
}  // namespace ddpgfd::robot_driver
