#include <pcl_mchmm/mesh/primitives.h> // SplitMix64
#include <pcl_mchmm/registration/rigid_ransac.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pcl_mchmm {
namespace registration {

namespace {

/// Kabsch on the points P[idx[k]], Q[idx[k]] (k < n). See estimateRigidKabsch. With
/// normals NP, NQ (same indexing) and a weight w > 0, each finite normal pair also adds
/// w * NP NQ^T to the cross-covariance: it pulls the rotation like a point pair at
/// distance sqrt(w) from the centroid.
bool
kabschIndexed (const std::vector<Eigen::Vector3d>& P,
               const std::vector<Eigen::Vector3d>& Q,
               const int* idx,
               int n,
               Eigen::Matrix3d& R,
               Eigen::Vector3d& t,
               const std::vector<Eigen::Vector3d>* NP = nullptr,
               const std::vector<Eigen::Vector3d>* NQ = nullptr,
               double normal_weight = 0.0)
{
  R.setIdentity();
  t.setZero();
  if (n < 3)
    return false;
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), qc = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    pc += P[idx[k]];
    qc += Q[idx[k]];
  }
  pc /= n;
  qc /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int k = 0; k < n; ++k)
    H.noalias() += (P[idx[k]] - pc) * (Q[idx[k]] - qc).transpose();
  if (NP != nullptr && normal_weight > 0.0)
    for (int k = 0; k < n; ++k)
      if ((*NP)[idx[k]].allFinite() && (*NQ)[idx[k]].allFinite())
        H.noalias() += normal_weight * (*NP)[idx[k]] * (*NQ)[idx[k]].transpose();
  if (!H.allFinite())
    return false;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd (
      H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  // Rank <= 1 (collinear or coincident points): the rotation about the line is free.
  // Rank 2 (planar) is fine: with the sign fix below the optimal proper rotation is
  // unique.
  if (!(s (0) > 0.0) || !(s (1) > 1e-10 * s (0)))
    return false;
  const Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D (2, 2) = (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0; // never a reflection
  R = V * D * U.transpose();
  t = qc - R * pc;
  return R.allFinite() && t.allFinite();
}

double
triangleArea (const Eigen::Vector3d& a,
              const Eigen::Vector3d& b,
              const Eigen::Vector3d& c)
{
  return 0.5 * (b - a).cross (c - a).norm();
}

/// Orthonormal frame [e1 e2 e3] of a non-degenerate triangle: e1 along ab, e3 its
/// normal.
Eigen::Matrix3d
triangleFrame (const Eigen::Vector3d& a,
               const Eigen::Vector3d& b,
               const Eigen::Vector3d& c)
{
  Eigen::Matrix3d F;
  const Eigen::Vector3d e1 = (b - a).normalized();
  const Eigen::Vector3d e3 = e1.cross (c - a).normalized();
  F.col (0) = e1;
  F.col (1) = e3.cross (e1);
  F.col (2) = e3;
  return F;
}

/// log P[Binomial(n, p) >= k].
double
logBinomialTail (int n, int k, double p)
{
  if (k <= 0)
    return 0.0;
  if (k > n || p <= 0.0)
    return -std::numeric_limits<double>::infinity();
  if (p >= 1.0)
    return 0.0;
  const double lp = std::log (p), lq = std::log1p (-p);
  const double lgn = std::lgamma (n + 1.0);
  std::vector<double> terms;
  terms.reserve (n - k + 1);
  double top = -std::numeric_limits<double>::infinity();
  for (int x = k; x <= n; ++x) {
    const double term =
        lgn - std::lgamma (x + 1.0) - std::lgamma (n - x + 1.0) + x * lp + (n - x) * lq;
    terms.push_back (term);
    top = std::max (top, term);
  }
  double sum = 0.0;
  for (const double term : terms)
    sum += std::exp (term - top);
  return std::min (0.0, top + std::log (sum));
}

struct Hypothesis {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int count = -1;
  double residual = std::numeric_limits<double>::infinity();

  bool
  betterThan (const Hypothesis& other) const
  {
    return count > other.count || (count == other.count && residual < other.residual);
  }
};

/// The pairs' points, gathered once, and the inlier test.
class PairSet {
public:
  /// Empty normal vectors: no normals. Normals never make a pair invalid: they only
  /// enter the final fit (see fit()).
  PairSet (const std::vector<Eigen::Vector3d>& source,
           const std::vector<Eigen::Vector3d>& target,
           const std::vector<Eigen::Vector3d>& source_normals,
           const std::vector<Eigen::Vector3d>& target_normals,
           const std::vector<std::pair<int, int>>& pairs,
           double tau)
  : tau_ (tau)
  {
    const bool normals = !source_normals.empty();
    p_.reserve (pairs.size());
    q_.reserve (pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      p_.push_back (source[pairs[k].first]);
      q_.push_back (target[pairs[k].second]);
      if (normals) {
        np_.push_back (source_normals[pairs[k].first]);
        nq_.push_back (target_normals[pairs[k].second]);
      }
      if (p_.back().allFinite() && q_.back().allFinite())
        valid_.push_back (static_cast<int> (k));
    }
  }

  /// Valid pair indices in PROSAC order.
  const std::vector<int>&
  valid () const
  {
    return valid_;
  }
  const std::vector<Eigen::Vector3d>&
  p () const
  {
    return p_;
  }
  const std::vector<Eigen::Vector3d>&
  q () const
  {
    return q_;
  }

  /// True when the pairs carry normals.
  bool
  hasNormals () const
  {
    return !np_.empty();
  }

  /// Least-squares pose of the pairs `idx`; with normals and normal_weight > 0 they
  /// join the fit (see kabschIndexed).
  bool
  fit (const std::vector<int>& idx, double normal_weight, Hypothesis& h) const
  {
    const bool normals = !np_.empty() && normal_weight > 0.0;
    return kabschIndexed (p_,
                          q_,
                          idx.data(),
                          static_cast<int> (idx.size()),
                          h.R,
                          h.t,
                          normals ? &np_ : nullptr,
                          normals ? &nq_ : nullptr,
                          normal_weight);
  }

  /// Sum of the residuals of (R, t) over `idx`.
  double
  residualSum (const Hypothesis& h, const std::vector<int>& idx) const
  {
    double sum = 0.0;
    for (const int k : idx)
      sum += (h.R * p_[k] + h.t - q_[k]).norm();
    return sum;
  }

  /// Counts the inliers of (R, t), sums their residuals, optionally lists them
  /// (ascending).
  void
  score (Hypothesis& h, std::vector<int>* inliers = nullptr) const
  {
    h.count = 0;
    h.residual = 0.0;
    if (inliers != nullptr)
      inliers->clear();
    for (const int k : valid_) {
      const double r = (h.R * p_[k] + h.t - q_[k]).norm();
      if (r < tau_) {
        ++h.count;
        h.residual += r;
        if (inliers != nullptr)
          inliers->push_back (k);
      }
    }
    if (inliers != nullptr)
      std::sort (inliers->begin(), inliers->end());
  }

  /// Edge-length agreement of two pairs.
  bool
  edgeCompatible (int a, int b) const
  {
    return std::abs ((p_[a] - p_[b]).norm() - (q_[a] - q_[b]).norm()) < 2.0 * tau_;
  }

  bool
  areaOk (int a, int b, int c) const
  {
    const double min_area = tau_ * tau_;
    return triangleArea (p_[a], p_[b], p_[c]) > min_area &&
           triangleArea (q_[a], q_[b], q_[c]) > min_area;
  }

  /// Solves and scores a sample that passed the pre-checks.
  bool
  solve (int a, int b, int c, Hypothesis& h) const
  {
    const int idx[3] = {a, b, c};
    if (!kabschIndexed (p_, q_, idx, 3, h.R, h.t))
      return false;
    score (h);
    return true;
  }

private:
  double tau_;
  std::vector<Eigen::Vector3d> p_, q_, np_, nq_;
  std::vector<int> valid_;
};

/** Empirical chance-inlier probability. The target sides of the pairs are randomly
 * permuted (destroying every correspondence but keeping both point sets, tau and the
 * pair count), random non-degenerate triplets of the permuted pairs are solved, and the
 * fraction of the other pairs that fall within tau is counted. Returns (hits + 1) /
 * (trials + 1), so that it is never 0 and is 1 without any usable sample. */
double
chanceInlierProbability (const PairSet& set,
                         double tau,
                         const RigidRANSACSettings& settings)
{
  const std::vector<int>& order = set.valid();
  const int m = static_cast<int> (order.size());
  const std::vector<Eigen::Vector3d>& P = set.p();
  const std::vector<Eigen::Vector3d>& Qin = set.q();
  double hits = 0.0, trials = 0.0;
  std::vector<Eigen::Vector3d> p (m), q (m);
  for (int k = 0; k < m; ++k)
    p[k] = P[order[k]];
  const double min_area = tau * tau;
  for (int r = 0; r < settings.null_shuffles; ++r) {
    mesh::SplitMix64 rng (settings.seed ^
                          (0x5bd1e9955bd1e995ULL * static_cast<std::uint64_t> (r + 1)));
    auto draw = [&rng] (int range) {
      return std::min (range - 1, static_cast<int> (rng.uniform() * range));
    };
    std::vector<int> perm (m);
    for (int k = 0; k < m; ++k)
      perm[k] = k;
    for (int k = m - 1; k > 0; --k)
      std::swap (perm[k], perm[draw (k + 1)]);
    for (int k = 0; k < m; ++k)
      q[k] = Qin[order[perm[k]]];
    int solved = 0;
    for (int attempt = 0;
         attempt < 4 * settings.null_samples && solved < settings.null_samples;
         ++attempt) {
      int idx[3];
      idx[0] = draw (m);
      do
        idx[1] = draw (m);
      while (idx[1] == idx[0]);
      do
        idx[2] = draw (m);
      while (idx[2] == idx[0] || idx[2] == idx[1]);
      if (!(triangleArea (p[idx[0]], p[idx[1]], p[idx[2]]) > min_area) ||
          !(triangleArea (q[idx[0]], q[idx[1]], q[idx[2]]) > min_area))
        continue;
      // Pose of the triplet by aligning the triangles' frames (edge ab, normal,
      // centroid): a proper rotation in ~30 flops, equal to Kabsch for congruent
      // triangles. The exact least-squares fit is not needed here: only the spread of
      // plausible 3-pair poses matters, and the SVD would cost ~10x.
      const Eigen::Matrix3d Fp = triangleFrame (p[idx[0]], p[idx[1]], p[idx[2]]);
      const Eigen::Matrix3d Fq = triangleFrame (q[idx[0]], q[idx[1]], q[idx[2]]);
      const Eigen::Matrix3d R = Fq * Fp.transpose();
      const Eigen::Vector3d t = (q[idx[0]] + q[idx[1]] + q[idx[2]]) / 3.0 -
                                R * ((p[idx[0]] + p[idx[1]] + p[idx[2]]) / 3.0);
      ++solved;
      for (int k = 0; k < m; ++k) {
        if (k == idx[0] || k == idx[1] || k == idx[2])
          continue;
        trials += 1.0;
        if ((R * p[k] + t - q[k]).norm() < tau)
          hits += 1.0;
      }
    }
  }
  return (hits + 1.0) / (trials + 1.0);
}

bool
fail (RigidRANSACResult& result, const std::string& message)
{
  result.converged = false;
  result.transformation.setIdentity();
  result.inliers.clear();
  result.residual_sum = 0.0;
  result.message = message;
  return false;
}

std::string
validateSettings (const RigidRANSACSettings& s)
{
  if (!(s.inlier_threshold > 0.0) || !std::isfinite (s.inlier_threshold))
    return "inlier_threshold must be finite and > 0";
  if (s.exhaustive_limit < 0)
    return "exhaustive_limit must be >= 0";
  if (s.max_iterations < 1)
    return "max_iterations must be >= 1";
  if (!(s.confidence > 0.0 && s.confidence < 1.0))
    return "confidence must be in (0, 1)";
  if (!(s.min_inlier_ratio >= 0.0 && s.min_inlier_ratio <= 1.0))
    return "min_inlier_ratio must be in [0, 1]";
  if (s.refine_iterations < 0)
    return "refine_iterations must be >= 0";
  if (!(s.max_false_alarms > 0.0))
    return "max_false_alarms must be > 0 (+inf disables the test)";
  if (s.null_shuffles < 0 || s.null_samples < 0)
    return "null_shuffles and null_samples must be >= 0";
  if (!(s.normal_lever >= 0.0) || !std::isfinite (s.normal_lever))
    return "normal_lever must be finite and >= 0";
  return "";
}

} // namespace

