// The driver's I/O ends, in-process: ROBOT_COMMAND is accepted only when
// signed with the safety key by an allow-listed source, fresh and finite
// (each rejection counted by reason) and reaches the loop's mailbox with its
// receive time; ROBOT_STATE leaves signed with the driver key, carrying the
// driver's id, session and mode, in increasing seq.
#include <gtest/gtest.h>

#include <limits>

#include "common/bus/bus.h"
#include "common/time.h"
#include "robot_driver/command_inbox.h"
#include "robot_driver/state_publisher.h"
#include "tests/support/bus_test_util.h"

namespace ddpgfd::robot_driver {
namespace {

using ddpgfd_msgs::robot_command_t;
using ddpgfd_msgs::robot_state_t;

msgs::Key MakeKey(uint8_t seed) {
  msgs::Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(seed * 31 + i);
  return k;
}

const msgs::Key kSafetyKey = MakeKey(1), kDriverKey = MakeKey(2), kActorKey = MakeKey(3);

robot_command_t Command(int8_t mode, double qd) {
  robot_command_t m{};
  m.mode = mode;
  for (double& v : m.qd) v = qd;
  m.state_seq = 77;
  return m;
}

TEST(CommandInbox, AcceptsTheGatesCommandsOnly) {
  CommandInbox inbox(kSafetyKey, {1});
  msgs::SignedSender<robot_command_t> gate(bus::kRobotCommand.name, kSafetyKey, 1, /*session_id=*/1000);
  const int64_t now = NowUtime();

  robot_command_t good = Command(robot_state_t::MODE_VELOCITY, 0.25);
  gate.Stamp(good, now);
  EXPECT_TRUE(inbox.OnMessage(good, now, 123'456));
  ReceivedCommand c;
  ASSERT_TRUE(inbox.mailbox().TakeNewest(&c));
  EXPECT_EQ(c.received_ns, 123'456);
  EXPECT_EQ(c.mode, DriverMode::kVelocity);
  EXPECT_EQ(c.qd[6], 0.25);
  EXPECT_EQ(c.seq, good.seq);
  EXPECT_EQ(c.state_seq, 77);

  // The same message again: a replay.
  EXPECT_FALSE(inbox.OnMessage(good, now, 1));
  // Signed with another role's key (an actor talking to the driver directly).
  msgs::SignedSender<robot_command_t> actor(bus::kRobotCommand.name, kActorKey, 1, 1000);
  robot_command_t forged = Command(robot_state_t::MODE_VELOCITY, 1.0);
  actor.Stamp(forged, now);
  EXPECT_FALSE(inbox.OnMessage(forged, now, 1));
  // A source not on the allow-list, with the right key.
  msgs::SignedSender<robot_command_t> other(bus::kRobotCommand.name, kSafetyKey, 2, 1000);
  robot_command_t stranger = Command(robot_state_t::MODE_VELOCITY, 1.0);
  other.Stamp(stranger, now);
  EXPECT_FALSE(inbox.OnMessage(stranger, now, 1));
  // Non-finite, correctly signed.
  robot_command_t nan = Command(robot_state_t::MODE_VELOCITY, std::numeric_limits<double>::quiet_NaN());
  gate.Stamp(nan, now);
  EXPECT_FALSE(inbox.OnMessage(nan, now, 1));
  // From another clock (1 s off).
  robot_command_t skewed = Command(robot_state_t::MODE_VELOCITY, 0.1);
  gate.Stamp(skewed, now - 1'000'000);
  EXPECT_FALSE(inbox.OnMessage(skewed, now, 1));
  // Tampered after signing.
  robot_command_t tampered = Command(robot_state_t::MODE_VELOCITY, 0.1);
  gate.Stamp(tampered, now);
  tampered.qd[0] = 1.5;
  EXPECT_FALSE(inbox.OnMessage(tampered, now, 1));
  EXPECT_FALSE(inbox.mailbox().TakeNewest(&c));  // nothing of those reached the loop

  const msgs::RobotBusCounters& n = inbox.counters();
  EXPECT_EQ(n.accepted.load(), 1);
  EXPECT_EQ(n.replay.load(), 1);
  EXPECT_EQ(n.mac.load(), 2);  // the actor's key, the tampered one
  EXPECT_EQ(n.source.load(), 1);
  EXPECT_EQ(n.nan.load(), 1);
  EXPECT_EQ(n.clock_skew.load(), 1);

  // A mode no gate sends is taken as HOLD.
  robot_command_t odd = Command(42, 0.3);
  gate.Stamp(odd, now);
  EXPECT_TRUE(inbox.OnMessage(odd, now, 2));
  ASSERT_TRUE(inbox.mailbox().TakeNewest(&c));
  EXPECT_EQ(c.mode, DriverMode::kHold);
}

TEST(StatePublisher, PublishesSignedStateOnTheBus) {
  bus::BusConfig config;
  config.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(config);
  testing::Inbox<robot_state_t> received;
  bus::Subscription sub = bus.Subscribe<robot_state_t>(bus::kRobotState, received.Handler());
  const int64_t session = NowUtime();
  StatePublisher publisher(bus, kDriverKey, /*source_id=*/1, session);

  StateSample s;
  s.mode = DriverMode::kFault;
  s.reading.q[2] = 0.5;
  s.reading.tau_ext[4] = -1.25;
  s.reading.f_ext[5] = 3.0;
  for (int i = 0; i < 3; ++i) {
    s.utime = NowUtime();
    s.tick = i;
    publisher.mailbox().Publish(s);
    publisher.wakeup()->Notify();
    ASSERT_GE(received.WaitFor(static_cast<size_t>(i + 1), 5000), static_cast<size_t>(i + 1));
  }
  const std::vector<robot_state_t> messages = received.Messages();
  ASSERT_EQ(messages.size(), 3u);
  msgs::RobotBusCounters counters;
  msgs::SignedReceiver<robot_state_t> gate(bus::kRobotState.name, kDriverKey, {1}, &counters);
  for (const robot_state_t& m : messages) {
    EXPECT_TRUE(gate.Accept(m, NowUtime()));
    EXPECT_EQ(m.mode, int8_t{robot_state_t::MODE_FAULT});
    EXPECT_EQ(m.source_id, 1);
    EXPECT_EQ(m.session_id, session);
    EXPECT_EQ(m.q[2], 0.5);
    EXPECT_EQ(m.tau_ext[4], -1.25);
    EXPECT_EQ(m.f_ext[5], 3.0);
  }
  EXPECT_LT(messages[0].seq, messages[1].seq);
  EXPECT_LT(messages[1].seq, messages[2].seq);
  // Nobody else's key verifies it.
  msgs::SignedReceiver<robot_state_t> wrong(bus::kRobotState.name, kSafetyKey, {1}, &counters);
  EXPECT_FALSE(wrong.Accept(messages[0], NowUtime()));
  // Counted after Publish returns, which (in-process) is after delivery.
  EXPECT_TRUE(testing::Eventually([&] { return publisher.published() == 3; }, 5000));
  EXPECT_EQ(publisher.publish_errors(), 0);
}

}  // namespace
}  // namespace ddpgfd::robot_driver
