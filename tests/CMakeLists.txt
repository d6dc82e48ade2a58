include(GoogleTest)

# Reference data and fixtures live next to the tests that use them.
set(MVEMCAL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR})

function(mvemcal_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main mvemcal_warnings
                                        ${MVEMCAL_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
      MVEMCAL_TEST_DATA_DIR="${MVEMCAL_TEST_DATA_DIR}"
      MVEMCAL_BINARY="$<TARGET_FILE:mvemcal>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

set(MVEMCAL_TEST_LIBS mvemcal_units)
mvemcal_test(units_test units/units_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_forms)
mvemcal_test(tables_test tables/lookup_table_test.cc)
mvemcal_test(forms_test
  forms/pressure_ratio_test.cc
  forms/throttle_area_test.cc
  forms/literature_values_test.cc
  forms/jacobian_test.cc
  forms/registry_test.cc
  forms/plausibility_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_engine)
mvemcal_test(engine_test engine/engine_spec_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_dynolog mvemcal_synth)
mvemcal_test(dynolog_test dynolog/dyno_log_test.cc dynolog/steady_state_test.cc)
mvemcal_test(synth_test synth/reference_campaign_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_fitters mvemcal_synth)
mvemcal_test(fitters_test fitters/nist_test.cc fitters/expression_test.cc fitters/least_squares_test.cc
  fitters/throttle_fit_test.cc fitters/form_fit_test.cc fitters/compare_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_forms nlohmann_json::nlohmann_json)
set(MVEMCAL_TEST_LIBS mvemcal_sim mvemcal_dynamic_fitters mvemcal_synth)
mvemcal_test(sim_test sim/simulator_test.cc sim/rosenbrock_test.cc sim/manifold_fit_test.cc
  sim/fuel_film_fit_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_validate mvemcal_dynamic_fitters)
mvemcal_test(validate_test validate/validation_test.cc)

set(MVEMCAL_TEST_LIBS mvemcal_pipeline)
mvemcal_test(pipeline_test pipeline/report_drift_test.cc)

mvemcal_test(cli_test cli/cli_test.cc cli/inspect_cli_test.cc cli/fit_cli_test.cc cli/simulate_cli_test.cc
  cli/compare_cli_test.cc)
add_dependencies(cli_test mvemcal)
