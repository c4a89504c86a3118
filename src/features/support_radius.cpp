// d_K and the detector's size D from the chosen bounding box
// (MCHMMSettings::support_box). Kept apart from mchmm_describer.cpp so that the
// describer takes lengths as given and the choice of box lives in one place.
#include <pcl_mchmm/features/mchmm_describer.h>

namespace pcl_mchmm {
namespace features {

double
resolveSupportRadius (MCHMMSettings& settings, const mesh::TriangleMesh& mesh)
{
  if (mesh.empty() || mesh.numFaces() == 0)
    return settings.support_radius > 0.0 ? settings.support_radius : 0.0;
  if (settings.support_radius > 0.0 && settings.saliency.diagonal > 0.0)
    return settings.support_radius;
  const double diagonal = mesh::boundingBoxDiagonal (mesh, settings.support_box);
  if (!(settings.support_radius > 0.0))
    settings.support_radius = settings.support_ratio * diagonal;
  if (!(settings.saliency.diagonal > 0.0))
    settings.saliency.diagonal = diagonal;
  settings.saliency.diagonal_box = settings.support_box;
  return settings.support_radius;
}

} // namespace features
} // namespace pcl_mchmm
