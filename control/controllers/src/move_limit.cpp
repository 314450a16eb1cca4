#include "craned/controllers/move_limit.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "craned/model/linear_model.hpp"

namespace craned {
namespace {

constexpr double kVerified = 1e-6;     ///< bound violation accepted by check_plan (relative)
constexpr double kShrink = 5e-7;       ///< the LP's boxes are this much tighter (relative)
constexpr double kRegularise = 1e-12;  ///< dual regularisation of the Newton system

/// The LP's input model. Force mode: the force, |F| <= F_max. Velocity
/// mode: the speed setpoint u_k = v_k + w_k, with w_k = tau a_k the input
/// (|a_k| <= accel_limit at the start of each period, where the lag makes it
/// largest): s+ = (A + B e_v') s + B w.
LinearModel input_model(const CraneParams& crane) {
  LinearModel d = discrete_model(crane);
  if (crane.velocity_mode()) d.A.col(kV) += d.B;
  return d;
}
double input_limit(const CraneParams& crane) {
  return crane.velocity_mode() ? crane.drive.speed_lag_s * crane.drive.accel_limit_mps2
                               : crane.force_max_n;
}

/// The theta_dot bound of the LP: far above anything a plan within the swing
/// limit reaches (theta_max times the swing frequency), there only so that
/// every variable is boxed; a plan that touches it is rejected.
double theta_dot_box(const CraneParams& crane) {
  return 20.0 * crane.theta_max_rad * crane.swing_frequency_radps();
}

/// The LP for N periods in the reduced states r = [v, theta, theta_dot]
/// (x does not act on them): variables u_0..u_{N-1} and r_1..r_{N-1}, each
/// scaled by its bound so that every box is [-1, 1]; r_N = 0 (rest) is
/// substituted into the last stage's dynamics row.
///   maximise (or minimise) x_N - x_0 = sum_k a_x' r_k + b_x u_k
///   subject to r_{k+1} = A_r r_k + B_r u_k,  k = 0..N-1,  |z| <= 1.
class StageLp {
 public:
  StageLp(const CraneParams& crane, const State& initial, int N)
      : N_(N), nv_(4 * N - 3), rows_(3 * N) {
    const LinearModel d = input_model(crane);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) ar_(i, j) = d.A(i + 1, j + 1);
      br_[i] = d.B[i + 1];
      ax_[i] = d.A(kX, i + 1);
      r0_[i] = initial[i + 1];
    }
    bx_ = d.B[kX];
    // The boxes are tightened by kShrink so that the interior-point iterate,
    // whose dynamics rows hold only to round-off, re-simulates inside the
    // true limits (check_plan allows kVerified).
    box_.resize(nv_);
    for (int k = 0; k < N_; ++k) box_[iu(k)] = input_limit(crane) * (1.0 - kShrink);
    for (int k = 1; k < N_; ++k) {
      box_[ir(k, 0)] = crane.v_max_mps * (1.0 - kShrink);
      box_[ir(k, 1)] = crane.theta_max_rad * (1.0 - kShrink);
      box_[ir(k, 2)] = theta_dot_box(crane);
    }
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(N_) * 15);
    b_.setZero(rows_);
    for (int k = 0; k < N_; ++k) {
      for (int c = 0; c < 3; ++c) {
        const int row = 3 * k + c;
        if (k + 1 < N_) t.emplace_back(row, ir(k + 1, c), box_[ir(k + 1, c)]);
        t.emplace_back(row, iu(k), -br_[c] * box_[iu(k)]);
        if (k == 0) {
          for (int j = 0; j < 3; ++j) b_[row] += ar_(c, j) * r0_[j];
        } else {
          for (int j = 0; j < 3; ++j) t.emplace_back(row, ir(k, j), -ar_(c, j) * box_[ir(k, j)]);
        }
      }
    }
    E_.resize(rows_, nv_);
    E_.setFromTriplets(t.begin(), t.end());
    E_.makeCompressed();
    gain_.setZero(nv_);  // d(x_N - x_0)/dz
    for (int k = 0; k < N_; ++k) gain_[iu(k)] = bx_ * box_[iu(k)];
    for (int k = 1; k < N_; ++k) {
      for (int c = 0; c < 3; ++c) gain_[ir(k, c)] = ax_[c] * box_[ir(k, c)];
    }
  }

  /// Solves for the largest (sign = +1) or smallest (-1) distance; fills the
  /// forces. False when the interior-point iteration does not converge
  /// (which is what an infeasible N does).
  bool solve(double sign, Eigen::VectorXd& forces) {
    const Eigen::VectorXd c = -sign * gain_;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(nv_), y = Eigen::VectorXd::Zero(rows_);
    Eigen::VectorXd al = Eigen::VectorXd::Ones(nv_), be = Eigen::VectorXd::Ones(nv_);
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
    bool analysed = false;
    const double cscale = 1.0 + c.cwiseAbs().maxCoeff(), bscale = 1.0 + b_.cwiseAbs().maxCoeff();
    Eigen::VectorXd dz(nv_), dy(rows_), da(nv_), db(nv_), corr_a(nv_), corr_b(nv_);
    for (int it = 0; it < 200; ++it) {
      const Eigen::VectorXd p = (1.0 + z.array()).matrix(), q = (1.0 - z.array()).matrix();
      const Eigen::VectorXd rd = c - E_.transpose() * y - al + be;
      const Eigen::VectorXd rp = b_ - E_ * z;
      const double mu = (p.dot(al) + q.dot(be)) / (2.0 * nv_);
      // Converged to round-off; the plan is checked on the model afterwards
      // (check_plan), which is what makes an answer count.
      const auto take = [&]() {
        forces.resize(N_);
        for (int k = 0; k < N_; ++k) forces[k] = z[iu(k)] * box_[iu(k)];
        return true;
      };
      if (!rp.allFinite() || !rd.allFinite()) return false;
      const bool near =
          rp.cwiseAbs().maxCoeff() <= 1e-8 * bscale && rd.cwiseAbs().maxCoeff() <= 1e-9 * cscale;
      // mu <= 1e-9: the duality gap 2 nv mu is below 4e-6 m even at 2000
      // periods; waiting for less lets round-off in the normal equations
      // (their diagonal spans 1e-12 .. 1e12 near the optimum) grow the
      // primal residual again.
      if (near && mu <= 1e-9) return take();
      // Newton step from the augmented (quasi-definite) system
      //   [ D  -E' ] [dz]   [ r1 ]
      //   [-E  -dI ] [dy] = [-rp ],  D = al/p + be/q,
      // which stays accurate near the optimum where D spans 1e-12 .. 1e12
      // (the normal equations E D^-1 E' lose the primal residual there).
      const Eigen::VectorXd dvec = (al.array() / p.array() + be.array() / q.array()).matrix();
      std::vector<Eigen::Triplet<double>> kt;
      kt.reserve(static_cast<std::size_t>(nv_ + rows_ + 2 * E_.nonZeros()));
      for (int i = 0; i < nv_; ++i) kt.emplace_back(i, i, dvec[i]);
      for (int i = 0; i < rows_; ++i) kt.emplace_back(nv_ + i, nv_ + i, -kRegularise);
      for (int col = 0; col < E_.outerSize(); ++col) {
        for (Eigen::SparseMatrix<double>::InnerIterator e(E_, col); e; ++e) {
          kt.emplace_back(nv_ + static_cast<int>(e.row()), col, -e.value());
          kt.emplace_back(col, nv_ + static_cast<int>(e.row()), -e.value());
        }
      }
      Eigen::SparseMatrix<double> kkt(nv_ + rows_, nv_ + rows_);
      kkt.setFromTriplets(kt.begin(), kt.end());
      if (!analysed) {
        ldlt.analyzePattern(kkt);
        analysed = true;
      }
      ldlt.factorize(kkt);
      if (ldlt.info() != Eigen::Success) return near && mu <= 1e-8 ? take() : false;
      Eigen::VectorXd rhs(nv_ + rows_), sol(nv_ + rows_), res(nv_ + rows_);
      const auto direction = [&](double target, const Eigen::VectorXd& ca,
                                 const Eigen::VectorXd& cb) {
        const Eigen::VectorXd r1 =
            -rd + ((target - (p.array() * al.array()) - ca.array()) / p.array() -
                   (target - (q.array() * be.array()) - cb.array()) / q.array())
                      .matrix();
        rhs << r1, -rp;
        sol = ldlt.solve(rhs);
        for (int pass = 0; pass < 2; ++pass) {  // refinement against the unregularised system
          res.head(nv_) = rhs.head(nv_) -
                          (dvec.asDiagonal() * sol.head(nv_) - E_.transpose() * sol.tail(rows_));
          res.tail(rows_) = rhs.tail(rows_) + E_ * sol.head(nv_);
          sol += ldlt.solve(res);
        }
        dz = sol.head(nv_);
        dy = sol.tail(rows_);
        da = ((target - p.array() * al.array() - ca.array() - al.array() * dz.array()) / p.array())
                 .matrix();
        db = ((target - q.array() * be.array() - cb.array() + be.array() * dz.array()) / q.array())
                 .matrix();
      };
      const auto primal_step = [&]() {
        double t = 1.0;
        for (int i = 0; i < nv_; ++i) {
          if (dz[i] < 0.0) t = std::min(t, -p[i] / dz[i]);
          if (dz[i] > 0.0) t = std::min(t, q[i] / dz[i]);
        }
        return t;
      };
      const auto dual_step = [&]() {
        double t = 1.0;
        for (int i = 0; i < nv_; ++i) {
          if (da[i] < 0.0) t = std::min(t, -al[i] / da[i]);
          if (db[i] < 0.0) t = std::min(t, -be[i] / db[i]);
        }
        return t;
      };
      corr_a.setZero();
      corr_b.setZero();
      direction(0.0, corr_a, corr_b);
      const double tp_aff = primal_step(), td_aff = dual_step();
      const double mu_aff =
          ((p + tp_aff * dz).dot(al + td_aff * da) + (q - tp_aff * dz).dot(be + td_aff * db)) /
          (2.0 * nv_);
      const double sigma = std::pow(std::max(0.0, mu_aff) / mu, 3.0);
      corr_a = (dz.array() * da.array()).matrix();
      corr_b = (-dz.array() * db.array()).matrix();
      direction(sigma * mu, corr_a, corr_b);
      const double tp = std::min(1.0, 0.995 * primal_step()),
                   td = std::min(1.0, 0.995 * dual_step());
      z += tp * dz;
      y += td * dy;
      al += td * da;
      be += td * db;
    }
    return false;
  }

 private:
  int iu(int k) const { return 4 * k; }
  int ir(int k, int c) const { return 4 * (k - 1) + 1 + c; }  // k = 1..N-1

  int N_, nv_, rows_;
  Eigen::Matrix3d ar_;
  Eigen::Vector3d br_, ax_, r0_;
  double bx_ = 0.0;
  Eigen::VectorXd box_, b_, gain_;
  Eigen::SparseMatrix<double> E_;
};

