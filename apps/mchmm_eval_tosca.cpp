// mchmm_eval_tosca: the paper's TOSCA matching protocol (§4.1) for MC-HMM and the
// baselines (method.md §8): geodesic spin images, the exponential map descriptor, and
// PCL's SHOT, FPFH, spin images and RoPS, all on the same keypoints, with the same
// support radius and the same ranking code.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/features/exponential_map_descriptor.h>
#include <pcl_mchmm/features/geodesic_spin_image.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/features/pcl_descriptors.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <pcl/console/print.h>

#include "app_common.h"
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <regex>
#include <sstream>

using namespace pcl_mchmm;
using nlohmann::json;

namespace {

const std::vector<std::string> kAllDescriptors = {
    "mchmm", "gsi", "emd", "shot", "fpfh", "spin", "rops"};

std::vector<std::string>
splitList (const std::string& text)
{
  std::vector<std::string> out;
  std::stringstream ss (text);
  std::string item;
  while (std::getline (ss, item, ','))
    if (!item.empty())
      out.push_back (item);
  return out;
}

/// Pose files of a class, sorted by pose number: "david0.off", "david1.off",
/// "david6.off", ...
std::vector<std::pair<int, std::string>>
poseFiles (const std::string& dir, const std::string& cls)
{
  std::vector<std::pair<int, std::string>> poses;
  const std::regex pattern (cls + "([0-9]+)\\.off");
  if (DIR* d = opendir (dir.c_str())) {
    while (dirent* e = readdir (d)) {
      std::smatch m;
      const std::string name = e->d_name;
      if (std::regex_match (name, m, pattern))
        poses.emplace_back (std::stoi (m[1]), dir + "/" + name);
    }
    closedir (d);
  }
  std::sort (poses.begin(), poses.end());
  return poses;
}

// --- the one code path: describe a mesh at vertices -> opaque descriptors; cost matrix
// ref x test -------

/// A mesh to describe: the support radius is the reference's d_K for every mesh of a
/// class.
struct MeshContext {
  std::string name;
  std::shared_ptr<const mesh::TriangleMesh> mesh;
  double support_radius = 0.0;
  /// MC-HMM describer already prepared on this mesh (the reference: it detected the
  /// keypoints).
  features::MCHMMDescriber::Ptr prepared;
};

/// Support radius of each descriptor in units of d_K (default 1): each one may be run
/// at its own best radius on the same keypoints ("shot:0.5,emd:0.5" or one number for
/// every descriptor but MC-HMM).
struct RadiusScales {
  std::map<std::string, double> scale;

  double
  of (const std::string& descriptor) const
  {
    const auto it = scale.find (descriptor);
    return it == scale.end() ? 1.0 : it->second;
  }
};

/// Parses "F" (every descriptor in `names` but mchmm) or "name:F,name:F".
bool
parseRadiusScales (const std::string& text,
                   const std::vector<std::string>& names,
                   RadiusScales& out,
                   std::string& error)
{
  for (const std::string& item : splitList (text)) {
    const std::size_t colon = item.find (':');
    const std::string name = colon == std::string::npos ? "" : item.substr (0, colon);
    if (!name.empty() && std::find (names.begin(), names.end(), name) == names.end()) {
      error = "unknown descriptor '" + name + "' in --radius-scale";
      return false;
    }
    double f = 0.0;
    try {
      std::size_t used = 0;
      const std::string number =
          colon == std::string::npos ? item : item.substr (colon + 1);
      f = std::stod (number, &used);
      if (used != number.size())
        f = 0.0;
    }
    catch (const std::exception&) {
    }
    if (!(f > 0.0) || !std::isfinite (f)) {
      error = "--radius-scale: '" + item + "' is not NAME:F or F with F > 0";
      return false;
    }
    if (!name.empty())
      out.scale[name] = f;
    else
      for (const std::string& n : names)
        if (n != "mchmm")
          out.scale[n] = f;
  }
  return true;
}

/// The surface the baselines see: `ctx` itself, or (smoothing > 0) a Taubin-smoothed
/// copy of its mesh with MCHMMSettings::smoothing_scale's rule, so that a baseline can
/// be given the same denoised surface as MC-HMM.
MeshContext
baselineSurface (const MeshContext& ctx, double smoothing, int num_rings)
{
  if (!(smoothing > 0.0))
    return ctx;
  auto smoothed = std::make_shared<mesh::TriangleMesh>();
  int done = 0;
  std::string error;
  if (!features::smoothForDescription (*ctx.mesh,
                                       smoothing,
                                       ctx.support_radius,
                                       num_rings,
                                       *smoothed,
                                       &done,
                                       &error)) {
    pcl::console::print_warn ("warning: %s: baselines on the raw mesh (%s)\n",
                              ctx.name.c_str(),
                              error.c_str());
    return ctx;
  }
  std::cerr << "  " << ctx.name << ": baselines on a copy smoothed by " << done
            << " Taubin iterations\n";
  return {ctx.name, smoothed, ctx.support_radius, nullptr};
}

/// What `descriptor` describes: MC-HMM the mesh itself, the others `baseline` (the mesh
/// or its smoothed copy), each at its own radius scale. A describer prepared at d_K is
/// only reused at scale 1 (the keypoints stay the detector's either way).
MeshContext
viewFor (const std::string& descriptor,
         const MeshContext& mesh,
         const MeshContext& baseline,
         const RadiusScales& scales)
{
  const MeshContext& base = descriptor == "mchmm" ? mesh : baseline;
  const double f = scales.of (descriptor);
  return {base.name,
          base.mesh,
          f * base.support_radius,
          f == 1.0 ? base.prepared : features::MCHMMDescriber::Ptr()};
}

/// Opaque descriptors of one mesh; valid[i] = 0 for keypoints the descriptor could not
/// describe.
struct Described {
  virtual ~Described() = default;
  std::vector<char> valid;
};

class DescriptorEngine {
public:
  virtual ~DescriptorEngine() = default;
  /// "mchmm", "gsi", ...
  virtual std::string
  name () const = 0;
  /// Name of the primary ranking (reported as "score").
  virtual std::string
  primary () const = 0;
  /// Every ranking costs() returns (the primary first).
  virtual std::vector<std::string>
  variants () const
  {
    return {primary()};
  }
  virtual std::unique_ptr<Described>
  describe (const MeshContext& mesh, const std::vector<int>& vertices) = 0;
  /// Cost matrices ref x test per variant; lower = better; +inf for an invalid pair.
  virtual std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref, const Described& test) = 0;
  virtual json
  settingsJson () const = 0;
  virtual json
  stagesJson () const
  {
    return json::object();
  }
  virtual bool
  normalized () const
  {
    return false;
  }
};