bool
estimateRigidKabsch (const Eigen::Matrix3Xd& src,
                     const Eigen::Matrix3Xd& tgt,
                     Eigen::Matrix3d& rotation,
                     Eigen::Vector3d& translation,
                     const Eigen::Matrix3Xd& src_normals,
                     const Eigen::Matrix3Xd& tgt_normals,
                     double normal_lever)
{
  rotation.setIdentity();
  translation.setZero();
  const bool normals = src_normals.cols() > 0 || tgt_normals.cols() > 0;
  if (src.cols() != tgt.cols() || src.cols() < 3 || !src.allFinite() ||
      !tgt.allFinite())
    return false;
  if (normals && (src_normals.cols() != src.cols() || tgt_normals.cols() != src.cols()))
    return false;
  const int n = static_cast<int> (src.cols());
  std::vector<Eigen::Vector3d> P (n), Q (n), NP, NQ;
  std::vector<int> idx (n);
  for (int k = 0; k < n; ++k) {
    P[k] = src.col (k);
    Q[k] = tgt.col (k);
    if (normals) {
      NP.push_back (src_normals.col (k));
      NQ.push_back (tgt_normals.col (k));
    }
    idx[k] = k;
  }
  return kabschIndexed (P,
                        Q,
                        idx.data(),
                        n,
                        rotation,
                        translation,
                        normals ? &NP : nullptr,
                        normals ? &NQ : nullptr,
                        normal_lever * normal_lever);
}

