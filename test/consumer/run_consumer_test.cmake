# Installs the build tree into a scratch prefix, then checks what a user of the installed module meets:
# an installed app runs from the prefix (install RPATH), the research-harness headers are not installed,
# pkg-config finds the module, and an outside CMake project configures, builds and runs against it,
# examples included.
# Arguments: -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DEXAMPLES_DIR=... -DDATA_DIR=...
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
set(mesh "${DATA_DIR}/models/mushroom.off")
set(run_app "")
set(run_example "")
if(EXISTS "${mesh}") # a real describe run and the example; skipped without the data folder
  set(run_app "${prefix}/bin/mchmm_describe;${mesh};-o;${WORK_DIR}/signatures.pcd;--max-keypoints;3")
  set(run_example "${WORK_DIR}/build/describe_and_match;${mesh};${mesh}")
else()
  message(STATUS "no ${mesh}: the installed app and the example are not run")
endif()
# (Each quoted argument is one command; its semicolons separate the command's arguments.)
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD_DIR};--prefix;${prefix}"
    "${prefix}/bin/mchmm_describe;--help"
    "${run_app}"
    "${CMAKE_COMMAND};-E;env;PKG_CONFIG_PATH=${prefix}/lib/pkgconfig;pkg-config;--exists;--print-errors;pcl_mchmm >= 0.2"
    "${CMAKE_COMMAND};-S;${SOURCE_DIR};-B;${WORK_DIR}/build;-DCMAKE_PREFIX_PATH=${prefix};-DCMAKE_BUILD_TYPE=Release;-DPCL_MCHMM_EXAMPLES_DIR=${EXAMPLES_DIR}"
    "${CMAKE_COMMAND};--build;${WORK_DIR}/build"
    "${WORK_DIR}/build/consumer"
    "${run_example}")
  if(step STREQUAL "")
    continue()
  endif()
  execute_process(COMMAND ${step} RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "step failed (${result}): ${step}\n${out}\n${err}")
  endif()
endforeach()
foreach(harness common/data_directory.h recognition/scene_generator.h evaluation)
  if(EXISTS "${prefix}/include/pcl_mchmm/${harness}")
    message(FATAL_ERROR "the research-harness header ${harness} was installed")
  endif()
endforeach()
message(STATUS "${out}")
