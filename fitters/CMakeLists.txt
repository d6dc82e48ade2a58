# Estimation: expressions, least squares with statistics (Ceres, Eigen, Boost.Math), fitters.
find_package(OpenSSL REQUIRED)  # SHA-256 of input files (provenance)

# User-defined forms: the expression program (double and Jet) and its FormInfo; the simulator
# takes them too.
add_library(mvemcal_expression expression/expression.cc expression/expression_form.cc)
target_include_directories(mvemcal_expression PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvemcal_expression PUBLIC mvemcal_forms Ceres::ceres PRIVATE mvemcal_warnings)

add_library(mvemcal_fitters
  core/fit_result.cc
  core/least_squares.cc
  core/penalised.cc
  custom/custom_fit.cc
  slots/throttle_fit.cc
  slots/form_fit.cc
  select/compare.cc
  select/candidates.cc)
target_include_directories(mvemcal_fitters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvemcal_fitters PUBLIC mvemcal_expression mvemcal_dynolog mvemcal_forms Ceres::ceres
                                              Eigen3::Eigen Boost::headers NLopt::nlopt
                                              nlohmann_json::nlohmann_json
                                      PRIVATE OpenSSL::Crypto Threads::Threads mvemcal_warnings)

# Fitters of the dynamics: they integrate the embedded model (src/sim).
add_library(mvemcal_dynamic_fitters dynamic/one_parameter.cc dynamic/manifold_fit.cc
                                    dynamic/fuel_film_fit.cc
                                    slots/fit_all.cc)
target_include_directories(mvemcal_dynamic_fitters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvemcal_dynamic_fitters PUBLIC mvemcal_fitters mvemcal_sim
                                              PRIVATE mvemcal_warnings Threads::Threads)