bool
estimateRigidRANSAC (const std::vector<Eigen::Vector3d>& source,
                     const std::vector<Eigen::Vector3d>& target,
                     const std::vector<std::pair<int, int>>& pairs,
                     const RigidRANSACSettings& settings,
                     RigidRANSACResult& result,
                     const std::vector<Eigen::Vector3d>& source_normals,
                     const std::vector<Eigen::Vector3d>& target_normals)
{
  result = RigidRANSACResult();
  const std::string bad = validateSettings (settings);
  if (!bad.empty())
    return fail (result, "invalid settings: " + bad);
  if (source_normals.empty() != target_normals.empty())
    return fail (result, "normals must be given for both sides or for neither");
  if (!source_normals.empty() && (source_normals.size() != source.size() ||
                                  target_normals.size() != target.size())) {
    std::ostringstream msg;
    msg << "one normal per point is required (source " << source.size() << " points, "
        << source_normals.size() << " normals; target " << target.size() << " points, "
        << target_normals.size() << " normals)";
    return fail (result, msg.str());
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& pr = pairs[k];
    if (pr.first < 0 || pr.first >= static_cast<int> (source.size()) || pr.second < 0 ||
        pr.second >= static_cast<int> (target.size())) {
      std::ostringstream msg;
      msg << "pair " << k << " (" << pr.first << ", " << pr.second
          << ") is out of range (source " << source.size() << " points, target "
          << target.size() << " points)";
      return fail (result, msg.str());
    }
  }
  const double tau = settings.inlier_threshold;
  const PairSet set (source, target, source_normals, target_normals, pairs, tau);
  const std::vector<int>& order = set.valid();
  const int m = static_cast<int> (order.size());
  if (m < 3) {
    std::ostringstream msg;
    msg << "at least 3 correspondences with finite points are needed, got " << m;
    return fail (result, msg.str());
  }

  Hypothesis best;
  result.exhaustive = m <= settings.exhaustive_limit;
  if (result.exhaustive) {
    // Every triplet, lexicographically in PROSAC order; the pairwise edge test is
    // tabulated once.
    std::vector<char> compatible (static_cast<std::size_t> (m) * m, 0);
    for (int a = 0; a < m; ++a)
      for (int b = a + 1; b < m; ++b)
        compatible[static_cast<std::size_t> (a) * m + b] =
            set.edgeCompatible (order[a], order[b]);
    for (int a = 0; a < m; ++a) {
      const char* ca = &compatible[static_cast<std::size_t> (a) * m];
      for (int b = a + 1; b < m; ++b) {
        if (!ca[b])
          continue;
        const char* cb = &compatible[static_cast<std::size_t> (b) * m];
        for (int c = b + 1; c < m; ++c) {
          ++result.samples;
          if (!ca[c] || !cb[c] || !set.areaOk (order[a], order[b], order[c]))
            continue;
          Hypothesis h;
          if (!set.solve (order[a], order[b], order[c], h))
            continue;
          ++result.hypotheses;
          if (h.betterThan (best))
            best = h;
        }
      }
      // Samples skipped wholesale by an incompatible first edge are still counted as
      // enumerated.
      for (int b = a + 1; b < m; ++b)
        if (!ca[b])
          result.samples += m - 1 - b;
    }
  }
  else {
    // PROSAC (Chum & Matas, CVPR 2005): the sampling pool grows from the best 3 pairs
    // to all m, following T_n = T_N * C(n, 3) / C(m, 3); each draw takes the newest
    // pair of the pool plus 2 from the rest, until the pool is complete (then plain
    // uniform sampling). Stopping: the usual adaptive RANSAC count for the best inlier
    // ratio, capped by max_iterations.
    mesh::SplitMix64 rng (settings.seed);
    auto draw = [&rng] (int range) {
      return std::min (range - 1, static_cast<int> (rng.uniform() * range));
    };
    const double T_N = settings.max_iterations;
    int pool = 3;
    double T_n = T_N;
    for (int i = 0; i < 3; ++i)
      T_n *= static_cast<double> (pool - i) / static_cast<double> (m - i);
    double T_prime = 1.0;
    long long limit = settings.max_iterations;
    for (long long it = 1; it <= limit; ++it) {
      while (static_cast<double> (it) > T_prime && pool < m) {
        const double T_next = T_n * (pool + 1) / (pool + 1 - 3);
        T_prime += std::ceil (T_next - T_n);
        T_n = T_next;
        ++pool;
      }
      int s[3];
      if (T_prime < static_cast<double> (it)) { // pool == m: uniform
        s[0] = draw (m);
        do
          s[1] = draw (m);
        while (s[1] == s[0]);
        do
          s[2] = draw (m);
        while (s[2] == s[0] || s[2] == s[1]);
      }
      else {
        s[0] = pool - 1;
        s[1] = draw (pool - 1);
        do
          s[2] = draw (pool - 1);
        while (s[2] == s[1]);
      }
      ++result.samples;
      const int a = order[s[0]], b = order[s[1]], c = order[s[2]];
      if (!set.edgeCompatible (a, b) || !set.edgeCompatible (a, c) ||
          !set.edgeCompatible (b, c) || !set.areaOk (a, b, c))
        continue;
      Hypothesis h;
      if (!set.solve (a, b, c, h))
        continue;
      ++result.hypotheses;
      if (h.betterThan (best)) {
        best = h;
        const double w = static_cast<double> (best.count) / m;
        const double w3 = w * w * w;
        long long needed = settings.max_iterations;
        if (w3 >= 1.0)
          needed = it;
        else if (w3 > 0.0) {
          const double n_adapt =
              std::ceil (std::log (1.0 - settings.confidence) / std::log1p (-w3));
          if (n_adapt < static_cast<double> (settings.max_iterations))
            needed = static_cast<long long> (n_adapt);
        }
        limit = std::min<long long> (settings.max_iterations, std::max (needed, it));
      }
    }
  }

  if (result.hypotheses == 0)
    return fail (result,
                 "no triplet passed the edge-length / area pre-checks (no rigidly "
                 "consistent sample)");

  // Least-squares refinement on the inlier set until it is stable. When a refit would
  // lose inliers, the set is kept and the pose is its least-squares fit: the pose
  // handed out is always fitted to all its inliers, never the bare triplet's (on the
  // bunny scans that had left 8 of the 20 overlapping pairs 0.04-1.05 deg worse).
  std::vector<int> inliers;
  set.score (best, &inliers);
  for (int it = 0; it < settings.refine_iterations && inliers.size() >= 3; ++it) {
    Hypothesis refit;
    if (!set.fit (inliers, 0.0, refit))
      break;
    std::vector<int> refit_inliers;
    set.score (refit, &refit_inliers);
    if (refit.count < best.count) {
      best.R = refit.R;
      best.t = refit.t;
      best.residual = set.residualSum (best, inliers);
      break;
    }
    const bool stable = refit_inliers == inliers;
    best = refit;
    inliers.swap (refit_inliers);
    if (stable)
      break;
  }
  // The normals only polish the pose of the final set. Inside the loop they changed
  // which pairs became inliers, and a chance consensus grown that way passes the
  // chance test (which models 3-pair poses): SHOT's no-overlap bunny pair bun000-bun180
  // was accepted 163 deg off.
  Hypothesis polished;
  if (settings.refine_iterations > 0 && settings.normal_lever > 0.0 &&
      set.hasNormals() &&
      set.fit (inliers, settings.normal_lever * settings.normal_lever, polished)) {
    best.R = polished.R;
    best.t = polished.t;
    best.residual = set.residualSum (best, inliers);
  }
  result.best_inlier_count = best.count;

  // Chance level: p0 = probability that a pair is an inlier by chance, measured on this
  // very geometry with the correspondences destroyed (see
  // RigidRANSACSettings::null_shuffles). (Skipped when the test is disabled.)
  double p0 = std::numeric_limits<double>::quiet_NaN();
  if (std::isfinite (settings.max_false_alarms)) {
    p0 = chanceInlierProbability (set, tau, settings);
    result.false_alarms = std::exp (std::log (static_cast<double> (result.hypotheses)) +
                                    logBinomialTail (m - 3, best.count - 3, p0));
  }
  result.chance_inlier_probability = p0;

  std::ostringstream why;
  const int min_inliers = std::max (3, settings.min_inliers);
  if (best.count < min_inliers)
    why << "best consensus has " << best.count << " inliers of " << m << " (need "
        << min_inliers << ")";
  else if (best.count < settings.min_inlier_ratio * m)
    why << "best consensus has " << best.count << " inliers of " << m
        << ", below min_inlier_ratio " << settings.min_inlier_ratio;
  else if (std::isfinite (settings.max_false_alarms) &&
           !(result.false_alarms < settings.max_false_alarms))
    why << "best consensus (" << best.count << " inliers of " << m
        << ") is explainable by chance: NFA " << result.false_alarms
        << " >= max_false_alarms " << settings.max_false_alarms
        << " (chance inlier probability " << p0 << ", " << result.hypotheses
        << " hypotheses)";
  if (!why.str().empty())
    return fail (result, why.str());

  result.converged = true;
  result.transformation.setIdentity();
  result.transformation.topLeftCorner<3, 3>() = best.R;
  result.transformation.topRightCorner<3, 1>() = best.t;
  result.inliers = inliers;
  result.residual_sum = best.residual;
  return true;
}

} // namespace registration
} // namespace pcl_mchmm
