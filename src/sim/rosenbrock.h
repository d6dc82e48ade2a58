#pragma once
// Rosenbrock 4(3) with dense output on fixed-size Eigen vectors: the method, step-size
// controller and interpolant of Boost.Odeint's rosenbrock4, rosenbrock4_controller and
// rosenbrock4_dense_output (Shampine's L-stable coefficients as odeint tabulates them, the
// same RMS error norm, the same predictive step control), written out because odeint's
// stepper is bound to ublas vectors and matrices on the heap: on the simulator's six states
// the containers cost a third of the run (lu_substitute alone 15 %). One change: a rejected
// step keeps the Jacobian and derivative it was taken from (same state and time) and only
// refactors for the smaller step, where odeint evaluates both again. And d4 has the sign the
// method needs (below). The unit test checks the trajectory against odeint's own stepper to
// rounding on autonomous systems, and the order on a non-autonomous one.
//
// The system is a pair, as for odeint: first(x, dxdt, t), second(x, J, t, dfdt).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace mvemcal {

// Thrown when no step down to 1e-14 (1 + |t|), or none in 500 tries, meets the tolerance:
// the model is not smooth there, or not finite.
class StepSizeCollapsed : public std::runtime_error {
 public:
  explicit StepSizeCollapsed(double t)
      : std::runtime_error("the Rosenbrock step size collapsed at t = " + std::to_string(t) + " s"),
        time(t) {}
  double time;
};

template <int N>
class Rosenbrock4Dense {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  Rosenbrock4Dense(double atol, double rtol) : atol_(atol), rtol_(rtol) {}

  // Starts (or restarts, after a discontinuity: the step history is dropped) at (x0, t0).
  void initialize(const Vector& x0, double t0, double dt0) {
    x_ = x0;
    t_ = t0;
    dt_ = dt0;
    first_step_ = true;
    last_rejected_ = false;
    err_old_ = 0.0;
    dt_old_ = 0.0;
  }

  // One accepted step; returns (t_old, t_new).
  template <typename System>
  std::pair<double, double> do_step(System& system) {
    constexpr double kSafe = 0.9, kFac1 = 5.0, kFac2 = 1.0 / 6.0;
    system.first(x_, dxdt_, t_);
    system.second(x_, jac_, t_, dfdt_);
    for (int tries = 0;; ++tries) {
      if (tries >= 500 || !(std::abs(dt_) > 1e-14 * (1.0 + std::abs(t_)))) {
        throw StepSizeCollapsed(t_);
      }
      Step(system);
      const double err = Error();
      double fac = std::max(kFac2, std::min(kFac1, std::pow(err, 0.25) / kSafe));
      double dt_new = dt_ / fac;
      if (err <= 1.0) {
        if (first_step_) {
          first_step_ = false;
        } else {
          double fac_pred = (dt_old_ / dt_) * std::pow(err * err / err_old_, 0.25) / kSafe;
          fac_pred = std::max(kFac2, std::min(kFac1, fac_pred));
          fac = std::max(fac, fac_pred);
          dt_new = dt_ / fac;
        }
        dt_old_ = dt_;
        err_old_ = std::max(0.01, err);
        if (last_rejected_) dt_new = std::min(dt_new, dt_);
        t_old_ = t_;
        t_ += dt_;
        dt_ = dt_new;
        last_rejected_ = false;
        x_old_ = x_;
        x_ = x_new_;
        cont3_ = kD21 * g_[0] + kD22 * g_[1] + kD23 * g_[2] + kD24 * g_[3] + kD25 * g_[4];
        cont4_ = kD31 * g_[0] + kD32 * g_[1] + kD33 * g_[2] + kD34 * g_[3] + kD35 * g_[4];
        return {t_old_, t_};
      }
      dt_ = dt_new;
      last_rejected_ = true;
    }
  }

  // The state at t in the last step [t_old, t] (third-order interpolant).
  void calc_state(double t, Vector& x) const {
    const double s = (t - t_old_) / (t_ - t_old_);
    const double s1 = 1.0 - s;
    x = x_old_ * s1 + s * (x_ + s1 * (cont3_ + s * cont4_));
  }

  double current_time() const { return t_; }
  double current_time_step() const { return dt_; }
  const Vector& current_state() const { return x_; }
  double previous_time() const { return t_old_; }
  const Vector& previous_state() const { return x_old_; }

