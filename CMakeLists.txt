cmake_minimum_required(VERSION 3.16)
project(tdvio VERSION 0.1.0 LANGUAGES CXX)

# Options ---------------------------------------------------------------------
option(TDVIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TDVIO_BUILD_APPS "Build the command-line programs" ON)
option(TDVIO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# AVX2 + FMA for Eigen's kernels (the MSCKF update is ~40% faster: docs/RESULTS.md,
# "Speed"), used only if the compiler takes the flags and the building machine's CPU
# has both. The flags are PUBLIC: code using tdvio::tdvio must compile Eigen with the same
# vector width, or the alignment of fixed-size Eigen members in tdvio's structs differs.
option(TDVIO_AVX2 "Compile with -mavx2 -mfma when the build machine supports them" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

# Dependencies (all from Debian packages; see scripts/install_deps.sh) ------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)  # Eigen::all, Eigen::seq (3.4)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(Threads REQUIRED)
# Ceres (with SuiteSparse/CHOLMOD, as Debian builds it): the fits of TD-ICP and the batch
# calibration (src/calib/). Private: users of tdvio::tdvio do not see it.
find_package(Ceres REQUIRED)
# LCM (Debian liblcm-dev, liblcm-bin): the live node (src/lcm/, apps lcm_node and
# to_lcmlog). Optional: without it the library, the other apps and tests build as before.
# Debian's lcm.pc needs glib's development files, so the library and lcm-gen are found
# directly.
option(TDVIO_BUILD_LCM "Build the LCM node (needs liblcm-dev and lcm-gen)" ON)
set(TDVIO_HAVE_LCM OFF)
if(TDVIO_BUILD_LCM)
  find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp)
  find_library(LCM_LIBRARY lcm)
  find_program(LCM_GEN lcm-gen)
  if(LCM_INCLUDE_DIR AND LCM_LIBRARY AND LCM_GEN)
    set(TDVIO_HAVE_LCM ON)
  else()
    message(STATUS "tdvio: LCM not found (liblcm-dev, lcm-gen): the LCM node is not built")
  endif()
endif()

# The library ---------------------------------------------------------------------
# Sources are globbed per module directory (src/<module>/*.cpp); headers live in
# include/tdvio/<module>/ and tests in tests/<module>/ mirror them.
file(GLOB_RECURSE TDVIO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
# src/lcm/ is the separate tdvio_lcm library below: the core library does not depend on LCM.
list(FILTER TDVIO_SOURCES EXCLUDE REGEX "/src/lcm/")
# Shared, so that the private dependencies (yaml-cpp, apriltag) stay private to users.
add_library(tdvio SHARED ${TDVIO_SOURCES})
add_library(tdvio::tdvio ALIAS tdvio)
target_compile_features(tdvio PUBLIC cxx_std_17)
set_target_properties(tdvio PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
target_compile_options(tdvio PRIVATE -Wall -Wextra -Wpedantic)
if(TDVIO_AVX2)
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
  check_cxx_source_runs("
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1;
    }" TDVIO_CPU_HAS_AVX2_FMA)
  unset(CMAKE_REQUIRED_FLAGS)
  if(TDVIO_CPU_HAS_AVX2_FMA)
    target_compile_options(tdvio PUBLIC -mavx2 -mfma)
    # GCC 12 reports the _mm256_undefined_pd of its own avxintrin.h, used by Eigen's
    # packet code, as "may be used uninitialized" in every file: a known false positive.
    target_compile_options(tdvio PRIVATE -Wno-maybe-uninitialized)
    message(STATUS "tdvio: AVX2 + FMA enabled")
  else()
    message(STATUS "tdvio: AVX2 + FMA not available on this machine; generic x86-64 build")
  endif()
endif()
# include/tdvio/ holds the public API (installed); src/<module>/ the internal headers beside
# their sources (docs/DESIGN.md, "Public API"). The in-tree programs and tests also use the
# internals, through tdvio::internal.
target_include_directories(tdvio
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
add_library(tdvio_internal INTERFACE)
add_library(tdvio::internal ALIAS tdvio_internal)
target_include_directories(tdvio_internal INTERFACE ${PROJECT_SOURCE_DIR}/src)
# Ceres too: some internal headers (src/calib/batch_*terms.h) declare Ceres cost functions,
# which their tests evaluate.
target_link_libraries(tdvio_internal INTERFACE tdvio yaml-cpp Ceres::ceres)
target_link_libraries(tdvio
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE yaml-cpp)
target_link_libraries(tdvio PRIVATE PkgConfig::APRILTAG Ceres::ceres)

# The LCM node's library: message conversion, the node, the log writer (src/lcm/), over
# the C++ bindings that lcm-gen makes from lcm/*.lcm at build time (into the build tree,
# included as <tdvio/<type>.hpp>; nothing generated is committed).
set(TDVIO_LCM_APPS lcm_node to_lcmlog lcmlog_summary lcm_burst)
if(TDVIO_HAVE_LCM)
  file(GLOB TDVIO_LCM_TYPES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lcm/*.lcm)
  set(TDVIO_LCM_GEN_DIR ${PROJECT_BINARY_DIR}/lcm_gen)
  set(TDVIO_LCM_HEADERS "")
  foreach(type_file ${TDVIO_LCM_TYPES})
    get_filename_component(type_name ${type_file} NAME_WE)
    list(APPEND TDVIO_LCM_HEADERS ${TDVIO_LCM_GEN_DIR}/tdvio/${type_name}.hpp)
  endforeach()
  add_custom_command(OUTPUT ${TDVIO_LCM_HEADERS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${TDVIO_LCM_GEN_DIR}
    COMMAND ${LCM_GEN} --cpp --cpp-hpath ${TDVIO_LCM_GEN_DIR} ${TDVIO_LCM_TYPES}
    DEPENDS ${TDVIO_LCM_TYPES}
    COMMENT "lcm-gen --cpp lcm/*.lcm"
    VERBATIM)
  file(GLOB TDVIO_LCM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/lcm/*.cpp)
  add_library(tdvio_lcm STATIC ${TDVIO_LCM_SOURCES} ${TDVIO_LCM_HEADERS})
  set_target_properties(tdvio_lcm PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(tdvio_lcm PRIVATE -Wall -Wextra)
  if(TDVIO_CPU_HAS_AVX2_FMA)
    target_compile_options(tdvio_lcm PRIVATE -Wno-maybe-uninitialized)
  endif()
  target_include_directories(tdvio_lcm PUBLIC ${TDVIO_LCM_GEN_DIR} ${LCM_INCLUDE_DIR})
  target_link_libraries(tdvio_lcm PUBLIC tdvio::internal ${LCM_LIBRARY})
endif()

# Apps: apps/<name>.cpp -> tdvio_<name> ------------------------------------------
if(TDVIO_BUILD_APPS)
  file(GLOB TDVIO_APPS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/*.cpp)
  foreach(app_src ${TDVIO_APPS})
    get_filename_component(app_name ${app_src} NAME_WE)
    if(app_name IN_LIST TDVIO_LCM_APPS AND NOT TDVIO_HAVE_LCM)
      continue()
    endif()
    add_executable(tdvio_${app_name} ${app_src})
    target_link_libraries(tdvio_${app_name} PRIVATE tdvio::internal)
    if(app_name IN_LIST TDVIO_LCM_APPS)
      target_link_libraries(tdvio_${app_name} PRIVATE tdvio_lcm)
    endif()
    target_compile_options(tdvio_${app_name} PRIVATE -Wall -Wextra)
    if(TDVIO_CPU_HAS_AVX2_FMA)
      target_compile_options(tdvio_${app_name} PRIVATE -Wno-maybe-uninitialized)
    endif()
    target_compile_definitions(tdvio_${app_name} PRIVATE
      TDVIO_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
    set_target_properties(tdvio_${app_name} PROPERTIES
      INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
    install(TARGETS tdvio_${app_name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endforeach()
endif()

if(TDVIO_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    file(GLOB TDVIO_BENCHES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/benchmarks/*.cpp)
    foreach(bench_src ${TDVIO_BENCHES})
      get_filename_component(bench_name ${bench_src} NAME_WE)
      add_executable(tdvio_bench_${bench_name} ${bench_src})
      target_link_libraries(tdvio_bench_${bench_name} PRIVATE tdvio::internal benchmark::benchmark)
      target_compile_definitions(tdvio_bench_${bench_name} PRIVATE
        TDVIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
    endforeach()
  endif()
endif()

# Tests: tests/<module>/<name>_test.cpp -> test_<module>_<name> --------------------
if(TDVIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Install + package config (find_package(tdvio) -> tdvio::tdvio) ------------------
include(CMakePackageConfigHelpers)
install(TARGETS tdvio EXPORT tdvioTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/tdvio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# Plotting and evaluation scripts: tdvio_replay --plots finds them at
# <bin>/../share/tdvio/tools once installed (the source tree's tools/ in a build tree).
install(DIRECTORY tools/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tdvio/tools
  FILES_MATCHING PATTERN "*.py")
install(EXPORT tdvioTargets NAMESPACE tdvio:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tdvio)
configure_package_config_file(cmake/tdvioConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/tdvioConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tdvio)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tdvioConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tdvioConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/tdvioConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tdvio)
