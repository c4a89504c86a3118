# The fuzz campaign of issue #21.
#  - Always (with the tests): replay_corpus feeds every file of fuzz/corpus/<target> (seeds)
#    and fuzz/regression/<target> (one reproducer per cause found) to the entry points;
#    CTest test fuzz_regression_replay. Built with the normal compiler, no libFuzzer.
#  - PCL_MCHMM_BUILD_FUZZERS=ON (clang only): one libFuzzer binary fuzz_<target> per parser.
#
# The entry points need the readers only: the math core plus the two PCL-side I/O files,
# compiled here, so an instrumented fuzz build does not compile the whole PCL glue.
add_library(pcl_mchmm_fuzz_targets STATIC
  fuzz_targets.cpp
  ${PROJECT_SOURCE_DIR}/src/io/mesh_io.cpp
  ${PROJECT_SOURCE_DIR}/src/io/checked_io.cpp
  ${PROJECT_SOURCE_DIR}/src/io/obj_reader.cpp)
target_include_directories(pcl_mchmm_fuzz_targets SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_include_directories(pcl_mchmm_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pcl_mchmm_fuzz_targets PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(pcl_mchmm_fuzz_targets PUBLIC pcl_mchmm_core ${PCL_LIBRARIES}
                      tinyobjloader::tinyobjloader)

if(PCL_MCHMM_BUILD_TESTS)
  add_executable(replay_corpus replay_corpus.cpp)
  target_link_libraries(replay_corpus PRIVATE pcl_mchmm_fuzz_targets)
  file(GLOB PCL_MCHMM_CORPUS_DIRS LIST_DIRECTORIES true
       ${CMAKE_CURRENT_SOURCE_DIR}/corpus/* ${CMAKE_CURRENT_SOURCE_DIR}/regression/*)
  add_test(NAME fuzz_regression_replay COMMAND replay_corpus ${PCL_MCHMM_CORPUS_DIRS})
  set_tests_properties(fuzz_regression_replay PROPERTIES TIMEOUT 300)
endif()

if(PCL_MCHMM_BUILD_FUZZERS)
  foreach(pair off:fuzzOFF ply:fuzzPLY pcd:fuzzPCD obj:fuzzOBJ conf:fuzzConf signature:fuzzSignaturePCD
               scene_json:fuzzSceneJSON)
    string(REPLACE ":" ";" pair "${pair}")
    list(GET pair 0 target)
    list(GET pair 1 function)
    add_executable(fuzz_${target} fuzz_main.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE PCL_MCHMM_FUZZ_TARGET=${function})
    target_link_libraries(fuzz_${target} PRIVATE pcl_mchmm_fuzz_targets)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
