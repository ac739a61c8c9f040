find_package(GTest REQUIRED)
include(GoogleTest)

# ---- Labels and timeouts (ctest -L unit | integration | slow) ---------------------------
# Every test has exactly one label, and the TIMEOUT of its label:
#   unit         fast (seconds): runs no command-line program, reads no real data
#   integration  runs a command-line program, or reads real data (data/ or ../shared/data),
#                e.g. a whole replay of a real dataset
#   slow         anything over ~20 s on a 2-core machine
# `ctest -L unit` runs the fast tests alone; scripts/test.sh runs them all.
#
# To label a new test: a test is `unit` unless a row below says otherwise. A row is
#   "<module>/<name> <label> [<regex>]"
# for the source tests/<module>/<name>_test.cpp, optionally restricted to the GoogleTest
# names (Suite.Name; "Prefix/Suite.Name/param" when parameterised) matching the regular
# expression (no spaces or ';'; a literal dot is written "\\."); the first matching row
# wins. A row that matches no test of a built executable is reported by ctest as a warning,
# so that a renamed test does not lose its label silently. The tests that are not
# GoogleTests are labelled where they are added, at the end of this file.
set(TDVIO_TEST_TIMEOUT_unit 60)
set(TDVIO_TEST_TIMEOUT_integration 300)
set(TDVIO_TEST_TIMEOUT_slow 900)
set(TDVIO_TEST_LABELS
  # They run the command-line programs.
  "calib/batch_euroc integration"
  "eval/eval_cli integration"
  "eval/montecarlo_cli integration"
  "pipeline/replay_cli integration"
  "pipeline/rendered_replay integration"
  "pipeline/damaged_recording integration"
  "calib/tdicp_cli integration"
  "calib/tdicp_encoder_cli integration"
  # Two 15 s simulated recordings through the spline batch (~10 s CPU, 1 min on a busy machine).
  "calib/batch_spline slow ^BatchSpline\\.RecoversTdAndExtrinsicsOnSimulatedBoardRecordings$"
  # They read real data (test_support/shared_data.h).
  "camera/camera_model integration ^CameraModel\\.UndistortsEveryRealEurocDetection$"
  "eval/trajectory_error integration ^TrajectoryError\\.RealEurocGroundTruthAgainstItselfTransformed$"
  "filter/estimator integration ^Estimator\\.EurocImuAprilTdNearZeroAndInjectedShiftRecovered$"
  "filter/static_start integration"
  # Two rendered sequences of 118 frames, each detected both ways (~25 s under load).
  "frontend/aprilgrid_detector slow ^AprilGridDetector\\.RegionOfInterestGivesWholeImageCornersOnRenderedSequences$"
  "frontend/aprilgrid_detector integration ^AprilGridDetector\\.(BoardLayoutMatchesLandmarksCsv|KalibrYamlGridHasTheDetectorsLayout|EurocPhotosFindAtLeast29TagsWithConsistentCorners)$"
  "frontend/apriltag_detector integration ^AprilTagDetector\\.(NasaFlickr|Duckietown)"
  "frontend/klt_tracker integration ^KltTracker\\.(RansacRejectsAnIndependentlyMovingBlock|EurocMicroTracksSurviveAndAgreeWithGroundTruth)$"
  "io/dataset integration ^(ReadDataset\\.|Shared/RoundTrip\\.)"
  "io/kalibr integration ^(KalibrCamchain\\.(ReferenceCamchainOfEurocImuApril|IntrinsicsOnlyFilesHaveNoExtrinsics)|KalibrImu\\.SharedImuFiles|AprilGrid\\.CornersMatchLandmarksCsvOfEurocImuApril|EurocSensor\\.CameraSensorYamlIsTheInverseOfTheReferenceCamchain)$"
  "io/true_calibration integration ^LoadTrueCalibration\\.SharedOpenVinsTruth$"
  "io/tum integration ^Tum\\.ReadsEurocGroundTruth$"
  "pipeline/streaming_estimator integration ^StreamingEstimator\\.(RealEurocImuApril|OpenVinsCorridor)AgreesWithTheDeterministicReplay$"
  "update/msckf_updater_vio integration ^MsckfVio\\.(OpenVinsCorridorRecoversTimeOffset|EurocV101TracksInjectedShift)$"
)
if(TDVIO_HAVE_LCM)
  # The real LCM tools over tcpq:// (hub, logger, player, the node): 10-40 s each.
  list(APPEND TDVIO_TEST_LABELS "lcm/live_tools slow")
