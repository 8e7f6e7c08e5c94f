#include "sim/mujoco_model.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"

#ifndef DDPGFD_SOURCE_MODELS_DIR
#error "DDPGFD_SOURCE_MODELS_DIR must name sim/models in the source tree"
#endif

namespace ddpgfd::sim {

namespace fs = std::filesystem;

std::string ModelsDir() {
  if (const char* env = std::getenv("DDPGFD_MODELS_DIR"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "ddpgfd" / "models";
    if (fs::exists(installed / "sawyer.xml")) return installed.string();
  }
  return DDPGFD_SOURCE_MODELS_DIR;
}

std::string ReadModelFile(const std::string& dir, const std::string& name) {
  const fs::path path = fs::path(dir) / name;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StartupError("sim: cannot read model file " + path.string() + " (set DDPGFD_MODELS_DIR?)");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

ModelPtr LoadTaskModel(const std::string& dir, const std::string& task_file, const std::string& plug_file) {
  struct Vfs {
    mjVFS vfs;
    Vfs() { mj_defaultVFS(&vfs); }
    ~Vfs() { mj_deleteVFS(&vfs); }
    void Add(const std::string& name, const std::string& text) {
      if (mj_makeEmptyFileVFS(&vfs, name.c_str(), static_cast<int>(text.size())) != 0) {
        throw StartupError("sim: cannot add " + name + " to MuJoCo's virtual file system");
      }
      const int i = mj_findFileVFS(&vfs, name.c_str());
      std::memcpy(vfs.filedata[i], text.data(), text.size());
    }
  } vfs;
  // Every model file, so task files may include shared parts (the arm, sockets).
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".xml") vfs.Add(entry.path().filename().string(), ReadModelFile(dir, entry.path().filename().string()));
  }
  if (ec) throw StartupError("sim: cannot list model directory " + dir + ": " + ec.message());
  if (mj_findFileVFS(&vfs.vfs, task_file.c_str()) < 0) throw StartupError("sim: no model file " + dir + "/" + task_file);
  vfs.Add("plug.xml", ReadModelFile(dir, plug_file));
  char error[1024] = "";
  mjModel* model = mj_loadXML(task_file.c_str(), &vfs.vfs, error, sizeof error);
  if (model == nullptr) throw StartupError("sim: " + dir + "/" + task_file + ": " + error);
  return ModelPtr(model);
}

void SetPassiveJointsToRest(const mjModel* m, mjData* d, int first_joint) {
  for (int j = first_joint; j < m->njnt; ++j) {
    const int qadr = m->jnt_qposadr[j], vadr = m->jnt_dofadr[j];
    const int nq = j + 1 < m->njnt ? m->jnt_qposadr[j + 1] - qadr : m->nq - qadr;
    const int nv = j + 1 < m->njnt ? m->jnt_dofadr[j + 1] - vadr : m->nv - vadr;
    for (int k = 0; k < nq; ++k) d->qpos[qadr + k] = m->qpos_spring[qadr + k];
    for (int k = 0; k < nv; ++k) d->qvel[vadr + k] = 0.0;
  }
}

}  // namespace ddpgfd::sim
