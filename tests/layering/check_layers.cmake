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

# The layer a file lives in, from its path relative to ROOT.
function(file_layer rel out)
  foreach(pair "src/model/;model" "src/data/;data" "src/sim/;sim" "fitters/;estimation"
               "src/validation/;validation" "src/report/;report" "src/export/;report"
               "src/app/;app")
    list(GET pair 0 prefix)
    list(GET pair 1 layer)
    string(FIND "${rel}" "${prefix}" at)
    if(at EQUAL 0)
      set(${out} ${layer} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  set(${out} "" PARENT_SCOPE)
endfunction()

# The layer an include names, from its first path components.
function(include_layer inc out)
  foreach(pair "model/;model" "mvemcal/;model" "data/;data" "sim/;sim" "fitters/;estimation"
               "validation/;validation" "report/;report" "export/;report" "app/;app")
    list(GET pair 0 prefix)
    list(GET pair 1 layer)
    string(FIND "${inc}" "${prefix}" at)
    if(at EQUAL 0)
      set(${out} ${layer} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  set(${out} "" PARENT_SCOPE)
endfunction()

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
  file_layer("${rel}" layer)
  if(layer STREQUAL "")
    string(APPEND errors "${rel}: not in any layer's folder\n")
    continue()
  endif()
  file(STRINGS "${ROOT}/${rel}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  file(READ "${ROOT}/${rel}" text)
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" inc "${line}")
    include_layer("${inc}" target)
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
