find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<module>/<name>_test.cpp becomes its own executable, so one module's
# tests build and run without the others.
file(GLOB_RECURSE TDVIO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_src ${TDVIO_TEST_SOURCES})
  get_filename_component(test_name ${test_src} NAME_WE)
  get_filename_component(test_dir ${test_src} DIRECTORY)
  get_filename_component(test_module ${test_dir} NAME)
  string(REGEX REPLACE "_test$" "" test_stem ${test_name})
  set(target test_${test_module}_${test_stem})
  add_executable(${target} ${test_src})
  target_link_libraries(${target} PRIVATE tdvio::internal GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    TDVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TDVIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    TDVIO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Some tests run the command-line programs: build those first.
  foreach(app tdvio_replay tdvio_eval tdvio_sim tdvio_montecarlo)
    if(TARGET ${app})
      add_dependencies(${target} ${app})
    endif()
  endforeach()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The layering rule of docs/DESIGN.md ("Layers"): passes on the tree, and fails on a file
# with an upward include (the check's own test).
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)
add_test(NAME layering_rejects_upward_include
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DEXTRA_FILE=${CMAKE_CURRENT_SOURCE_DIR}/layering/wrong_include.cpp -DEXTRA_MODULE=state
    -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)
set_tests_properties(layering_rejects_upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "state \\(layer 1\\) includes \"filter/estimator_mode.h\" of filter \\(layer 4\\)")

# The installed package works for a separate consumer project.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install_consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 900)
