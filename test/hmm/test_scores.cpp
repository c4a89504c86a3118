// Correspondence scores (method.md §7.1): identities, symmetry, caching, the model-only
// pre-filter.

#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/hmm/scores.h>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "hmm/hmm_test_utils.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

using namespace pcl_mchmm::hmm;
using namespace pcl_mchmm::hmm::test;

namespace {

/** The same model with its states relabelled by perm (new state s = old state perm[s]).
 */
CircularGaussianHMM
permuteStates (const CircularGaussianHMM& m, const std::vector<int>& perm)
{
  const int n = m.numStates();
  Eigen::MatrixXd A (n, n), mu (n, m.dimension()), var (n, m.dimension());
  for (int s = 0; s < n; ++s) {
    for (int k = 0; k < n; ++k)
      A (s, k) = m.transition() (perm[s], perm[k]);
    mu.row (s) = m.means().row (perm[s]);
    var.row (s) = m.variances().row (perm[s]);
  }
  CircularGaussianHMM out;
  out.setParameters (A, mu, var);
  return out;
}

struct Keypoints {
  CircularGaussianHMM mi, mj;
  MultiSequence oi, oj;
};

Keypoints
twoKeypoints ()
{
  Keypoints k;
  k.mi = randomModel (6, 4, 1);
  k.mj = randomModel (6, 4, 2);
  k.oi = k.mi.sample (15, 150, 10);
  k.oj = k.mj.sample (15, 150, 20);
  return k;
}

} // namespace

TEST (Scores, MeanLogLikelihoodDefinition)
{
  const Keypoints k = twoKeypoints();
  EXPECT_DOUBLE_EQ (meanLogLikelihood (k.mi, k.oj, false),
                    k.mi.logLikelihood (k.oj) / 2250.0);
  EXPECT_DOUBLE_EQ (meanLogLikelihood (k.mi, k.oj, true),
                    k.mi.logLikelihood (k.oj, true) / 2250.0);
  EXPECT_NEAR (meanLogLikelihood (k.mi, k.oj, true) -
                   meanLogLikelihood (k.mi, k.oj, false),
               -15.0 * k.mi.logTraceTransitionPower (150) / 2250.0,
               1e-12);
  EXPECT_EQ (meanLogLikelihood (k.mi, MultiSequence{}, true),
             -std::numeric_limits<double>::infinity());
  // A model scores its own data higher than foreign data (sanity of the sign
  // convention).
  EXPECT_GT (meanLogLikelihood (k.mi, k.oi), meanLogLikelihood (k.mi, k.oj));
}

TEST (Scores, IdentitiesAndSymmetry)
{
  const Keypoints k = twoKeypoints();
  for (bool normalized : {true, false}) {
    const ScoredKeypoint i = makeScoredKeypoint (k.mi, k.oi, normalized);
    const ScoredKeypoint j = makeScoredKeypoint (k.mj, k.oj, normalized);
    JuangRabinerDistance jr;
    jr.normalized = normalized;
    SmythScore smyth;
    smyth.normalized = normalized;
    OneSidedScore one;
    one.normalized = normalized;
    EXPECT_EQ (jr (i, i), 0.0);
    EXPECT_EQ (jr (k.mi, k.oi, k.mi, k.oi), 0.0); // uncached path
    EXPECT_EQ (jr (i, j), jr (j, i));
    EXPECT_EQ (smyth (i, j), smyth (j, i));
    EXPECT_GT (jr (i, j), 0.0);
    EXPECT_DOUBLE_EQ (one (i, j), meanLogLikelihood (k.mi, k.oj, normalized));
    EXPECT_DOUBLE_EQ (smyth (i, j), 0.5 * (one (i, j) + one (j, i)));
    EXPECT_DOUBLE_EQ (jr (i, j), jr (k.mi, k.oi, k.mj, k.oj)); // cache == recomputation
    EXPECT_DOUBLE_EQ (jr (i, j),
                      JuangRabinerDistance::fromTerms (
                          one (i, j), one (j, i), i.self_term, j.self_term));
    EXPECT_DOUBLE_EQ (smyth (i, i), i.self_term);
  }
  // A cache computed with the other normalisation is not used.
  const ScoredKeypoint i_raw = makeScoredKeypoint (k.mi, k.oi, false);
  const ScoredKeypoint j_raw = makeScoredKeypoint (k.mj, k.oj, false);
  JuangRabinerDistance jr_norm; // normalized = true
  EXPECT_DOUBLE_EQ (jr_norm (i_raw, j_raw), jr_norm (k.mi, k.oi, k.mj, k.oj));
  EXPECT_FALSE (OneSidedScore::kHigherIsMoreAlike ==
                JuangRabinerDistance::kHigherIsMoreAlike);
  // Invalid terms give ±inf, not NaN.
  ScoredKeypoint empty;
  EXPECT_EQ (JuangRabinerDistance() (empty, empty),
             std::numeric_limits<double>::infinity());
  EXPECT_EQ (SmythScore() (empty, empty), -std::numeric_limits<double>::infinity());
}

