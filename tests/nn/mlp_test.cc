// MLP gradients against central finite differences; Adam against hand-computed
// steps; network files bit-exact and refused when corrupted.
#include "nn/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "common/checksum.h"
#include "nn/adam.h"
#include "nn/param_file.h"

namespace ddpgfd::nn {
namespace {

// Loss = sum(c .* output) for a fixed random c: dLoss/doutput = c. `signs`
// gets the sign pattern of every hidden pre-activation (the ReLU kinks).
double Loss(const Mlp& net, const Matrix& x, const Matrix& c, std::vector<bool>* signs = nullptr) {
  MlpWorkspace ws;
  const double loss = static_cast<double>((net.Forward(x, ws).array() * c.array()).sum());
  if (signs != nullptr) {
    signs->clear();
    const std::vector<Matrix>& kinks = net.spec().hidden_layer_norm ? ws.normed : ws.pre;  // ReLU inputs
    for (size_t l = 1; l + 1 < kinks.size(); ++l) {
      for (Eigen::Index i = 0; i < kinks[l].size(); ++i) signs->push_back(kinks[l](i) > 0.0f);
    }
  }
  return loss;
}

// Uniform [-1, 1] from a fixed seed: test data that does not depend on what
// other tests drew from std::rand (Matrix::Random) before.
Matrix SeededMatrix(int rows, int cols, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

// (output activation, hidden layer norm)
class MlpGradientTest : public ::testing::TestWithParam<std::tuple<Activation, bool>> {};

TEST_P(MlpGradientTest, WeightAndInputGradientsMatchFiniteDifferences) {
  MlpSpec spec{{5, 8, 6, 3}, std::get<0>(GetParam()), 0.5f, std::get<1>(GetParam())};
  Mlp net(spec, 42);
  const Matrix x = SeededMatrix(5, 4, 1);
  const Matrix c = SeededMatrix(3, 4, 2);
  MlpWorkspace ws;
  net.Forward(x, ws);
  net.ZeroGrads();
  net.Backward(c, ws, true);
  const Vector analytic = net.grads();
  const Matrix input_grad = ws.input_grad;
  const float h = 1e-2f;
  // Every parameter: (L(theta + h) - L(theta - h)) / 2h. Float32 with h = 1e-2
  // keeps the rounding error of the difference well under the tolerance.
  int checked = 0;
  std::vector<bool> signs_up, signs_down;
  for (Eigen::Index i = 0; i < net.params().size(); ++i) {
    const float saved = net.params()[i];
    net.params()[i] = saved + h;
    const double up = Loss(net, x, c, &signs_up);
    net.params()[i] = saved - h;
    const double down = Loss(net, x, c, &signs_down);
    net.params()[i] = saved;
    // A difference across a ReLU kink is not a derivative: skip those (rare).
    if (signs_up != signs_down) continue;
    const double numeric = (up - down) / (2.0 * h);
    EXPECT_NEAR(analytic[i], numeric, 2e-3 * std::max(1.0, std::abs(numeric))) << "param " << i;
    ++checked;
  }
  EXPECT_GT(checked, net.params().size() * 9 / 10);
  for (int r = 0; r < 5; ++r) {
    for (int col = 0; col < 4; ++col) {
      Matrix xp = x, xm = x;
      xp(r, col) += h;
      xm(r, col) -= h;
      std::vector<bool> sp, sm;
      const double numeric = (Loss(net, xp, c, &sp) - Loss(net, xm, c, &sm)) / (2.0 * h);
      if (sp != sm) continue;
      EXPECT_NEAR(input_grad(r, col), numeric, 5e-3 * std::max(1.0, std::abs(numeric))) << r << "," << col;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(OutputActivationsAndNorms, MlpGradientTest,
                         ::testing::Combine(::testing::Values(Activation::kLinear, Activation::kTanh,
                                                              Activation::kRelu),
                                            ::testing::Bool()));

TEST(Mlp, LayerNormNormalisesEveryHiddenColumnAndChangesTheOutput) {
  MlpSpec plain{{4, 16, 8, 2}, Activation::kLinear, 0.5f, false};
  MlpSpec normed = plain;
  normed.hidden_layer_norm = true;
  Mlp a(plain, 3), b(normed, 3);  // same seed: identical parameters
  ASSERT_EQ(a.params(), b.params());
  const Matrix x = SeededMatrix(4, 5, 9) * 100.0f;  // large inputs: LN output must not scale with them
  MlpWorkspace wa, wb;
  const Matrix ya = a.Forward(x, wa), yb = b.Forward(x, wb);
  EXPECT_GT((ya - yb).norm(), 1e-3);
  for (size_t l = 1; l <= 2; ++l) {
    for (Eigen::Index col = 0; col < 5; ++col) {
      const auto column = wb.normed[l].col(col);
      EXPECT_NEAR(column.mean(), 0.0, 1e-5);
      EXPECT_NEAR((column.array().square().mean()), 1.0, 1e-3);
    }
  }
  // The output of a normed network is bounded by its last layer, whatever the input scale.
  const Matrix y_huge = b.Forward(x * 1000.0f, wb);
  EXPECT_LT((y_huge - yb).norm(), 1e-2 * std::max(1.0f, yb.norm()));
}

TEST(Mlp, SkippingTheInputGradientLeavesParameterGradientsIdentical) {
  Mlp net(MlpSpec{{6, 10, 4}, Activation::kTanh}, 5);
  const Matrix x = SeededMatrix(6, 7, 3);
  const Matrix c = SeededMatrix(4, 7, 4);
  MlpWorkspace full, skipped;
  net.Forward(x, full);
  net.ZeroGrads();
  net.Backward(c, full, true, /*input_grad=*/true);
  const Vector with_input = net.grads();
  net.Forward(x, skipped);
  net.ZeroGrads();
  net.Backward(c, skipped, true, /*input_grad=*/false);
  EXPECT_EQ(net.grads(), with_input);
  EXPECT_EQ(full.input_grad.rows(), 6);
  EXPECT_EQ(skipped.input_grad.size(), 0);  // never computed
}

TEST(Mlp, ForwardIsTheLayerFormula) {
  Mlp net(MlpSpec{{2, 2, 1}, Activation::kTanh}, 1);
  // params: W0 (2x2 row-major), b0 (2), W1 (1x2), b1 (1)
  net.params() << 1, -1, 0.5f, 2, 0.1f, -0.2f, 1.5f, -0.5f, 0.25f;
  Matrix x(2, 1);
  x << 0.3f, 0.7f;
  MlpWorkspace ws;
  const float h0 = std::max(0.0f, 1 * 0.3f - 1 * 0.7f + 0.1f);
  const float h1 = std::max(0.0f, 0.5f * 0.3f + 2 * 0.7f - 0.2f);
  EXPECT_FLOAT_EQ(net.Forward(x, ws)(0, 0), std::tanh(1.5f * h0 - 0.5f * h1 + 0.25f));
}

TEST(Mlp, L2AndTargetUpdates) {
  Mlp a(MlpSpec{{1, 1}, Activation::kLinear}, 3), b(MlpSpec{{1, 1}, Activation::kLinear}, 4);
  a.params() << 2.0f, 1.0f;  // W = 2, b = 1
  b.params() << 4.0f, 3.0f;
  EXPECT_DOUBLE_EQ(a.L2Norm2Half(), 2.0);  // biases excluded: 0.5 * 2^2
  a.ZeroGrads();
  a.AddL2Grad(0.5f);
  EXPECT_FLOAT_EQ(a.grads()[0], 1.0f);
  EXPECT_FLOAT_EQ(a.grads()[1], 0.0f);
  a.SoftUpdateFrom(b, 0.25f);
  EXPECT_FLOAT_EQ(a.params()[0], 2.5f);
  EXPECT_FLOAT_EQ(a.params()[1], 1.5f);
  a.CopyFrom(b);
  EXPECT_EQ(a.params(), b.params());
  Mlp other(MlpSpec{{2, 1}, Activation::kLinear}, 1);
  EXPECT_THROW(a.CopyFrom(other), std::invalid_argument);
}

TEST(Mlp, SameSeedSameNetwork) {
  const MlpSpec spec{{3, 16, 2}, Activation::kTanh};
  EXPECT_EQ(Mlp(spec, 9).params(), Mlp(spec, 9).params());
  EXPECT_NE(Mlp(spec, 9).params(), Mlp(spec, 10).params());
}

TEST(Adam, StepsMatchHandComputedValues) {
  Adam adam(2, {0.1f, 0.9f, 0.999f, 1e-8f});
  Vector p(2), g(2);
  p << 1.0f, -1.0f;
  g << 0.5f, -2.0f;
  adam.Step(p, g);
  // t=1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2 -> step = lr * sign(g)
  EXPECT_NEAR(p[0], 1.0f - 0.1f, 1e-6);
  EXPECT_NEAR(p[1], -1.0f + 0.1f, 1e-6);
  g << 1.0f, 0.0f;
  adam.Step(p, g);
  // t=2, first coordinate: m = 0.9*0.05 + 0.1*1 = 0.145, v = 0.999*0.00025 + 0.001*1 = 0.00124975
  const double m_hat = 0.145 / (1 - 0.81), v_hat = 0.00124975 / (1 - 0.998001);
  EXPECT_NEAR(p[0], 0.9 - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8), 1e-5);
  // second: m = 0.9 * -0.2 = -0.18, v = 0.999 * 0.004 = 0.003996
  const double m2 = -0.18 / (1 - 0.81), v2 = 0.003996 / (1 - 0.998001);
  EXPECT_NEAR(p[1], -0.9 - 0.1 * m2 / (std::sqrt(v2) + 1e-8), 1e-5);
  EXPECT_EQ(adam.steps(), 2);
}

class ParamFileTest : public ::testing::Test {
 protected:
  std::string FileBytes() const {
    std::ifstream in(path_, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  std::string path_ = ::testing::TempDir() + "/ddpgfd_params.nn";
};

TEST_F(ParamFileTest, SaveLoadIsBitExactWithOptimizerState) {
  Mlp actor(MlpSpec{{4, 32, 2}, Activation::kTanh}, 5);
  Mlp critic(MlpSpec{{6, 32, 1}, Activation::kLinear, 3e-3f, /*hidden_layer_norm=*/true}, 6);
  Adam adam(actor.params().size(), {});
  actor.grads().setRandom();
  adam.Step(actor.params(), actor.grads());
  SaveNetworks(path_, {{"actor", &actor, &adam}, {"critic", &critic, nullptr}});
  const auto loaded = LoadNetworks(path_);
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded[0].name, "actor");
  EXPECT_EQ(loaded[0].network.spec(), actor.spec());
  EXPECT_EQ(std::memcmp(loaded[0].network.params().data(), actor.params().data(),
                        sizeof(float) * static_cast<size_t>(actor.params().size())),
            0);
  EXPECT_TRUE(loaded[0].has_optimizer);
  EXPECT_EQ(loaded[0].adam_steps, 1);
  EXPECT_EQ(loaded[0].adam_m, adam.m());
  EXPECT_EQ(loaded[1].network.params(), critic.params());
  EXPECT_TRUE(loaded[1].network.spec().hidden_layer_norm);
  EXPECT_FALSE(loaded[0].network.spec().hidden_layer_norm);
  EXPECT_FALSE(loaded[1].has_optimizer);
  EXPECT_EQ(LoadNetwork(path_, "critic", critic.spec()).params(), critic.params());
  EXPECT_THROW(LoadNetwork(path_, "critic", actor.spec()), std::runtime_error);
  EXPECT_THROW(LoadNetwork(path_, "value", critic.spec()), std::runtime_error);
}

std::string ErrorOf(const std::string& path) {
  try {
    LoadNetworks(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST_F(ParamFileTest, CorruptedTruncatedAndForeignFilesAreRefused) {
  Mlp net(MlpSpec{{3, 8, 1}, Activation::kLinear}, 1);
  SaveNetworks(path_, {{"critic", &net, nullptr}});
  const std::string bytes = FileBytes();
  auto write = [&](const std::string& b) { std::ofstream(path_, std::ios::binary | std::ios::trunc) << b; };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  write(flipped);
  EXPECT_NE(ErrorOf(path_).find("checksum mismatch"), std::string::npos);
  write(bytes.substr(0, bytes.size() - 20));
  EXPECT_NE(ErrorOf(path_).find("checksum"), std::string::npos);
  write("not a network file at all, just text");
  EXPECT_NE(ErrorOf(path_).find("bad magic"), std::string::npos);
  EXPECT_NE(ErrorOf(path_ + ".missing").find("cannot open"), std::string::npos);
  write(bytes);
  EXPECT_EQ(ErrorOf(path_), "");
}

// Files written before the layer-norm byte (format version 1) still load, as
// networks without it.
TEST_F(ParamFileTest, VersionOneFilesLoadWithoutLayerNorm) {
  Mlp net(MlpSpec{{3, 8, 1}, Activation::kTanh}, 1);
  SaveNetworks(path_, {{"actor", &net, nullptr}});
  const std::string bytes = FileBytes();
  // magic 8, version 4, count 4, name length 4 + "actor", sizes count 4 + 3 x 4, activation 1.
  const size_t norm_byte = 8 + 4 + 4 + 4 + 5 + 4 + 3 * 4 + 1;
  ASSERT_EQ(bytes[norm_byte], 0);
  std::string v1 = bytes.substr(0, bytes.size() - 8);
  v1.erase(norm_byte, 1);
  v1[8] = 1;
  const uint64_t sum = Fnv1a64(v1.data(), v1.size());
  v1.append(reinterpret_cast<const char*>(&sum), 8);
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << v1;
  const Mlp loaded = LoadNetwork(path_, "actor", net.spec());
  EXPECT_EQ(loaded.params(), net.params());
  EXPECT_FALSE(loaded.spec().hidden_layer_norm);
}

}  // namespace
}  // namespace ddpgfd::nn
