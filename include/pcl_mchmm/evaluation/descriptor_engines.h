#pragma once

/** \file descriptor_engines.h
 * \brief The descriptors of the TOSCA protocol behind one interface (method.md §8):
 * MC-HMM, geodesic spin images (gsi), the exponential map descriptor (emd) and PCL's
 * SHOT, FPFH, spin images and RoPS. Each engine describes a mesh at given vertices
 * into opaque descriptors and turns a reference and a test set into cost matrices
 * (lower = better), so that every descriptor is ranked by the same code
 * (tosca_protocol.h) on the same keypoints with the same support radius.
 *
 * Research harness, not public API: these headers are not installed.
 */

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace evaluation {

/** \brief Every descriptor name the engines know: mchmm, gsi, emd, shot, fpfh, spin,
 * rops (the order of `--descriptor all`). */
const std::vector<std::string>&
allDescriptorNames ();

/** \brief "a,b,,c" -> {"a", "b", "c"} (empty items dropped). */
std::vector<std::string>
splitList (const std::string& text);

/** \brief A mesh to describe. In the TOSCA protocol the support radius is the
 * reference pose's d_K for every mesh of a class. */
struct MeshContext {
  /// Name in messages (the file, or "sigma<s>" for a noisy copy).
  std::string name;
  std::shared_ptr<const mesh::TriangleMesh> mesh;
  /// Support radius (mesh units).
  double support_radius = 0.0;
  /// MC-HMM describer already prepared on this mesh at `support_radius` (the
  /// reference's: it detected the keypoints), or null.
  features::MCHMMDescriber::Ptr prepared;
};

/** \brief Support radius of each descriptor in units of d_K (default 1), so that each
 * one may run at its own best radius on the same keypoints. */
struct RadiusScales {
  std::map<std::string, double> scale;

  /// The scale of `descriptor` (1 when none was given).
  double
  of (const std::string& descriptor) const
  {
    const auto it = scale.find (descriptor);
    return it == scale.end() ? 1.0 : it->second;
  }
};

/** \brief Parses "F" (every descriptor in `names` but mchmm) or "name:F,name:F" into
 * `out` (F > 0 and finite).
 * \return false with `error` (the message --radius-scale prints) on a bad item or an
 * unknown name */
bool
parseRadiusScales (const std::string& text,
                   const std::vector<std::string>& names,
                   RadiusScales& out,
                   std::string& error);

/** \brief The surface the baselines see: `ctx` itself, or (smoothing > 0) a
 * Taubin-smoothed copy of its mesh with MCHMMSettings::smoothing_scale's rule, so that
 * a baseline can be given the same denoised surface as MC-HMM. Falls back to `ctx`
 * with a warning when smoothing fails.
 * \param[in] smoothing smoothing length in ring spacings (0 = none)
 * \param[in] num_rings rings per keypoint (the ring spacing is d_K / num_rings)
 * \param[in] log progress messages (null: none) */
MeshContext
baselineSurface (const MeshContext& ctx,
                 double smoothing,
                 int num_rings,
                 std::ostream* log = nullptr);

/** \brief What `descriptor` describes: MC-HMM the mesh itself, the others `baseline`
 * (the mesh or its smoothed copy), each at its own radius scale. A describer prepared
 * at d_K is only reused at scale 1 (the keypoints stay the detector's either way). */
MeshContext
viewFor (const std::string& descriptor,
         const MeshContext& mesh,
         const MeshContext& baseline,
         const RadiusScales& scales);

/** \brief Opaque descriptors of one mesh; valid[i] = 0 for keypoints the descriptor
 * could not describe. */
struct Described {
  virtual ~Described() = default;
  std::vector<char> valid;
};

/** \brief One descriptor of the protocol. */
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
  /** \brief Describes `mesh` at `vertices`.
   * \return null with `error` ("NAME: reason") when the mesh cannot be prepared */
  virtual std::unique_ptr<Described>
  describe (const MeshContext& mesh,
            const std::vector<int>& vertices,
            std::string* error = nullptr) = 0;
  /// Cost matrices ref x test per variant; lower = better; +inf for an invalid pair.
  virtual std::map<std::string, Eigen::MatrixXd>
  costs (const Described& ref, const Described& test) = 0;
  /// The descriptor's own settings, as the result JSON reports them.
  virtual nlohmann::json
  settingsJson () const = 0;
  /// CPU seconds per stage so far (MC-HMM only).
  virtual nlohmann::json
  stagesJson () const
  {
    return nlohmann::json::object();
  }
  /// Whether the primary score is normalised (MC-HMM only).
  virtual bool
  normalized () const
  {
    return false;
  }
  /// Where progress messages go (null, the default: nowhere).
  void
  setLog (std::ostream* log)
  {
    log_ = log;
  }

protected:
  std::ostream* log_ = nullptr;
};

/** \brief The engine called `name` (see allDescriptorNames), or null for an unknown
 * name. GSI and EMD take the ring settings and thread count of `settings`.
 * \param[in] settings MC-HMM settings (the support radius is set per mesh)
 * \param[in] score MC-HMM's primary ranking (type and normalisation)
 * \param[in] gsi_lambda GSI's lambda of C = atanh(R)^2 - lambda/(N-3) (default 3) */
std::unique_ptr<DescriptorEngine>
makeEngine (const std::string& name,
            const features::MCHMMSettings& settings,
            const hmm::ScoreMatrixSettings& score,
            double gsi_lambda = 3.0);

} // namespace evaluation
} // namespace pcl_mchmm
