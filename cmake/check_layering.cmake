# The layering rule of docs/DESIGN.md, checked over the project's own includes:
#   - a module includes its own headers and those of lower layers only;
#   - a public header (include/tdvio/...) includes public headers only, so the installed
#     tree is self-contained;
#   - every project include names a header that exists (public: include/tdvio/M/x.h,
#     written "tdvio/M/x.h"; internal: src/M/x.h, written "M/x.h").
# Usage: cmake -DSOURCE_DIR=<repo> [-DEXTRA_FILE=<file> -DEXTRA_MODULE=<module>] -P check_layering.cmake
# EXTRA_FILE is checked as if it were a file of EXTRA_MODULE (the test of the check itself).
cmake_minimum_required(VERSION 3.16)

# Layer of each module: lower numbers are lower layers.
set(TDVIO_LAYER_core 0)
set(TDVIO_LAYER_math 0)
set(TDVIO_LAYER_camera 1)
set(TDVIO_LAYER_state 1)
set(TDVIO_LAYER_propagation 2)
set(TDVIO_LAYER_frontend 2)
set(TDVIO_LAYER_update 3)
set(TDVIO_LAYER_io 3)
set(TDVIO_LAYER_filter 4)
set(TDVIO_LAYER_sim 4)
set(TDVIO_LAYER_pipeline 5)
set(TDVIO_LAYER_calib 5)
set(TDVIO_LAYER_eval 6)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layering: pass -DSOURCE_DIR=<repository root>")
endif()

set(violations "")

# Checks one file that belongs to `module`; `public` is TRUE for an installed header.
function(check_file file module public)
  set(layer_var TDVIO_LAYER_${module})
  if(NOT DEFINED ${layer_var})
    set(violations "${violations}\n  ${file}: module '${module}' has no layer in cmake/check_layering.cmake" PARENT_SCOPE)
    return()
  endif()
  set(my_layer ${${layer_var}})
  file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  set(found "")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*$" "\\1" inc "${line}")
    set(inc_public FALSE)
    if(inc MATCHES "^tdvio/([a-z_]+)/[^/]+\\.h$")
      set(inc_module ${CMAKE_MATCH_1})
      set(inc_public TRUE)
      set(inc_path "${SOURCE_DIR}/include/${inc}")
    elseif(inc MATCHES "^([a-z_]+)/[^/]+\\.h$")
      set(inc_module ${CMAKE_MATCH_1})
      if(NOT DEFINED TDVIO_LAYER_${inc_module})
        continue()  # not one of our modules: a third-party or a test's own header
      endif()
      set(inc_path "${SOURCE_DIR}/src/${inc}")
    else()
      continue()  # a system or third-party header
    endif()
    if(NOT EXISTS "${inc_path}")
      set(found "${found}\n  ${file}: includes \"${inc}\", which is not ${inc_path}")
      continue()
    endif()
    if(public AND NOT inc_public)
      set(found "${found}\n  ${file}: a public header includes the internal header \"${inc}\"")
    endif()
    if(NOT inc_module STREQUAL module)
      set(inc_layer ${TDVIO_LAYER_${inc_module}})
      if(NOT inc_layer LESS my_layer)
        set(found "${found}\n  ${file}: ${module} (layer ${my_layer}) includes \"${inc}\" of ${inc_module} (layer ${inc_layer})")
      endif()
    endif()
  endforeach()
  set(violations "${violations}${found}" PARENT_SCOPE)
endfunction()

file(GLOB_RECURSE public_headers RELATIVE "${SOURCE_DIR}/include/tdvio" "${SOURCE_DIR}/include/tdvio/*.h")
foreach(rel IN LISTS public_headers)
  string(REGEX REPLACE "/.*$" "" module "${rel}")
  check_file("${SOURCE_DIR}/include/tdvio/${rel}" ${module} TRUE)
endforeach()
file(GLOB_RECURSE sources RELATIVE "${SOURCE_DIR}/src" "${SOURCE_DIR}/src/*.h" "${SOURCE_DIR}/src/*.cpp")
foreach(rel IN LISTS sources)
  string(REGEX REPLACE "/.*$" "" module "${rel}")
  check_file("${SOURCE_DIR}/src/${rel}" ${module} FALSE)
endforeach()
if(EXTRA_FILE)
  check_file("${EXTRA_FILE}" ${EXTRA_MODULE} FALSE)
endif()

list(LENGTH public_headers n_public)
list(LENGTH sources n_sources)
if(violations)
  message(FATAL_ERROR "layering violations (docs/DESIGN.md, \"Layers\"):${violations}")
endif()
message(STATUS "layering ok: ${n_public} public headers, ${n_sources} internal files")
