#include "craned/model/linear_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace craned {

LinearModel linearise(const CraneParams& p) {
  return linearise(p, p.rope_length_m);
}

LinearModel linearise(const CraneParams& p, double l) {
  const double M = p.trolley_mass_kg, m = p.payload_mass_kg, g = p.gravity_mps2;
  LinearModel c;
  c.A.setZero();
  c.A(kX, kV) = 1.0;
  c.A(kTheta, kThetaDot) = 1.0;
  if (p.velocity_mode()) {
    // a = (u - v) / tau; theta'' = -(g / l) theta - a / l.
    const double tau = p.drive.speed_lag_s;
    c.A(kV, kV) = -1.0 / tau;
    c.A(kThetaDot, kTheta) = -g / l;
    c.A(kThetaDot, kV) = 1.0 / (tau * l);
    c.B << 0.0, 1.0 / tau, 0.0, -1.0 / (tau * l);
    return c;
  }
  c.A(kV, kTheta) = m * g / M;
  c.A(kThetaDot, kTheta) = -(M + m) * g / (l * M);
  c.B << 0.0, 1.0 / M, 0.0, -1.0 / (l * M);
  return c;
}

LinearModel discretise_zoh(const LinearModel& c, double period_s) {
  Eigen::Matrix<double, 5, 5> aug = Eigen::Matrix<double, 5, 5>::Zero();
  aug.topLeftCorner<4, 4>() = c.A * period_s;
  aug.topRightCorner<4, 1>() = c.B * period_s;
  const Eigen::Matrix<double, 5, 5> e = aug.exp();
  LinearModel d;
  d.A = e.topLeftCorner<4, 4>();
  d.B = e.topRightCorner<4, 1>();
  return d;
}

LinearModel discrete_model(const CraneParams& p) {
  return discretise_zoh(linearise(p), p.period_s);
}

LinearModel zoh_step(const LinearModel& c, double dt_s) {
  using Matrix5 = Eigen::Matrix<double, 5, 5>;
  LinearModel d;
  if (!(dt_s >= 0.0 && dt_s <= 1.0)) {
    d.A.setConstant(std::numeric_limits<double>::quiet_NaN());
    d.B.setConstant(std::numeric_limits<double>::quiet_NaN());
    return d;
  }
  Matrix5 aug = Matrix5::Zero();
  aug.topLeftCorner<4, 4>() = c.A * dt_s;
  aug.topRightCorner<4, 1>() = c.B * dt_s;
  // Scale so that the norm is below 1/2, sum 14 Taylor terms (remainder below
  // 2^-14 / 15! relative), square back.
  const double norm = aug.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  while (norm / static_cast<double>(1 << squarings) > 0.5 && squarings < 30) ++squarings;
  const Matrix5 scaled = aug / static_cast<double>(1 << squarings);
  Matrix5 term = Matrix5::Identity();
  Matrix5 sum = Matrix5::Identity();
  for (int k = 1; k <= 14; ++k) {
    term = (term * scaled) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = (sum * sum).eval();
  d.A = sum.topLeftCorner<4, 4>();
  d.B = sum.topRightCorner<4, 1>();
  return d;
}

Prediction predict(const LinearModel& d, int Np, int Nc) {
  if (Nc < 1 || Np < 1 || Nc > Np) throw std::invalid_argument("predict: need 1 <= Nc <= Np");
  std::vector<int> blocks(static_cast<std::size_t>(Nc), 1);
  blocks.back() = Np - Nc + 1;
  return predict_blocked(d, blocks);
}

Prediction predict_blocked(const LinearModel& d, const std::vector<int>& block_lengths) {
  int Np = 0;
  for (int b : block_lengths) {
    if (b < 1) throw std::invalid_argument("predict_blocked: block lengths must be >= 1");
    Np += b;
  }
  if (block_lengths.empty()) throw std::invalid_argument("predict_blocked: no moves");
  const int nu = static_cast<int>(block_lengths.size());
  Prediction pr;
  pr.block_lengths = block_lengths;
  pr.P.resize(4 * Np, 4);
  pr.Psi = Eigen::MatrixXd::Zero(4 * Np, nu);
  // move_of[k]: which free move acts during period k (0-based).
  std::vector<int> move_of;
  for (int j = 0; j < nu; ++j)
    move_of.insert(move_of.end(),
                   static_cast<std::size_t>(block_lengths[static_cast<std::size_t>(j)]), j);
  Matrix4 Ak = Matrix4::Identity();
  // Impulse responses A^i B, i = 0..Np-1.
  std::vector<Vector4> AiB(static_cast<std::size_t>(Np));
  Vector4 v = d.B;
  for (int i = 0; i < Np; ++i) {
    AiB[static_cast<std::size_t>(i)] = v;
    v = d.A * v;
  }
  for (int k = 1; k <= Np; ++k) {
    Ak = d.A * Ak;
    pr.P.block<4, 4>(4 * (k - 1), 0) = Ak;
    // s(k) = A^k s0 + sum_{i=0}^{k-1} A^{k-1-i} B u(i)
    for (int i = 0; i < k; ++i) {
      pr.Psi.block<4, 1>(4 * (k - 1), move_of[static_cast<std::size_t>(i)]) +=
          AiB[static_cast<std::size_t>(k - 1 - i)];
    }
  }
  return pr;
}

}  // namespace craned

namespace craned {

std::vector<int> growing_blocks(int horizon, int fine_moves, int moves) {
  const int N = std::max(1, horizon);
  const int fine = std::max(1, std::min({fine_moves, moves, N}));
  std::vector<int> blocks(static_cast<std::size_t>(fine), 1);
  const int rest = N - fine;
  const int K = std::min(moves - fine, rest);
  if (rest > 0 && K <= 0) {
    blocks.back() += rest;  // no coarse moves: the last fine move is held
    return blocks;
  }
  int previous = 0;
  for (int i = 1; i <= K; ++i) {
    const double share = static_cast<double>(i) * (i + 1) / (static_cast<double>(K) * (K + 1));
    int end = static_cast<int>(std::lround(rest * share));
    end = std::max(end, previous + 1);
    end = std::min(end, rest - (K - i));
    blocks.push_back(end - previous);
    previous = end;
  }
  return blocks;
}

LinearModel planning_model(const CraneParams& p) {
  LinearModel d = discrete_model(p);
  if (p.velocity_mode()) d.A.col(kV) += d.B;  // u = v + w
  return d;
}

double planning_input_limit(const CraneParams& p) {
  return p.velocity_mode() ? p.drive.speed_lag_s * p.drive.accel_limit_mps2 : p.force_max_n;
}

double planning_input_force_scale(const CraneParams& p) {
  return p.velocity_mode() ? (p.trolley_mass_kg + p.payload_mass_kg) / p.drive.speed_lag_s : 1.0;
}

}  // namespace craned
