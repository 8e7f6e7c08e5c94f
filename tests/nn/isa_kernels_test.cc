// Every x86-64 level compiled in (nn/isa_kernels.h) that this CPU runs gives
// the baseline's (SSE2) results: the three layer products, their follow-up
// (bias, layer norm, activations), L2 and Adam directly,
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
      // The layer's follow-up at every activation, with and without layer norm,
      // from the same input (the baseline's product) at both levels.
      const auto b = Random(mz, 20);
      for (const int act : {0, 1, 2}) {
        for (const bool norm : {false, true}) {
          if (norm && (act != 1 || m < 2)) continue;  // the norm is of hidden (ReLU) layers
          const std::string how = what + " act " + std::to_string(act) + (norm ? " norm" : "");
          std::vector<float> pre = want, pre_want = want, normed(mz * nz), normed_want(mz * nz), inv(nz), inv_want(nz),
                             post(mz * nz), post_want(mz * nz);
          k.activate(b.data(), pre.data(), normed.data(), inv.data(), post.data(), m, n, act, norm);
          Baseline().activate(b.data(), pre_want.data(), normed_want.data(), inv_want.data(), post_want.data(), m, n, act,
                              norm);
          ExpectClose(post, post_want, "activate " + how);
          auto delta = Random(mz * nz, 21), delta_want = delta;
          auto bias_grad = Random(mz, 22), bias_grad_want = bias_grad;
          k.activate_backward(normed.data(), inv.data(), post.data(), delta.data(), bias_grad.data(), m, n, act, norm);
          Baseline().activate_backward(normed_want.data(), inv_want.data(), post_want.data(), delta_want.data(),
                                       bias_grad_want.data(), m, n, act, norm);
          ExpectClose(delta, delta_want, "activate_backward " + how);
          ExpectClose(bias_grad, bias_grad_want, "bias gradient " + how);
        }
      }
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
      auto y = p, y_want = p;
      k.axpy(y.data(), grads.data(), -0.25f, n);
      Baseline().axpy(y_want.data(), grads.data(), -0.25f, n);
      ExpectClose(y, y_want, std::string("axpy ") + k.name);
      const double squares = k.sum_squares(grads.data(), n), squares_want = Baseline().sum_squares(grads.data(), n);
      EXPECT_NEAR(squares, squares_want, 1e-12 * squares_want) << k.name;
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
    constexpr int kResults = 12;
    std::vector<float> want[kResults];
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
      // What follows a product: bias, layer norm, ReLU (42 rows: a partial
      // packet at every level), tanh, and their backward; L2's two loops.
      const auto mz = static_cast<size_t>(m * b), kz = static_cast<size_t>(k * b);
      Buffer pre(d, offset(aligned)), normed(std::vector<float>(mz, 7.0f), offset(aligned)),
          inv_std(std::vector<float>(static_cast<size_t>(b), 7.0f), offset(aligned)),
          post(std::vector<float>(mz, 7.0f), offset(aligned)), bias(x, offset(aligned));
      kern.activate(bias.at, pre.at, normed.at, inv_std.at, post.at, m, b, 1, true);
      Buffer delta(d, offset(aligned)), bias_grad(w, offset(aligned));
      kern.activate_backward(normed.at, inv_std.at, post.at, delta.at, bias_grad.at, m, b, 1, true);
      Buffer pre_t(x, offset(aligned)), post_t(std::vector<float>(kz, 7.0f), offset(aligned)), delta_t(x, offset(aligned));
      kern.activate(bias.at, pre_t.at, nullptr, nullptr, post_t.at, k, b, 2, false);
      kern.activate_backward(nullptr, nullptr, post_t.at, delta_t.at, nullptr, k, b, 2, false);
      Buffer y(params, offset(aligned)), l2_of(grads, offset(aligned));
      kern.axpy(y.at, l2_of.at, 1e-5f, n);
      const float sum_squares = static_cast<float>(kern.sum_squares(l2_of.at, n));
      const std::vector<float> got[kResults] = {
          p1.Values(static_cast<size_t>(n)), p2.Values(static_cast<size_t>(n)), m2.Values(static_cast<size_t>(n)),
          out.Values(mz), dw.Values(static_cast<size_t>(m * k)), g.Values(kz),
          post.Values(mz), delta.Values(mz), bias_grad.Values(static_cast<size_t>(m)),
          post_t.Values(kz), delta_t.Values(kz), {y.at[n - 1], y.at[0], sum_squares}};
      const char* names[kResults] = {"adam step 1", "adam step 3", "adam m", "forward", "weight_grad", "input_grad",
                                     "layer norm + relu", "its backward", "bias gradient", "tanh", "tanh backward",
                                     "axpy, sum_squares"};
      for (int r = 0; r < kResults; ++r) {
        if (aligned) {
          want[r] = got[r];
        } else {
          EXPECT_TRUE(got[r] == want[r]) << kern.name << " " << names[r] << " moved in trial " << trial;
        }
      }
    }
  }
}

