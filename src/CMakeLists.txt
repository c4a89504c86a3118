# Two libraries:
#  - pcl_mchmm_core: the math core (mesh, curvature, geodesics, rings, circular HMM). Eigen only, no PCL headers,
#    so its tests compile in seconds.
#  - pcl_mchmm: the PCL glue (I/O, point types, Feature/CorrespondenceEstimation/Rejector subclasses and their
#    explicit template instantiations).
# Each area keeps its own source list below.

set(PCL_MCHMM_COMMON_SOURCES
  common/data_directory.cpp
  common/atomic_write.cpp
  common/file_checks.cpp
  common/gnuplot.cpp
)
set(PCL_MCHMM_MESH_SOURCES
  mesh/triangle_mesh.cpp
  mesh/off_io.cpp
  mesh/stanford_conf.cpp
  mesh/primitives.cpp
  mesh/neighborhood.cpp
  mesh/smoothing.cpp
  mesh/bounding_box.cpp
)
set(PCL_MCHMM_GEOMETRY_SOURCES
  geometry/curvature.cpp
)
set(PCL_MCHMM_GEODESIC_SOURCES
  geodesic/refined_patch.cpp
  geodesic/fast_marching.cpp
  geodesic/rings.cpp
  geodesic/observations.cpp
)
set(PCL_MCHMM_HMM_SOURCES
  hmm/circular_hmm.cpp
  hmm/fit.cpp
  registration/assignment.cpp # Eigen only; the HMM state matching and the PCL rejectors share it
  hmm/scores.cpp
)
set(PCL_MCHMM_DESCRIBER_SOURCES
  features/mchmm_describer.cpp
  features/mchmm_signature.cpp
  features/support_radius.cpp
  hmm/score_matrix.cpp
)
set(PCL_MCHMM_KEYPOINTS_SOURCES
  keypoints/mesh_saliency.cpp
)

set(PCL_MCHMM_SCENES_SOURCES
  recognition/scene_generator.cpp
  recognition/scene_truth.cpp
)

# Baselines (method.md §8): geodesic spin image, exponential map descriptor (Eigen only).
set(PCL_MCHMM_BASELINE_SOURCES
  features/geodesic_patch_field.cpp
  features/geodesic_spin_image.cpp
  features/exponential_map_descriptor.cpp
)

