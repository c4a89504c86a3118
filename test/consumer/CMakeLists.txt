# A tiny outside project that uses an installed pcl_mchmm exactly as a PCL user would.
cmake_minimum_required(VERSION 3.16)
project(pcl_mchmm_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_mchmm 0.2 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pcl_mchmm::pcl_mchmm)

# The examples, built as a user builds them: against the installed package only.
if(PCL_MCHMM_EXAMPLES_DIR)
  foreach(example describe_and_match register_scans recognize_in_scene)
    add_executable(${example} ${PCL_MCHMM_EXAMPLES_DIR}/${example}.cpp)
    target_link_libraries(${example} PRIVATE pcl_mchmm::pcl_mchmm)
  endforeach()
endif()
