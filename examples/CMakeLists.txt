# Small programs a user can start from; each is run by CTest on the shared data.
# The same file also builds them against an installed pcl_mchmm (test/consumer does so).
foreach(example describe_and_match register_scans recognize_in_scene)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE pcl_mchmm)
  target_compile_options(${example} PRIVATE -Wall -Wextra)
endforeach()

if(BUILD_TESTING AND PCL_MCHMM_BUILD_TESTS)
  set(data "${PCL_MCHMM_DATA_DIR}")
  add_test(NAME example_describe_and_match
           COMMAND describe_and_match ${data}/tosca/cat0.off ${data}/tosca/cat1.off)
  add_test(NAME example_register_scans
           COMMAND register_scans ${data}/stanford/bunny/bun000.ply ${data}/stanford/bunny/bun045.ply
                   ${data}/stanford/bunny/bun.conf)
  add_test(NAME example_recognize_in_scene
           COMMAND recognize_in_scene ${data}/uwa/chef.pcd ${data}/uwa/rs1.pcd)
  set_tests_properties(example_describe_and_match example_register_scans example_recognize_in_scene
                       PROPERTIES TIMEOUT 600)
  # The README's C++ blocks are excerpts of these examples, so they compile as long as the examples do.
  add_test(NAME readme_code_is_an_example_excerpt
           COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                   -DEXAMPLES=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_excerpt.cmake)
endif()
