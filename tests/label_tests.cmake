# Run by ctest (included from the generated <build>/tests/tdvio_test_labels.cmake, after the
# files of gtest_discover_tests): gives every discovered GoogleTest its label and timeout.
# The rows and the timeouts are defined in tests/CMakeLists.txt ("Labels and timeouts");
# this file only applies them. Inputs:
#   TDVIO_TEST_TARGETS             the test executables
#   <target>_TESTS                 the tests discovered in one (undefined if it is not built)
#   TDVIO_TEST_RULES_<target>      label;regex pairs, in the order of the rows
#   TDVIO_TEST_TIMEOUT_<label>     seconds
foreach(tdvio_target IN LISTS TDVIO_TEST_TARGETS)
  if(NOT DEFINED ${tdvio_target}_TESTS)
    continue()  # not built: gtest_discover_tests added a <target>_NOT_BUILT test instead
  endif()
  set(tdvio_rules "${TDVIO_TEST_RULES_${tdvio_target}}")
  list(LENGTH tdvio_rules tdvio_n)
  set(tdvio_i 0)
  while(tdvio_i LESS tdvio_n)
    set(tdvio_hits_${tdvio_i} 0)
    math(EXPR tdvio_i "${tdvio_i} + 2")
  endwhile()
  foreach(tdvio_test IN LISTS ${tdvio_target}_TESTS)
    set(tdvio_label unit)
    set(tdvio_i 0)
    while(tdvio_i LESS tdvio_n)
      math(EXPR tdvio_j "${tdvio_i} + 1")
      list(GET tdvio_rules ${tdvio_j} tdvio_regex)
      if(tdvio_test MATCHES "${tdvio_regex}")
        list(GET tdvio_rules ${tdvio_i} tdvio_label)
        math(EXPR tdvio_hits_${tdvio_i} "${tdvio_hits_${tdvio_i}} + 1")
        break()
      endif()
      math(EXPR tdvio_i "${tdvio_i} + 2")
    endwhile()
    set_tests_properties("${tdvio_test}" PROPERTIES
      LABELS ${tdvio_label} TIMEOUT ${TDVIO_TEST_TIMEOUT_${tdvio_label}})
  endforeach()
  set(tdvio_i 0)
  while(tdvio_i LESS tdvio_n)
    if(tdvio_hits_${tdvio_i} EQUAL 0)
      math(EXPR tdvio_j "${tdvio_i} + 1")
      list(GET tdvio_rules ${tdvio_i} tdvio_label)
      list(GET tdvio_rules ${tdvio_j} tdvio_regex)
      message(WARNING "tests/CMakeLists.txt, TDVIO_TEST_LABELS: the ${tdvio_label} row "
                      "'${tdvio_regex}' of ${tdvio_target} matches none of its tests")
    endif()
    math(EXPR tdvio_i "${tdvio_i} + 2")
  endwhile()
endforeach()
