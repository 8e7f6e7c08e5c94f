// DdpgfdLearner::Update allocates nothing once its buffers have their sizes
// (the promise of nn/mlp.h and learner/ddpgfd_update.h): counted by the
// interposed allocator (LD_PRELOAD=libddpgfd_malloc_counter.so, set by ctest).
#include <gtest/gtest.h>

#include <random>

#include "common/rt/realtime.h"
#include "learner/ddpgfd_update.h"

namespace ddpgfd::learner {
namespace {

struct Shape {
  const char* name;
  int width, batch;
  bool layer_norm;
  float bc_weight = 0.0f;  // > 0: with the behaviour-cloning term (DdpgfdConfig::bc_weight)
  int critics = 1;         // 2: clipped double Q (DdpgfdConfig::critics)
};

core::TransitionBatch RandomBatch(int obs, int act, int batch, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  core::TransitionBatch b;
  b.Resize(obs, act, batch);
  for (auto* m : {&b.s, &b.s_next, &b.s_n}) {
    for (int64_t i = 0; i < m->size(); ++i) m->data()[i] = n(rng);
  }
  for (int64_t i = 0; i < b.a.size(); ++i) b.a.data()[i] = std::tanh(n(rng));
  for (int i = 0; i < batch; ++i) {
    b.r[i] = i % 7 == 0 ? 10.0f : 0.0f;
    b.done[i] = i % 7 == 0 ? 1.0f : 0.0f;
    b.n_step_return[i] = 0.5f * n(rng);
    b.gamma_n[i] = 0.35f;
    b.n_step_done[i] = b.done[i];
    b.is_demo[i] = i % 3 == 0 ? 1.0f : 0.0f;
    b.weight[i] = 0.5f + 0.5f * std::abs(n(rng));
  }
  return b;
}

void PrintTo(const Shape& shape, std::ostream* os) { *os << shape.name; }

class UpdateAllocations : public ::testing::TestWithParam<Shape> {};

TEST_P(UpdateAllocations, NoneAfterTheFirstUpdate) {
  rt::ResolveAllocationCounter();
  ASSERT_GE(rt::ThreadAllocations(), 0) << "run under LD_PRELOAD=libddpgfd_malloc_counter.so (ctest sets it)";
  {
    const int64_t before = rt::ThreadAllocations();
    auto* probe = new std::vector<int>(3);  // the counter does count: one for the vector, one for its buffer
    delete probe;
    ASSERT_EQ(rt::ThreadAllocations() - before, 2);
  }
  const Shape& shape = GetParam();
  DdpgfdConfig c;
  c.obs_dim = 35;  // the insertion tasks' observation and action
  c.act_dim = 7;
  c.actor_hidden = c.critic_hidden = {shape.width, shape.width};
  c.critic_layer_norm = shape.layer_norm;
  c.bc_weight = shape.bc_weight;
  c.critics = shape.critics;
  c.tau = 0.0f;
  c.target_period = 3;  // target copies within the counted updates too
  DdpgfdLearner learner(c);
  const core::TransitionBatch batch = RandomBatch(c.obs_dim, c.act_dim, shape.batch, 5);
  std::vector<double> priorities;
  learner.Update(batch, &priorities);  // sizes every buffer
  learner.Update(batch, &priorities, /*update_actor=*/false);
  const int64_t before = rt::ThreadAllocations();
  for (int i = 0; i < 10; ++i) learner.Update(batch, &priorities, /*update_actor=*/i % 4 != 1);
  EXPECT_EQ(rt::ThreadAllocations() - before, 0) << shape.name;
}

INSTANTIATE_TEST_SUITE_P(Shapes, UpdateAllocations,
                         ::testing::Values(Shape{"training config: 64x64, batch 64, layer norm", 64, 64, true},
                                           Shape{"64x64, batch 64, no layer norm", 64, 64, false},
                                           Shape{"training config + behaviour cloning (Q filter)", 64, 64, true, 1.0f},
                                           Shape{"training config + two critics + behaviour cloning", 64, 64, true, 1.0f, 2},
                                           Shape{"256x256, batch 256, layer norm", 256, 256, true},
                                           Shape{"256x256, batch 256, no layer norm", 256, 256, false}),
                         [](const ::testing::TestParamInfo<Shape>& p) { return "Shape" + std::to_string(p.index); });

}  // namespace
}  // namespace ddpgfd::learner