// Hand-computed: the column [1 1 3 3] + b has mean 2 and variance 1 (b moves
// it by [0.5 0.5 0.5 0.5]: same variance, mean 2.5), so layer norm gives
// [-1 -1 1 1] / sqrt(1 + 1e-5) and ReLU keeps the last two. Five copies of it
// in one column of 20 (the same mean and variance): a partial packet at every
// level. Backward of that with dL/dpost = [1 2 3 4]: ReLU leaves g = [0 0 3 4],
// mean(g) = 7/4, mean(g normed) = 7/4 s (s = 1/sqrt(1 + 1e-5)), so
// dL/dpre = s (g - 7/4 - normed 7/4 s) = s [0, 0, -1/2, 1/2] up to s^2 = 1 - 1e-5.
TEST(IsaKernels, BiasLayerNormActivationsAndTheirBackwardAreTheFormulas) {
  const float s = 1.0f / std::sqrt(1.0f + 1e-5f);
  for (const IsaLevel& level : IsaLevels()) {
    if (!level.runnable) continue;
    const IsaKernels& k = *level.kernels;
    const std::string name = k.name;
    for (const int copies : {1, 5}) {
      const int m = 4 * copies;
      std::vector<float> pre, b, dpost;
      for (int c = 0; c < copies; ++c) {
        pre.insert(pre.end(), {1.0f, 1.0f, 3.0f, 3.0f});
        b.insert(b.end(), {0.5f, 0.5f, 0.5f, 0.5f});
        dpost.insert(dpost.end(), {1.0f, 2.0f, 3.0f, 4.0f});
      }
      std::vector<float> normed(pre.size(), 9.0f), post(pre.size(), 9.0f), bias_grad(pre.size(), 1.0f);
      float inv_std = 9.0f;
      k.activate(b.data(), pre.data(), normed.data(), &inv_std, post.data(), m, 1, 1, true);
      EXPECT_NEAR(inv_std, s, 1e-7f) << name;
      for (int i = 0; i < m; ++i) {
        const float want_pre = i % 4 < 2 ? 1.5f : 3.5f, want_normed = i % 4 < 2 ? -s : s;
        EXPECT_FLOAT_EQ(pre[static_cast<size_t>(i)], want_pre) << name << " pre " << i;
        EXPECT_NEAR(normed[static_cast<size_t>(i)], want_normed, 1e-6f) << name << " normed " << i;
        EXPECT_NEAR(post[static_cast<size_t>(i)], std::max(want_normed, 0.0f), 1e-6f) << name << " post " << i;
      }
      std::vector<float> delta = dpost;
      k.activate_backward(normed.data(), &inv_std, post.data(), delta.data(), bias_grad.data(), m, 1, 1, true);
      const float want[4] = {0.0f, 0.0f, -0.5f, 0.5f};
      for (int i = 0; i < m; ++i) {
        EXPECT_NEAR(delta[static_cast<size_t>(i)], want[i % 4], 1e-4f) << name << " dL/dpre " << i << " of " << m;
        EXPECT_NEAR(bias_grad[static_cast<size_t>(i)], 1.0f + want[i % 4], 1e-4f) << name << " bias grad " << i;
      }
    }
    // No norm: ReLU [-1 0 2] (+ b = 0), tanh of atanh(0.5) and 0, linear; then backward.
    std::vector<float> pre{-1.0f, 0.0f, 2.0f}, zero_b(3, 0.0f), post(3, 9.0f);
    k.activate(zero_b.data(), pre.data(), nullptr, nullptr, post.data(), 3, 1, 1, false);
    EXPECT_EQ(post, (std::vector<float>{0.0f, 0.0f, 2.0f})) << name;
    std::vector<float> delta{5.0f, 6.0f, 7.0f}, bias_grad(3, 0.0f);
    k.activate_backward(nullptr, nullptr, post.data(), delta.data(), bias_grad.data(), 3, 1, 1, false);
    EXPECT_EQ(delta, (std::vector<float>{0.0f, 0.0f, 7.0f})) << name;
    EXPECT_EQ(bias_grad, delta) << name;
    std::vector<float> pre_t{0.0f, 0.54930614f}, post_t(2, 9.0f), delta_t{2.0f, 2.0f};
    k.activate(zero_b.data(), pre_t.data(), nullptr, nullptr, post_t.data(), 2, 1, 2, false);
    EXPECT_NEAR(post_t[0], 0.0f, 1e-7f) << name;
    EXPECT_NEAR(post_t[1], 0.5f, 1e-6f) << name;
    k.activate_backward(nullptr, nullptr, post_t.data(), delta_t.data(), nullptr, 2, 1, 2, false);
    EXPECT_NEAR(delta_t[0], 2.0f, 1e-6f) << name;   // 2 (1 - 0^2)
    EXPECT_NEAR(delta_t[1], 1.5f, 1e-5f) << name;   // 2 (1 - 0.5^2)
    std::vector<float> lin{-3.0f, 4.0f}, b2{1.0f, -1.0f}, post_l(2, 9.0f);
    k.activate(b2.data(), lin.data(), nullptr, nullptr, post_l.data(), 2, 1, 0, false);
    EXPECT_EQ(post_l, (std::vector<float>{-2.0f, 3.0f})) << name;
    // L2: y += 0.5 [2 4 ...], sum of squares of 1..19 = 19 20 39 / 6 = 2470.
    std::vector<float> y(19, 1.0f), x(19);
    for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(i + 1);
    k.axpy(y.data(), x.data(), 0.5f, 19);
    for (size_t i = 0; i < y.size(); ++i) EXPECT_FLOAT_EQ(y[i], 1.0f + 0.5f * static_cast<float>(i + 1)) << name;
    EXPECT_DOUBLE_EQ(k.sum_squares(x.data(), 19), 2470.0) << name;
    EXPECT_DOUBLE_EQ(k.sum_squares(x.data(), 0), 0.0) << name;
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