// MC-HMM
// -------------------------------------------------------------------------------------------------

struct MCHMMDescribed : Described {
  std::vector<hmm::CircularGaussianHMM> models;
  std::vector<hmm::MultiSequence> observations;
  std::vector<float> self_score[2];

  std::vector<hmm::ScoredKeypoint>
  keys (bool normalized) const
  {
    std::vector<hmm::ScoredKeypoint> out (models.size());
    for (std::size_t i = 0; i < models.size(); ++i)
      if (valid[i]) {
        out[i].model = &models[i];
        out[i].observations = &observations[i];
        out[i].self_term = self_score[normalized ? 1 : 0][i];
        out[i].self_term_normalized = normalized;
        out[i].has_self_term = true;
      }
    return out;
  }
};

struct Variant {
  hmm::ScoreType type;
  bool normalized;
};

std::string
variantName (const Variant& v)
{
  return hmm::toString (v.type) + (v.normalized ? "" : "-unnormalized");
}

class MCHMMEngine : public DescriptorEngine {
public:
  MCHMMEngine (const features::MCHMMSettings& settings,
               const hmm::ScoreMatrixSettings& score)
  : settings_ (settings), score_ (score)
  {}
  std::string
  name () const override
  {
    return "mchmm";
  }
  std::string
  primary () const override
  {
    return variantName ({score_.type, score_.normalized});
  }
  std::vector<std::string>
  variants () const override
  {
    std::vector<std::string> out = {primary()};
    for (const auto& v : allVariants())
      if (variantName (v) != primary())
        out.push_back (variantName (v));
    return out;
  }
  bool
  normalized () const override
  {
    return score_.normalized;
  }

  std::unique_ptr<Described>
  describe (const MeshContext& ctx, const std::vector<int>& vertices) override
  {
    auto out = std::make_unique<MCHMMDescribed>();
    features::MCHMMDescriber::Ptr describer = ctx.prepared;
    if (!describer) {
      features::MCHMMSettings s = settings_;
      s.support_radius = ctx.support_radius;
      describer = std::make_shared<features::MCHMMDescriber> (s);
      std::string error;
      if (!describer->setMesh (ctx.mesh, &error)) {
        pcl::console::print_error ("error: %s: %s\n", ctx.name.c_str(), error.c_str());
        return nullptr;
      }
    }
    if (describer->smoothingIterations() > 0)
      std::cerr << "  " << ctx.name << ": described on a copy smoothed by "
                << describer->smoothingIterations() << " Taubin iterations\n";
    const features::DescriberTimings before = describer->timings();
    std::vector<features::KeypointDescription> descriptions;
    describer->describe (vertices, descriptions);
    const std::size_t n = vertices.size();
    out->models.assign (n, hmm::CircularGaussianHMM());
    out->observations.assign (n, hmm::MultiSequence());
    out->valid.assign (n, 0);
    out->self_score[0].assign (n, 0.f);
    out->self_score[1].assign (n, 0.f);
    // Through the shipped signature (float-rounded), as a user of the library gets it;
    // experimental sizes the signature cannot hold (other than N = 6, D = 4) are scored
    // in double precision.
    const bool fits_signature =
        settings_.hmm.num_states == MCHMM_NUM_STATES &&
        static_cast<int> (settings_.observations.rows.size()) == MCHMM_FEATURE_DIM;
    for (std::size_t i = 0; i < n; ++i) {
      if (!descriptions[i].valid)
        continue;
      if (!fits_signature) {
        out->models[i] = descriptions[i].model;
        out->observations[i] = descriptions[i].observations;
        const double count = static_cast<double> (out->observations[i].size()) *
                             out->observations[i].front().cols();
        for (int s = 0; s < 2; ++s)
          out->self_score[s][i] = static_cast<float> (
              out->models[i].logLikelihood (out->observations[i], s == 1) / count);
        out->valid[i] = 1;
        continue;
      }
      MCHMMSignature signature;
      if (!toSignature (descriptions[i].model, descriptions[i].observations, signature))
        continue;
      out->valid[i] = fromSignature (signature, out->models[i], out->observations[i]);
      out->self_score[0][i] = signature.self_score[0];
      out->self_score[1][i] = signature.self_score[1];
    }
    // Curvature and saliency: the describer's preparation for this mesh, here or, for
    // the reference, in main (each describer is prepared once and describes once).
    const auto& t = describer->timings();
    timings_.curvature += t.curvature;
    timings_.saliency += t.saliency;
    timings_.rings += t.rings - before.rings;
    timings_.observations += t.observations - before.observations;
    timings_.hmm += t.hmm - before.hmm;
    return out;
  }

  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const MCHMMDescribed&> (ref_base);
    const auto& test = static_cast<const MCHMMDescribed&> (test_base);
    std::map<std::string, Eigen::MatrixXd> out;
    for (bool normalized : {true, false}) {
      // Mean log-likelihoods per observation, forward L(O_test_j | ref_i) and backward
      // L(O_ref_i | test_j).
      hmm::ScoreMatrixSettings one_sided;
      one_sided.type = hmm::ScoreType::OneSided;
      one_sided.normalized = normalized;
      one_sided.num_threads = settings_.num_threads;
      Eigen::MatrixXd cost, forward, backward;
      hmm::computeCostMatrix (
          ref.keys (normalized), test.keys (normalized), one_sided, cost);
      forward = -cost;
      hmm::computeCostMatrix (
          test.keys (normalized), ref.keys (normalized), one_sided, cost);
      backward = -cost.transpose();
      const int s = normalized ? 1 : 0;
      for (const auto& v : allVariants()) {
        if (v.normalized != normalized)
          continue;
        Eigen::MatrixXd c (forward.rows(), forward.cols());
        for (Eigen::Index i = 0; i < c.rows(); ++i)
          for (Eigen::Index j = 0; j < c.cols(); ++j) {
            const double f = forward (i, j), b = backward (i, j);
            double x;
            if (v.type == hmm::ScoreType::OneSided)
              x = -f;
            else if (v.type == hmm::ScoreType::Smyth)
              x = -0.5 * (f + b);
            else
              x = hmm::JuangRabinerDistance::fromTerms (
                  f, b, ref.self_score[s][i], test.self_score[s][j]);
            c (i, j) = std::isfinite (x) ? x : std::numeric_limits<double>::infinity();
          }
        out[variantName (v)] = c;
      }
    }
    return out;
  }

  json
  settingsJson () const override
  {
    return {{"num_states", settings_.hmm.num_states},
            {"restarts", settings_.hmm.restarts},
            {"rings", settings_.rings.num_rings},
            {"samples_per_ring", settings_.rings.samples_per_ring}};
  }
  json
  stagesJson () const override
  {
    return {{"curvature", timings_.curvature},
            {"saliency", timings_.saliency},
            {"rings", timings_.rings},
            {"observations", timings_.observations},
            {"hmm", timings_.hmm}};
  }
  static std::vector<Variant>
  allVariants ()
  {
    return {{hmm::ScoreType::JuangRabiner, true},
            {hmm::ScoreType::JuangRabiner, false},
            {hmm::ScoreType::Smyth, true},
            {hmm::ScoreType::Smyth, false},
            {hmm::ScoreType::OneSided, true},
            {hmm::ScoreType::OneSided, false}};
  }

