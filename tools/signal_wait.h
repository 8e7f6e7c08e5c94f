#pragma once

namespace ddpgfd {

// Blocks until SIGINT or SIGTERM arrives (both blocked in every thread created
// after the call, and consumed here), so a main can shut down cleanly.
void WaitForTerminationSignal();

}  // namespace ddpgfd