/// Re-simulates a plan on the discrete model; returns the distance and the
/// largest violation of the bounds and of the rest rows, each relative to
/// its limit (rest rows: relative to v_max, theta_max, theta_max * omega).
struct Check {
  double distance_m = 0.0;
  double violation = 0.0;
};
Check check_plan(const CraneParams& crane, const State& initial, const Eigen::VectorXd& forces) {
  const LinearModel d = input_model(crane);
  State s = initial;
  s[kX] = 0.0;
  Check out;
  const double thd_ref = crane.theta_max_rad * crane.swing_frequency_radps();
  const auto over = [&out](double value, double limit) {
    out.violation = std::max(out.violation, (std::abs(value) - limit) / limit);
  };
  for (Eigen::Index k = 0; k < forces.size(); ++k) {
    over(forces[k], input_limit(crane));
    s = d.A * s + d.B * forces[k];
    over(s[kV], crane.v_max_mps);
    over(s[kTheta], crane.theta_max_rad);
    // The theta_dot box must never bind (it is not a constraint of the limit).
    if (std::abs(s[kThetaDot]) > 0.99 * theta_dot_box(crane)) out.violation = 1.0;
  }
  out.violation =
      std::max({out.violation, std::abs(s[kV]) / crane.v_max_mps,
                std::abs(s[kTheta]) / crane.theta_max_rad, std::abs(s[kThetaDot]) / thd_ref});
  out.distance_m = s[kX];
  return out;
}

}  // namespace