private:
  features::MCHMMSettings settings_;
  hmm::ScoreMatrixSettings score_;
  features::DescriberTimings timings_;
};

// Geodesic spin image
// -----------------------------------------------------------------------------------

struct FloatDescribed : Described {
  std::vector<std::vector<float>> data;
  std::vector<int> orientations; ///< EMD only
};

class GSIEngine : public DescriptorEngine {
public:
  GSIEngine (const features::GeodesicSpinImageSettings& settings) : settings_ (settings)
  {}
  std::string
  name () const override
  {
    return "gsi";
  }
  std::string
  primary () const override
  {
    return settings_.use_correlation_only ? "jh-correlation" : "jh-similarity";
  }
  std::unique_ptr<Described>
  describe (const MeshContext& ctx, const std::vector<int>& vertices) override
  {
    features::GeodesicSpinImageSettings s = settings_;
    s.support_radius = ctx.support_radius;
    features::GeodesicSpinImageDescriber describer (s);
    std::string error;
    if (!describer.setMesh (ctx.mesh, &error)) {
      pcl::console::print_error ("error: %s: %s\n", ctx.name.c_str(), error.c_str());
      return nullptr;
    }
    std::vector<features::GeodesicSpinImage> images;
    describer.describe (vertices, images);
    auto out = std::make_unique<FloatDescribed>();
    for (auto& g : images) {
      out->valid.push_back (g.valid);
      out->data.push_back (std::move (g.histogram));
    }
    return out;
  }
  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const FloatDescribed&> (ref_base);
    const auto& test = static_cast<const FloatDescribed&> (test_base);
    Eigen::MatrixXd c (ref.data.size(), test.data.size());
    for (std::size_t i = 0; i < ref.data.size(); ++i)
      for (std::size_t j = 0; j < test.data.size(); ++j) {
        const double sim =
            ref.valid[i] && test.valid[j]
                ? features::spinImageSimilarity (ref.data[i].data(),
                                                 test.data[j].data(),
                                                 GSI_BINS,
                                                 settings_.lambda,
                                                 settings_.use_correlation_only)
                : -std::numeric_limits<double>::infinity();
        c (i, j) = std::isfinite (sim) ? -sim : std::numeric_limits<double>::infinity();
      }
    return {{primary(), c}};
  }
  json
  settingsJson () const override
  {
    return {
        {"rows", GSI_ROWS},
        {"cols", GSI_COLS},
        {"bin_size", "d_K/15"},
        {"alpha", settings_.alpha_from_projection ? "sqrt(d_geo^2-beta^2)" : "d_geo"},
        {"support_angle_deg", settings_.support_angle_deg},
        {"lambda", settings_.lambda}};
  }

private:
  features::GeodesicSpinImageSettings settings_;
};

// Exponential map descriptor
// ----------------------------------------------------------------------------

class EMDEngine : public DescriptorEngine {
public:
  EMDEngine (const features::ExponentialMapSettings& settings) : settings_ (settings) {}
  std::string
  name () const override
  {
    return "emd";
  }
  std::string
  primary () const override
  {
    return "ncc";
  }
  std::unique_ptr<Described>
  describe (const MeshContext& ctx, const std::vector<int>& vertices) override
  {
    features::ExponentialMapSettings s = settings_;
    s.support_radius = ctx.support_radius;
    features::ExponentialMapDescriber describer (s);
    std::string error;
    if (!describer.setMesh (ctx.mesh, &error)) {
      pcl::console::print_error ("error: %s: %s\n", ctx.name.c_str(), error.c_str());
      return nullptr;
    }
    std::vector<features::ExponentialMapDescription> descriptions;
    describer.describe (vertices, descriptions);
    auto out = std::make_unique<FloatDescribed>();
    for (auto& e : descriptions) {
      out->valid.push_back (e.valid);
      out->orientations.push_back (e.orientations);
      out->data.push_back (std::move (e.grid));
    }
    return out;
  }
  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const FloatDescribed&> (ref_base);
    const auto& test = static_cast<const FloatDescribed&> (test_base);
    Eigen::MatrixXd c (ref.data.size(), test.data.size());
#pragma omp parallel for num_threads(std::max(1, settings_.num_threads))               \
    schedule(dynamic, 4)
    for (int i = 0; i < static_cast<int> (ref.data.size()); ++i)
      for (std::size_t j = 0; j < test.data.size(); ++j) {
        const double ncc =
            ref.valid[i] && test.valid[j]
                ? features::exponentialMapSimilarity (ref.data[i].data(),
                                                      ref.orientations[i],
                                                      test.data[j].data(),
                                                      test.orientations[j],
                                                      settings_.min_overlap)
                : -std::numeric_limits<double>::infinity();
        c (i, j) = std::isfinite (ncc) ? -ncc : std::numeric_limits<double>::infinity();
      }
    return {{primary(), c}};
  }
  json
  settingsJson () const override
  {
    return {{"grid", EMD_GRID},
            {"exponential_map", settings_.use_exponential_map},
            {"rescale_to_geodesic", settings_.rescale_to_geodesic},
            {"orientation_bins", settings_.orientation_bins},
            {"second_peak_ratio", settings_.second_peak_ratio},
            {"min_overlap", settings_.min_overlap}};
  }

private:
  features::ExponentialMapSettings settings_;
};

// PCL descriptors
// ---------------------------------------------------------------------------------------

struct MatrixDescribed : Described {
  Eigen::MatrixXf rows;
};

