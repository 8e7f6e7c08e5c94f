#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

namespace ddpgfd::sim {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Where the MJCF files are: $DDPGFD_MODELS_DIR if set, else the installed
// share/ddpgfd/models next to the executable's prefix, else the source tree.
std::string ModelsDir();

// Loads `task_file` (e.g. peg.xml) from `dir` with the arm (sawyer.xml,
// sawyer_common.xml) and the task's plug file served to it as plug.xml,
// through a MuJoCo virtual file system. Throws StartupError with MuJoCo's
// message when a file is missing or does not compile.
ModelPtr LoadTaskModel(const std::string& dir, const std::string& task_file, const std::string& plug_file);

// The composed files as one string each, for --dump-xml style inspection.
std::string ReadModelFile(const std::string& dir, const std::string& name);

}  // namespace ddpgfd::sim