add_library(pcl_mchmm_core STATIC
  ${PCL_MCHMM_COMMON_SOURCES}
  ${PCL_MCHMM_MESH_SOURCES}
  ${PCL_MCHMM_GEOMETRY_SOURCES}
  ${PCL_MCHMM_GEODESIC_SOURCES}
  ${PCL_MCHMM_HMM_SOURCES}
  ${PCL_MCHMM_KEYPOINTS_SOURCES}
  ${PCL_MCHMM_DESCRIBER_SOURCES}
  ${PCL_MCHMM_SCENES_SOURCES}
  ${PCL_MCHMM_BASELINE_SOURCES}
)
target_include_directories(pcl_mchmm_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pcl_mchmm_core PUBLIC Eigen3::Eigen)
# Debian's PCL 1.13 is compiled as C++14, where EIGEN_MAKE_ALIGNED_OPERATOR_NEW gives
# pcl::PointCloud & co. class-specific (aligned) operator new/delete; compiled as C++17,
# Eigen 3.4 empties the macro, so the inline code both sides emit (shared_ptr deleters
# among them) disagrees on how a PCL object is freed, and the dynamic linker binds PCL's
# calls to our copies. ASan reports it as an alloc-dealloc mismatch inside PCL's
# GeometricConsistencyGrouping. Keeping the C++14 definition makes both sides agree
# (PCL 1.14's own config exports the same definition, PCL pull request 5793); PUBLIC, so
# a consumer's inline code agrees too.
target_compile_definitions(pcl_mchmm_core PUBLIC EIGEN_HAS_CXX17_OVERALIGN=0)
# nlohmann_json (header-only) reads the scene ground truth; BUILD_INTERFACE keeps it out
# of the installed package's link interface.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(pcl_mchmm_core PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
if(OpenMP_CXX_FOUND)
  target_link_libraries(pcl_mchmm_core PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_definitions(pcl_mchmm_core PRIVATE PCL_MCHMM_DEFAULT_DATA_DIR="${PCL_MCHMM_DATA_DIR}")
target_compile_options(pcl_mchmm_core PRIVATE -Wall -Wextra)

# --- PCL glue -------------------------------------------------------------------------------------------
set(PCL_MCHMM_IO_SOURCES
  io/mesh_io.cpp
  io/checked_io.cpp
  io/obj_reader.cpp
)
set(PCL_MCHMM_KEYPOINTS_PCL_SOURCES
  keypoints/mesh_saliency_keypoint.cpp
)
set(PCL_MCHMM_FEATURES_SOURCES
  point_types.cpp
  features/mchmm_estimation.cpp
)
set(PCL_MCHMM_REGISTRATION_SOURCES
  registration/correspondence_estimation_mchmm.cpp
  registration/rigid_ransac.cpp
  registration/correspondence_rejection_one_to_one_assignment.cpp
  registration/correspondence_rejection_rigid_ransac.cpp
  registration/pairwise_registration.cpp
  registration/view_graph.cpp
  registration/pair_verification.cpp
  registration/multiview_icp.cpp
  search/serial_kdtree.cpp
)
set(PCL_MCHMM_RECOGNITION_SOURCES
  recognition/scene_verifier.cpp
  recognition/recognition_by_fitting.cpp
)
# VTK (through PCL) mesh processing on TriangleMesh.
set(PCL_MCHMM_SURFACE_SOURCES
  surface/mesh_subdivision.cpp
)

# Baselines, PCL side: the GSI / EMD pcl::Feature layers and PCL's SHOT, FPFH, spin images, RoPS on a mesh.
set(PCL_MCHMM_BASELINE_PCL_SOURCES
  features/baseline_estimation.cpp
  features/pcl_descriptors.cpp
)
add_library(pcl_mchmm SHARED
  ${PCL_MCHMM_IO_SOURCES}
  ${PCL_MCHMM_KEYPOINTS_PCL_SOURCES}
  ${PCL_MCHMM_FEATURES_SOURCES}
  ${PCL_MCHMM_REGISTRATION_SOURCES}
  ${PCL_MCHMM_RECOGNITION_SOURCES}
  ${PCL_MCHMM_SURFACE_SOURCES}
  ${PCL_MCHMM_BASELINE_PCL_SOURCES}
)
include(GenerateExportHeader)
generate_export_header(pcl_mchmm
  BASE_NAME PCL_MCHMM
  EXPORT_FILE_NAME ${PROJECT_BINARY_DIR}/include/pcl_mchmm/pcl_mchmm_exports.h)
# PCL per component (imported targets: they carry their include directories, definitions
# and dependencies). PUBLIC: what the installed headers include, so a consumer compiles
# and links against them: common (point types, PolygonMesh, conversions), features
# (pcl::Feature, MCHMMEstimation's base, which brings search and kdtree) and
# registration (CorrespondenceEstimation / CorrespondenceRejector bases). PRIVATE: what
# only the library's sources use (mesh and cloud I/O, voxel grid, surface
# reconstruction, correspondence grouping, RANSAC plane removal). visualization is
# linked by the two apps that draw, never here.
set(PCL_MCHMM_PCL_PUBLIC_LIBRARIES
  ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
  ${PCL_FEATURES_LIBRARIES} ${PCL_REGISTRATION_LIBRARIES})
set(PCL_MCHMM_PCL_PRIVATE_LIBRARIES
  ${PCL_IO_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_SURFACE_LIBRARIES}
  ${PCL_RECOGNITION_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES}
  ${PCL_SEGMENTATION_LIBRARIES})
# surface/mesh_subdivision.cpp calls VTK's vtkAdaptiveSubdivisionFilter directly.
set(PCL_MCHMM_VTK_LIBRARIES VTK::FiltersModeling VTK::CommonExecutionModel VTK::CommonDataModel
    VTK::CommonCore)
target_link_libraries(pcl_mchmm
  PUBLIC pcl_mchmm_core ${PCL_MCHMM_PCL_PUBLIC_LIBRARIES}
  PRIVATE ${PCL_MCHMM_PCL_PRIVATE_LIBRARIES} ${PCL_MCHMM_VTK_LIBRARIES}
          tinyobjloader::tinyobjloader)
target_compile_options(pcl_mchmm PRIVATE -Wall -Wextra)
set_target_properties(pcl_mchmm PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

# --- evaluation harness -----------------------------------------------------------------------------------
# The benchmark protocols behind mchmm_eval_tosca, mchmm_register and mchmm_eval_recognition: research
# harness, not public API. A static library of its own, linked by the apps and the tests; neither it nor
# its headers (include/pcl_mchmm/evaluation/) are installed or exported.
set(PCL_MCHMM_EVALUATION_SOURCES
  evaluation/ranking.cpp
  evaluation/descriptor_engines.cpp
  evaluation/tosca_protocol.cpp
  evaluation/multiview_registration.cpp
  evaluation/recognition_benchmark.cpp
)
add_library(pcl_mchmm_evaluation STATIC ${PCL_MCHMM_EVALUATION_SOURCES})
# The multi-view run calls PCL's PCD reader, voxel grid and SampleConsensusPrerejective itself; the library
# links those components privately, so they are named here.
target_link_libraries(pcl_mchmm_evaluation PUBLIC pcl_mchmm nlohmann_json::nlohmann_json
                      PRIVATE ${PCL_IO_LIBRARIES} ${PCL_FILTERS_LIBRARIES})
target_compile_options(pcl_mchmm_evaluation PRIVATE -Wall -Wextra)
if(Open3D_FOUND)
  # One translation unit sees Open3D. The define is PUBLIC so that the tests know the
  # open3d baseline is there.
  target_sources(pcl_mchmm_evaluation PRIVATE evaluation/open3d_multiway.cpp)
  target_compile_definitions(pcl_mchmm_evaluation PUBLIC PCL_MCHMM_HAVE_OPEN3D)
  target_link_libraries(pcl_mchmm_evaluation PRIVATE Open3D::Open3D)
endif()
