#include "sim/environment.h"

#include "common/error.h"
#include "sim/insertion_demonstrator.h"
#include "sim/insertion_env.h"
#include "sim/slot_env.h"

namespace ddpgfd::sim {

std::unique_ptr<Environment> MakeEnvironment(const std::string& task) {
  if (task == "slot") return std::make_unique<SlotEnv>();
  return std::make_unique<InsertionEnv>(GetInsertionTask(task));  // throws naming --task
}

std::unique_ptr<Demonstrator> MakeDemonstrator(const std::string& task) {
  if (task == "slot") return std::make_unique<SlotDemonstrator>();
  return std::make_unique<InsertionDemonstrator>(GetInsertionTask(task));
}

}  // namespace ddpgfd::sim
