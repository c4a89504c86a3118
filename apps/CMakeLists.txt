find_package(nlohmann_json 3 REQUIRED)
# One command-line parser for every app (Boost is already a dependency through PCL).
find_package(Boost REQUIRED COMPONENTS program_options)

# Shared helpers of the apps (mesh loading, CLI settings, JSON, gnuplot plots).
add_library(pcl_mchmm_app_common STATIC common/app_common.cpp)
# The apps call PCL's PCD/PLY writers and its voxel grid themselves; the library links
# those components privately, so they are named here.
target_link_libraries(pcl_mchmm_app_common PUBLIC pcl_mchmm ${PCL_IO_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                      nlohmann_json::nlohmann_json Boost::program_options)
target_include_directories(pcl_mchmm_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_options(pcl_mchmm_app_common PRIVATE -Wall -Wextra)

# pcl_mchmm_add_app(<name> SOURCES <files...> LIBS <targets...>)
function(pcl_mchmm_add_app name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pcl_mchmm pcl_mchmm_app_common ${ARG_LIBS})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

pcl_mchmm_add_app(mchmm_describe SOURCES mchmm_describe.cpp)
pcl_mchmm_add_app(mchmm_eval_tosca SOURCES mchmm_eval_tosca.cpp LIBS pcl_mchmm_evaluation)
pcl_mchmm_add_app(mchmm_make_scenes SOURCES mchmm_make_scenes.cpp)
pcl_mchmm_add_app(mchmm_make_multiview SOURCES mchmm_make_multiview.cpp)
pcl_mchmm_add_app(mchmm_match SOURCES mchmm_match.cpp)

# mchmm_register: the only app that renders (--screenshot), so only it links PCL's visualization (VTK
# rendering). Without it the app builds all the same and --screenshot says why it cannot render.
pcl_mchmm_add_app(mchmm_register SOURCES mchmm_register.cpp LIBS pcl_mchmm_evaluation)
find_package(PCL 1.13 QUIET COMPONENTS visualization)
if(PCL_VISUALIZATION_FOUND)
  target_link_libraries(mchmm_register PRIVATE ${PCL_VISUALIZATION_LIBRARIES})
  target_compile_definitions(mchmm_register PRIVATE PCL_MCHMM_HAVE_VISUALIZATION=1)
else()
  target_compile_definitions(mchmm_register PRIVATE PCL_MCHMM_HAVE_VISUALIZATION=0)
endif()

# Recognition (issue #7). mchmm_recognize draws (--screenshot), so it links visualization like mchmm_register.
pcl_mchmm_add_app(mchmm_eval_recognition SOURCES mchmm_eval_recognition.cpp LIBS pcl_mchmm_evaluation)
pcl_mchmm_add_app(mchmm_recognize SOURCES mchmm_recognize.cpp)
if(PCL_VISUALIZATION_FOUND)
  target_link_libraries(mchmm_recognize PRIVATE ${PCL_VISUALIZATION_LIBRARIES})
  target_compile_definitions(mchmm_recognize PRIVATE PCL_MCHMM_HAVE_VISUALIZATION=1)
else()
  target_compile_definitions(mchmm_recognize PRIVATE PCL_MCHMM_HAVE_VISUALIZATION=0)
endif()