class PCLEngine : public DescriptorEngine {
public:
  PCLEngine (features::PCLDescriptorType type, int threads)
  : type_ (type), threads_ (threads)
  {}
  std::string
  name () const override
  {
    return features::toString (type_);
  }
  std::string
  primary () const override
  {
    return "l2";
  }
  std::unique_ptr<Described>
  describe (const MeshContext& ctx, const std::vector<int>& vertices) override
  {
    auto out = std::make_unique<MatrixDescribed>();
    std::string error;
    if (!features::computePCLDescriptors (type_,
                                          *ctx.mesh,
                                          vertices,
                                          ctx.support_radius,
                                          threads_,
                                          out->rows,
                                          out->valid,
                                          &error)) {
      pcl::console::print_error ("error: %s: %s\n", ctx.name.c_str(), error.c_str());
      return nullptr;
    }
    return out;
  }
  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const MatrixDescribed&> (ref_base);
    const auto& test = static_cast<const MatrixDescribed&> (test_base);
    return {
        {primary(),
         features::euclideanCostMatrix (ref.rows, ref.valid, test.rows, test.valid)}};
  }
  json
  settingsJson () const override
  {
    switch (type_) {
    case features::PCLDescriptorType::SHOT:
      return {
          {"class", "pcl::SHOTEstimationOMP"}, {"size", 352}, {"lrf_radius", "d_K"}};
    case features::PCLDescriptorType::FPFH:
      return {{"class", "pcl::FPFHEstimationOMP"}, {"size", 33}};
    case features::PCLDescriptorType::SpinImage:
      return {{"class", "pcl::SpinImageEstimation"}, {"size", 153}, {"image_width", 8}};
    case features::PCLDescriptorType::RoPS:
      return {{"class", "pcl::ROPSEstimation"},
              {"size", 135},
              {"partition_bins", 5},
              {"rotations", 3}};
    }
    return json::object();
  }

private:
  features::PCLDescriptorType type_;
  int threads_;
};

// --- evaluation (shared by every descriptor)
// ------------------------------------------------------------

/// rank_i = 1 + number of test keypoints not worse than the true one (ties count
/// against it).
std::vector<int>
trueRanks (const Eigen::MatrixXd& cost, const std::vector<char>& ref_valid)
{
  std::vector<int> ranks;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    if (!ref_valid[i])
      continue;
    const double truth = cost (i, i);
    int rank = 1;
    for (Eigen::Index j = 0; j < cost.cols(); ++j)
      if (j != i && !(cost (i, j) > truth))
        ++rank;
    ranks.push_back (rank);
  }
  return ranks;
}

/// Mean of the k smallest finite entries of `values` (0 when none is finite).
double
meanOfSmallest (std::vector<double> values, int k)
{
  values.erase (std::remove_if (values.begin(),
                                values.end(),
                                [] (double v) { return !std::isfinite (v); }),
                values.end());
  if (values.empty())
    return 0.0;
  const std::size_t n = std::min<std::size_t> (k, values.size());
  std::partial_sort (values.begin(), values.begin() + n, values.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    sum += values[i];
  return sum / static_cast<double> (n);
}

/// Cross-domain similarity local scaling (CSLS, Conneau et al. 2018) of a ref x test
/// cost matrix: c'(i, j) = 2 c(i, j) - r_i - s_j, with r_i the mean of the k smallest
/// costs of row i and s_j that of column j (finite entries only). A "hub", a test
/// keypoint close to many references, gets a low s_j and so a higher cost everywhere.
/// The row term does not change a row's ranking; it keeps c' symmetric in its roles.
/// Every descriptor gets the same transform (--csls), since it changes the protocol.
Eigen::MatrixXd
cslsCost (const Eigen::MatrixXd& cost, int k)
{
  const Eigen::Index rows = cost.rows(), cols = cost.cols();
  Eigen::VectorXd r (rows), c (cols);
  std::vector<double> buffer;
  for (Eigen::Index i = 0; i < rows; ++i) {
    buffer.clear();
    for (Eigen::Index j = 0; j < cols; ++j)
      buffer.push_back (cost (i, j));
    r[i] = meanOfSmallest (buffer, k);
  }
  for (Eigen::Index j = 0; j < cols; ++j) {
    buffer.clear();
    for (Eigen::Index i = 0; i < rows; ++i)
      buffer.push_back (cost (i, j));
    c[j] = meanOfSmallest (buffer, k);
  }
  Eigen::MatrixXd out (rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j)
      out (i, j) = 2.0 * cost (i, j) - r[i] - c[j];
  return out;
}

std::vector<double>
precisionCurve (const std::vector<int>& ranks, int length)
{
  std::vector<double> curve (length, 0.0);
  for (int p = 1; p <= length; ++p) {
    int hits = 0;
    for (int r : ranks)
      hits += r <= p;
    curve[p - 1] = ranks.empty() ? 0.0 : static_cast<double> (hits) / ranks.size();
  }
  return curve;
}

/// Mirror twin of each keypoint of the reference mesh: the keypoint j != i nearest
/// to keypoint i's position mirrored in x about the bounding-box centre, accepted
/// only within 0.25 d_K (else -1). A diagnostic of left/right symmetric confusions.
std::vector<int>
mirrorTwins (const mesh::TriangleMesh& mesh,
             const std::vector<int>& keypoints,
             double d_k)
{
  const double centre_x = mesh.boundingBox().center().x();
  std::vector<int> twin (keypoints.size(), -1);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    Eigen::Vector3d mirrored = mesh.vertex (keypoints[i]);
    mirrored.x() = 2.0 * centre_x - mirrored.x();
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < keypoints.size(); ++j) {
      const double d = (mesh.vertex (keypoints[j]) - mirrored).norm();
      if (j != i && d < best) {
        best = d;
        twin[i] = static_cast<int> (j);
      }
    }
    if (!(best <= 0.25 * d_k))
      twin[i] = -1;
  }
  return twin;
}

/// One class (or noise level) for one descriptor: mean precision curve per variant.
struct ClassResult {
  int keypoints = 0, valid_reference = 0, tests = 0;
  double support_radius = 0.0;
  std::map<std::string, std::vector<double>> curves;
  /// Mirror-twin diagnostic (TOSCA mode only; -1 = not computed): keypoints with a
  /// twin, and rank-1 misses of the primary ranking (valid reference keypoints whose
  /// true correspondent is not ranked first), summed over the test poses, and how
  /// many of them rank the twin first.
  int keypoints_with_mirror_twin = -1;
  int rank1_misses = 0, rank1_misses_to_mirror_twin = 0;
  /// Wall time of the cost matrices (all score variants) of this class's test poses.
  double match_seconds = 0.0;
};

json
classJson (const ClassResult& r, const std::string& variant)
{
  const auto& c = r.curves.at (variant);
  auto at = [&] (int p) { return c[std::min<int> (p, c.size()) - 1]; };
  return {{"keypoints", r.keypoints},
          {"valid_reference_keypoints", r.valid_reference},
          {"support_radius", r.support_radius},
          {"p1", at (1)},
          {"p5", at (5)},
          {"p15", at (15)},
          {"match_seconds", r.match_seconds},
          {"curve", c}};
}