TEST (Scores, ModelDissimilarityEqualsTheBoundWithBruteForceStateMatching)
{
  // D(a‖b) = Σ_i π^a_i [KL(a_i· ‖ b_φ(i)φ(·)) + KL(N^a_i ‖ N^b_φ(i))] with φ the
  // permutation minimising the emission part, found here over all 720 permutations.
  auto directed = [] (const CircularGaussianHMM& a, const CircularGaussianHMM& b) {
    const int n = a.numStates();
    const Eigen::VectorXd pi = stationaryDistribution (a.transition());
    auto gaussian_kl = [&] (int i, int j) {
      double s = 0.0;
      for (int d = 0; d < a.dimension(); ++d) {
        const double v1 = a.variances() (i, d), v2 = b.variances() (j, d);
        const double diff = a.means() (i, d) - b.means() (j, d);
        s += v1 / v2 + diff * diff / v2 - 1.0 - std::log (v1 / v2);
      }
      return 0.5 * s;
    };
    std::vector<int> perm (n), best_perm;
    std::iota (perm.begin(), perm.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do {
      double s = 0.0;
      for (int i = 0; i < n; ++i)
        s += pi (i) * gaussian_kl (i, perm[i]);
      if (s < best) {
        best = s;
        best_perm = perm;
      }
    }
    while (std::next_permutation (perm.begin(), perm.end()));
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
      double row = 0.0;
      for (int k = 0; k < n; ++k) {
        const double p = a.transition() (i, k);
        row += p * std::log (p / b.transition() (best_perm[i], best_perm[k]));
      }
      total += pi (i) * (row + gaussian_kl (i, best_perm[i]));
    }
    return total;
  };
  for (int seed = 0; seed < 4; ++seed) {
    const CircularGaussianHMM a = randomModel (6, 4, 10 + seed);
    const CircularGaussianHMM b = randomModel (6, 4, 20 + seed);
    const double expected = 0.5 * (directed (a, b) + directed (b, a));
    // Through precomputed summaries, as the pre-filter calls it.
    EXPECT_NEAR (modelDissimilarity (ModelSummary (a), ModelSummary (b)),
                 expected,
                 1e-12 * expected);
  }
  EXPECT_FALSE (ModelSummary (CircularGaussianHMM()).isValid());
  EXPECT_EQ (modelDissimilarity (ModelSummary(), ModelSummary (randomModel (6, 4, 1))),
             std::numeric_limits<double>::infinity());
}

TEST (Scores, ModelDissimilarity)
{
  const CircularGaussianHMM a = randomModel (6, 4, 3);
  const CircularGaussianHMM b = randomModel (6, 4, 4);
  EXPECT_EQ (modelDissimilarity (a, a), 0.0);
  const double ab = modelDissimilarity (a, b);
  EXPECT_GT (ab, 0.0);
  EXPECT_EQ (ab, modelDissimilarity (b, a));
  for (const std::vector<int>& perm :
       {std::vector<int>{5, 4, 3, 2, 1, 0}, std::vector<int>{1, 2, 0, 4, 5, 3}}) {
    const CircularGaussianHMM pa = permuteStates (a, perm);
    EXPECT_NEAR (modelDissimilarity (a, pa), 0.0, 1e-12);
    EXPECT_NEAR (modelDissimilarity (pa, b), ab, 1e-12 * ab);
    EXPECT_NEAR (modelDissimilarity (a, permuteStates (b, perm)), ab, 1e-12 * ab);
    // The likelihood itself is invariant to relabelling the states.
    const Ring ring = a.sample (1, 150, 3).front();
    EXPECT_NEAR (pa.logLikelihood (ring),
                 a.logLikelihood (ring),
                 1e-10 * std::abs (a.logLikelihood (ring)));
  }
  // Closer models are closer: shift b's means towards a.
  Eigen::MatrixXd mu = a.means();
  mu.array() += 0.1;
  CircularGaussianHMM near;
  near.setParameters (a.transition(), mu, a.variances());
  EXPECT_LT (modelDissimilarity (a, near), ab);
  EXPECT_EQ (modelDissimilarity (a, randomModel (5, 4, 1)),
             std::numeric_limits<double>::infinity());
  // Stationary distribution: π A = π.
  const Eigen::VectorXd pi = stationaryDistribution (a.transition());
  EXPECT_LT ((pi.transpose() * a.transition() - pi.transpose()).cwiseAbs().maxCoeff(),
             1e-14);
  EXPECT_NEAR (pi.sum(), 1.0, 1e-14);
}