 private:
  // Shampine's coefficients, as Boost.Odeint's default_rosenbrock_coefficients, except d4:
  // the d_i multiply df/dt and must be the row sums gamma_i of the method's Gamma (Hairer and
  // Wanner IV.7), which from gamma and the c_ij below are 0.25, -0.1043, 0.1035 and -0.0362
  // (as Numerical Recipes' StepperRoss has it); odeint's +0.0362 makes the method first order
  // on non-autonomous systems (rosenbrock_test's Prothero-Robinson problem).
  static constexpr double kGamma = 0.25;
  static constexpr double kD1 = 0.25, kD2 = -0.1043, kD3 = 0.1035, kD4 = -0.3620000000000023e-01;
  static constexpr double kC2 = 0.386, kC3 = 0.21, kC4 = 0.63;
  static constexpr double kC21 = -0.5668800000000000e+01, kA21 = 0.1544000000000000e+01;
  static constexpr double kC31 = -0.2430093356833875e+01, kC32 = -0.2063599157091915e+00;
  static constexpr double kA31 = 0.9466785280815826e+00, kA32 = 0.2557011698983284e+00;
  static constexpr double kC41 = -0.1073529058151375e+00, kC42 = -0.9594562251023355e+01,
                          kC43 = -0.2047028614809616e+02;
  static constexpr double kA41 = 0.3314825187068521e+01, kA42 = 0.2896124015972201e+01,
                          kA43 = 0.9986419139977817e+00;
  static constexpr double kC51 = 0.7496443313967647e+01, kC52 = -0.1024680431464352e+02,
                          kC53 = -0.3399990352819905e+02, kC54 = 0.1170890893206160e+02;
  static constexpr double kA51 = 0.1221224509226641e+01, kA52 = 0.6019134481288629e+01,
                          kA53 = 0.1253708332932087e+02, kA54 = -0.6878860361058950e+00;
  static constexpr double kC61 = 0.8083246795921522e+01, kC62 = -0.7981132988064893e+01,
                          kC63 = -0.3152159432874371e+02, kC64 = 0.1631930543123136e+02,
                          kC65 = -0.6058818238834054e+01;
  static constexpr double kD21 = 0.1012623508344586e+02, kD22 = -0.7487995877610167e+01,
                          kD23 = -0.3480091861555747e+02, kD24 = -0.7992771707568823e+01,
                          kD25 = 0.1025137723295662e+01;
  static constexpr double kD31 = -0.6762803392801253e+00, kD32 = 0.6087714651680015e+01,
                          kD33 = 0.1643084320892478e+02, kD34 = 0.2476722511418386e+02,
                          kD35 = -0.6594389125716872e+01;

  // One try from (x_, t_) with dt_: x_new_ and err_ (and the stages g_).
  template <typename System>
  void Step(System& system) {
    const double dt = dt_;
    const Eigen::PartialPivLU<Matrix> lu(Matrix::Identity() / (kGamma * dt) - jac_);
    Vector xtmp, dn;
    g_[0] = lu.solve(dxdt_ + dt * kD1 * dfdt_);
    xtmp = x_ + kA21 * g_[0];
    system.first(xtmp, dn, t_ + kC2 * dt);
    g_[1] = lu.solve(dn + dt * kD2 * dfdt_ + kC21 * g_[0] / dt);
    xtmp = x_ + kA31 * g_[0] + kA32 * g_[1];
    system.first(xtmp, dn, t_ + kC3 * dt);
    g_[2] = lu.solve(dn + dt * kD3 * dfdt_ + (kC31 * g_[0] + kC32 * g_[1]) / dt);
    xtmp = x_ + kA41 * g_[0] + kA42 * g_[1] + kA43 * g_[2];
    system.first(xtmp, dn, t_ + kC4 * dt);
    g_[3] = lu.solve(dn + dt * kD4 * dfdt_ + (kC41 * g_[0] + kC42 * g_[1] + kC43 * g_[2]) / dt);
    xtmp = x_ + kA51 * g_[0] + kA52 * g_[1] + kA53 * g_[2] + kA54 * g_[3];
    system.first(xtmp, dn, t_ + dt);
    g_[4] = lu.solve(dn + (kC51 * g_[0] + kC52 * g_[1] + kC53 * g_[2] + kC54 * g_[3]) / dt);
    xtmp += g_[4];
    system.first(xtmp, dn, t_ + dt);
    err_ = lu.solve(
        dn + (kC61 * g_[0] + kC62 * g_[1] + kC63 * g_[2] + kC64 * g_[3] + kC65 * g_[4]) / dt);
    x_new_ = xtmp + err_;
  }

  // The RMS of the error over atol + rtol max(|x_old|, |x_new|).
  double Error() const {
    const Vector sk = (x_.cwiseAbs().cwiseMax(x_new_.cwiseAbs()).array() * rtol_ + atol_).matrix();
    return std::sqrt((err_.array() / sk.array()).square().sum() / static_cast<double>(N));
  }

  double atol_, rtol_;
  Vector x_ = Vector::Zero(), x_old_ = Vector::Zero(), x_new_ = Vector::Zero();
  Vector dxdt_ = Vector::Zero(), dfdt_ = Vector::Zero(), err_ = Vector::Zero();
  Vector cont3_ = Vector::Zero(), cont4_ = Vector::Zero();
  Vector g_[5];
  Matrix jac_ = Matrix::Zero();
  double t_ = 0.0, t_old_ = 0.0, dt_ = 0.0;
  bool first_step_ = true, last_rejected_ = false;
  double err_old_ = 0.0, dt_old_ = 0.0;
};

}  // namespace mvemcal
