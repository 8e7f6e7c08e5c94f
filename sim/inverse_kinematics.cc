#include "sim/inverse_kinematics.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace ddpgfd::sim {

namespace {

constexpr int kArm = 7;

void SetArm(const mjModel* m, mjData* d, const ArmQ& q) {
  for (int j = 0; j < kArm; ++j) d->qpos[m->jnt_qposadr[j]] = q[static_cast<size_t>(j)];
  mj_kinematics(m, d);
  mj_comPos(m, d);
}

double MaxError(const mjData* d, const std::vector<SiteTarget>& targets) {
  double worst = 0;
  for (const auto& t : targets) {
    double e2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = t.pos[static_cast<size_t>(k)] - d->site_xpos[3 * t.site + k];
      e2 += e * e;
    }
    worst = std::max(worst, std::sqrt(e2));
  }
  return worst;
}

}  // namespace

IkResult SolveIk(const mjModel* m, mjData* d, const ArmQ& q0, const std::vector<SiteTarget>& targets, const ArmQ& rest,
                 const IkOptions& options) {
  const int rows = 3 * static_cast<int>(targets.size());
  Eigen::MatrixXd jac(rows, kArm);
  Eigen::VectorXd err(rows);
  std::vector<double> jac_site(static_cast<size_t>(3 * m->nv));
  IkResult result;
  result.q = q0;
  SetArm(m, d, result.q);
  for (int it = 0; it < options.max_iterations; ++it) {
    result.error = MaxError(d, targets);
    if (result.error < options.tolerance) {
      result.converged = true;
      break;
    }
    for (size_t i = 0; i < targets.size(); ++i) {
      const SiteTarget& t = targets[i];
      mj_jacSite(m, d, jac_site.data(), nullptr, t.site);
      for (int k = 0; k < 3; ++k) {
        const auto row = static_cast<Eigen::Index>(3 * i) + k;
        err[row] = t.weight * (t.pos[static_cast<size_t>(k)] - d->site_xpos[3 * t.site + k]);
        for (int j = 0; j < kArm; ++j) jac(row, j) = t.weight * jac_site[static_cast<size_t>(k * m->nv + m->jnt_dofadr[j])];
      }
    }
    // dq = J^T (J J^T + lambda^2 I)^-1 e  +  (I - J^+ J) k (rest - q)
    const Eigen::MatrixXd jjt = jac * jac.transpose() + options.damping * options.damping * Eigen::MatrixXd::Identity(rows, rows);
    const Eigen::LDLT<Eigen::MatrixXd> solver(jjt);
    Eigen::VectorXd dq = jac.transpose() * solver.solve(err);
    Eigen::VectorXd to_rest(kArm);
    for (int j = 0; j < kArm; ++j) to_rest[j] = options.rest_gain * (rest[static_cast<size_t>(j)] - result.q[static_cast<size_t>(j)]);
    dq += to_rest - jac.transpose() * solver.solve(jac * to_rest);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step) dq *= options.max_step / largest;
    for (int j = 0; j < kArm; ++j) {
      double& q = result.q[static_cast<size_t>(j)];
      q += dq[j];
      if (m->jnt_limited[j]) q = std::clamp(q, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
    }
    SetArm(m, d, result.q);
  }
  result.error = MaxError(d, targets);
  result.converged = result.error < options.tolerance;
  return result;
}

}  // namespace ddpgfd::sim