TEST (Scores, LowerBoundNeverExceedsTheDissimilarity)
{
  for (int seed = 0; seed < 200; ++seed) {
    const ModelSummary a (randomModel (6, 4, 1000 + seed));
    const ModelSummary b (randomModel (6, 4, 2000 + seed, 1.0 + 0.02 * seed));
    const double bound = modelDissimilarityLowerBound (a, b);
    const double value = modelDissimilarity (a, b);
    ASSERT_TRUE (std::isfinite (bound));
    EXPECT_GE (bound, 0.0);
    EXPECT_LE (bound, value + 1e-12 * value);
  }
  const ModelSummary a (randomModel (6, 4, 5));
  EXPECT_EQ (modelDissimilarityLowerBound (a, a), 0.0);
  EXPECT_EQ (modelDissimilarityLowerBound (a, ModelSummary()),
             std::numeric_limits<double>::infinity());
}

TEST (Scores, PrefilterKeepsTheBruteForceTopK)
{
  // 6 sources x 60 targets; targets 10, 11 and 12 repeat target 3's model, and so does
  // source 0, so that its four best targets tie at exactly 0 (broken by index).
  std::vector<CircularGaussianHMM> models;
  std::vector<MultiSequence> rings;
  for (int k = 0; k < 66; ++k) {
    const int target = k - 6;
    const bool repeat = target == 10 || target == 11 || target == 12;
    models.push_back (repeat ? models[6 + 3] : randomModel (6, 4, 300 + k));
    rings.push_back (models.back().sample (3, 40, 700 + k));
  }
  models[0] = models[6 + 3];
  rings[0] = models[0].sample (3, 40, 699);
  std::vector<ScoredKeypoint> sources, targets;
  for (int k = 0; k < 66; ++k)
    (k < 6 ? sources : targets)
        .push_back (makeScoredKeypoint (models[k], rings[k], true));
  ScoreMatrixSettings exact, filtered;
  filtered.prefilter_top_k = 7;
  Eigen::MatrixXd full, cost;
  ASSERT_TRUE (computeCostMatrix (sources, targets, exact, full));
  ASSERT_TRUE (computeCostMatrix (sources, targets, filtered, cost));
  for (int i = 0; i < 6; ++i) {
    std::vector<std::pair<double, int>> ranked;
    for (int j = 0; j < 60; ++j)
      ranked.emplace_back (
          modelDissimilarity (ModelSummary (models[i]), ModelSummary (models[6 + j])),
          j);
    std::sort (ranked.begin(), ranked.end());
    std::vector<char> kept (60, 0);
    for (int r = 0; r < 7; ++r)
      kept[ranked[r].second] = 1;
    for (int j = 0; j < 60; ++j) {
      if (kept[j])
        EXPECT_EQ (cost (i, j), full (i, j)) << i << ", " << j;
      else
        EXPECT_EQ (cost (i, j), std::numeric_limits<double>::infinity())
            << i << ", " << j;
    }
  }
  // A cut inside the four-way tie of source 0 keeps the lowest indices: 3 and 10.
  ScoreMatrixSettings two;
  two.prefilter_top_k = 2;
  ASSERT_TRUE (computeCostMatrix (sources, targets, two, cost));
  for (int j = 0; j < 60; ++j)
    EXPECT_EQ (std::isfinite (cost (0, j)), j == 3 || j == 10) << j;
  // A target with five observation rows among four-row keypoints: an error naming both
  // counts, and every cost +inf.
  const CircularGaussianHMM five = randomModel (6, 5, 999);
  const MultiSequence five_rings = five.sample (3, 40, 998);
  targets.push_back (makeScoredKeypoint (five, five_rings, true));
  std::string error;
  EXPECT_FALSE (computeCostMatrix (sources, targets, exact, cost, &error));
  EXPECT_NE (error.find ("4 and with 5 observation rows"), std::string::npos) << error;
  EXPECT_EQ (cost.rows(), 6);
  EXPECT_EQ (cost.cols(), 61);
  EXPECT_EQ (cost.minCoeff(), std::numeric_limits<double>::infinity());
}
