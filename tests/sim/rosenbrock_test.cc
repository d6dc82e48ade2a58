// The fixed-size Rosenbrock 4(3) (sim/rosenbrock.h) against Boost.Odeint's rosenbrock4 with
// its controller and dense output, whose method it restates: on a stiff linear system with a
// known solution and on the Van der Pol oscillator (mu = 10) the accepted steps fall at the
// same times and the dense output agrees to rounding; both meet the exact solution. Those
// systems are autonomous (df/dt = 0), where the coefficients d_i of df/dt do not enter: the
// Prothero-Robinson problem below is not, and checks them against its exact solution (odeint
// tabulates d4 with the wrong sign, +0.0362; the method's row sum of Gamma is -0.0362).

#include "sim/rosenbrock.h"

#include <gtest/gtest.h>

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

namespace mvemcal {
namespace {

namespace odeint = boost::numeric::odeint;
using UVector = boost::numeric::ublas::vector<double>;
using UMatrix = boost::numeric::ublas::matrix<double>;

// x' = A x with eigenvalues -1 and -1000 (A = V diag(-1, -1000) V^-1, V = [[1, 1], [1, -1]]).
constexpr double kL1 = -1.0, kL2 = -1000.0;
template <typename V>
void LinearRhs(const V& x, V& dx) {
  const double a = 0.5 * (kL1 + kL2), b = 0.5 * (kL1 - kL2);
  dx[0] = a * x[0] + b * x[1];
  dx[1] = b * x[0] + a * x[1];
}
template <typename M>
void LinearJacobian(M& j) {
  const double a = 0.5 * (kL1 + kL2), b = 0.5 * (kL1 - kL2);
  j(0, 0) = a;
  j(0, 1) = b;
  j(1, 0) = b;
  j(1, 1) = a;
}
template <typename V>
void VanDerPolRhs(const V& x, V& dx) {
  const double mu = 10.0;
  dx[0] = x[1];
  dx[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
}
template <typename M, typename V>
void VanDerPolJacobian(const V& x, M& j) {
  const double mu = 10.0;
  j(0, 0) = 0.0;
  j(0, 1) = 1.0;
  j(1, 0) = -2.0 * mu * x[0] * x[1] - 1.0;
  j(1, 1) = mu * (1.0 - x[0] * x[0]);
}

struct Run {
  std::vector<double> times;               // accepted step ends
  std::vector<std::vector<double>> dense;  // at 0.05, 0.10, ...
};

template <typename Stepper, typename System, typename State>
Run Integrate(Stepper& stepper, System& system, State x0, double end) {
  Run r;
  stepper.initialize(x0, 0.0, 1e-4);
  double t_out = 0.05;
  State x = x0;
  while (stepper.current_time() < end) {
    stepper.do_step(system);
    r.times.push_back(stepper.current_time());
    while (t_out <= stepper.current_time() && t_out <= end) {
      stepper.calc_state(t_out, x);
      r.dense.push_back({x[0], x[1]});
      t_out += 0.05;
    }
  }
  return r;
}

template <bool kVanDerPol>
void Compare(double end, double tol, double exact_tol) {
  using E = Rosenbrock4Dense<2>;
  auto erhs = [](const E::Vector& x, E::Vector& dx, double) {
    kVanDerPol ? VanDerPolRhs(x, dx) : LinearRhs(x, dx);
  };
  auto ejac = [](const E::Vector& x, E::Matrix& j, double, E::Vector& dfdt) {
    if (kVanDerPol) {
      VanDerPolJacobian(x, j);
    } else {
      LinearJacobian(j);
    }
    dfdt.setZero();
  };
  auto urhs = [](const UVector& x, UVector& dx, double) {
    kVanDerPol ? VanDerPolRhs(x, dx) : LinearRhs(x, dx);
  };
  auto ujac = [](const UVector& x, UMatrix& j, double, UVector& dfdt) {
    if (kVanDerPol) {
      VanDerPolJacobian(x, j);
    } else {
      LinearJacobian(j);
    }
    dfdt[0] = dfdt[1] = 0.0;
  };
  E mine(tol, tol);
  auto msys = std::make_pair(erhs, ejac);
  E::Vector x0(2.0, 0.0);
  const Run a = Integrate(mine, msys, x0, end);
  auto theirs = odeint::make_dense_output(tol, tol, odeint::rosenbrock4<double>());
  auto usys = std::make_pair(urhs, ujac);
  UVector u0(2);
  u0[0] = 2.0;
  u0[1] = 0.0;
  const Run b = Integrate(theirs, usys, u0, end);
  ASSERT_EQ(a.times.size(), b.times.size());
  for (size_t i = 0; i < a.times.size(); ++i) {
    // The step control amplifies rounding in the error estimate (err^{1/4}): to 1e-6.
    EXPECT_NEAR(a.times[i], b.times[i], 1e-6 * b.times[i]) << i;
  }
  ASSERT_EQ(a.dense.size(), b.dense.size());
  for (size_t i = 0; i < a.dense.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(a.dense[i][k], b.dense[i][k], 1e-9 * (1.0 + std::abs(b.dense[i][k])))
          << "sample " << i;
    }
  }
  if (!kVanDerPol) {
    // x0 = (2, 0) = v1 + v2: x(t) = e^{l1 t} (1, 1) + e^{l2 t} (1, -1).
    for (size_t i = 0; i < a.dense.size(); ++i) {
      const double t = 0.05 * static_cast<double>(i + 1);
      const double e1 = std::exp(kL1 * t), e2 = std::exp(kL2 * t);
      EXPECT_NEAR(a.dense[i][0], e1 + e2, exact_tol) << t;
      EXPECT_NEAR(a.dense[i][1], e1 - e2, exact_tol) << t;
    }
  }
}

TEST(Rosenbrock4Dense, MatchesOdeintOnAStiffLinearSystemAndTheExactSolution) {
  Compare<false>(5.0, 1e-8, 1e-7);
}

TEST(Rosenbrock4Dense, MatchesOdeintOnVanDerPol) { Compare<true>(20.0, 1e-6, 0.0); }

TEST(Rosenbrock4Dense, StepsGrowWhereTheStiffSystemSitsStill) {
  // Explicit methods need h < ~3/1000 here for all t; Rosenbrock's last steps are long.
  using E = Rosenbrock4Dense<2>;
  auto rhs = [](const E::Vector& x, E::Vector& dx, double) { LinearRhs(x, dx); };
  auto jac = [](const E::Vector&, E::Matrix& j, double, E::Vector& dfdt) {
    LinearJacobian(j);
    dfdt.setZero();
  };
  auto sys = std::make_pair(rhs, jac);
  E s(1e-6, 1e-6);
  s.initialize(E::Vector(2.0, 0.0), 0.0, 1e-4);
  int steps = 0;
  while (s.current_time() < 20.0) {
    s.do_step(sys);
    ++steps;
  }
  EXPECT_LT(steps, 200);
  EXPECT_GT(s.current_time() - 20.0, -1e-12);
}

// Prothero-Robinson: x' = -lambda (x - sin t) + cos t, x(0) = x0: x = sin t + x0 e^{-lambda t}.
struct ProtheroRobinson {
  double lambda;
  using E = Rosenbrock4Dense<1>;
  void first(const E::Vector& x, E::Vector& dx, double t) const {
    dx[0] = -lambda * (x[0] - std::sin(t)) + std::cos(t);
  }
  void second(const E::Vector&, E::Matrix& j, double t, E::Vector& dfdt) const {
    j(0, 0) = -lambda;
    dfdt[0] = lambda * std::cos(t) - std::sin(t);
  }
  double exact(double x0, double t) const { return std::sin(t) + x0 * std::exp(-lambda * t); }
};

// The error at t = 2 after fixed steps h (each step restarted at h, the tolerances too loose
// to reject it).
double FixedStepError(const ProtheroRobinson& p, double h) {
  using E = ProtheroRobinson::E;
  E s(1e30, 1e30);
  E::Vector x(1.0);
  double t = 0.0;
  while (t < 2.0 - 1e-12) {
    s.initialize(x, t, h);
    s.do_step(p);
    x = s.current_state();
    t = s.current_time();
  }
  return std::abs(x[0] - p.exact(1.0, t));
}

TEST(Rosenbrock4Dense, FourthOrderOnANonAutonomousProblem) {
  // Non-stiff (lambda = 1): halving h divides the error by 2^4. Measured: observed orders 4.03
  // and 4.01 (with odeint's d4 = +0.0362: 0.87 and 0.94).
  const ProtheroRobinson p{1.0};
  const double e1 = FixedStepError(p, 0.2), e2 = FixedStepError(p, 0.1), e3 = FixedStepError(p, 0.05);
  std::printf("errors %.3g %.3g %.3g, observed order %.2f %.2f\n", e1, e2, e3,
              std::log2(e1 / e2), std::log2(e2 / e3));
  EXPECT_GT(std::log2(e1 / e2), 3.7);
  EXPECT_GT(std::log2(e2 / e3), 3.7);
}

TEST(Rosenbrock4Dense, StiffNonAutonomousProblemMeetsItsToleranceInFewSteps) {
  // lambda = 1e4 from x0 = 0 (the solution sin t itself) over 10 s at rtol = atol = 1e-6: the
  // error stays within 10 tolerances and the steps are few. Measured: 69 steps, max error
  // 2.3e-6 (with d4 = +0.0362: 26992 steps, 1.2e-5).
  using E = ProtheroRobinson::E;
  const ProtheroRobinson p{1e4};
  E s(1e-6, 1e-6);
  s.initialize(E::Vector(0.0), 0.0, 1e-4);
  int steps = 0;
  double worst = 0.0;
  while (s.current_time() < 10.0) {
    s.do_step(p);
    ++steps;
    worst = std::max(worst, std::abs(s.current_state()[0] - p.exact(0.0, s.current_time())));
  }
  std::printf("%d steps, max error %.3g\n", steps, worst);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(steps, 200);
}

}  // namespace
}  // namespace mvemcal
