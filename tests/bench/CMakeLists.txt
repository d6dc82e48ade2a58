# `bench`: Google Benchmark. Speed is measured here, never in a unit test.
add_executable(bench forms_bench.cc dynolog_bench.cc fit_bench.cc sim_bench.cc export_bench.cc)
target_include_directories(bench PRIVATE ${FCCP_INCLUDE_DIR})
target_link_libraries(bench PRIVATE mvemcal_estimation mvemcal_export
                                    benchmark::benchmark Threads::Threads PkgConfig::MATIO
                                    mvemcal_warnings)
target_compile_definitions(bench PRIVATE MVEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                  MVEMCAL_FMU_BINARY="$<TARGET_FILE:mvemcal_fmi2>")
target_link_libraries(bench PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(bench mvemcal_fmi2)

# The Python module's overhead (python_bench.cc): the interpreter embedded, the module
# imported from <build>/python.
if(TARGET mvemcal_python AND Python3_Development.Embed_FOUND)
  target_sources(bench PRIVATE python_bench.cc)
  target_link_libraries(bench PRIVATE pybind11::embed)
  target_compile_definitions(bench PRIVATE MVEMCAL_PYTHON_DIR="${PROJECT_BINARY_DIR}/python")
  add_dependencies(bench mvemcal_python)
endif()
