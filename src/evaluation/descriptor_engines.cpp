#include <pcl_mchmm/evaluation/descriptor_engines.h>
#include <pcl_mchmm/features/exponential_map_descriptor.h>
#include <pcl_mchmm/features/geodesic_spin_image.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/features/pcl_descriptors.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

namespace pcl_mchmm {
namespace evaluation {

const std::vector<std::string>&
allDescriptorNames ()
{
  static const std::vector<std::string> names = {
      "mchmm", "gsi", "emd", "shot", "fpfh", "spin", "rops"};
  return names;
}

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

MeshContext
baselineSurface (const MeshContext& ctx,
                 double smoothing,
                 int num_rings,
                 std::ostream* log)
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
    PCL_WARN ("[pcl_mchmm::evaluation::baselineSurface] %s: baselines on the raw mesh "
              "(%s)\n",
              ctx.name.c_str(),
              error.c_str());
    return ctx;
  }
  if (log)
    *log << "  " << ctx.name << ": baselines on a copy smoothed by " << done
         << " Taubin iterations\n";
  return {ctx.name, smoothed, ctx.support_radius, nullptr};
}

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

namespace {

/// The engines' failure: "NAME: reason" in `error`, and no descriptors.
std::nullptr_t
fail (const MeshContext& ctx, const std::string& why, std::string* error)
{
  if (error)
    *error = ctx.name + ": " + why;
  return nullptr;
}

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
  describe (const MeshContext& ctx,
            const std::vector<int>& vertices,
            std::string* error) override
  {
    auto out = std::make_unique<MCHMMDescribed>();
    features::MCHMMDescriber::Ptr describer = ctx.prepared;
    if (!describer) {
      features::MCHMMSettings s = settings_;
      s.support_radius = ctx.support_radius;
      // The keypoints are given: the saliency map is needed only by an sv row.
      s.compute_saliency = s.observations.usesSaliency();
      describer = std::make_shared<features::MCHMMDescriber> (s);
      std::string why;
      if (!describer->setMesh (ctx.mesh, &why))
        return fail (ctx, why, error);
    }
    if (describer->smoothingIterations() > 0 && log_)
      *log_ << "  " << ctx.name << ": described on a copy smoothed by "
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
    // experimental sizes the signature cannot hold (other than N = 6, D <= 5) are
    // scored in double precision.
    const bool fits_signature =
        settings_.hmm.num_states == MCHMM_NUM_STATES &&
        static_cast<int> (settings_.observations.rows.size()) <= MCHMM_MAX_FEATURE_DIM;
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
    // the reference, in the protocol's keypoint detection (each describer is prepared
    // once and describes once).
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

  nlohmann::json
  settingsJson () const override
  {
    return {{"num_states", settings_.hmm.num_states},
            {"restarts", settings_.hmm.restarts},
            {"rings", settings_.rings.num_rings},
            {"samples_per_ring", settings_.rings.samples_per_ring}};
  }
  nlohmann::json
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

/// Describes `ctx` with a GSI or EMD describer made from `settings` at the mesh's
/// support radius; `keep` moves each description into the FloatDescribed.
template <typename Describer, typename Description, typename Settings, typename Keep>
std::unique_ptr<Described>
describeFloats (Settings settings,
                const MeshContext& ctx,
                const std::vector<int>& vertices,
                std::string* error,
                Keep keep)
{
  settings.support_radius = ctx.support_radius;
  Describer describer (settings);
  std::string why;
  if (!describer.setMesh (ctx.mesh, &why))
    return fail (ctx, why, error);
  std::vector<Description> descriptions;
  describer.describe (vertices, descriptions);
  auto out = std::make_unique<FloatDescribed>();
  for (auto& d : descriptions)
    keep (d, *out);
  return out;
}

/// Cost matrix ref x test of a similarity (higher = better): -similarity (i, j) for
/// valid pairs with a finite similarity, +inf otherwise; rows in parallel.
template <typename Similarity>
Eigen::MatrixXd
negatedSimilarity (const Described& ref,
                   const Described& test,
                   int threads,
                   Similarity similarity)
{
  const int rows = static_cast<int> (ref.valid.size());
  const std::size_t cols = test.valid.size();
  Eigen::MatrixXd c (rows, cols);
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(dynamic, 4)
  for (int i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) {
      const double sim = ref.valid[i] && test.valid[j]
                             ? similarity (i, j)
                             : -std::numeric_limits<double>::infinity();
      c (i, j) = std::isfinite (sim) ? -sim : std::numeric_limits<double>::infinity();
    }
  return c;
}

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
  describe (const MeshContext& ctx,
            const std::vector<int>& vertices,
            std::string* error) override
  {
    return describeFloats<features::GeodesicSpinImageDescriber,
                          features::GeodesicSpinImage> (
        settings_,
        ctx,
        vertices,
        error,
        [] (features::GeodesicSpinImage& g, FloatDescribed& out) {
          out.valid.push_back (g.valid);
          out.data.push_back (std::move (g.histogram));
        });
  }
  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const FloatDescribed&> (ref_base);
    const auto& test = static_cast<const FloatDescribed&> (test_base);
    // Serially, as the protocol always ranked spin images (each entry is independent,
    // so the thread count does not change a figure).
    return {{primary(), negatedSimilarity (ref, test, 1, [&] (int i, std::size_t j) {
               return features::spinImageSimilarity (ref.data[i].data(),
                                                     test.data[j].data(),
                                                     GSI_BINS,
                                                     settings_.lambda,
                                                     settings_.use_correlation_only);
             })}};
  }
  nlohmann::json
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
  describe (const MeshContext& ctx,
            const std::vector<int>& vertices,
            std::string* error) override
  {
    return describeFloats<features::ExponentialMapDescriber,
                          features::ExponentialMapDescription> (
        settings_,
        ctx,
        vertices,
        error,
        [] (features::ExponentialMapDescription& e, FloatDescribed& out) {
          out.valid.push_back (e.valid);
          out.orientations.push_back (e.orientations);
          out.data.push_back (std::move (e.grid));
        });
  }
  std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref_base, const Described& test_base) override
  {
    const auto& ref = static_cast<const FloatDescribed&> (ref_base);
    const auto& test = static_cast<const FloatDescribed&> (test_base);
    return {{primary(),
             negatedSimilarity (
                 ref, test, settings_.num_threads, [&] (int i, std::size_t j) {
                   return features::exponentialMapSimilarity (ref.data[i].data(),
                                                              ref.orientations[i],
                                                              test.data[j].data(),
                                                              test.orientations[j],
                                                              settings_.min_overlap);
                 })}};
  }
  nlohmann::json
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
  describe (const MeshContext& ctx,
            const std::vector<int>& vertices,
            std::string* error) override
  {
    auto out = std::make_unique<MatrixDescribed>();
    std::string why;
    if (!features::computePCLDescriptors (type_,
                                          *ctx.mesh,
                                          vertices,
                                          ctx.support_radius,
                                          threads_,
                                          out->rows,
                                          out->valid,
                                          &why))
      return fail (ctx, why, error);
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
  nlohmann::json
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
    return nlohmann::json::object();
  }

private:
  features::PCLDescriptorType type_;
  int threads_;
};

} // namespace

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

} // namespace evaluation
} // namespace pcl_mchmm
