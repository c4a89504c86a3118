#pragma once

/** \file baseline_signatures.h
 * \brief Fixed-size signatures of the two baselines of the paper (method.md §8): the
 * Geodesic Spin Image and the Exponential Map Descriptor. Plain floats, no PCL:
 * `pcl_mchmm/point_types.h` registers them with PCL.
 */

namespace pcl_mchmm {

/// GSI image: rows = alpha bins 0..GSI_IMAGE_WIDTH (16), columns = beta bins over
/// [-d_K, d_K] (31).
constexpr int GSI_IMAGE_WIDTH = 15;
constexpr int GSI_ROWS = GSI_IMAGE_WIDTH + 1;
constexpr int GSI_COLS = 2 * GSI_IMAGE_WIDTH + 1;
constexpr int GSI_BINS = GSI_ROWS * GSI_COLS;

/// EMD grid: G x G cells over [-d_K, d_K]^2, 3 floats (rotated normal) per cell, up to
/// 2 orientations.
constexpr int EMD_GRID = 31;
constexpr int EMD_CELLS = EMD_GRID * EMD_GRID;
constexpr int EMD_MAX_ORIENTATIONS = 2;
constexpr int EMD_FLOATS = EMD_MAX_ORIENTATIONS * EMD_CELLS * 3;

/** \brief Geodesic spin image (method.md §8.1): row-major GSI_ROWS x GSI_COLS
 * histogram, normalised to sum 1. An invalid keypoint is all NaN. */
struct GeodesicSpinImageSignature {
  float histogram[GSI_BINS] = {0.f};
  static constexpr int
  descriptorSize ()
  {
    return GSI_BINS;
  }
};

/** \brief Exponential map descriptor (method.md §8.2): for each of `num_orientations`
 * (1 or 2) dominant orientations, a row-major EMD_GRID x EMD_GRID grid of rotated
 * normals (x, y, z per cell); cells that are outside the disc of radius d_K or not
 * covered by the surface are NaN. An invalid keypoint has num_orientations = 0 and all
 * NaN. */
struct ExponentialMapSignature {
  float descriptor[EMD_FLOATS] = {0.f};
  float num_orientations = 0.f;
  static constexpr int
  descriptorSize ()
  {
    return EMD_FLOATS + 1;
  }
};

} // namespace pcl_mchmm
