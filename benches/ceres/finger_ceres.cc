// Ceres Solver counterpart of fingercal's `full_solve_500_poses_9_params`
// (benches/engine.rs): the built-in index finger (DESIGN §1.3), 9 identified
// parameters, plain least squares on measured minus predicted endpoints,
// Levenberg-Marquardt from the nominal estimate.
//
// usage: finger_ceres TRIAL.csv [N=200] [dense_qr|dense_normal_cholesky] [autodiff|analytic] [tight]
//
// `tight` drops the tolerances to 1e-15, only to check that both solvers
// reach the same minimum; timings use the fingercal defaults.

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef CXXFLAGS_STR
#define CXXFLAGS_STR "unknown"
#endif

namespace {

// The identified parameters, in Table 1 order, and their nominal values.
constexpr int kL = 9;
const char* const kNames[kL] = {"theta0", "alpha1", "s0", "s1", "a1", "d2", "d3", "d4", "b"};
const double kNominal[kL] = {1.57, -1.57, -2405.0, -139.0, 0.0, 40.0, 30.0, 20.0, 0.08};
enum { THETA0, ALPHA1, S0, S1, A1, D2, D3, D4, B };

// The fixed parameters at their nominal values. They stay in the chain
// (not folded away) so that both solvers evaluate the same transforms.
constexpr double kAlpha0 = 1.57, kA0 = 0.0, kM = 1.0;
constexpr double kAlphaH[3] = {0.0, 0.0, 0.0};  // alpha2..alpha4
constexpr double kBetaH[3] = {0.0, 0.0, 0.0};   // beta2..beta4

struct Pose {
  double base, theta[3], xyz[3];
};

// A frame in tracker coordinates: axes x, y, z (columns of R) and origin o.
template <typename T>
struct Frame {
  T x[3], y[3], z[3], o[3];
};

// R <- R * Rz(t): turns x and y about z.
template <typename T, typename S>
void TurnZ(Frame<T>& f, const S& st, const S& ct) {
  for (int k = 0; k < 3; ++k) {
    T x = f.x[k] * ct + f.y[k] * st;
    f.y[k] = f.y[k] * ct - f.x[k] * st;
    f.x[k] = x;
  }
}
// R <- R * Rx(a).
template <typename T, typename S>
void TurnX(Frame<T>& f, const S& sa, const S& ca) {
  for (int k = 0; k < 3; ++k) {
    T y = f.y[k] * ca + f.z[k] * sa;
    f.z[k] = f.z[k] * ca - f.y[k] * sa;
    f.y[k] = y;
  }
}
// R <- R * Ry(b).
template <typename T, typename S>
void TurnY(Frame<T>& f, const S& sb, const S& cb) {
  for (int k = 0; k < 3; ++k) {
    T x = f.x[k] * cb - f.z[k] * sb;
    f.z[k] = f.x[k] * sb + f.z[k] * cb;
    f.x[k] = x;
  }
}
template <typename T, typename S>
void Move(Frame<T>& f, const T (&axis)[3], const S& len) {
  for (int k = 0; k < 3; ++k) f.o[k] += axis[k] * len;
}

// The sines and cosines of the measured angles are constant, so they are
// computed once per pose, as fingercal does once per calibration.
struct PoseTrig {
  double st[3], ct[3];
  explicit PoseTrig(const Pose& p) {
    for (int i = 0; i < 3; ++i) st[i] = std::sin(p.theta[i]), ct[i] = std::cos(p.theta[i]);
  }
};

// Forward kinematics of DESIGN §1.1; keeps the frames the analytic Jacobian needs.
template <typename T>
void Chain(const T* q, const Pose& p, const PoseTrig& trig, Frame<T>* frames /* [6]: -1..4 */) {
  using std::cos;
  using std::sin;
  Frame<T> f;
  for (int k = 0; k < 3; ++k) {
    f.x[k] = T(k == 0), f.y[k] = T(k == 1), f.z[k] = T(k == 2), f.o[k] = T(0.0);
  }
  frames[0] = f;
  // Link 0, DH: Rz(theta0) Tz(s0) Tx(a0) Rx(alpha0).
  TurnZ(f, sin(q[THETA0]), cos(q[THETA0]));
  Move(f, f.z, q[S0]);
  Move(f, f.x, kA0);
  TurnX(f, std::sin(kAlpha0), std::cos(kAlpha0));
  frames[1] = f;
  // Link 1, DH with the linear joint theta1 = m*base + b.
  const T theta1 = kM * p.base + q[B];
  TurnZ(f, sin(theta1), cos(theta1));
  Move(f, f.z, q[S1]);
  Move(f, f.x, q[A1]);
  TurnX(f, sin(q[ALPHA1]), cos(q[ALPHA1]));
  frames[2] = f;
  // Links 2..4, Hayati: Rz(theta_i) Tx(d_i) Rx(alpha_i) Ry(beta_i).
  for (int i = 0; i < 3; ++i) {
    TurnZ(f, trig.st[i], trig.ct[i]);
    Move(f, f.x, q[D2 + i]);
    TurnX(f, std::sin(kAlphaH[i]), std::cos(kAlphaH[i]));
    TurnY(f, std::sin(kBetaH[i]), std::cos(kBetaH[i]));
    frames[3 + i] = f;
  }
}

// Residual of one pose: measured minus predicted endpoint (3 values, mm).
struct PoseResidual {
  Pose p;
  PoseTrig trig;
  explicit PoseResidual(const Pose& pose) : p(pose), trig(pose) {}
  template <typename T>
  bool operator()(const T* q, T* r) const {
    Frame<T> frames[6];
    Chain(q, p, trig, frames);
    for (int k = 0; k < 3; ++k) r[k] = p.xyz[k] - frames[5].o[k];
    return true;
  }
};

// The same residual with the screw Jacobian of DESIGN §2 (negated, since the
// residual is measured minus predicted).
class AnalyticPoseResidual : public ceres::SizedCostFunction<3, kL> {
 public:
  explicit AnalyticPoseResidual(const Pose& pose) : f_(pose) {}
  bool Evaluate(double const* const* q, double* r, double** jac) const override {
    Frame<double> fr[6];
    Chain(q[0], f_.p, f_.trig, fr);
    const double* pe = fr[5].o;
    for (int k = 0; k < 3; ++k) r[k] = f_.p.xyz[k] - pe[k];
    if (!jac || !jac[0]) return true;
    auto cross_to_tip = [&](const double* u, const double* o, double* c) {
      double b[3] = {pe[0] - o[0], pe[1] - o[1], pe[2] - o[2]};
      c[0] = u[1] * b[2] - u[2] * b[1], c[1] = u[2] * b[0] - u[0] * b[2], c[2] = u[0] * b[1] - u[1] * b[0];
    };
    double col[kL][3];
    cross_to_tip(fr[0].z, fr[0].o, col[THETA0]);
    cross_to_tip(fr[2].x, fr[2].o, col[ALPHA1]);
    cross_to_tip(fr[1].z, fr[1].o, col[B]);
    for (int k = 0; k < 3; ++k) {
      col[S0][k] = fr[0].z[k];
      col[S1][k] = fr[1].z[k];
      col[A1][k] = fr[2].x[k];  // DH x' is the new x: Rx(alpha) leaves x alone
      // Hayati x' is x before Ry(beta); beta = 0 here, so it is the frame's x.
      for (int i = 0; i < 3; ++i) col[D2 + i][k] = fr[3 + i].x[k];
    }
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < kL; ++j) jac[0][k * kL + j] = -col[j][k];
    return true;
  }

