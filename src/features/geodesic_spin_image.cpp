#include <pcl_mchmm/features/geodesic_spin_image.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace features {

void
GeodesicSpinImageDescriber::imageFromField (const GeodesicPatchField& field,
                                            const GeodesicSpinImageSettings& settings,
                                            std::vector<float>& histogram)
{
  const geodesic::RefinedPatch& patch = *field.patch;
  const double d_k = field.support_radius;
  const double bin = d_k / GSI_IMAGE_WIDTH;
  const double cos_support = settings.support_angle_deg >= 180.0
                                 ? -2.0
                                 : std::cos (settings.support_angle_deg * M_PI / 180.0);
  std::vector<double> image (GSI_BINS, 0.0);
  double total = 0.0;
  for (int v = 0; v < patch.numVertices(); ++v) {
    const double d = patch.distance[v];
    if (!(d <= d_k) || field.areas[v] <= 0.0)
      continue;
    if (field.normals[v].dot (field.normal) < cos_support)
      continue;
    const double beta = field.normal.dot (patch.vertices[v] - field.origin);
    const double alpha = settings.alpha_from_projection
                             ? std::sqrt (std::max (d * d - beta * beta, 0.0))
                             : d;
    // Bin centres at integer multiples of b: alpha in [0, 15], beta + 15 in [0, 30].
    const double a = std::clamp (alpha / bin, 0.0, double (GSI_ROWS - 1));
    const double c =
        std::clamp (beta / bin + GSI_IMAGE_WIDTH, 0.0, double (GSI_COLS - 1));
    const int a0 = std::min (static_cast<int> (a), GSI_ROWS - 2),
              c0 = std::min (static_cast<int> (c), GSI_COLS - 2);
    const double fa = a - a0, fc = c - c0, w = field.areas[v];
    image[a0 * GSI_COLS + c0] += w * (1 - fa) * (1 - fc);
    image[a0 * GSI_COLS + c0 + 1] += w * (1 - fa) * fc;
    image[(a0 + 1) * GSI_COLS + c0] += w * fa * (1 - fc);
    image[(a0 + 1) * GSI_COLS + c0 + 1] += w * fa * fc;
    total += w;
  }
  histogram.assign (GSI_BINS, 0.f);
  if (total > 0.0)
    for (int k = 0; k < GSI_BINS; ++k)
      histogram[k] = static_cast<float> (image[k] / total);
}

bool
GeodesicSpinImageDescriber::describe (const std::vector<int>& vertices,
                                      std::vector<GeodesicSpinImage>& out) const
{
  const auto describe_one = [this] (const GeodesicPatchField& field,
                                    GeodesicSpinImage& g) {
    imageFromField (field, settings_, g.histogram);
    double sum = 0.0;
    for (float h : g.histogram)
      sum += h;
    g.valid = sum > 0.5; // normalised to 1 unless no vertex fell in the support
    if (!g.valid) {
      g.histogram.clear();
      g.reason = "no vertex within the support";
    }
  };
  return describePatches (vertices, out, describe_one);
}

double
spinImageSimilarity (
    const float* a, const float* b, int size, double lambda, bool correlation_only)
{
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int n = 0;
  for (int k = 0; k < size; ++k) {
    if (!std::isfinite (a[k]) || !std::isfinite (b[k]))
      return -std::numeric_limits<double>::infinity();
    if (a[k] == 0.f || b[k] == 0.f)
      continue;
    const double x = a[k], y = b[k];
    sa += x;
    sb += y;
    saa += x * x;
    sbb += y * y;
    sab += x * y;
    ++n;
  }
  if (n <= 3)
    return -std::numeric_limits<double>::infinity();
  const double va = n * saa - sa * sa, vb = n * sbb - sb * sb;
  double r = va > 0.0 && vb > 0.0 ? (n * sab - sa * sb) / std::sqrt (va * vb) : 0.0;
  r = std::clamp (r, -1.0 + 1e-7, 1.0 - 1e-7);
  if (correlation_only)
    return r;
  const double z = std::atanh (r);
  return (r >= 0.0 ? 1.0 : -1.0) * z * z - lambda / (n - 3);
}

} // namespace features
} // namespace pcl_mchmm
