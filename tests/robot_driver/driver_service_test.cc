// The whole driver on an in-process bus, in real time, against a stand-in
// gate on the test's thread: signed VELOCITY commands move the twin and the
// signed state says VELOCITY; commands signed with another role's key move
// nothing and are counted; a silent gate leaves the driver in FAULT (its own
// watchdog); HOLD commands at rest bring it back to HOLD; Stop() holds the
// arm to rest.
#include "robot_driver/driver_service.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "common/time.h"
#include "robot_driver/mujoco_twin.h"

namespace ddpgfd::robot_driver {
namespace {

using ddpgfd_msgs::robot_command_t;
using ddpgfd_msgs::robot_state_t;

// Values (the generated static constants have no out-of-line definition to bind a reference to).
constexpr int8_t kVelocity = robot_state_t::MODE_VELOCITY, kHold = robot_state_t::MODE_HOLD,
                 kFault = robot_state_t::MODE_FAULT;

msgs::Key MakeKey(uint8_t seed) {
  msgs::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(seed * 17 + i);
  return k;
}

class DriverServiceTest : public ::testing::Test {
 protected:
  static std::unique_ptr<bus::Bus> InProcessBus() {
    bus::BusConfig config;
    config.transport = bus::TransportKind::kInProcess;
    return std::make_unique<bus::Bus>(config);
  }

  DriverServiceTest() {
    keys_.driver = MakeKey(1);
    keys_.safety = MakeKey(2);
    config_.key_file = "(in memory)";
    state_sub_ = bus_->Subscribe<robot_state_t>(bus::kRobotState, [this](const robot_state_t& m) {
      std::lock_guard lock(mutex_);
      if (!state_check_.Accept(m, NowUtime())) return;
      state_ = m;
      ++states_;
    });
    auto twin = std::make_unique<MujocoTwin>(config_.twin);
    twin->Open();
    service_ = std::make_unique<DriverService>(*bus_, config_, keys_, std::move(twin));
  }

  robot_state_t State() {
    std::lock_guard lock(mutex_);
    return state_;
  }
  int64_t States() {
    std::lock_guard lock(mutex_);
    return states_;
  }
  // A gate for `ms` milliseconds: a command every ~1 ms, `qd` on joint 0 in
  // VELOCITY, or HOLD while the driver reports FAULT (the protocol).
  // Returns when `done(state)` or the time is up.
  template <typename Done>
  bool Gate(int ms, double qd, bool hold_only, Done done, msgs::SignedSender<robot_command_t>* sender = nullptr) {
    msgs::SignedSender<robot_command_t>& s = sender != nullptr ? *sender : gate_;
    const int64_t end = MonotonicNs() + int64_t{ms} * 1'000'000;
    while (MonotonicNs() < end) {
      const robot_state_t state = State();
      if (done(state)) return true;
      robot_command_t c{};
      c.state_seq = state.seq;
      c.mode = hold_only || state.mode == kFault ? kHold
                                                                     : kVelocity;
      if (c.mode == kVelocity) c.qd[0] = qd;
      s.Stamp(c, NowUtime());
      (void)commands_.Publish(c);
      ++sent_;
      std::this_thread::sleep_for(std::chrono::microseconds(900));
    }
    return done(State());
  }

  std::unique_ptr<bus::Bus> bus_ = InProcessBus();  // first: the members below use it
  DriverKeys keys_;
  DriverConfig config_;
  msgs::RobotBusCounters state_counters_;
  msgs::SignedReceiver<robot_state_t> state_check_{bus::kRobotState.name, MakeKey(1), {1}, &state_counters_};
  std::mutex mutex_;
  robot_state_t state_{};
  int64_t states_ = 0;
  int64_t sent_ = 0;  // commands the stand-in gate sent
  bus::Subscription state_sub_;
  bus::Publisher<robot_command_t> commands_{bus_->MakePublisher(bus::kRobotCommand)};
  msgs::SignedSender<robot_command_t> gate_{bus::kRobotCommand.name, MakeKey(2), 1, NowUtime()};
  std::unique_ptr<DriverService> service_;
};

TEST_F(DriverServiceTest, FollowsTheGateFaultsWhenItFallsSilentAndResetsOnHold) {
  // Signed state arrives at ~1 kHz, in HOLD, before any command.
  ASSERT_TRUE(Gate(2000, 0.0, true, [&](const robot_state_t&) { return States() >= 50; }));
  EXPECT_EQ(State().mode, kHold);
  EXPECT_EQ(state_counters_.mac.load(), 0);
  EXPECT_EQ(State().session_id, service_->session_id());

  // An actor signing commands itself moves nothing.
  msgs::SignedSender<robot_command_t> actor(bus::kRobotCommand.name, MakeKey(3), 1, NowUtime());
  sent_ = 0;
  Gate(100, 0.3, false, [](const robot_state_t&) { return false; }, &actor);
  EXPECT_NE(State().mode, kVelocity);
  EXPECT_LT(std::abs(State().qd[0]), 0.01);
  EXPECT_GE(sent_, 50);
  EXPECT_EQ(service_->command_counters().mac.load(), sent_);
  // (That silence also faulted the driver: the gate below resets it with HOLD first.)

  // The gate: 0.2 rad/s on the base joint.
  ASSERT_TRUE(Gate(3000, 0.2, false, [](const robot_state_t& s) {
    return s.mode == kVelocity && std::abs(s.qd[0] - 0.2) < 0.01;
  })) << service_->DescribeCounters();

  // Silence: the driver's own watchdog holds and then faults (20 ms).
  const int64_t silent = MonotonicNs();
  bool faulted = false;
  while (MonotonicNs() - silent < 2'000'000'000 && !faulted) {
    faulted = State().mode == kFault;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(faulted) << service_->DescribeCounters();
  // Still FAULT with a VELOCITY command... (the stand-in sends HOLD in FAULT, so sign one by hand)
  robot_command_t c{};
  c.mode = kVelocity;
  c.qd[0] = 0.2;
  gate_.Stamp(c, NowUtime());
  (void)commands_.Publish(c);
  std::this_thread::sleep_for(std::chrono::milliseconds(3));
  EXPECT_EQ(State().mode, kFault);
  // ... and HOLD commands, once the arm is at rest, reset it.
  ASSERT_TRUE(Gate(3000, 0.0, true, [](const robot_state_t& s) { return s.mode == kHold; }))
      << service_->DescribeCounters();
  EXPECT_LT(std::abs(State().qd[0]), 0.01);
  // Every fault was a command timeout, and every one was reset.
  const DriverLoopCounters& n = service_->loop_counters();
  EXPECT_GE(n.timeout_faults.load(), 2) << service_->DescribeCounters();
  EXPECT_EQ(n.fault_resets.load(), n.timeout_faults.load()) << service_->DescribeCounters();
  EXPECT_EQ(n.backend_faults.load(), 0);
  EXPECT_GE(n.silence_holds.load(), 1);  // VELOCITY -> HOLD on the way to the fault

  // Moving again, then Stop(): it decelerates to rest before it returns.
  ASSERT_TRUE(Gate(3000, 0.2, false, [](const robot_state_t& s) { return std::abs(s.qd[0] - 0.2) < 0.01; }));
  service_->Stop();
  EXPECT_TRUE(service_->stopped_at_rest()) << service_->DescribeCounters();
}

}  // namespace
}  // namespace ddpgfd::robot_driver