 private:
  PoseResidual f_;
};

std::vector<Pose> ReadTrial(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<Pose> poses;
  std::vector<std::string> header;
  std::string line;
  auto col = [&](const std::string& name) {
    return int(std::find(header.begin(), header.end(), name) - header.begin());
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (header.empty()) {
      header = cells;
      continue;
    }
    auto get = [&](const std::string& name, double dflt) {
      int i = col(name);
      if (i < int(cells.size())) return std::stod(cells[i]);
      if (i < int(header.size()) || std::isnan(dflt)) throw std::runtime_error("missing column " + name);
      return dflt;  // base defaults to 0 (DESIGN §1.3)
    };
    Pose p;
    p.base = get("base", 0.0);
    p.theta[0] = get("theta2", NAN), p.theta[1] = get("theta3", NAN), p.theta[2] = get("theta4", NAN);
    p.xyz[0] = get("x", NAN), p.xyz[1] = get("y", NAN), p.xyz[2] = get("z", NAN);
    poses.push_back(p);
  }
  return poses;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s TRIAL.csv [N=200] [dense_qr|dense_normal_cholesky] [autodiff|analytic] [tight]\n", argv[0]);
    return 2;
  }
  const std::vector<Pose> poses = ReadTrial(argv[1]);
  const int n = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  const std::string solver = argc > 3 ? argv[3] : "dense_qr";
  const std::string jacobian = argc > 4 ? argv[4] : "autodiff";
  const bool tight = argc > 5 && std::string(argv[5]) == "tight";

  ceres::Solver::Options opt;
  opt.minimizer_type = ceres::TRUST_REGION;
  opt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opt.linear_solver_type = solver == "dense_normal_cholesky" ? ceres::DENSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  opt.function_tolerance = tight ? 1e-15 : 1e-6;
  opt.parameter_tolerance = tight ? 1e-15 : 1e-8;
  if (tight) opt.gradient_tolerance = 1e-15;
  opt.max_num_iterations = 50;
  opt.num_threads = 1;
  opt.minimizer_progress_to_stdout = false;
  opt.logging_type = ceres::SILENT;

  // Each repetition builds the problem and solves it from the nominal
  // estimate, as the criterion bench builds a Calibration in every iteration.
  std::vector<double> wall_ms, solve_ms, jac_ms, lin_ms;
  ceres::Solver::Summary summary;
  double q[kL];
  for (int rep = 0; rep < n; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    std::copy(kNominal, kNominal + kL, q);
    ceres::Problem problem;
    for (const Pose& p : poses) {
      ceres::CostFunction* cost =
          jacobian == "analytic"
              ? static_cast<ceres::CostFunction*>(new AnalyticPoseResidual(p))
              : new ceres::AutoDiffCostFunction<PoseResidual, 3, kL>(new PoseResidual(p));
      problem.AddResidualBlock(cost, nullptr, q);
    }
    ceres::Solve(opt, &problem, &summary);
    auto t1 = std::chrono::steady_clock::now();
    wall_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    solve_ms.push_back(1e3 * summary.total_time_in_seconds);
    jac_ms.push_back(1e3 * summary.jacobian_evaluation_time_in_seconds);
    lin_ms.push_back(1e3 * summary.linear_solver_time_in_seconds);
  }

  // Ceres's cost is 1/2 sum |e_p|^2, so RMS = sqrt(2 cost / m) (DESIGN §3.9).
  const double rms = std::sqrt(2.0 * summary.final_cost / poses.size());
  std::printf("{\n  \"ceres_version\": \"%s\",\n  \"cxxflags\": \"%s\",\n", CERES_VERSION_STRING, CXXFLAGS_STR);
  std::printf("  \"linear_solver\": \"%s\",\n  \"jacobian\": \"%s\",\n  \"tolerances\": \"%s\",\n", solver.c_str(),
              jacobian.c_str(), tight ? "tight (1e-15)" : "ftol 1e-6, ptol 1e-8, max 50");
  std::printf("  \"poses\": %zu,\n  \"repetitions\": %d,\n", poses.size(), n);
  std::printf("  \"median_ms\": %.4f,\n  \"min_ms\": %.4f,\n", Median(wall_ms),
              *std::min_element(wall_ms.begin(), wall_ms.end()));
  // Where the time goes: Solve() alone, and its Jacobian and linear-solve parts.
  std::printf("  \"median_solve_only_ms\": %.4f,\n  \"median_jacobian_ms\": %.4f,\n  \"median_linear_solver_ms\": %.4f,\n",
              Median(solve_ms), Median(jac_ms), Median(lin_ms));
  // Ceres counts the starting point as iteration 0 and as a successful step.
  std::printf("  \"iterations\": %d,\n  \"accepted_steps\": %d,\n  \"rejected_steps\": %d,\n",
              int(summary.iterations.size()) - 1, summary.num_successful_steps - 1, summary.num_unsuccessful_steps);
  std::printf("  \"termination\": \"%s\",\n", ceres::TerminationTypeToString(summary.termination_type));
  std::printf("  \"initial_cost\": %.10g,\n  \"final_cost\": %.10g,\n  \"final_rms_mm\": %.15g,\n",
              summary.initial_cost, summary.final_cost, rms);
  std::printf("  \"parameters\": {");
  for (int j = 0; j < kL; ++j) std::printf("%s\"%s\": %.15g", j ? ", " : "", kNames[j], q[j]);
  std::printf("}\n}\n");
  return summary.IsSolutionUsable() ? 0 : 1;
}
