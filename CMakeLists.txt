cmake_minimum_required(VERSION 3.16)
# LANGUAGES C CXX is required on Debian 12: PCL pulls VTK 9.1, whose config references MPI::MPI_C, and FindMPI
# only creates that target when C is enabled (see ../shared/docs/pcl_notes.md §6).
project(pcl_mchmm VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The standard BUILD_TESTING switch (what packagers set) and the module's own both have to be ON.
option(BUILD_TESTING "Build the tests" ON)
option(PCL_MCHMM_BUILD_TESTS "Build the GoogleTest suite (also needs BUILD_TESTING)" ON)
option(PCL_MCHMM_BUILD_APPS "Build the command-line apps" ON)
option(PCL_MCHMM_BUILD_EXAMPLES "Build the examples (run by CTest when tests are built)" ON)
option(PCL_MCHMM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(PCL_MCHMM_USE_CCACHE "Use ccache when it is installed" ON)

# Installed programs find the installed library wherever the prefix is: a relative RPATH
# ($ORIGIN/../lib), so a prefix can also be moved after installation.
include(GNUInstallDirs)
file(RELATIVE_PATH PCL_MCHMM_BIN_TO_LIB "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/${PCL_MCHMM_BIN_TO_LIB}")

# Hardening (issue #21). SANITIZE: GCC's or clang's ASan + UBSan (float-cast-overflow too)
# over everything built, any error fatal; CI builds and tests with it. FUZZERS: the
# libFuzzer targets under fuzz/ (clang only; implies the sanitizers plus coverage).
option(PCL_MCHMM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PCL_MCHMM_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
# The one setting through which every test, benchmark and app finds the shared data. The environment variable
# of the same name overrides it at run time.
set(PCL_MCHMM_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "Benchmark data directory")

if(PCL_MCHMM_USE_CCACHE)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  endif()
endif()

if(PCL_MCHMM_SANITIZE OR PCL_MCHMM_BUILD_FUZZERS)
  # -g1 (line tables) is enough for a report's file:line, at about half the compile time
  # of -g on these template-heavy sources.
  add_compile_options(-fsanitize=address,undefined -fsanitize=float-cast-overflow
                      -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  # Eigen switches to its own offset-pointer aligned malloc when __SANITIZE_ADDRESS__ is
  # defined, while Debian's uninstrumented PCL frees Eigen storage with plain free(): the
  # two copies of the inline allocator then disagree across the library boundary (ASan
  # "free on address which was not malloc()-ed" inside PCL's SHOT and RANSAC). glibc's
  # malloc is 16-byte aligned, which is all Eigen asks for here, so keep PCL's choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PCL_MCHMM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PCL_MCHMM_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# OBJ files are read by tinyobjloader: PCL's OBJReader is not safe on hostile input
# (issue #21; io/checked_io.h says how it fails).
find_package(tinyobjloader REQUIRED)
find_package(OpenMP COMPONENTS CXX)
# The PCL components the library uses (src/CMakeLists.txt says which are PUBLIC); the apps
# add visualization on their own. In PCL's dependency order: PCLConfig gives each
# component's imported target only the dependencies found before it.
find_package(PCL 1.13 REQUIRED
             COMPONENTS common kdtree octree search sample_consensus filters io features ml segmentation
                        surface registration recognition)

# Open3D (libopen3d-dev) is a comparison only: the multi-view benchmark's "open3d" baseline
# (issue #18). The library never links it; without it that baseline reports that it is missing.
option(PCL_MCHMM_WITH_OPEN3D "Build the Open3D baseline of the multi-view benchmark when Open3D is found" ON)
if(PCL_MCHMM_WITH_OPEN3D)
  find_package(Open3D QUIET)
  if(Open3D_FOUND)
    message(STATUS "Open3D ${Open3D_VERSION}: the multi-view benchmark has its open3d baseline")
  else()
    message(STATUS "Open3D not found: the multi-view benchmark has no open3d baseline")
  endif()
endif()

add_subdirectory(src)

if(PCL_MCHMM_BUILD_APPS)
  add_subdirectory(apps)
endif()

if(BUILD_TESTING AND PCL_MCHMM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(test)
endif()
if(PCL_MCHMM_BUILD_TESTS OR PCL_MCHMM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# After enable_testing(), so that CTest runs them.
if(PCL_MCHMM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(PCL_MCHMM_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: benchmarks are not built")
  endif()
endif()

# --- install + exported package config: find_package(pcl_mchmm) / pcl_mchmm::pcl_mchmm -------------------
include(CMakePackageConfigHelpers)
# The research harness (the data folder lookup, the benchmark scene generator and the evaluation
# protocols) is not public API.
install(DIRECTORY include/pcl_mchmm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "data_directory.h" EXCLUDE
        PATTERN "scene_generator.h" EXCLUDE
        PATTERN "evaluation" EXCLUDE)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/pcl_mchmm/pcl_mchmm_exports.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pcl_mchmm)
install(TARGETS pcl_mchmm_core pcl_mchmm EXPORT pcl_mchmmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pcl_mchmmTargets NAMESPACE pcl_mchmm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_mchmm)
configure_package_config_file(cmake/pcl_mchmmConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmmConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_mchmm)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmmConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmmConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_mchmm)

# pkg-config: pkg-config --cflags --libs pcl_mchmm (for build systems other than CMake).
# Relative to the .pc file itself, so the file stays right under `cmake --install --prefix P`.
file(RELATIVE_PATH PCL_MCHMM_PC_TO_PREFIX "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
configure_file(cmake/pcl_mchmm.pc.in ${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmm.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_mchmm.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# API reference of the public headers (docs/Doxyfile): `cmake --build BUILD --target doc`; CTest fails on any
# doxygen warning.
find_program(DOXYGEN_PROGRAM doxygen)
if(DOXYGEN_PROGRAM)
  set(PCL_MCHMM_DOXYGEN_COMMAND ${CMAKE_COMMAND} -E env PCL_MCHMM_DOXYGEN_OUTPUT=${CMAKE_CURRENT_BINARY_DIR}/doc
      ${DOXYGEN_PROGRAM} docs/Doxyfile)
  add_custom_target(doc COMMAND ${PCL_MCHMM_DOXYGEN_COMMAND} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    COMMENT "API reference in ${CMAKE_CURRENT_BINARY_DIR}/doc/html")
  if(BUILD_TESTING AND PCL_MCHMM_BUILD_TESTS)
    add_test(NAME doxygen_no_warnings COMMAND ${PCL_MCHMM_DOXYGEN_COMMAND} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
else()
  message(STATUS "doxygen not found: no API reference target, no doxygen test")
endif()
