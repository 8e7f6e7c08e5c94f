#pragma once

#include <string>

#include "robot_driver/robot_backend.h"

namespace ddpgfd::robot_driver {

// `driver.backend = vendor`: where a real arm's SDK plugs in. No vendor SDK
// is available to this build, so this is a skeleton: it compiles, documents
// at every method what the SDK call would be and which guarantees the driver
// needs from it, and its Open() fails with a StartupError ("no vendor SDK
// compiled in"). It never pretends to be a device.
//
// Porting it to an arm (Sawyer through Intera's joint-velocity interface, a
// Franka through libfranka, a UR through RTDE): keep the RobotBackend
// contract -- Read/Write/ClearFault on the 1 kHz loop without allocation,
// locks or unbounded blocking; a link the SDK reports lost is a fault
// (Read returns false or sets RobotReading::fault), never an old value
// repeated. The arm's own watchdog stays on as the last line: the driver's
// HOLD / FAULT come first (5 / 20 ms), the arm's own (Intera 0.2 s, UR
// 100 ms, libfranka 20 cycles) catches a dead driver.
class VendorBackend final : public RobotBackend {
 public:
  // `address`: how the SDK finds the arm (a hostname, an IP, a bus id).
  explicit VendorBackend(std::string address) : address_(std::move(address)) {}
  ~VendorBackend() override { Close(); }

  std::string name() const override { return "vendor"; }
  void Open() override;
  bool Read(int64_t now_ns, RobotReading* out) override;
  void Write(const JointArray& qd) override;
  bool ClearFault() override;
  void Close() override;
  std::string Summary() const override;

 private:
  std::string address_;
  bool connected_ = false;
};

}  // namespace ddpgfd::robot_driver
