#include "common/process/process_identity.h"

#include <unistd.h>

#include <array>

#include "common/time.h"

namespace ddpgfd {

const ProcessIdentity& ThisProcess() {
  static const ProcessIdentity identity = [] {
    ProcessIdentity id;
    std::array<char, 65> name{};
    if (gethostname(name.data(), name.size() - 1) == 0) id.host = name.data();
    id.pid = static_cast<int32_t>(getpid());
    id.start_utime = NowUtime();
    return id;
  }();
  return identity;
}

}  // namespace ddpgfd
