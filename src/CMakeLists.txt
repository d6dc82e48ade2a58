# The layers, bottom up (DESIGN.md section 3), one library each, linking only those below:
#   model -> data -> sim -> estimation (fitters/) -> validation -> report -> app.
# sim needs the model alone; validation runs and compares models and fits nothing.
# Includes are written from the layer's folder ("model/forms/registry.h", "sim/mvem.h",
# "fitters/core/least_squares.h"), and tests/layering checks every one of them.

# model: units, tables, forms, expression forms, engine, parameter set, scenario.
add_library(mvemcal_model
  model/units/units.cc model/units/quantities.cc
  model/forms/registry.cc model/forms/plausibility.cc model/forms/form_parts.cc
  model/expression/expression.cc model/expression/expression_form.cc
  model/common/json_location.cc model/common/read_file.cc model/common/staged_directory.cc
  model/common/atomic_file.cc model/common/output_path.cc model/engine/engine_spec.cc
  model/params/parameter_set.cc
  model/scenario/scenario.cc)
target_include_directories(mvemcal_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(mvemcal_model PUBLIC Ceres::ceres Eigen3::Eigen fmt::fmt
                                            nlohmann_json::nlohmann_json
                                     PRIVATE mvemcal_warnings)
mvemcal_inline_jets(model/forms/registry.cc)  # every form's evaluation under Jet

# data: dyno logs (on fast-cpp-csv-parser), steady-state windows, datasets, scenario files,
# and the synthetic reference campaign (its truth engine is its own code, independent of
# the model under test).
add_library(mvemcal_data
  data/dynolog/dyno_log.cc data/dynolog/csv_lexer.cc data/dynolog/log_header.cc
  data/dynolog/row_checks.cc data/dynolog/relaxations.cc data/dynolog/derived_columns.cc
  data/dynolog/log_from_columns.cc data/dynolog/numeric_table.cc
  data/dynolog/steady_state.cc data/dynolog/log_uses.cc
  data/dynolog/campaign.cc
  data/dynolog/slot_table.cc data/dynolog/mat_log.cc data/dynolog/mat_columns.cc
  data/dynolog/mat5_reader.cc data/dynolog/mat73_reader.cc data/dynolog/child_process.cc
  data/dynolog/dataset.cc
  data/scenario/scenario_file.cc data/scenario/replay.cc
  data/synth/reference_engine.cc data/synth/test_cell.cc data/synth/campaign.cc
  data/synth/campaign_readme.cc data/synth/boosted_engine.cc)
target_include_directories(mvemcal_data PRIVATE ${FCCP_INCLUDE_DIR})
target_link_libraries(mvemcal_data PUBLIC mvemcal_model PRIVATE Threads::Threads PkgConfig::MATIO
                      PkgConfig::ZLIB mvemcal_warnings)

# sim: the embedded MVEM, its steppers and the steady-state solver.
add_library(mvemcal_sim sim/slot_function.cc sim/mvem.cc sim/simulator.cc sim/steady_state.cc)
mvemcal_inline_jets(sim/simulator.cc sim/steady_state.cc)
target_link_libraries(mvemcal_sim PUBLIC mvemcal_model Boost::headers PRIVATE mvemcal_warnings)

# estimation: fitters/ (its own CMakeLists), mvemcal_estimation.

# validation: table 6.1, closure, uncertainty.
add_library(mvemcal_validation validation/validation.cc validation/uncertainty.cc
  validation/table61.cc validation/closure.cc validation/replays.cc validation/bands.cc)
mvemcal_inline_jets(validation/bands.cc)
target_link_libraries(mvemcal_validation PUBLIC mvemcal_sim mvemcal_data PRIVATE mvemcal_warnings)

# report: ranking tables (text, CSV, Markdown), gnuplot figures, the HTML page.
add_library(mvemcal_report report/gnuplot.cc report/compare_report.cc report/html.cc
  report/report_text.cc report/run_report.cc report/validation_tables.cc)
target_link_libraries(mvemcal_report PUBLIC mvemcal_estimation mvemcal_validation
                                     PRIVATE mvemcal_warnings)

# export (the report layer's other half): the fitted model for other tools (DCM, FMU).
# mvemcal_fmu_model is the simulator's model behind the FMU's variables; mvemcal_fmi2 the
# FMI 2.0 shared library over it that every FMU carries (only the fmi2* functions exported),
# built beside the mvemcal executable, which packs it.
# modelDescription.xml is written by mvemcal_export (export/fmu/fmu_description.cc), which
# the module does not carry.
add_library(mvemcal_fmu_model export/fmu/fmu_model.cc export/fmu/fmu_layout.cc)
target_link_libraries(mvemcal_fmu_model PUBLIC mvemcal_sim PRIVATE mvemcal_warnings)
add_library(mvemcal_fmi2 MODULE export/fmu/fmi2_api.cc)
target_link_libraries(mvemcal_fmi2 PRIVATE mvemcal_fmu_model mvemcal_warnings)
set_target_properties(mvemcal_fmi2 PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                      ${CMAKE_CURRENT_BINARY_DIR} CXX_VISIBILITY_PRESET hidden
                      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/export/fmu/fmi2.map)
target_link_options(mvemcal_fmi2 PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/export/fmu/fmi2.map -Wl,--as-needed)

add_library(mvemcal_export export/dcm.cc export/fmu/fmu_archive.cc
  export/fmu/fmu_description.cc)
target_link_libraries(mvemcal_export PUBLIC mvemcal_sim
                                     PRIVATE mvemcal_fmu_model mvemcal_estimation PkgConfig::LIBZIP
                                             mvemcal_warnings)

# app: the pipeline (`mvemcal run`) and the command line.
add_library(mvemcal_app
  app/pipeline/pipeline.cc
  app/cli/forms_command.cc app/cli/log_commands.cc app/cli/fit_command.cc
  app/cli/compare_command.cc app/cli/simulate_command.cc app/cli/validate_command.cc
  app/cli/run_command.cc app/cli/run.cc app/cli/exclusions.cc app/cli/relax_options.cc
  app/cli/steady_options.cc app/cli/input_options.cc app/cli/option_checks.cc
  app/cli/export_command.cc)
target_link_libraries(mvemcal_app PUBLIC mvemcal_report mvemcal_export mvemcal_validation
                                         mvemcal_estimation
                                         CLI11::CLI11
                                  PRIVATE Threads::Threads mvemcal_warnings)
# `run` without a dataset takes the bundled engine from the current directory, else from the
# source tree it was built from.
target_compile_definitions(mvemcal_app PRIVATE MVEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(mvemcal app/cli/main.cc)
target_link_libraries(mvemcal PRIVATE mvemcal_app mvemcal_warnings)
add_dependencies(mvemcal mvemcal_fmi2)  # `export fmu` packs it from beside the executable

# The Python module `mvemcal` (app/python/module.cc) in <build>/python: PYTHONPATH=that.
# The static libraries' symbols stay inside it.
if(pybind11_FOUND)
  pybind11_add_module(mvemcal_python MODULE NO_EXTRAS app/python/module.cc)
  target_link_libraries(mvemcal_python PRIVATE mvemcal_app mvemcal_warnings)
  target_link_options(mvemcal_python PRIVATE -Wl,--exclude-libs,ALL)
  set_target_properties(mvemcal_python PROPERTIES OUTPUT_NAME mvemcal
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
endif()
