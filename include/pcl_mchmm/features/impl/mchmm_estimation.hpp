#pragma once

#include <pcl_mchmm/features/impl/mesh_feature_base.hpp>
#include <pcl_mchmm/features/mchmm_estimation.h>

namespace pcl_mchmm {

template <typename PointInT, typename PointOutT>
bool
MCHMMEstimation<PointInT, PointOutT>::initCompute()
{
  if (!Base::initCompute())
    return false;
  // The registered signature holds N = 6 states and up to 5 observation rows.
  const std::size_t rows = settings_.observations.rows.size();
  if (rows < 1 || rows > static_cast<std::size_t> (MCHMM_MAX_FEATURE_DIM) ||
      settings_.hmm.num_states != MCHMM_NUM_STATES) {
    PCL_ERROR ("[pcl_mchmm::%s::initCompute] MCHMMSignature holds 1 to %d observation "
               "rows and %d HMM states (settings: %zu rows, %d states)\n",
               this->getClassName().c_str(),
               MCHMM_MAX_FEATURE_DIM,
               MCHMM_NUM_STATES,
               rows,
               settings_.hmm.num_states);
    return false;
  }
  features::MCHMMSettings settings = settings_;
  if (this->search_radius_ > 0.0)
    settings.support_radius = this->search_radius_;
  // d_K (when not given) and the detector's size from settings.support_box, so that a
  // rotated mesh is described at the same scale.
  features::resolveSupportRadius (settings, *this->mesh_);
  if (describer_ &&
      describer_->getSettings().support_radius == settings.support_radius &&
      describer_->mesh().numVertices() == this->mesh_->numVertices())
    return true; // prepared on this mesh (setDescriber, or a previous compute)
  auto describer = std::make_shared<features::MCHMMDescriber> (settings);
  std::string error;
  if (!describer->setMesh (this->mesh_, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::initCompute] %s\n",
               this->getClassName().c_str(),
               error.c_str());
    return false;
  }
  describer_ = describer;
  return true;
}

template <typename PointInT, typename PointOutT>
void
MCHMMEstimation<PointInT, PointOutT>::computeFeature (PointCloudOut& output)
{
  std::vector<features::KeypointDescription> descriptions;
  describer_->describe (this->keypointVertices (describer_->supportRadius()),
                        descriptions);
  this->invalid_count_ = 0;
  for (std::size_t i = 0; i < descriptions.size(); ++i) {
    const auto& d = descriptions[i];
    if (!d.valid || !toSignature (d.model, d.observations, output[i])) {
      setInvalid (output[i]);
      ++this->invalid_count_;
    }
  }
  output.is_dense = this->invalid_count_ == 0;
  if (this->invalid_count_ > 0)
    PCL_WARN ("[pcl_mchmm::%s::computeFeature] %zu of %zu keypoints have an invalid "
              "neighbourhood "
              "(NaN signature).\n",
              this->getClassName().c_str(),
              this->invalid_count_,
              descriptions.size());
}

} // namespace pcl_mchmm
