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

// Loads `task_file` (e.g. peg.xml) from `dir` through a MuJoCo virtual file
// system holding every .xml file of `dir` (the arm, shared sockets) and the
// task's plug file once more as plug.xml, which sawyer.xml mounts on the flange. Throws StartupError with MuJoCo's
// message when a file is missing or does not compile.
ModelPtr LoadTaskModel(const std::string& dir, const std::string& task_file, const std::string& plug_file);

// Puts every joint from `first_joint` on (the plug's own: spin, prongs, cable
// links) at its spring reference (qpos_spring), at rest: the pose the plug
// relaxes to, e.g. the clip's prongs pinched inward.
void SetPassiveJointsToRest(const mjModel* model, mjData* data, int first_joint);

// The composed files as one string each, for --dump-xml style inspection.
std::string ReadModelFile(const std::string& dir, const std::string& name);

}  // namespace ddpgfd::sim
