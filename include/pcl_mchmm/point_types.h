#pragma once

/** \file point_types.h
 * \brief pcl_mchmm's point types, registered with PCL (fields, PCD I/O, point
 * representation).
 *
 * The registration must be seen by every translation unit that saves, loads or searches
 * these types, so include this header rather than `features/mchmm_signature.h` wherever
 * PCL touches a signature.
 */

#include <pcl_mchmm/features/baseline_signatures.h>
#include <pcl_mchmm/features/mchmm_signature.h>

#include <pcl/point_representation.h>
#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>

// Field tags carry an mchmm_ prefix: they become pcl::fields:: structs and the PCD
// column names.
POINT_CLOUD_REGISTER_POINT_STRUCT (
    pcl_mchmm::MCHMMSignature,
    (float[pcl_mchmm::MCHMM_NUM_STATES * pcl_mchmm::MCHMM_NUM_STATES],
     transition,
     mchmm_transition) (
        float[pcl_mchmm::MCHMM_NUM_STATES * pcl_mchmm::MCHMM_MAX_FEATURE_DIM],
        mean,
        mchmm_mean) (
        float[pcl_mchmm::MCHMM_NUM_STATES * pcl_mchmm::MCHMM_MAX_FEATURE_DIM],
        variance,
        mchmm_variance) (float[2], self_score, mchmm_self_score) (
        float, num_rings, mchmm_num_rings) (float, num_features, mchmm_num_features) (
        float[pcl_mchmm::MCHMM_OBSERVATION_FLOATS], observations, mchmm_observations))

namespace pcl {
/** \brief Without this specialisation PCL's default representation would use only the
 * first 3 floats (point_representation.h caps unknown types at 3 dimensions). Note that
 * a k-d tree over signatures is not how MC-HMMs are matched: the probabilistic scores
 * are not metrics (see registration/correspondence_estimation_mchmm.h). */
template <>
class DefaultPointRepresentation<pcl_mchmm::MCHMMSignature>
: public DefaultFeatureRepresentation<pcl_mchmm::MCHMMSignature> {};
} // namespace pcl

// Baselines (method.md §8): geodesic spin image and exponential map descriptor.
POINT_CLOUD_REGISTER_POINT_STRUCT (pcl_mchmm::GeodesicSpinImageSignature,
                                   (float[pcl_mchmm::GSI_BINS],
                                    histogram,
                                    gsi_histogram))
POINT_CLOUD_REGISTER_POINT_STRUCT (pcl_mchmm::ExponentialMapSignature,
                                   (float[pcl_mchmm::EMD_FLOATS],
                                    descriptor,
                                    emd_descriptor) (float,
                                                     num_orientations,
                                                     emd_num_orientations))

namespace pcl {
/** \brief All GSI_BINS floats (not the first 3). */
template <>
class DefaultPointRepresentation<pcl_mchmm::GeodesicSpinImageSignature>
: public DefaultFeatureRepresentation<pcl_mchmm::GeodesicSpinImageSignature> {};
/** \brief All floats; EMD grids hold NaN in invalid cells, so match them with
 * features::exponentialMapSimilarity, not a k-d tree. */
template <>
class DefaultPointRepresentation<pcl_mchmm::ExponentialMapSignature>
: public DefaultFeatureRepresentation<pcl_mchmm::ExponentialMapSignature> {};
} // namespace pcl
