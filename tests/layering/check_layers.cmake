# The layering check (DESIGN.md section 3): every project include of a file under src/ or
# fitters/ must name a layer that the file's own layer may use. Layers, bottom up:
#   model -> data -> sim -> estimation (fitters/) -> validation -> report -> app,
# with two narrower rules: sim uses the model alone, and validation compares parameter sets
# and runs without fitting (it does not reach into estimation).
# Usage: cmake -DROOT=<tree holding src/ and fitters/> -P check_layers.cmake
# Exits non-zero, listing every offending include with file and line.
cmake_minimum_required(VERSION 3.20)
if(NOT DEFINED ROOT)
  message(FATAL_ERROR "check_layers: set -DROOT=<source tree>")
endif()

# The layer of a path: the layer of the first "prefix;layer" pair whose prefix starts it.
function(layer_of path out)
  foreach(pair IN LISTS ARGN)
    string(REPLACE ":" ";" pair "${pair}")
    list(GET pair 0 prefix)
    list(GET pair 1 layer)
    string(FIND "${path}" "${prefix}" at)
    if(at EQUAL 0)
      set(${out} ${layer} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  set(${out} "" PARENT_SCOPE)
endfunction()

# Where files live (relative to ROOT), and what includes name (from the include roots).
set(file_folders src/model/:model src/data/:data src/sim/:sim fitters/:estimation
    src/validation/:validation src/report/:report src/export/:report src/app/:app)
set(include_folders model/:model mvemcal/:model data/:data sim/:sim fitters/:estimation
    validation/:validation report/:report export/:report app/:app)

set(allowed_model model)
set(allowed_data model data)
set(allowed_sim model sim)
set(allowed_estimation model data sim estimation)
set(allowed_validation model data sim validation)
set(allowed_report model data sim estimation validation report)
set(allowed_app model data sim estimation validation report app)

file(GLOB_RECURSE files RELATIVE "${ROOT}" "${ROOT}/src/*.h" "${ROOT}/src/*.cc"
     "${ROOT}/fitters/*.h" "${ROOT}/fitters/*.cc")
set(errors "")
set(checked 0)
foreach(rel IN LISTS files)
  layer_of("${rel}" layer ${file_folders})
  if(layer STREQUAL "")
    string(APPEND errors "${rel}: not in any layer's folder\n")
    continue()
  endif()
  file(STRINGS "${ROOT}/${rel}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  file(READ "${ROOT}/${rel}" text)
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" inc "${line}")
    layer_of("${inc}" target ${include_folders})
    math(EXPR checked "${checked} + 1")
    if(target STREQUAL "")
      string(APPEND errors "${rel}: #include \"${inc}\" names no layer (write it from its layer's folder: model/..., data/..., sim/..., fitters/..., validation/..., report/..., app/...)\n")
    elseif(NOT target IN_LIST allowed_${layer})
      string(FIND "${text}" "${line}" at)
      string(SUBSTRING "${text}" 0 ${at} before)
      string(REGEX MATCHALL "\n" breaks "${before}")
      list(LENGTH breaks number)
      math(EXPR number "${number} + 1")
      string(APPEND errors "${rel}:${number}: the ${layer} layer includes \"${inc}\" of the ${target} layer\n")
    endif()
  endforeach()
endforeach()
list(LENGTH files n)
if(NOT errors STREQUAL "")
  message(FATAL_ERROR "layering check failed:\n${errors}")
endif()
message(STATUS "layering check: ${n} files, ${checked} project includes, every one in its layer")
