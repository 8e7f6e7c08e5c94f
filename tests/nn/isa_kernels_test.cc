// Every x86-64 level compiled in (nn/isa_kernels.h) that this CPU runs gives
// the baseline's (SSE2) results: the three layer products and Adam directly,
// and a whole network's forward and backward. Sums are taken in another order
// and with FMA at wider levels, so results agree to a few float ulps times
// the sum's length, not bit for bit: tolerance 1e-5 relative to the largest
// magnitude of the result.
#include "nn/isa_kernels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "nn/adam.h"
#include "nn/mlp.h"

namespace ddpgfd::nn {
namespace {

std::vector<float> Random(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> d(0.0f, 1.0f);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

void ExpectClose(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  float scale = 1e-30f;
  for (float x : b) scale = std::max(scale, std::abs(x));
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_NEAR(a[i], b[i], 1e-5f * scale) << what << " at " << i;
  }
}

const IsaKernels& Baseline() { return *IsaLevels().front().kernels; }

TEST(IsaKernels, TheBaselineRunsEverywhereAndAutoPicksTheWidest) {
  ASSERT_EQ(IsaLevels().size(), 4u);
  EXPECT_STREQ(Baseline().name, "x86-64");
  EXPECT_TRUE(IsaLevels().front().runnable);
  const IsaKernels* widest = nullptr;
  for (const IsaLevel& level : IsaLevels()) {
    if (level.runnable) widest = level.kernels;
  }
  EXPECT_EQ(&SelectKernels("auto"), widest);
  EXPECT_EQ(&Kernels(), widest);
  // Levels are cumulative: a CPU that runs one runs every narrower one.
  for (size_t i = 1; i < IsaLevels().size(); ++i) {
    if (IsaLevels()[i].runnable) {
      EXPECT_TRUE(IsaLevels()[i - 1].runnable) << IsaLevels()[i].kernels->name;
    }
  }
}

TEST(IsaKernels, SelectingByNameAndTheErrors) {
  EXPECT_STREQ(SelectKernels("x86-64").name, "x86-64");
  EXPECT_STREQ(Kernels().name, "x86-64");
  try {
    SelectKernels("avx9000");
    ADD_FAILURE() << "an unknown level was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "'avx9000' is not one of auto | x86-64 | x86-64-v2 | x86-64-v3 | x86-64-v4");
  }
  for (const IsaLevel& level : IsaLevels()) {
    if (!level.runnable) {
      EXPECT_THROW(SelectKernels(level.kernels->name), std::invalid_argument);
    }
  }
  SelectKernels("auto");
}

TEST(IsaKernels, EveryRunnableLevelComputesTheBaselinesProductsAndAdam) {
  // Shapes of the learner (35 + 7 inputs, 64 and 256 wide, batches 1 to 256)
  // and odd ones that leave partial vector registers.
  const int shapes[][3] = {{64, 42, 64}, {256, 256, 256}, {1, 64, 64}, {7, 64, 1}, {33, 17, 5}, {3, 1, 9}};
  int levels_run = 0;
  for (const IsaLevel& level : IsaLevels()) {
    if (!level.runnable) continue;
    ++levels_run;
    const IsaKernels& k = *level.kernels;
    for (const auto& [m, kk, n] : shapes) {
      const std::string what = std::string(k.name) + " " + std::to_string(m) + "x" + std::to_string(kk) + "x" + std::to_string(n);
      const auto mz = static_cast<size_t>(m), kz = static_cast<size_t>(kk), nz = static_cast<size_t>(n);
      const auto w = Random(mz * kz, 1), x = Random(kz * nz, 2), d = Random(mz * nz, 3);
      std::vector<float> out(mz * nz, 9.0f), want(mz * nz, -9.0f);
      k.forward(w.data(), x.data(), out.data(), m, kk, n);
      Baseline().forward(w.data(), x.data(), want.data(), m, kk, n);
      ExpectClose(out, want, "forward " + what);
      // By hand for one entry: out(0, 0) = sum_j W(0, j) x(j, 0).
      double dot = 0;
      for (size_t j = 0; j < kz; ++j) dot += static_cast<double>(w[j]) * x[j];
      EXPECT_NEAR(out[0], dot, 1e-4 * (1 + std::abs(dot))) << what;
      auto dw = Random(mz * kz, 4), dw_want = dw;  // accumulates
      k.weight_grad(d.data(), x.data(), dw.data(), m, kk, n);
      Baseline().weight_grad(d.data(), x.data(), dw_want.data(), m, kk, n);
      ExpectClose(dw, dw_want, "weight_grad " + what);
      std::vector<float> g(kz * nz, 9.0f), g_want(kz * nz, -9.0f);
      k.input_grad(w.data(), d.data(), g.data(), m, kk, n);
      Baseline().input_grad(w.data(), d.data(), g_want.data(), m, kk, n);
      ExpectClose(g, g_want, "input_grad " + what);
    }
    for (const int64_t n : {int64_t{1}, int64_t{17}, int64_t{70000}}) {
      const auto nz = static_cast<size_t>(n);
      auto p = Random(nz, 5), m = Random(nz, 6), v = Random(nz, 7);
      for (auto& x : v) x = x * x;  // second moments are >= 0
      auto p_want = p, m_want = m, v_want = v;
      const auto grads = Random(nz, 8);
      k.adam(p.data(), grads.data(), m.data(), v.data(), n, 1e-3f, 0.9f, 0.999f, 1e-8f, 0.19f, 0.002f);
      Baseline().adam(p_want.data(), grads.data(), m_want.data(), v_want.data(), n, 1e-3f, 0.9f, 0.999f, 1e-8f, 0.19f, 0.002f);
      ExpectClose(m, m_want, std::string("adam m ") + k.name);
      ExpectClose(v, v_want, std::string("adam v ") + k.name);
      ExpectClose(p, p_want, std::string("adam params ") + k.name);
    }
  }
  EXPECT_GE(levels_run, 1);
}

// A buffer the heap places 16 bytes further along must not change a single
// bit: a training run is reproducible only if its numbers do not depend on
// where malloc put the networks (a vector loop that peels a scalar head up to
// the next aligned address computes those elements differently -- exact vs
// approximate sqrt, fused vs separate multiply-add). Each buffer moved on its
// own by 0..15 floats, against the same call at 64-byte-aligned addresses.
TEST(IsaKernels, NoResultDependsOnWhereItsBuffersLie) {
  constexpr size_t kSlack = 16;  // floats: every offset mod 64 bytes
  struct Buffer {
    std::vector<float> storage;
    float* at = nullptr;
    Buffer(const std::vector<float>& values, size_t offset) : storage(values.size() + 2 * kSlack) {
      const auto base = reinterpret_cast<uintptr_t>(storage.data());
      at = storage.data() + (64 - base % 64) % 64 / sizeof(float) + offset;  // 64-aligned, then moved
      std::copy(values.begin(), values.end(), at);
    }
    std::vector<float> Values(size_t n) const { return {at, at + n}; }
  };
  // Gradients from 1e-9 to 1 in magnitude: where |g| nears Adam's epsilon the
  // step is not +-lr exactly, so its rounding shows how it was computed.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> exponent(-9.0f, 0.0f);
  const int64_t n = 4482;  // the slot actor's parameter count (2-64-64-2)
  std::vector<float> grads(static_cast<size_t>(n)), zeros(static_cast<size_t>(n), 0.0f);
  for (size_t i = 0; i < grads.size(); ++i) grads[i] = (i % 2 ? 1.0f : -1.0f) * std::pow(10.0f, exponent(rng));
  // Parameters near the step's size (1e-3): p - lr q then rounds in the step's
  // own bits, where a fused and a separate multiply-subtract differ.
  auto params = Random(static_cast<size_t>(n), 12);
  for (auto& p : params) p *= 3e-3f;
  auto second = Random(static_cast<size_t>(n), 13);
  for (auto& x : second) x = 1e-6f * x * x;
  const int m = 64, k = 42, b = 64;
  const auto w = Random(static_cast<size_t>(m * k), 14), x = Random(static_cast<size_t>(k * b), 15),
             d = Random(static_cast<size_t>(m * b), 16);
  std::mt19937_64 offsets(17);
  auto offset = [&](bool aligned) { return aligned ? size_t{0} : static_cast<size_t>(offsets() % kSlack); };
  for (const IsaLevel& level : IsaLevels()) {
    if (!level.runnable) continue;
    const IsaKernels& kern = *level.kernels;
    std::vector<float> want[6];
    for (int trial = 0; trial < 40; ++trial) {
      const bool aligned = trial == 0;
      // Adam at its first step (m = v = 0) and at a later one.
      Buffer p1(params, offset(aligned)), g1(grads, offset(aligned)), m1(zeros, offset(aligned)), v1(zeros, offset(aligned));
      kern.adam(p1.at, g1.at, m1.at, v1.at, n, 1e-3f, 0.9f, 0.999f, 1e-8f, 0.1f, 0.001f);
      Buffer p2(params, offset(aligned)), g2(grads, offset(aligned)), m2(grads, offset(aligned)), v2(second, offset(aligned));
      kern.adam(p2.at, g2.at, m2.at, v2.at, n, 1e-3f, 0.9f, 0.999f, 1e-8f, 0.271f, 0.003f);
      Buffer wb(w, offset(aligned)), xb(x, offset(aligned)), db(d, offset(aligned));
      Buffer out(std::vector<float>(static_cast<size_t>(m * b), 7.0f), offset(aligned));
      Buffer dw(w, offset(aligned)), g(std::vector<float>(static_cast<size_t>(k * b), 7.0f), offset(aligned));
      kern.forward(wb.at, xb.at, out.at, m, k, b);
      kern.weight_grad(db.at, xb.at, dw.at, m, k, b);
      kern.input_grad(wb.at, db.at, g.at, m, k, b);
      const std::vector<float> got[6] = {p1.Values(static_cast<size_t>(n)), p2.Values(static_cast<size_t>(n)),
                                         m2.Values(static_cast<size_t>(n)), out.Values(static_cast<size_t>(m * b)),
                                         dw.Values(static_cast<size_t>(m * k)), g.Values(static_cast<size_t>(k * b))};
      const char* names[6] = {"adam step 1", "adam step 3", "adam m", "forward", "weight_grad", "input_grad"};
      for (int r = 0; r < 6; ++r) {
        if (aligned) {
          want[r] = got[r];
        } else {
          EXPECT_TRUE(got[r] == want[r]) << kern.name << " " << names[r] << " moved in trial " << trial;
        }
      }
    }
  }
}

TEST(IsaKernels, ANetworkGivesTheSameOutputsAndGradientsAtEveryLevel) {
  MlpSpec spec;
  spec.sizes = {42, 256, 256, 1};
  spec.hidden_layer_norm = true;
  const auto in = Random(42 * 64, 9), up = Random(64, 10);
  const Eigen::Map<const Matrix> input(in.data(), 42, 64);
  const Eigen::Map<const Matrix> output_grad(up.data(), 1, 64);
  std::vector<float> want_out, want_grads, want_input_grad;
  for (const IsaLevel& level : IsaLevels()) {
    if (!level.runnable) continue;
    SelectKernels(level.kernels->name);
    Mlp net(spec, 3);
    MlpWorkspace ws;
    const Matrix& out = net.Forward(input, ws);
    std::vector<float> got_out(out.data(), out.data() + out.size());
    net.ZeroGrads();
    net.Backward(output_grad, ws, true);
    std::vector<float> got_grads(net.grads().data(), net.grads().data() + net.grads().size());
    std::vector<float> got_input_grad(ws.input_grad.data(), ws.input_grad.data() + ws.input_grad.size());
    if (want_out.empty()) {  // the baseline, first in the list
      want_out = got_out;
      want_grads = got_grads;
      want_input_grad = got_input_grad;
      continue;
    }
    ExpectClose(got_out, want_out, std::string("forward ") + level.kernels->name);
    ExpectClose(got_grads, want_grads, std::string("parameter gradients ") + level.kernels->name);
    ExpectClose(got_input_grad, want_input_grad, std::string("input gradient ") + level.kernels->name);
  }
  SelectKernels("auto");
}

}  // namespace
}  // namespace ddpgfd::nn
