// No allocation and no page fault in the gate's loop: run under the
// interposed allocation counter (LD_PRELOAD=libddpgfd_malloc_counter.so,
// common/rt/malloc_counter.cc; glibc has no malloc hooks), 200,000 ticks of
// the loop body with states, commands, faults and clears arriving, then one
// second of the real 1 kHz loop; the loop's thread allocates 0 times and
// faults in 0 pages once memory is locked.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>

#include "common/rt/realtime.h"
#include "safety/gate_loop.h"

namespace ddpgfd::safety {
namespace {

TEST(GateLoopAllocations, TheCounterCountsThisThread) {
  rt::ResolveAllocationCounter();
  ASSERT_GE(rt::ThreadAllocations(), 0) << "run with LD_PRELOAD=libddpgfd_malloc_counter.so";
  const int64_t before = rt::ThreadAllocations();
  auto p = std::make_unique<int>(3);
  EXPECT_EQ(rt::ThreadAllocations() - before, 1);  // the check can fail: it sees an allocation
  EXPECT_EQ(*p, 3);
}

TEST(GateLoopAllocations, TheLoopBodyAllocatesNothingAndFaultsInNoPage) {
  rt::ResolveAllocationCounter();
  ASSERT_GE(rt::ThreadAllocations(), 0);
  const rt::RealtimeReport locked = rt::LockMemory();
  ASSERT_TRUE(locked.memory_locked) << locked.problem;
  GateConfig config;
  auto loop = std::make_unique<GateLoop>(config);
  LoopOutput out;
  StateMail state;
  state.state.valid = true;
  state.state.q = {0, -1.18, 0, 2.18, 0, 0.57, 3.3161};
  state.state.mode = DriverMode::kVelocity;
  CommandMail command;
  command.command.valid = true;
  int64_t now = 0, faults_before = 0, allocations_before = 0;
  for (int64_t k = 1; k <= 201'000; ++k) {
    if (k == 1000) {  // steady state from here
      faults_before = rt::ThreadMinorFaults();
      allocations_before = rt::ThreadAllocations();
    }
    now += 1000;
    // A state every tick except in a 20 ms gap every 10 s (a fault), a
    // command at 6 Hz with a changing velocity, a clear every 3 s.
    if (k % 10'000 < 9'980) {
      state.state.received_us = now;
      state.state.seq = k;
      state.state.qd = out.qd;
      for (size_t j = 0; j < kJoints; ++j) state.state.q[j] += out.qd[j] * 0.001;
      loop->state_mailbox().Publish(state);
    }
    if (k % 167 == 0) {
      command.command.received_us = now;
      command.command.serial++;
      command.command.qd = {0, 0, 0, 0, 0, 0, 0.2 * ((k / 167) % 3 == 0 ? -1.0 : 1.0)};
      loop->command_mailbox().Publish(command);
    }
    if (k % 3000 == 0) loop->clear_mailbox().Publish(ClearMail{k});
    loop->Tick(now);
    (void)loop->output().TakeNewest(&out);
  }
  EXPECT_GT(out.tick, 200'000);
  EXPECT_GT(out.counters.commands_used, 1000);      // it did command the arm
  EXPECT_GT(out.counters.clears_granted, 5);        // and went through faults and clears
  EXPECT_EQ(rt::ThreadAllocations() - allocations_before, 0);
  EXPECT_EQ(rt::ThreadMinorFaults() - faults_before, 0);
}

TEST(GateLoopAllocations, TheRealLoopReportsNoAllocationOverASecond) {
  rt::ResolveAllocationCounter();
  ASSERT_GE(rt::ThreadAllocations(), 0);
  ASSERT_TRUE(rt::LockMemory().memory_locked);
  GateConfig config;
  auto loop = std::make_unique<GateLoop>(config);
  std::atomic<bool> stop{false};
  std::thread t([&] { loop->Run(stop); });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  stop = true;
  t.join();
  LoopOutput out;
  ASSERT_TRUE(loop->output().TakeNewest(&out));
  EXPECT_GT(out.tick, 1000);
  EXPECT_EQ(out.allocations, 0);  // measured by the loop on its own thread
  EXPECT_EQ(out.minor_faults, 0);
}

}  // namespace
}  // namespace ddpgfd::safety
