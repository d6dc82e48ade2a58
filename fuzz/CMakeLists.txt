# libFuzzer targets (clang, the `fuzz` preset): one per parser a user's file or option
# reaches, each linking only the layers that input goes through. scripts/fuzz runs each with
# its seed corpus (the bundled files and fuzz/regressions/<target>).
function(mvemcal_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN} mvemcal_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE MVEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()

add_custom_target(fuzzers)
mvemcal_fuzzer(fuzz_dyno_log mvemcal_data)
mvemcal_fuzzer(fuzz_units mvemcal_model)
mvemcal_fuzzer(fuzz_expression mvemcal_model)
mvemcal_fuzzer(fuzz_engine mvemcal_model)
mvemcal_fuzzer(fuzz_parameter_set mvemcal_sim)
mvemcal_fuzzer(fuzz_scenario mvemcal_data)
mvemcal_fuzzer(fuzz_mat_log mvemcal_data)
mvemcal_fuzzer(fuzz_mat73_log mvemcal_data)
mvemcal_fuzzer(fuzz_manifest mvemcal_data)
# The DCM reader is export/dcm.cc alone (on the simulator's model); compiled in, rather than
# linking mvemcal_export and the estimation layer it brings.
mvemcal_fuzzer(fuzz_dcm mvemcal_sim)
target_sources(fuzz_dcm PRIVATE ${PROJECT_SOURCE_DIR}/src/export/dcm.cc)
