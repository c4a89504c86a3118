include(GoogleTest)

# pcl_mchmm_add_test(<name> SOURCES <files...> LIBS <targets...>): one GoogleTest executable, registered with CTest.
function(pcl_mchmm_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  foreach(src ${ARG_SOURCES})
    if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
      message(WARNING "${name}: ${src} does not exist; ${name} is not built")
      return()
    endif()
  endforeach()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  # Tests of the PCL glue also call PCL's readers/writers and recognition classes directly,
  # which the library links privately.
  if("pcl_mchmm" IN_LIST ARG_LIBS)
    target_link_libraries(${name} PRIVATE ${PCL_IO_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_RECOGNITION_LIBRARIES})
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name}
    PROPERTIES ENVIRONMENT "PCL_MCHMM_DATA_DIR=$ENV{PCL_MCHMM_DATA_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

pcl_mchmm_add_test(test_mesh SOURCES mesh/test_triangle_mesh.cpp mesh/test_off_io.cpp mesh/test_smoothing.cpp mesh/test_bounding_box.cpp LIBS pcl_mchmm_core)
pcl_mchmm_add_test(test_io SOURCES io/test_mesh_io.cpp io/test_hostile_input.cpp surface/test_mesh_subdivision.cpp LIBS pcl_mchmm)
# The hostile-input tests read the fuzz seed and regression corpora.
if(TARGET test_io)
  target_compile_definitions(test_io PRIVATE PCL_MCHMM_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")
endif()
pcl_mchmm_add_test(test_geometry SOURCES geometry/test_curvature.cpp LIBS pcl_mchmm_core)

# package.xml must stay well-formed XML.
find_program(XMLLINT_PROGRAM xmllint)
if(XMLLINT_PROGRAM)
  add_test(NAME package_xml_is_valid COMMAND ${XMLLINT_PROGRAM} --noout ${PROJECT_SOURCE_DIR}/package.xml)
endif()

# An outside project finds and links the installed library (find_package(pcl_mchmm) + pcl_mchmm::pcl_mchmm).
add_test(NAME install_and_consume
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_test
                 -DEXAMPLES_DIR=${PROJECT_SOURCE_DIR}/examples -DDATA_DIR=${PCL_MCHMM_DATA_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600)
pcl_mchmm_add_test(test_hmm SOURCES hmm/test_forward_backward.cpp hmm/test_sampler_viterbi.cpp hmm/test_fit.cpp hmm/test_scores.cpp LIBS pcl_mchmm_core)
# test_forward_backward.cpp also checks the private forward-backward kernel (src/hmm/forward_backward.h) directly.
if(TARGET test_hmm)
  target_include_directories(test_hmm PRIVATE ${PROJECT_SOURCE_DIR}/src)
endif()
pcl_mchmm_add_test(test_registration SOURCES registration/test_registration.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_geodesic SOURCES geodesic/test_fast_marching.cpp geodesic/test_rings.cpp geodesic/test_observations.cpp LIBS pcl_mchmm_core)

pcl_mchmm_add_test(test_features SOURCES features/test_mchmm_estimation.cpp features/test_settings_validation.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_keypoints SOURCES keypoints/test_mesh_saliency.cpp LIBS pcl_mchmm_core)
pcl_mchmm_add_test(test_keypoint_class SOURCES keypoints/test_mesh_saliency_keypoint.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_scenes SOURCES recognition/test_scene_generator.cpp LIBS pcl_mchmm_core)
pcl_mchmm_add_test(test_baselines SOURCES features/test_baselines.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_view_registration SOURCES registration/test_view_registration.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_view_graph SOURCES registration/test_view_graph.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_pair_verification SOURCES registration/test_pair_verification.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_recognition SOURCES recognition/test_recognition.cpp LIBS pcl_mchmm)
pcl_mchmm_add_test(test_search SOURCES search/test_serial_kdtree.cpp LIBS pcl_mchmm)

# Every app's command line (--help, unknown flags, defaults stated as the code uses them).
if(TARGET pcl_mchmm_app_common)
  pcl_mchmm_add_test(test_app_cli SOURCES apps/test_app_cli.cpp LIBS pcl_mchmm pcl_mchmm_app_common)
  target_compile_definitions(test_app_cli PRIVATE PCL_MCHMM_APP_DIR="$<TARGET_FILE_DIR:mchmm_describe>")
  add_dependencies(test_app_cli mchmm_describe mchmm_eval_tosca mchmm_register mchmm_make_scenes
                   mchmm_recognize mchmm_eval_recognition)
endif()

# The evaluation harness (benchmark protocols of the apps; not installed).
pcl_mchmm_add_test(test_evaluation SOURCES evaluation/test_ranking.cpp evaluation/test_tosca_protocol.cpp
                   evaluation/test_multiview_registration.cpp evaluation/test_recognition_benchmark.cpp
                   LIBS pcl_mchmm pcl_mchmm_evaluation)
