# The installed package from a consumer's side: installs the built tree into a private
# prefix, then
#   1. every installed header compiles on its own, with only what find_package(tdvio) finds;
#   2. examples/consumer (find_package(tdvio REQUIRED), tdvio::tdvio) builds and runs over
#      data/euroc_imu_april and prints td with its sigma, through the Estimator and through
#      the StreamingEstimator (--streaming, two producer threads);
#   3. the installed apps run (RPATH) and tdvio_replay --plots finds its script.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
if(EXISTS ${WORK_DIR}/prefix/include/tdvio/state OR EXISTS ${WORK_DIR}/prefix/include/tdvio/math)
  message(FATAL_ERROR "internal headers were installed")
endif()

# 1. One translation unit per installed header.
file(GLOB_RECURSE headers RELATIVE ${WORK_DIR}/prefix/include ${WORK_DIR}/prefix/include/tdvio/*.h)
list(LENGTH headers n_headers)
if(n_headers LESS 10)
  message(FATAL_ERROR "only ${n_headers} headers installed")
endif()
set(hdir ${WORK_DIR}/headers)
set(sources "")
foreach(h IN LISTS headers)
  string(MAKE_C_IDENTIFIER "${h}" id)
  file(WRITE ${hdir}/${id}.cpp "#include <${h}>\n#include <${h}>  // include guard\n")
  list(APPEND sources ${id}.cpp)
endforeach()
file(WRITE ${hdir}/main.cpp "int main() { return 0; }\n")
file(WRITE ${hdir}/CMakeLists.txt "cmake_minimum_required(VERSION 3.16)
project(tdvio_headers LANGUAGES CXX)
find_package(tdvio REQUIRED)
add_executable(headers main.cpp ${sources})
target_compile_options(headers PRIVATE -Wall -Wextra -Werror)
target_link_libraries(headers PRIVATE tdvio::tdvio)
")
execute_process(COMMAND ${CMAKE_COMMAND} -S ${hdir} -B ${hdir}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the header check failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${hdir}/build -j 2 RESULT_VARIABLE rc
  OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "an installed header does not compile on its own:\n${out}\n${err}")
endif()
message(STATUS "${n_headers} installed headers compile on their own")

# 2. The consumer example.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring examples/consumer failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building examples/consumer failed (${rc})")
endif()
set(data ${SOURCE_DIR}/data/euroc_imu_april)
# Once through the Estimator, once through the StreamingEstimator from two producer threads.
foreach(path "" "--streaming")
  execute_process(COMMAND ${WORK_DIR}/build/consumer --dataset ${data}
    --config ${SOURCE_DIR}/config/map_board.yaml ${path} RESULT_VARIABLE rc OUTPUT_VARIABLE out
    ERROR_VARIABLE err)
  message(STATUS "consumer ${path} printed:\n${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "examples/consumer ${path} failed (${rc})")
  endif()
  if(path STREQUAL "--streaming" AND NOT out MATCHES "streaming: [0-9]+ IMU samples")
    message(FATAL_ERROR "examples/consumer --streaming did not use the streaming estimator")
  endif()
  # The recording is hardware-synchronised: td within 0.2 ms of 0, with a sigma below 0.1 ms.
  if(NOT out MATCHES "td = (-?[0-9.]+) \\+- ([0-9.]+) ms")
    message(FATAL_ERROR "examples/consumer ${path} did not print td")
  endif()
  set(td_ms ${CMAKE_MATCH_1})
  set(sigma_ms ${CMAKE_MATCH_2})
  if(td_ms GREATER 0.2 OR td_ms LESS -0.2 OR sigma_ms GREATER 0.1 OR NOT sigma_ms GREATER 0)
    message(FATAL_ERROR "examples/consumer ${path}: td ${td_ms} +- ${sigma_ms} ms, expected |td| < 0.2 ms, 0 < sigma < 0.1 ms")
  endif()
endforeach()

# 3. The installed apps.
if(NOT EXISTS ${WORK_DIR}/prefix/share/tdvio/tools/plot_run.py)
  message(FATAL_ERROR "share/tdvio/tools/plot_run.py was not installed")
endif()
execute_process(COMMAND ${WORK_DIR}/prefix/bin/tdvio_replay --help RESULT_VARIABLE rc
  OUTPUT_VARIABLE help_out ERROR_VARIABLE help_err)
if(NOT rc EQUAL 0 OR NOT "${help_out}${help_err}" MATCHES "--plots")
  message(FATAL_ERROR "the installed tdvio_replay --help failed (${rc}): ${help_err}")
endif()
