// EKF IMU step (target: <= 5 us, docs/performance.md): propagate + IMU update of one rig (omega and a), on the core
// math and through RelativeEkf::add_imu (merge buffer, gating, history ring, estimate output).
#include <benchmark/benchmark.h>

#include "flexstereo/filter/ekf_core.hpp"
#include "flexstereo/filter/relative_ekf.hpp"

namespace {

using namespace flexstereo;
using namespace flexstereo::filter;

EkfState bench_state() {
  EkfState x;
  x.q_i1_i2 = exp_so3(Vec3(0.01, 0.0, 0.0));
  x.p_i1_i2 = Vec3(0.0, -3.0, 0.01);
  x.a_i1 = x.a_i2 = Vec3(0.0, 0.0, 9.81);
  return x;
}

void BM_ImuStepCore(benchmark::State& st) {
  EkfState x = bench_state();
  ErrMat P = ErrMat::Identity() * 1e-4;
  ProcessNoise pn{4.0, 400.0, 2.0 * 3.9e-5 * 3.9e-5, 2.0 * 6e-3 * 6e-3};
  pn.omega_common_mode = st.range(0) == 1;  // Arg(1): the common-mode rate model
  pn.omega_rel_psd = Vec3(0.01, 9.0, 9.0).asDiagonal();
  const double r_g = 1.225e-5, r_a = 1.6e-3;
  int k = 0;
  for (auto _ : st) {
    const int rig = k++ & 1;
    propagate(x, P, 0.005, pn);
    update_imu(x, P, rig ? kOmega2 : kOmega1, rig ? kBiasGyro : kNoBias, Vec3(0.01, 0.0, 0.0), r_g);
    update_imu(x, P, rig ? kAcc2 : kAcc1, rig ? kBiasAccel : kNoBias, Vec3(0.0, 0.0, 9.81), r_a);
    benchmark::DoNotOptimize(P.data());
  }
}
BENCHMARK(BM_ImuStepCore)->Arg(0)->Arg(1)->Repetitions(10)->ReportAggregatesOnly(true);

void BM_ImuStepRelativeEkf(benchmark::State& st) {
  BaselinePrior prior;
  prior.T_mu = Pose(Quat::Identity(), Vec3(0.0, -3.0, 0.0134));
  prior.sigma << 0.035, 1.3e-4, 2.4e-4, 3e-4, 3e-3, 0.053;
  RelativeEkfOptions opt;
  opt.mode = Mode::kImuPrior;
  RelativeEkf ekf(prior, opt);
  int64_t t = 0;
  int k = 0;
  for (auto _ : st) {
    ImuSample s;
    s.rig = (k & 1) ? RigId::kRig2 : RigId::kRig1;
    if ((k & 1) == 0) t += 10000000;
    ++k;
    s.t_ns = t;
    s.omega = Vec3(0.01, 0.0, 0.0);
    s.specific_force = Vec3(0.0, 0.0, 9.81);
    ekf.add_imu(s);
  }
  benchmark::DoNotOptimize(ekf.latest());
}
BENCHMARK(BM_ImuStepRelativeEkf)->Repetitions(10)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
