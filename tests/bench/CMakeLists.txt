# `bench`: Google Benchmark. Speed is measured here, never in a unit test.
add_executable(bench forms_bench.cc)
target_link_libraries(bench PRIVATE mvemcal_forms benchmark::benchmark mvemcal_warnings)