/// classJson plus the mirror-twin diagnostic when it was computed.
json
classJsonWithTwins (const ClassResult& r, const std::string& variant)
{
  json c = classJson (r, variant);
  if (r.keypoints_with_mirror_twin >= 0) {
    c["keypoints_with_mirror_twin"] = r.keypoints_with_mirror_twin;
    c["rank1_misses"] = r.rank1_misses;
    c["rank1_misses_to_mirror_twin"] = r.rank1_misses_to_mirror_twin;
  }
  return c;
}

/// Per-descriptor bookkeeping of a run.
struct EngineRun {
  std::unique_ptr<DescriptorEngine> engine;
  std::map<std::string, ClassResult> results; ///< class or "sigma<s>"
  std::vector<std::string> order;
  json noise_levels = json::array();
  double describe_seconds = 0.0, match_seconds = 0.0;
  std::size_t described = 0;
  std::unique_ptr<Described> ref; ///< the current class's reference descriptors
};

std::unique_ptr<DescriptorEngine>
makeEngine (const std::string& name,
            const features::MCHMMSettings& settings,
            const hmm::ScoreMatrixSettings& score,
            double gsi_lambda)
{
  if (name == "mchmm")
    return std::make_unique<MCHMMEngine> (settings, score);
  if (name == "gsi") {
    features::GeodesicSpinImageSettings s;
    s.rings = settings.rings;
    s.lambda = gsi_lambda;
    s.num_threads = settings.num_threads;
    return std::make_unique<GSIEngine> (s);
  }
  if (name == "emd") {
    features::ExponentialMapSettings s;
    s.rings = settings.rings;
    s.num_threads = settings.num_threads;
    return std::make_unique<EMDEngine> (s);
  }
  const std::map<std::string, features::PCLDescriptorType> pcl_types = {
      {"shot", features::PCLDescriptorType::SHOT},
      {"fpfh", features::PCLDescriptorType::FPFH},
      {"spin", features::PCLDescriptorType::SpinImage},
      {"rops", features::PCLDescriptorType::RoPS}};
  const auto it = pcl_types.find (name);
  if (it != pcl_types.end())
    return std::make_unique<PCLEngine> (it->second, settings.num_threads);
  return nullptr;
}

void
accumulate (EngineRun& run,
            const std::string& key,
            const Described& test,
            int tests_in_key,
            int csls_k,
            const std::vector<int>* twins = nullptr)
{
  apps::Stopwatch watch;
  auto costs = run.engine->costs (*run.ref, test);
  if (csls_k > 0)
    for (auto& entry : costs)
      entry.second = cslsCost (entry.second, csls_k);
  const double seconds = watch.seconds();
  run.match_seconds += seconds;
  ClassResult& r = run.results[key];
  r.match_seconds += seconds;
  const int length = std::max (1, r.keypoints);
  for (const auto& [variant, cost] : costs) {
    auto& acc = r.curves[variant];
    acc.resize (length, 0.0);
    const auto curve = precisionCurve (trueRanks (cost, run.ref->valid), length);
    for (int p = 0; p < length; ++p)
      acc[p] += curve[p] / tests_in_key;
  }
  if (twins) {
    // Same miss criterion as P@1 (trueRanks: ties count against the truth); the
    // miss "lands" on the first best-cost test keypoint other than the truth.
    const Eigen::MatrixXd& cost = costs.at (run.engine->primary());
    const auto& valid = run.ref->valid;
    for (Eigen::Index i = 0; i < cost.rows(); ++i) {
      if (!valid[i])
        continue;
      Eigen::Index best = -1;
      for (Eigen::Index j = 0; j < cost.cols(); ++j)
        if (j != i && (best < 0 || cost (i, j) < cost (i, best)))
          best = j;
      if (best < 0 || cost (i, best) > cost (i, i))
        continue; // rank 1
      ++r.rank1_misses;
      if ((*twins)[i] == best)
        ++r.rank1_misses_to_mirror_twin;
    }
  }
  ++r.tests;
}

json
resultJson (const EngineRun& run,
            const features::MCHMMSettings& settings,
            bool noise_mode)
{
  const std::string primary = run.engine->primary();
  json out = {{"descriptor", run.engine->name()},
              {"score", primary},
              {"normalized", run.engine->normalized()}};
  out["settings"] = {
      {"support_ratio", settings.support_ratio},
      {"support_box", mesh::toString (settings.support_box)},
      {"support_radius", settings.support_radius},
      {"observations", geodesic::toString (settings.observations.rows)},
      {"tangent_span", settings.observations.tangent_span},
      {"curvature_radius_factor", settings.curvature.radius_factor},
      {"curvature_radius_ratio", settings.curvature_radius_ratio},
      {"second_curvature_radius_ratio", settings.second_curvature_radius_ratio},
      {"smoothing_scale", settings.smoothing_scale},
      {"max_keypoints", settings.saliency.max_keypoints},
      {"threads", settings.num_threads},
      {"seed", settings.seed},
      {"descriptor", run.engine->settingsJson()}};
  out["classes"] = json::object();
  std::map<std::string, double> mean_sum;
  for (const auto& name : run.order) {
    const json c = classJsonWithTwins (run.results.at (name), primary);
    out["classes"][name] = c;
    for (const char* k : {"p1", "p5", "p15"})
      mean_sum[k] += c[k].get<double>() / run.order.size();
  }
  out["mean"] = {
      {"p1", mean_sum["p1"]}, {"p5", mean_sum["p5"]}, {"p15", mean_sum["p15"]}};
  json ablation = json::object();
  for (const auto& v : run.engine->variants()) {
    double p1 = 0, p5 = 0, p15 = 0;
    for (const auto& name : run.order) {
      const json c = classJson (run.results.at (name), v);
      p1 += c["p1"].get<double>() / run.order.size();
      p5 += c["p5"].get<double>() / run.order.size();
      p15 += c["p15"].get<double>() / run.order.size();
    }
    ablation[v] = {{"p1", p1}, {"p5", p5}, {"p15", p15}};
  }
  out["ablation"] = ablation;
  if (noise_mode)
    out["noise_levels"] = run.noise_levels;
  out["seconds"] = {
      {"describe", run.describe_seconds},
      {"match", run.match_seconds},
      {"total", run.describe_seconds + run.match_seconds},
      {"describe_ms_per_keypoint",
       1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described)},
      {"described_keypoints", run.described},
      {"stages_cpu", run.engine->stagesJson()}};
  return out;
}

