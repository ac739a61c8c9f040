# Installs the built tree into a private prefix, then configures, builds and runs a tiny
# consumer project that uses find_package(tdvio REQUIRED) and links tdvio::tdvio.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
# The installed apps run (RPATH) and tdvio_replay --plots finds its script in the prefix.
if(NOT EXISTS ${WORK_DIR}/prefix/share/tdvio/tools/plot_run.py)
  message(FATAL_ERROR "share/tdvio/tools/plot_run.py was not installed")
endif()
execute_process(COMMAND ${WORK_DIR}/prefix/bin/tdvio_replay --help RESULT_VARIABLE rc
  OUTPUT_VARIABLE help_out ERROR_VARIABLE help_err)
if(NOT rc EQUAL 0 OR NOT "${help_out}${help_err}" MATCHES "--plots")
  message(FATAL_ERROR "the installed tdvio_replay --help failed (${rc}): ${help_err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/install/consumer -B ${WORK_DIR}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer project failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer project failed (${rc})")
endif()
execute_process(COMMAND ${WORK_DIR}/build/tdvio_consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "consumer printed: ${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer program failed (${rc})")
endif()
if(NOT out MATCHES "tdvio consumer ok")
  message(FATAL_ERROR "the consumer program did not print its check line")
endif()
