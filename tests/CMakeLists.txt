include(GoogleTest)

# Reference data and fixtures live next to the tests that use them; the folders mirror the
# layers of src/ and fitters/.
set(MVEMCAL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR})

function(mvemcal_test_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main mvemcal_warnings
                                        ${MVEMCAL_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
      MVEMCAL_TEST_DATA_DIR="${MVEMCAL_TEST_DATA_DIR}"
      MVEMCAL_BINARY="$<TARGET_FILE:mvemcal>")
endfunction()

# A test binary whose ctest tests are its gtest tests, a process each.
function(mvemcal_test name)
  mvemcal_test_executable(${name} ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# A test binary whose tests share a fitted fixture (tests/common/bundled_fit.h,
# bundled_report.h): ctest runs it as one process, the fixture computed once, instead of a
# process per test that would each compute it again. SEPARATE: gtest tests that run as ctest
# tests of their own (the long ones, started first, so that both cores stay busy).
function(mvemcal_test_whole name)
  cmake_parse_arguments(ARG "" "" "SOURCES;SEPARATE" ${ARGN})
  mvemcal_test_executable(${name} ${ARG_SOURCES})
  set(filter "*")
  foreach(t IN LISTS ARG_SEPARATE)
    add_test(NAME ${t} COMMAND ${name} --gtest_filter=${t})
    set_tests_properties(${t} PROPERTIES COST 1000)
  endforeach()
  if(ARG_SEPARATE)
    list(JOIN ARG_SEPARATE ":" separate)
    set(filter "-${separate}")
  endif()
  add_test(NAME ${name} COMMAND ${name} --gtest_filter=${filter} --gtest_brief=1)
  set_tests_properties(${name} PROPERTIES COST 100)
endfunction()

# The layering check on the tree, and on a fixture tree that breaks it (the check must fail
# there, naming the offending include).
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                               -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
add_test(NAME layering_detects_violation
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering/violating_tree
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
set_tests_properties(layering_detects_violation PROPERTIES
    PASS_REGULAR_EXPRESSION "src/sim/bad.h:4: the sim layer includes \"data/dynolog/dyno_log.h\"")

# model
set(MVEMCAL_TEST_LIBS mvemcal_model)
mvemcal_test(units_test model/units/units_test.cc)
mvemcal_test(tables_test model/tables/lookup_table_test.cc)
mvemcal_test(forms_test
  model/forms/pressure_ratio_test.cc
  model/forms/throttle_area_test.cc
  model/forms/literature_values_test.cc
  model/forms/jacobian_test.cc
  model/forms/registry_test.cc
  model/forms/form_parts_test.cc
  model/forms/plausibility_test.cc)
mvemcal_test(engine_test model/engine/engine_spec_test.cc model/engine/json_location_test.cc
  model/common/atomic_file_test.cc model/common/demand_test.cc
  model/common/output_path_test.cc)
target_link_libraries(engine_test PRIVATE Threads::Threads)

# data
set(MVEMCAL_TEST_LIBS mvemcal_data)
mvemcal_test(dynolog_test data/dynolog/dyno_log_test.cc data/dynolog/steady_state_test.cc
  data/dynolog/mat_log_test.cc data/dynolog/child_process_test.cc)
target_link_libraries(dynolog_test PRIVATE PkgConfig::MATIO PkgConfig::ZLIB)  # writes .mat files
mvemcal_test(synth_test data/synth/reference_campaign_test.cc)

# estimation
set(MVEMCAL_TEST_LIBS mvemcal_estimation)
mvemcal_test(fitters_test fitters/nist_test.cc fitters/expression_test.cc
  fitters/least_squares_test.cc fitters/throttle_fit_test.cc fitters/pressure_cut_test.cc fitters/map_spacing_test.cc fitters/form_fit_test.cc
  fitters/compare_test.cc fitters/manifold_fit_test.cc fitters/fuel_film_fit_test.cc
  fitters/slot_table_test.cc)

# sim (its tests take fitted parameter sets and the synthetic campaign)
set(MVEMCAL_TEST_LIBS mvemcal_sim mvemcal_estimation mvemcal_data)
mvemcal_test_whole(sim_test SOURCES sim/simulator_test.cc sim/rosenbrock_test.cc)

# validation
set(MVEMCAL_TEST_LIBS mvemcal_validation mvemcal_estimation)
mvemcal_test_whole(validate_test SOURCES validation/validation_test.cc
                   validation/coverage_test.cc validation/bands_test.cc
                   SEPARATE Coverage.Table61BandsOverReplicatedCampaigns)

# report
set(MVEMCAL_TEST_LIBS mvemcal_report)
mvemcal_test(report_test report/report_text_test.cc report/compare_report_test.cc
             report/gnuplot_test.cc report/escape_test.cc)

# export (the truth engine of data/synth for what the exported maps predict)
set(MVEMCAL_TEST_LIBS mvemcal_export mvemcal_data)
mvemcal_test(export_test export/dcm_test.cc)
# the FMU, dlopen'ed as an importer does (libxml2 parses its modelDescription.xml)
find_package(LibXml2 REQUIRED)
set(MVEMCAL_TEST_LIBS mvemcal_export mvemcal_sim LibXml2::LibXml2 ${CMAKE_DL_LIBS})
mvemcal_test(fmu_test export/fmu_test.cc)
target_compile_definitions(fmu_test PRIVATE MVEMCAL_FMU_BINARY="$<TARGET_FILE:mvemcal_fmi2>")
add_dependencies(fmu_test mvemcal_fmi2 mvemcal)

# app
set(MVEMCAL_TEST_LIBS mvemcal_app)
mvemcal_test_whole(pipeline_test SOURCES app/pipeline/report_drift_test.cc
  app/pipeline/truth_test.cc app/pipeline/partial_campaign_test.cc
  app/pipeline/boosted_engine_test.cc app/pipeline/trust_statement_test.cc
  app/pipeline/report_page_test.cc app/pipeline/staged_directory_test.cc)
mvemcal_test(cli_test app/cli/cli_test.cc app/cli/inspect_cli_test.cc app/cli/fit_cli_test.cc
  app/cli/simulate_cli_test.cc app/cli/compare_cli_test.cc app/cli/export_cli_test.cc
  app/cli/outputs_cli_test.cc app/cli/limits_cli_test.cc)
add_dependencies(cli_test mvemcal)

# examples: the C++ example, run on the bundled sweep, against the truth engine
set(MVEMCAL_TEST_LIBS mvemcal_data)
mvemcal_test(example_test examples/example_test.cc)
target_compile_definitions(example_test PRIVATE
    MVEMCAL_EXAMPLE_BINARY="$<TARGET_FILE:fit_throttle_example>")
add_dependencies(example_test fit_throttle_example)

# The Python module's tests (pytest), where python3 is present; where it is not, a test that
# says it is skipped.
if(TARGET mvemcal_python)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                               ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python PROPERTIES ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MVEMCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};MVEMCAL_BINARY=$<TARGET_FILE:mvemcal>")
else()
  if(NOT MVEMCAL_BUILD_PYTHON)
    set(_why "MVEMCAL_BUILD_PYTHON is OFF")
  else()
    set(_why "no python3 on this machine")
  endif()
  add_test(NAME python COMMAND ${CMAKE_COMMAND} -E echo
           "python: SKIPPED: ${_why}, so the Python module was not built")
  set_tests_properties(python PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
endif()