std::string
fmt (double x, int digits = 2)
{
  char buf[32];
  std::snprintf (buf, sizeof (buf), "%.*f", digits, x);
  return buf;
}

/// The combined markdown table of a run.
std::string
markdownTable (const std::vector<EngineRun>& runs, bool noise_mode)
{
  std::ostringstream md;
  const auto& order = runs.front().order;
  if (noise_mode)
    md << "| descriptor | score |";
  else
    md << "| descriptor | score |";
  for (const auto& name : order)
    md << " " << name << (noise_mode ? " P@1 / P@15 |" : " P@1 / P@5 / P@15 |");
  md << (noise_mode ? " mean P@1 / P@15 |" : " mean P@1 / P@5 / P@15 |")
     << " describe ms/keypoint |\n|---|---|";
  for (std::size_t k = 0; k <= order.size(); ++k)
    md << "---|";
  md << "---|\n";
  for (const auto& run : runs) {
    const std::string primary = run.engine->primary();
    md << "| " << run.engine->name() << " | " << primary << " |";
    double m1 = 0, m5 = 0, m15 = 0;
    for (const auto& name : order) {
      const json c = classJson (run.results.at (name), primary);
      const double p1 = c["p1"], p5 = c["p5"], p15 = c["p15"];
      m1 += p1 / order.size();
      m5 += p5 / order.size();
      m15 += p15 / order.size();
      md << " " << fmt (p1) << " / " << (noise_mode ? "" : fmt (p5) + " / ")
         << fmt (p15) << " |";
    }
    md << " **" << fmt (m1) << "** / " << (noise_mode ? "" : fmt (m5) + " / ")
       << fmt (m15) << " | "
       << fmt (1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described),
               1)
       << " |\n";
  }
  return md.str();
}

bool
makeDirectory (const std::string& dir)
{
  if (dir.empty())
    return true;
  struct stat st;
  if (stat (dir.c_str(), &st) == 0)
    return S_ISDIR (st.st_mode);
  const auto slash = dir.find_last_of ('/');
  if (slash != std::string::npos && slash > 0 && !makeDirectory (dir.substr (0, slash)))
    return false;
  return mkdir (dir.c_str(), 0755) == 0;
}

