# One library target per module; the `mvemcal` executable on top.

add_library(mvemcal_common INTERFACE)
target_include_directories(mvemcal_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(mvemcal_common INTERFACE fmt::fmt)

add_library(mvemcal_units units/units.cc units/quantities.cc)
target_link_libraries(mvemcal_units PUBLIC mvemcal_common PRIVATE mvemcal_warnings)

# Lookup tables and sub-model forms are header templates (double and ceres::Jet);
# the registry and the plausibility checks are compiled once.
add_library(mvemcal_tables INTERFACE)
target_link_libraries(mvemcal_tables INTERFACE mvemcal_common)

add_library(mvemcal_forms forms/registry.cc forms/plausibility.cc)
target_link_libraries(mvemcal_forms PUBLIC mvemcal_tables mvemcal_units Ceres::ceres
                                           Eigen3::Eigen PRIVATE mvemcal_warnings)

add_library(mvemcal_engine engine/engine_spec.cc)
target_link_libraries(mvemcal_engine PUBLIC mvemcal_units nlohmann_json::nlohmann_json
                                     PRIVATE mvemcal_warnings)

add_library(mvemcal_dynolog dynolog/dyno_log.cc dynolog/steady_state.cc dynolog/log_uses.cc
                            dynolog/dataset.cc)
target_include_directories(mvemcal_dynolog PRIVATE ${FCCP_INCLUDE_DIR})
target_link_libraries(mvemcal_dynolog PUBLIC mvemcal_engine nlohmann_json::nlohmann_json PRIVATE Threads::Threads
                                      mvemcal_warnings)

add_library(mvemcal_synth synth/reference_engine.cc)
target_link_libraries(mvemcal_synth PUBLIC mvemcal_forms mvemcal_engine PRIVATE mvemcal_warnings)

# The model library: the parameter set and the embedded MVEM simulator (Boost.Odeint).
add_library(mvemcal_sim model/parameter_set.cc sim/slot_function.cc sim/mvem.cc sim/scenario.cc
                        sim/simulator.cc sim/steady_state.cc)
target_link_libraries(mvemcal_sim PUBLIC mvemcal_forms mvemcal_expression mvemcal_engine mvemcal_dynolog Boost::headers
                                  Eigen3::Eigen PRIVATE mvemcal_warnings)

# Validation: table 6.1, closure, uncertainty.
add_library(mvemcal_validate validate/validation.cc)
target_link_libraries(mvemcal_validate PUBLIC mvemcal_sim mvemcal_fitters PRIVATE mvemcal_warnings)

# Report writers: tables (text, CSV, Markdown), gnuplot figures, the HTML page.
add_library(mvemcal_report report/gnuplot.cc report/compare_report.cc report/html.cc)
target_link_libraries(mvemcal_report PUBLIC mvemcal_fitters mvemcal_common PRIVATE mvemcal_warnings)

# The whole job (`mvemcal run`).
add_library(mvemcal_pipeline pipeline/pipeline.cc)
target_link_libraries(mvemcal_pipeline PUBLIC mvemcal_validate mvemcal_report mvemcal_dynamic_fitters
                                       PRIVATE Threads::Threads
                                       mvemcal_warnings)

add_library(mvemcal_cli_lib cli/forms_command.cc cli/log_commands.cc cli/fit_command.cc
                            cli/compare_command.cc cli/simulate_command.cc cli/validate_command.cc cli/run_command.cc cli/run.cc)
target_link_libraries(mvemcal_cli_lib PUBLIC mvemcal_forms mvemcal_engine mvemcal_dynolog mvemcal_synth mvemcal_fitters mvemcal_report mvemcal_sim mvemcal_validate mvemcal_pipeline mvemcal_dynamic_fitters CLI11::CLI11
                                             nlohmann_json::nlohmann_json
                                      PRIVATE mvemcal_warnings)

add_executable(mvemcal cli/main.cc)
target_link_libraries(mvemcal PRIVATE mvemcal_cli_lib mvemcal_warnings)