endif()

# Every tests/<module>/<name>_test.cpp becomes its own executable, so one module's
# tests build and run without the others.
file(GLOB_RECURSE TDVIO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_src ${TDVIO_TEST_SOURCES})
  get_filename_component(test_name ${test_src} NAME_WE)
  get_filename_component(test_dir ${test_src} DIRECTORY)
  get_filename_component(test_module ${test_dir} NAME)
  string(REGEX REPLACE "_test$" "" test_stem ${test_name})
  set(target test_${test_module}_${test_stem})
  if(test_module STREQUAL "lcm" AND NOT TDVIO_HAVE_LCM)
    continue()  # tests/lcm/: the LCM node, built only with LCM
  endif()
  add_executable(${target} ${test_src})
  target_link_libraries(${target} PRIVATE tdvio::internal GTest::gtest GTest::gtest_main)
  if(test_module STREQUAL "lcm")
    target_link_libraries(${target} PRIVATE tdvio_lcm)
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    TDVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TDVIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    TDVIO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Some tests run the command-line programs: build those first.
  foreach(app tdvio_replay tdvio_eval tdvio_sim tdvio_montecarlo tdvio_lcm_node tdvio_to_lcmlog tdvio_lcmlog_summary)
    if(TARGET ${app})
      add_dependencies(${target} ${app})
    endif()
  endforeach()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
  list(APPEND TDVIO_TEST_TARGETS ${target})
  set(TDVIO_TEST_TARGET_OF_${test_module}/${test_stem} ${target})
endforeach()

# The labels of the GoogleTests, whose names are known only after the build: ctest includes
# this generated script after the discovered tests, and tests/label_tests.cmake applies the
# rows to each executable's list of tests (<target>_TESTS).
set(label_script "# Generated from TDVIO_TEST_LABELS in tests/CMakeLists.txt.\n")
foreach(label unit integration slow)
  string(APPEND label_script "set(TDVIO_TEST_TIMEOUT_${label} ${TDVIO_TEST_TIMEOUT_${label}})\n")
endforeach()
string(APPEND label_script "set(TDVIO_TEST_TARGETS ${TDVIO_TEST_TARGETS})\n")
foreach(row IN LISTS TDVIO_TEST_LABELS)
  string(REGEX MATCHALL "[^ ]+" fields "${row}")
  list(LENGTH fields n)
  if(n LESS 2 OR n GREATER 3)
    message(FATAL_ERROR "TDVIO_TEST_LABELS: bad row '${row}'")
  endif()
  list(GET fields 0 source)
  list(GET fields 1 label)
  set(regex ".")
  if(n EQUAL 3)
    list(GET fields 2 regex)
  endif()
  if(NOT DEFINED TDVIO_TEST_TIMEOUT_${label})
    message(FATAL_ERROR "TDVIO_TEST_LABELS: row '${row}': unknown label '${label}'")
  endif()
  if(NOT DEFINED TDVIO_TEST_TARGET_OF_${source})
    message(FATAL_ERROR "TDVIO_TEST_LABELS: row '${row}': no tests/${source}_test.cpp")
  endif()
  string(APPEND label_script
    "list(APPEND TDVIO_TEST_RULES_${TDVIO_TEST_TARGET_OF_${source}} ${label} [==[${regex}]==])\n")
endforeach()
string(APPEND label_script "include(\"${CMAKE_CURRENT_SOURCE_DIR}/label_tests.cmake\")\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tdvio_test_labels.cmake "${label_script}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/tdvio_test_labels.cmake)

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
set_tests_properties(layering layering_rejects_upward_include PROPERTIES
  LABELS unit TIMEOUT ${TDVIO_TEST_TIMEOUT_unit})

# The installed package works for a separate consumer project.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install_consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.cmake)
# Configures, builds and installs a consumer project: 46 s on an idle 2-core machine, 188 s
# on a loaded one, hence slow (integration's 300 s would be too close).
set_tests_properties(install_consumer PROPERTIES
  LABELS slow TIMEOUT ${TDVIO_TEST_TIMEOUT_slow})
