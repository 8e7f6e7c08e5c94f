#pragma once

#include <string>

namespace ddpgfd {

// Replaces `path` with `text` so that a reader (or a restart after kill -9)
// sees the old file or the new one, never a torn one: written to path.tmp,
// then renamed over path. Throws std::runtime_error naming the file when it
// cannot be written (a full disk, a missing directory).
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace ddpgfd
