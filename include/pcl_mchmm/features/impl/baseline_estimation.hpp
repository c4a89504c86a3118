#pragma once

#include <pcl_mchmm/features/baseline_estimation.h>
#include <pcl_mchmm/features/impl/mesh_feature_base.hpp>

#include <cstring>
#include <limits>

namespace pcl_mchmm {

template <typename PointInT, typename PointOutT>
void
GeodesicSpinImageEstimation<PointInT, PointOutT>::computeFeature (PointCloudOut& output)
{
  features::GeodesicSpinImageSettings settings = settings_;
  settings.support_radius = this->supportRadius (settings_.support_ratio);
  features::GeodesicSpinImageDescriber describer (settings);
  std::vector<features::GeodesicSpinImage> images;
  std::string error;
  if (!describer.setMesh (this->mesh_, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::computeFeature] %s\n",
               this->getClassName().c_str(),
               error.c_str());
    output.clear();
    return;
  }
  describer.describe (this->keypointVertices (settings.support_radius), images);
  this->invalid_count_ = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (images[i].valid &&
        images[i].histogram.size() == static_cast<std::size_t> (GSI_BINS))
      std::memcpy (
          output[i].histogram, images[i].histogram.data(), sizeof (float) * GSI_BINS);
    else {
      std::fill_n (
          output[i].histogram, GSI_BINS, std::numeric_limits<float>::quiet_NaN());
      ++this->invalid_count_;
    }
  }
  output.is_dense = this->invalid_count_ == 0;
}

template <typename PointInT, typename PointOutT>
void
ExponentialMapEstimation<PointInT, PointOutT>::computeFeature (PointCloudOut& output)
{
  features::ExponentialMapSettings settings = settings_;
  settings.support_radius = this->supportRadius (settings_.support_ratio);
  features::ExponentialMapDescriber describer (settings);
  std::vector<features::ExponentialMapDescription> descriptions;
  std::string error;
  if (!describer.setMesh (this->mesh_, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::computeFeature] %s\n",
               this->getClassName().c_str(),
               error.c_str());
    output.clear();
    return;
  }
  describer.describe (this->keypointVertices (settings.support_radius), descriptions);
  this->invalid_count_ = 0;
  for (std::size_t i = 0; i < descriptions.size(); ++i) {
    const auto& d = descriptions[i];
    std::fill_n (
        output[i].descriptor, EMD_FLOATS, std::numeric_limits<float>::quiet_NaN());
    if (d.valid && d.orientations >= 1 && d.orientations <= EMD_MAX_ORIENTATIONS) {
      std::memcpy (output[i].descriptor, d.grid.data(), sizeof (float) * d.grid.size());
      output[i].num_orientations = static_cast<float> (d.orientations);
    }
    else {
      output[i].num_orientations = 0.f;
      ++this->invalid_count_;
    }
  }
  output.is_dense = this->invalid_count_ == 0;
}

} // namespace pcl_mchmm
