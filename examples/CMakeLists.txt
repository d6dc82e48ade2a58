# The C++ example: one slot fitted through the library (built with the tests, run by
# tests/examples/example_test.cc).
add_executable(fit_throttle_example fit_throttle.cc)
set_target_properties(fit_throttle_example PROPERTIES OUTPUT_NAME fit_throttle)
target_link_libraries(fit_throttle_example PRIVATE mvemcal_estimation mvemcal_warnings)