ReachInterval reachable_distances(const CraneParams& crane, const State& initial, int periods) {
  ReachInterval r;
  if (periods < 2) return r;
  StageLp lp(crane, initial, periods);
  Eigen::VectorXd hi, lo;
  if (!lp.solve(1.0, hi) || !lp.solve(-1.0, lo)) return r;
  const Check ch = check_plan(crane, initial, hi), cl = check_plan(crane, initial, lo);
  if (ch.violation > kVerified || cl.violation > kVerified) return r;
  r.ok = true;
  r.max_m = ch.distance_m;
  r.min_m = cl.distance_m;
  return r;
}

MoveLimit compute_move_limit(const CraneParams& crane, const State& initial, double distance_m,
                             const MoveLimitOptions& options) {
  MoveLimit out;
  // Mirror a move towards -x.
  const double dir = distance_m < 0.0 ? -1.0 : 1.0;
  const State s0 = dir * initial;
  const double D = dir * distance_m;
  const double T = crane.period_s;
  Eigen::VectorXd plan;
  // reaches(N): a verified plan of N periods ends at rest D away. The set of
  // distances reachable at rest in N periods is an interval, and it only
  // grows with N (wait at rest), so reaches() is monotone in N.
  // From rest the LP is symmetric (D_min = -D_max <= 0 <= D); otherwise
  // D >= D_min(N) once holds for every larger N, so it is checked until then.
  const bool at_rest = s0.tail<3>().isZero(0.0);
  int min_ok_from = at_rest ? 0 : std::numeric_limits<int>::max();
  const auto reaches = [&](int N, Eigen::VectorXd* forces) {
    if (N < 2) return false;
    StageLp lp(crane, s0, N);
    Eigen::VectorXd hi, lo;
    ++out.lp_solves;
    if (!lp.solve(1.0, hi)) return false;
    const Check ch = check_plan(crane, s0, hi);
    if (ch.violation > kVerified || D > ch.distance_m) return false;
    Check cl;
    const bool need_min = N < min_ok_from || forces != nullptr;
    if (need_min && !at_rest) {
      ++out.lp_solves;
      if (!lp.solve(-1.0, lo)) return false;
      cl = check_plan(crane, s0, lo);
      if (cl.violation > kVerified || D < cl.distance_m) return false;
      min_ok_from = std::min(min_ok_from, N);
    }
    if (forces != nullptr) {
      // The plan to D: the convex combination of the two extreme plans
      // (from rest the lower one is the mirror image of the upper one).
      if (at_rest) {
        lo = -hi;
        cl.distance_m = -ch.distance_m;
      }
      const double w = ch.distance_m > cl.distance_m
                           ? (D - cl.distance_m) / (ch.distance_m - cl.distance_m)
                           : 1.0;
      *forces = w * hi + (1.0 - w) * lo;
    }
    return true;
  };
  // |x_N| <= v_max N T at the samples, so N >= D / (v_max T) nearly always;
  // start there and search both ways.
  int start = std::max(2, static_cast<int>(std::ceil(D / (crane.v_max_mps * T))));
  int bad = 1, good = -1;
  if (reaches(start, nullptr)) {
    good = start;
    for (int step = 1; good - step >= 2; step *= 2) {
      if (!reaches(good - step, nullptr)) {
        bad = good - step;
        break;
      }
      good -= step;
    }
  } else {
    bad = start;
    for (int step = std::max(20, start / 16);; step *= 2) {
      const int n = std::min(bad + step, options.max_periods);
      if (reaches(n, nullptr)) {
        good = n;
        break;
      }
      bad = n;
      if (n >= options.max_periods) return out;
    }
  }
  while (good - bad > 1) {
    const int mid = (good + bad) / 2;
    (reaches(mid, nullptr) ? good : bad) = mid;
  }
  Eigen::VectorXd forces;
  if (!reaches(good, &forces)) return out;
  const Check c = check_plan(crane, s0, forces);
  out.ok = true;
  out.periods = good;
  out.min_time_s = good * T;
  out.max_violation = c.violation;
  out.forces_n.resize(static_cast<std::size_t>(good));
  const LinearModel d = input_model(crane);
  State s = s0;
  s[kX] = 0.0;
  for (int k = 0; k < good; ++k) {
    // Velocity mode: the setpoint u_k = v_k + w_k.
    const double u = crane.velocity_mode() ? s[kV] + forces[k] : forces[k];
    out.forces_n[static_cast<std::size_t>(k)] = dir * u;
    s = d.A * s + d.B * forces[k];
  }
  return out;
}

}  // namespace craned
