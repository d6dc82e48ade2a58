# estimation: least squares with statistics (Ceres, Eigen, Boost.Math), global search (NLopt),
# the slot fitters, model selection, the lookup-table estimator, and the dynamic fits, which
# integrate the embedded model (src/sim).
find_package(OpenSSL REQUIRED)  # SHA-256 of input files (provenance)

add_library(mvemcal_estimation
  core/fit_result.cc
  core/least_squares.cc
  core/penalised.cc
  custom/custom_fit.cc
  slots/throttle_fit.cc
  slots/throttle_streamed.cc
  slots/throttle_points.cc
  slots/throttle_subsets.cc
  slots/pressure_cut.cc
  slots/map_spacing.cc
  slots/form_fit.cc
  slots/fit_all.cc
  select/compare.cc
  select/candidates.cc
  select/calibrate.cc
  select/fit_service.cc
  tables/lookup_model.cc
  dynamic/one_parameter.cc
  dynamic/manifold_fit.cc
  dynamic/fuel_film_fit.cc)
target_include_directories(mvemcal_estimation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvemcal_estimation PUBLIC mvemcal_sim mvemcal_data Boost::headers NLopt::nlopt
                                         PRIVATE OpenSSL::Crypto Threads::Threads mvemcal_warnings)
