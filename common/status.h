#pragma once

#include <string>
#include <utility>

namespace ddpgfd {

// Result of an operation at a component boundary (no exceptions past start-up).
class Status {
 public:
  enum class Code { kOk, kTimeout, kTooLarge, kInvalid, kTransportError };

  Status() = default;
  static Status Ok() { return {}; }
  static Status Error(Code code, std::string message) { return Status(code, std::move(message)); }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

}  // namespace ddpgfd
