#pragma once

#include <pcl_mchmm/features/baseline_signatures.h>
#include <pcl_mchmm/features/geodesic_patch_field.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace features {

/** \brief Settings of the Geodesic Spin Image (method.md §8.1). */
struct GeodesicSpinImageSettings {
  /// d_K in mesh units; <= 0 means support_ratio x bounding-box diagonal (default 0).
  double support_radius = 0.0;
  /// d_K as a fraction of the bounding-box diagonal when support_radius <= 0 (default
  /// 0.05, the paper's).
  double support_ratio = 0.05;
  /// Radial coordinate: false (default) alpha = d_geo (the geodesic distance itself);
  /// true: the variant alpha = sqrt(max(d_geo^2 - beta^2, 0)) (the geodesic analogue of
  /// J&H's distance to the normal line).
  bool alpha_from_projection = false;
  /// Only vertices whose normal makes an angle <= support_angle_deg with the keypoint
  /// normal contribute;
  /// >= 180 disables the test (default 180: off, as for TOSCA; J&H use 60 degrees on
  /// scans).
  double support_angle_deg = 180.0;
  /// Similarity: C = atanh(R)^2 - lambda / (N - 3) (J&H 1999) with lambda = `lambda`
  /// (default 3). When `use_correlation_only` (default false) rank by R alone.
  double lambda = 3.0;
  bool use_correlation_only = false;
  /// Rings settings that fix the refined patch and its fast-marching field (the MC-HMM
  /// ones by default; support_radius / support_ratio above override theirs).
  geodesic::RingSettings rings;
  /// OpenMP threads over keypoints (default 1; the output does not depend on it).
  int num_threads = 1;
};

/** \brief One keypoint's spin image: GSI_ROWS x GSI_COLS row-major, sums to 1 (empty
 * when invalid). */
struct GeodesicSpinImage {
  int vertex = -1;
  bool valid = false;
  std::string reason;
  std::vector<float> histogram;
};

/** \brief Geodesic spin images on a triangle mesh (Eigen only).
 *
 * For a keypoint p with unit normal n (the mesh vertex normal): every vertex x of the
 * refined geodesic patch (the same fast-marching field as the MC-HMM rings) with
 * d_geo(x) <= d_K is splatted bilinearly at (alpha, beta) = (d_geo(x), n.(x - p)) with
 * weight = its mixed Voronoi area. Bin size b = d_K / 15: 16 alpha rows over [0, d_K],
 * 31 beta columns over [-d_K, d_K] (bin centres at integer multiples of b, as PCL's
 * SpinImageEstimation). The image is normalised to sum 1. Rotation- and
 * translation-invariant by construction, and independent of the sampling up to the area
 * weights.
 */
class GeodesicSpinImageDescriber
: public PatchFieldDescriber<GeodesicSpinImageSettings> {
public:
  explicit GeodesicSpinImageDescriber (
      const GeodesicSpinImageSettings& settings = GeodesicSpinImageSettings())
  : PatchFieldDescriber (settings)
  {}

  /** \brief One image per vertex (OpenMP over keypoints, deterministic). \return false
   * when no mesh is set. */
  bool
  describe (const std::vector<int>& vertices,
            std::vector<GeodesicSpinImage>& out) const;

  /** \brief Image of one keypoint from its patch field (exposed for tests). */
  static void
  imageFromField (const GeodesicPatchField& field,
                  const GeodesicSpinImageSettings& settings,
                  std::vector<float>& histogram);
};

/** \brief J&H similarity of two images of `size` bins: R = Pearson correlation over the
 * N bins non-empty in both, C = sign(R) atanh(R)^2 - lambda / (N - 3) (signed so that
 * anti-correlated images rank last; R is clamped to +-(1 - 1e-7)); or R alone. Returns
 * -infinity when N <= 3 or an image holds NaN (no evidence).
 */
double
spinImageSimilarity (const float* a,
                     const float* b,
                     int size,
                     double lambda,
                     bool correlation_only = false);

} // namespace features
} // namespace pcl_mchmm