apps::Curve
curveOf (const std::string& label, const std::vector<double>& y)
{
  apps::Curve c;
  c.name = label;
  for (std::size_t p = 0; p < y.size(); ++p) {
    c.x.push_back (p + 1);
    c.y.push_back (y[p]);
  }
  return c;
}

} // namespace

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "--out RESULT.json [options]\n       mchmm_eval_tosca --descriptor all --out-dir "
      "DIR [options]",
      "TOSCA point-to-point matching (Castellani et al. 2011, \u00a74.1): keypoints "
      "are the "
      "MC-HMM saliency keypoints\nof each class's pose 0; their correspondents on the "
      "other poses are the same vertex indices. Every\ndescriptor describes the same "
      "keypoints with the same support radius d_K (5% of the reference's\nbounding-box "
      "diagonal, or --support-radius); each reference keypoint ranks all test "
      "keypoints "
      "by the\ndescriptor's cost; precision(P) is the fraction whose true "
      "correspondent "
      "ranks within the first P,\naveraged over the test poses.");
  std::string data_dir = dataPath ("tosca"), out_path, out_dir, plot_path,
              classes_arg = "cat,centaur,david,dog";
  std::string descriptor_arg = "mchmm", noise_arg, noise_class = "david";
  double gsi_lambda = 3.0, baseline_smoothing = 0.0;
  int csls_k = 0;
  std::string radius_scale_arg;
  features::MCHMMSettings settings;
  hmm::ScoreMatrixSettings score;
  cli.add() ("data", apps::bound (data_dir, "DIR"), "TOSCA folder") (
      "descriptor",
      apps::bound (descriptor_arg, "NAME"),
      "mchmm, gsi, emd, shot, fpfh, spin, rops, a comma-separated list, or all") (
      "out,o", apps::optional (out_path, "FILE"), "result JSON (one descriptor)") (
      "out-dir",
      apps::optional (out_dir, "DIR"),
      "several descriptors: DIR/RESULT_<name>.json, DIR/RESULTS.md (table) and one PNG "
      "of all precision curves per class (or per noise level)") (
      "classes", apps::bound (classes_arg, "LIST"), "comma-separated classes") (
      "plot",
      apps::optional (plot_path, "FILE.png"),
      "precision curves, one per class (one descriptor)") (
      "noise",
      apps::optional (noise_arg, "LIST"),
      "noise experiment instead: david0 against seeded noisy copies, sigma in TOSCA "
      "units (e.g. 0.25,0.5,0.75,1.0)") (
      "noise-class", apps::bound (noise_class, "C"), "class of the noise experiment") (
      "gsi-lambda",
      apps::bound (gsi_lambda, "L"),
      "GSI: lambda of C = atanh(R)^2 - lambda/(N-3)") (
      "baseline-smoothing",
      apps::bound (baseline_smoothing, "S"),
      "every descriptor but MC-HMM describes a Taubin-smoothed copy of each mesh, "
      "smoothing length S ring spacings (the rule of --smoothing-scale; 0 = none)") (
      "radius-scale",
      apps::optional (radius_scale_arg, "LIST"),
      "support radius per descriptor in units of d_K, \"shot:0.5,emd:0.5\", or one "
      "number for every descriptor but MC-HMM (default: all at d_K; the keypoints "
      "stay)") (
      "csls",
      apps::bound (csls_k, "K"),
      "rank every descriptor's costs after CSLS hubness reduction, 2 c(i,j) - "
      "mean of row i's K smallest - mean of column j's K smallest (0 = off)");
  // The paper's protocol: d_K = 5% of the reference pose's axis-aligned bounding-box
  // diagonal, and the detector's scale from the same box; rounding ties resolved as
  // when the README's figures were measured.
  apps::addDescriptorOptions (cli, settings, [] (features::MCHMMSettings& s) {
    s.support_box = mesh::BoundingBoxType::AxisAligned;
    s.saliency.diagonal_box = mesh::BoundingBoxType::AxisAligned;
    s.saliency.break_rounding_ties = false;
  });
  apps::addScoreOptions (cli, score);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  score.num_threads = settings.num_threads;
  if (!(baseline_smoothing >= 0.0) || !std::isfinite (baseline_smoothing)) {
    pcl::console::print_error ("error: --baseline-smoothing must be >= 0\n");
    return 2;
  }
  if (csls_k < 0) {
    pcl::console::print_error ("error: --csls must be >= 0\n");
    return 2;
  }

  const std::vector<std::string> names =
      descriptor_arg == "all" ? kAllDescriptors : splitList (descriptor_arg);
  if (names.empty()) {
    pcl::console::print_error ("error: --descriptor needs a name (see --help)\n");
    return 2;
  }
  for (const auto& n : names)
    if (std::find (kAllDescriptors.begin(), kAllDescriptors.end(), n) ==
        kAllDescriptors.end()) {
      pcl::console::print_error ("error: unknown --descriptor %s (mchmm, gsi, emd, "
                                 "shot, fpfh, spin, rops, all)\n",
                                 n.c_str());
      return 2;
    }
  RadiusScales radius_scales;
  {
    std::string error;
    if (!radius_scale_arg.empty() &&
        !parseRadiusScales (radius_scale_arg, kAllDescriptors, radius_scales, error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 2;
    }
  }
  if (names.size() > 1 && out_dir.empty()) {
    pcl::console::print_error (
        "error: several descriptors need --out-dir DIR (see --help)\n");
    return 2;
  }
  if (names.size() == 1 && out_path.empty() && out_dir.empty()) {
    pcl::console::print_error (
        "error: --out RESULT.json (or --out-dir DIR) is required (see --help)\n");
    return 2;
  }
  if (!out_dir.empty() && !makeDirectory (out_dir)) {
    pcl::console::print_error ("error: cannot create %s\n", out_dir.c_str());
    return 1;
  }
  if (!apps::prepareOutputPath (out_path) || !apps::prepareOutputPath (plot_path))
    return 1;

  std::vector<EngineRun> runs;
  for (const auto& n : names) {
    runs.emplace_back();
    runs.back().engine = makeEngine (n, settings, score, gsi_lambda);
  }

  const bool noise_mode = !noise_arg.empty();
  const std::vector<std::string> classes =
      noise_mode ? std::vector<std::string>{noise_class} : splitList (classes_arg);
  apps::Stopwatch total;
  for (const auto& cls : classes) {
    const auto poses = poseFiles (data_dir, cls);
    if (poses.empty() || (!noise_mode && poses.size() < 2)) {
      pcl::console::print_error ("error: no %s poses (%s0.off, ...) in %s\n",
                                 cls.c_str(),
                                 cls.c_str(),
                                 data_dir.c_str());
      return 1;
    }
    auto ref_mesh = std::make_shared<mesh::TriangleMesh>();
    if (!apps::loadMesh (poses[0].second, *ref_mesh, false))
      return 1;
    // One d_K per class, the reference's (method.md §0), for every pose and every
    // descriptor.
    const double d_k =
        settings.support_radius > 0.0
            ? settings.support_radius
            : settings.support_ratio *
                  mesh::boundingBoxDiagonal (*ref_mesh, settings.support_box);
    std::cerr << "[" << cls << "] reference " << poses[0].second << ": "
              << ref_mesh->numVertices() << " vertices, d_K = " << d_k << "\n";

    // Keypoints: the MC-HMM saliency keypoints of the reference (the same for every
    // descriptor). The describer that found them is reused by MC-HMM, so its
    // curvature/saliency time counts as MC-HMM's.
    apps::Stopwatch detect_watch;
    features::MCHMMSettings ref_settings = settings;
    ref_settings.support_radius = d_k;
    auto detector = std::make_shared<features::MCHMMDescriber> (ref_settings);
    std::string error;
    if (!detector->setMesh (ref_mesh, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    const double detect_seconds = detect_watch.seconds();
    const std::vector<int> keypoints = detector->saliency().keypoints;
    std::cerr << "  " << keypoints.size() << " keypoints (" << detect_seconds
              << " s)\n";

    const std::vector<int> twins =
        noise_mode ? std::vector<int>{} : mirrorTwins (*ref_mesh, keypoints, d_k);

    const MeshContext ref_ctx{poses[0].second, ref_mesh, d_k, detector};
    const MeshContext ref_baseline =
        baselineSurface (ref_ctx, baseline_smoothing, settings.rings.num_rings);
    for (auto& run : runs) {
      apps::Stopwatch w;
      run.ref = run.engine->describe (
          viewFor (run.engine->name(), ref_ctx, ref_baseline, radius_scales),
          keypoints);
      if (!run.ref)
        return 1;
      const double s =
          w.seconds() + (run.engine->name() == "mchmm" ? detect_seconds : 0.0);
      run.describe_seconds += s;
      run.described += keypoints.size();
      std::cerr << "  " << run.engine->name() << ": "
                << std::count (run.ref->valid.begin(), run.ref->valid.end(), 1)
                << " valid (" << s << " s)\n";
    }

    std::vector<std::pair<std::string, std::string>> tests; // (key, file or sigma)
    if (noise_mode)
      for (const auto& s : splitList (noise_arg))
        tests.emplace_back ("sigma" + s, s);
    else
      for (std::size_t p = 1; p < poses.size(); ++p)
        tests.emplace_back (cls, poses[p].second);
    for (auto& run : runs) {
      for (const auto& [key, what] : tests) {
        if (run.results.count (key))
          continue;
        ClassResult& r = run.results[key];
        r.keypoints = static_cast<int> (keypoints.size());
        r.valid_reference = static_cast<int> (
            std::count (run.ref->valid.begin(), run.ref->valid.end(), 1));
        r.support_radius = d_k;
        if (!noise_mode)
          r.keypoints_with_mirror_twin = static_cast<int> (std::count_if (
              twins.begin(), twins.end(), [] (int j) { return j >= 0; }));
        run.order.push_back (key);
      }
    }
    for (std::size_t t = 0; t < tests.size(); ++t) {
      const auto& [key, what] = tests[t];
      std::shared_ptr<mesh::TriangleMesh> m;
      if (noise_mode)
        m = std::make_shared<mesh::TriangleMesh> (
            mesh::addVertexNoise (*ref_mesh, std::stod (what), 1000 + t));
      else {
        m = std::make_shared<mesh::TriangleMesh>();
        if (!apps::loadMesh (what, *m, false))
          return 1;
        if (m->numVertices() != ref_mesh->numVertices()) {
          pcl::console::print_error (
              "error: %s has %d vertices, the reference %d: TOSCA poses must share "
              "vertex indexing\n",
              what.c_str(),
              m->numVertices(),
              ref_mesh->numVertices());
          return 1;
        }
      }
      const MeshContext ctx{noise_mode ? key : what, m, d_k, nullptr};
      const MeshContext baseline =
          baselineSurface (ctx, baseline_smoothing, settings.rings.num_rings);
      for (auto& run : runs) {
        apps::Stopwatch w;
        const auto test = run.engine->describe (
            viewFor (run.engine->name(), ctx, baseline, radius_scales), keypoints);
        if (!test)
          return 1;
        const double s = w.seconds();
        run.describe_seconds += s;
        run.described += keypoints.size();
        accumulate (run,
                    key,
                    *test,
                    noise_mode ? 1 : static_cast<int> (tests.size()),
                    csls_k,
                    noise_mode ? nullptr : &twins);
        const auto& c = run.results[key].curves.at (run.engine->primary());
        std::cerr << "  test " << ctx.name << " " << run.engine->name() << ": "
                  << std::count (test->valid.begin(), test->valid.end(), 1)
                  << " valid (" << s << " s), P@1 so far "
                  << c[0] * (noise_mode ? 1 : double (tests.size()) / (t + 1)) << "\n";
      }
    }
    if (noise_mode)
      for (auto& run : runs)
        for (const auto& [key, what] : tests) {
          const std::string primary = run.engine->primary();
          const ClassResult& r = run.results.at (key);
          json level = {{"sigma", std::stod (what)},
                        {"descriptor", run.engine->name()},
                        {"score", primary},
                        {"classes", {{cls, classJson (r, primary)}}}};
          level["mean"] = {{"p1", level["classes"][cls]["p1"]},
                           {"p5", level["classes"][cls]["p5"]},
                           {"p15", level["classes"][cls]["p15"]}};
          json ablation = json::object();
          for (const auto& v : run.engine->variants())
            ablation[v] = {
                {"p1", r.curves.at (v)[0]},
                {"p15",
                 r.curves.at (v)[std::min<int> (14, r.curves.at (v).size() - 1)]}};
          level["ablation"] = ablation;
          run.noise_levels.push_back (level);
        }
    for (auto& run : runs)
      run.ref.reset();
  }

  // Report: one JSON per descriptor (the MC-HMM shape), the table, the plots.
  for (const auto& run : runs) {
    json out = resultJson (run, settings, noise_mode);
    out["settings"]["radius_scale"] = radius_scales.of (run.engine->name());
    out["settings"]["csls_k"] = csls_k;
    if (run.engine->name() != "mchmm")
      out["settings"]["baseline_smoothing"] = baseline_smoothing;
    std::printf ("\n== %s (%s)\n%-14s %5s %7s %7s %7s %9s\n",
                 run.engine->name().c_str(),
                 run.engine->primary().c_str(),
                 "class",
                 "kp",
                 "P@1",
                 "P@5",
                 "P@15",
                 "match s");
    for (const auto& name : run.order) {
      const json& c = out["classes"][name];
      std::printf ("%-14s %5d %7.3f %7.3f %7.3f %9.2f\n",
                   name.c_str(),
                   c["keypoints"].get<int>(),
                   c["p1"].get<double>(),
                   c["p5"].get<double>(),
                   c["p15"].get<double>(),
                   c["match_seconds"].get<double>());
      if (c.contains ("keypoints_with_mirror_twin"))
        std::printf (
            "  mirror twins: %d of %d keypoints; rank-1 misses %d, of which %d "
            "to the twin\n",
            c["keypoints_with_mirror_twin"].get<int>(),
            c["keypoints"].get<int>(),
            c["rank1_misses"].get<int>(),
            c["rank1_misses_to_mirror_twin"].get<int>());
    }
    std::printf ("%-14s %5s %7.3f %7.3f %7.3f\n",
                 "mean",
                 "",
                 out["mean"]["p1"].get<double>(),
                 out["mean"]["p5"].get<double>(),
                 out["mean"]["p15"].get<double>());
    if (run.engine->variants().size() > 1) {
      std::printf ("ablation (mean over %s):\n",
                   noise_mode ? "noise levels" : "classes");
      for (const auto& [v, a] : out["ablation"].items())
        std::printf ("  %-24s %7.3f %7.3f %7.3f\n",
                     v.c_str(),
                     a["p1"].get<double>(),
                     a["p5"].get<double>(),
                     a["p15"].get<double>());
    }
    std::printf (
        "describe %.1f s (%zu keypoint descriptions, %.1f ms each), match %.1f s\n",
        run.describe_seconds,
        run.described,
        1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described),
        run.match_seconds);
    const std::string path = names.size() == 1 && !out_path.empty()
                                 ? out_path
                                 : out_dir + "/RESULT_" + run.engine->name() + ".json";
    if (!apps::writeJson (path, out))
      return 1;
  }
  std::cerr << "total " << total.seconds() << " s\n";
  if (!out_dir.empty() && runs.size() > 1) {
    const std::string table = markdownTable (runs, noise_mode);
    std::printf ("\n%s", table.c_str());
    if (!apps::writeJson (out_dir + "/RESULTS.json", {{"table_markdown", table}}))
      return 1;
    FILE* f = std::fopen ((out_dir + "/RESULTS.md.tmp").c_str(), "w");
    if (!f || std::fputs (table.c_str(), f) < 0 || std::fclose (f) != 0 ||
        std::rename ((out_dir + "/RESULTS.md.tmp").c_str(),
                     (out_dir + "/RESULTS.md").c_str()) != 0) {
      pcl::console::print_error ("error: cannot write %s/RESULTS.md\n",
                                 out_dir.c_str());
      return 1;
    }
    for (const auto& key : runs.front().order) {
      std::vector<apps::Curve> curves;
      for (const auto& run : runs)
        curves.push_back (
            curveOf (run.engine->name(),
                     run.results.at (key).curves.at (run.engine->primary())));
      const std::string title =
          noise_mode
              ? "TOSCA " + noise_class + "0 + noise " + key.substr (5) + " (units)"
              : "TOSCA " + key + ": precision(P), all descriptors";
      if (!apps::plotCurves (
              out_dir + "/" + (noise_mode ? "noise_" + key : "tosca_" + key) + ".png",
              title,
              "rank P",
              "precision(P)",
              curves,
              "set yrange [0:1.02]\nset xrange [1:30]\nset key right bottom"))
        return 1;
    }
  }
  if (!plot_path.empty()) {
    std::vector<apps::Curve> curves;
    for (const auto& run : runs)
      for (const auto& name : run.order)
        curves.push_back (
            curveOf (runs.size() > 1 ? run.engine->name() + " " + name : name,
                     run.results.at (name).curves.at (run.engine->primary())));
    if (!apps::plotCurves (plot_path,
                           "Precision on TOSCA (" + runs.front().engine->primary() +
                               ")",
                           "rank P",
                           "precision(P)",
                           curves,
                           "set yrange [0:1.02]\nset xrange [1:30]"))
      return 1;
  }
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
