// Circular HMM engine benchmarks (K = 15 rings x T = 150, D = 4, N = 6,
// single-threaded): one E-step, a full fit with default settings, one keypoint
// log-likelihood, one Viterbi; plus a peak-throughput probe.
//
// Run: ./build-hmm/bench/bench_hmm --benchmark_min_time=0.2

#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/hmm/scores.h>

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "hmm/forward_backward.h" // the private kernel (src/hmm)

using namespace pcl_mchmm::hmm;

namespace {

constexpr int kN = 6, kD = 4, kK = 15, kT = 150;

CircularGaussianHMM
referenceModel ()
{
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant (kN, kN, 0.15 / 4);
  for (int j = 0; j < kN; ++j) {
    A (j, j) = 0.6;
    A (j, (j + 1) % kN) = 0.25;
  }
  Eigen::MatrixXd mu (kN, kD);
  mu << 0, 0, 0, 0, 3, 0, 0, 0, 0, 3, 0, 0, 0, 0, 3, 0, 0, 0, 0, 3, 3, 3, 3, 3;
  Eigen::MatrixXd var = Eigen::MatrixXd::Constant (kN, kD, 0.8);
  CircularGaussianHMM m;
  m.setParameters (A, mu, var);
  return m;
}

const CircularGaussianHMM&
model ()
{
  static const CircularGaussianHMM m = referenceModel();
  return m;
}

const MultiSequence&
rings ()
{
  static const MultiSequence r = model().sample (kK, kT, 42);
  return r;
}

/** Multiply-adds of one E-step as implemented (src/hmm/forward_backward.h), per ring of
 * length T: emissions T·N·D (the (o-μ)²·(-½/σ²) terms), forward (T-1)·(N³ + N²) (F·(A
 * diag w) and A diag w), backward (T-1)·(2N³ + 3N²) (G·F, (A diag w)·G, A diag w, γ =
 * diag(G F), X += diag(w) H), plus Σ γ o T·N·D. The exp / log / sums are not counted.
 */
double
eStepMacs ()
{
  const double n = kN, d = kD, T = kT;
  const double per_ring = T * n * d + (T - 1) * (n * n * n + n * n) +
                          (T - 1) * (2 * n * n * n + 3 * n * n) + T * n * d;
  return kK * per_ring;
}

/** Multiply-adds of one forward pass over the keypoint (the log-likelihood). */
double
forwardMacs ()
{
  const double n = kN, d = kD, T = kT;
  return kK * (T * n * d + (T - 1) * (n * n * n + n * n));
}

void
BM_EStep (benchmark::State& state)
{
  SufficientStatistics stats;
  for (auto _ : state) {
    computeSufficientStatistics (model(), rings(), stats);
    benchmark::DoNotOptimize (stats.log_likelihood);
  }
  state.counters["MACs"] = eStepMacs();
  state.counters["FLOPS"] =
      benchmark::Counter (2.0 * eStepMacs(),
                          benchmark::Counter::kIsIterationInvariantRate,
                          benchmark::Counter::kIs1000);
}
BENCHMARK (BM_EStep)->Unit (benchmark::kMicrosecond);

void
BM_LogLikelihood (benchmark::State& state)
{
  const bool normalized = state.range (0) != 0;
  for (auto _ : state)
    benchmark::DoNotOptimize (model().logLikelihood (rings(), normalized));
  state.counters["FLOPS"] =
      benchmark::Counter (2.0 * forwardMacs(),
                          benchmark::Counter::kIsIterationInvariantRate,
                          benchmark::Counter::kIs1000);
}
BENCHMARK (BM_LogLikelihood)->Arg (0)->Arg (1)->Unit (benchmark::kMicrosecond);

/** The forward passes of one log-likelihood (15 rings of 150, two at a time) on
 * precomputed emissions, with the AVX-512 kernels (arg 1, when the CPU has them) or the
 * AVX2 ones (arg 0): the part of a log-likelihood that AVX-512 speeds up. Both give
 * the same bits (test_hmm). */
void
BM_ForwardPass (benchmark::State& state)
{
  const bool avx512 = state.range (0) != 0;
  if (avx512 && !detail::cpuHasAvx512()) {
    state.SkipWithError ("this CPU has no AVX-512F");
    return;
  }
  const auto& r = rings();
  const int pairs = static_cast<int> (r.size()) / 2;
  std::vector<detail::ForwardBackwardKernel<6, 4>> kernels (2 * pairs);
  for (int k = 0; k < 2 * pairs; ++k) {
    kernels[k].setModel (model());
    kernels[k].setUseAvx512 (avx512);
    kernels[k].computeEmissions (r[k]);
  }
  const int T = static_cast<int> (r.front().cols());
  for (auto _ : state)
    for (int p = 0; p < pairs; ++p) {
      double a = 0.0, b = 0.0;
      kernels[2 * p].forwardPair (kernels[2 * p + 1], T, a, b);
      benchmark::DoNotOptimize (a + b);
    }
}
BENCHMARK (BM_ForwardPass)->Arg (0)->Arg (1)->Unit (benchmark::kMicrosecond);

/** A second model: the reference with permuted, perturbed states. */
const CircularGaussianHMM&
otherModel ()
{
  static const CircularGaussianHMM other = [] {
    const CircularGaussianHMM& a = model();
    Eigen::MatrixXd mu = a.means().colwise().reverse() * 1.1;
    Eigen::MatrixXd var = a.variances() * 1.3;
    CircularGaussianHMM m;
    m.setParameters (a.transition().transpose().eval(), mu, var);
    return m;
  }();
  return other;
}

/** The model-only KL pre-filter of one pair (recognition runs it for every scene x
 * model keypoint), against one pair's exact JR, which costs two log-likelihoods.
 * Arg 0: from the two models (their summaries are built per call); arg 1: from
 * precomputed ModelSummary objects, as computeCostMatrix's pre-filter runs it. */
void
BM_ModelDissimilarity (benchmark::State& state)
{
  const ModelSummary sa (model()), sb (otherModel());
  for (auto _ : state)
    benchmark::DoNotOptimize (state.range (0) == 0
                                  ? modelDissimilarity (model(), otherModel())
                                  : modelDissimilarity (sa, sb));
}
BENCHMARK (BM_ModelDissimilarity)->Arg (0)->Arg (1)->Unit (benchmark::kMicrosecond);

/** The pre-filter's lower bound on the same pair (summaries precomputed): the top-k
 * scan pays this for every target and the full value only for competitive ones. */
void
BM_ModelDissimilarityLowerBound (benchmark::State& state)
{
  const ModelSummary sa (model()), sb (otherModel());
  for (auto _ : state)
    benchmark::DoNotOptimize (modelDissimilarityLowerBound (sa, sb));
}
BENCHMARK (BM_ModelDissimilarityLowerBound)->Unit (benchmark::kMicrosecond);

void
BM_FitDefault (benchmark::State& state)
{
  HMMTrainingSettings settings; // defaults: 3 restarts x 10 k-means, tol 1e-6 nats/obs
  settings.seed = 1;
  FitReport report;
  int iterations = 0;
  for (auto _ : state) {
    CircularGaussianHMM fit;
    fitCircularHMM (rings(), settings, fit, &report);
    iterations = report.iterations;
    benchmark::DoNotOptimize (fit);
  }
  state.counters["kept_run_iterations"] = iterations;
}
BENCHMARK (BM_FitDefault)->Unit (benchmark::kMillisecond);

void
BM_ViterbiOneRing (benchmark::State& state)
{
  std::vector<int> path;
  for (auto _ : state)
    benchmark::DoNotOptimize (model().viterbi (rings().front(), path));
}
BENCHMARK (BM_ViterbiOneRing)->Unit (benchmark::kMicrosecond);

void
BM_ViterbiKeypoint (benchmark::State& state)
{
  std::vector<int> path;
  for (auto _ : state)
    for (const Ring& r : rings())
      benchmark::DoNotOptimize (model().viterbi (r, path));
}
BENCHMARK (BM_ViterbiKeypoint)->Unit (benchmark::kMicrosecond);

/** Peak probe: 16 independent 2-wide (SSE2, the portable baseline) multiply+add chains,
 * acc = acc*m + c, which the compiler emits as separate mulpd + addpd (no FMA with the
 * default flags). FLOPS counts 2 flops per element update; the scalar peak is half of
 * it (1 lane instead of 2). */
void
BM_PeakMulAdd (benchmark::State& state)
{
  Eigen::Array<double, 32, 1> acc = Eigen::Array<double, 32, 1>::LinSpaced (0.0, 1.0);
  const double m = 0.999999, c = 1e-7;
  constexpr int kInner = 1000;
  for (auto _ : state) {
    for (int i = 0; i < kInner; ++i) {
      acc = acc * m + c;
      benchmark::DoNotOptimize (acc.data());
    }
  }
  benchmark::DoNotOptimize (acc);
  state.counters["FLOPS"] =
      benchmark::Counter (2.0 * 32 * kInner,
                          benchmark::Counter::kIsIterationInvariantRate,
                          benchmark::Counter::kIs1000);
}
BENCHMARK (BM_PeakMulAdd);

} // namespace

BENCHMARK_MAIN();
