// The expression parser: precedence, powers, functions and constants against the same
// arithmetic written in C++, exact derivatives under ceres::Jet against the analytic ones,
// and errors that point at the offending column.

#include "model/expression/expression.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "model/common/error.h"

namespace mvemcal {
namespace {

double Eval(const std::string& text, const std::vector<double>& p, const std::vector<double>& x,
            const std::vector<std::string>& pn, const std::vector<std::string>& xn) {
  Expression e = Expression::Parse(text);
  e.Bind(pn, xn);
  return e.Evaluate(p.data(), x.data());
}

TEST(Expression, PrecedenceAndPowers) {
  const std::vector<std::string> none;
  EXPECT_DOUBLE_EQ(Eval("1 + 2*3 - 4/2", {}, {}, none, none), 5.0);
  EXPECT_DOUBLE_EQ(Eval("2^3^2", {}, {}, none, none), 512.0);  // right associative
  EXPECT_DOUBLE_EQ(Eval("2**3**2", {}, {}, none, none), 512.0);
  EXPECT_DOUBLE_EQ(Eval("-2^2", {}, {}, none, none), -4.0);  // -(2^2)
  EXPECT_DOUBLE_EQ(Eval("(1+1)**(-2)", {}, {}, none, none), 0.25);
  EXPECT_DOUBLE_EQ(Eval("4**(-.5)", {}, {}, none, none), 0.5);
  EXPECT_DOUBLE_EQ(Eval("2*-3", {}, {}, none, none), -6.0);
  EXPECT_DOUBLE_EQ(Eval("[1+2]*3", {}, {}, none, none), 9.0);
  EXPECT_DOUBLE_EQ(Eval("1e-3*1E3 + .5", {}, {}, none, none), 1.5);
}

TEST(Expression, FunctionsConstantsAndNames) {
  const double x = 0.3, b = 1.7;
  EXPECT_DOUBLE_EQ(
      Eval("exp(-b*x) + log(b) + sqrt(x) + sin(x)*cos(x) + tan(x)", {b}, {x}, {"b"}, {"x"}),
      std::exp(-b * x) + std::log(b) + std::sqrt(x) + std::sin(x) * std::cos(x) + std::tan(x));
  EXPECT_DOUBLE_EQ(
      Eval("arctan[b/(x-4)]/pi + atan2(x, b) + abs(-x) + pow(b, x)", {b}, {x}, {"b"}, {"x"}),
      std::atan(b / (x - 4)) / M_PI + std::atan2(x, b) + x + std::pow(b, x));
  EXPECT_DOUBLE_EQ(
      Eval("min(x, b) + max(x, b) + log10(100) + ln(b) + tanh(x)", {b}, {x}, {"b"}, {"x"}),
      x + b + 2.0 + std::log(b) + std::tanh(x));
  const Expression e = Expression::Parse("y = a0 + a1*cos(phi) + a2*cos(phi)^2");
  EXPECT_EQ(e.target(), "y");
  EXPECT_EQ(e.names(), (std::vector<std::string>{"a0", "a1", "phi", "a2"}));
}

TEST(Expression, JetDerivativesAreExact) {
  // d/db1 and d/db2 of b1*(1 - exp(-b2*x)) are (1 - e) and b1*x*e with e = exp(-b2*x).
  Expression e = Expression::Parse("y = b1*(1-exp[-b2*x])");
  e.Bind({"b1", "b2"}, {"x"});
  using J = ceres::Jet<double, 2>;
  const J p[2] = {J(240.0, 0), J(5.5e-4, 1)};
  const double x = 300.0;
  const J y = e.Evaluate(p, &x);
  const double ex = std::exp(-5.5e-4 * x);
  EXPECT_NEAR(y.a, 240.0 * (1 - ex), 1e-12);
  EXPECT_NEAR(y.v[0], 1 - ex, 1e-15);
  EXPECT_NEAR(y.v[1], 240.0 * x * ex, 1e-9);
  // Integer powers go through repeated multiplication: d/db of b^3 at 2 is 12 exactly.
  Expression c = Expression::Parse("b^3");
  c.Bind({"b"}, {});
  const J b[1] = {J(2.0, 0)};
  EXPECT_EQ(c.Evaluate(b, static_cast<const double*>(nullptr)).v[0], 12.0);
}

TEST(Expression, ErrorsPointAtTheColumn) {
  try {
    Expression::Parse("y = b1*(1-exp(-b2*x)", "--expr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.column(), 21) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected ')'"), std::string::npos) << e.what();
  }
  try {
    Expression::Parse("y = b1 * foo(x)", "--expr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.column(), 10) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown function 'foo'"), std::string::npos);
  }
  EXPECT_THROW(Expression::Parse("y = "), InputError);
  EXPECT_THROW(Expression::Parse("y = 2 $ 3"), InputError);
  Expression e = Expression::Parse("y = a*x + c");
  EXPECT_THROW(e.Bind({"a"}, {"x"}), InputError);  // c is neither
}

TEST(Expression, NestingAndLengthHaveLimitsNotStackOverflows) {
  // 4,000 nested parentheses, 5,000 unary minuses (each overflowed the stack before) and a
  // text of 10^6 characters: an error naming the limit. 150 parentheses parse and evaluate.
  auto message = [](const std::string& text) {
    try {
      Expression::Parse(text, "--expr");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("y = " + std::string(4000, '(') + "x" + std::string(4000, ')'))
                .find("nested deeper than 400 levels"),
            std::string::npos);
  EXPECT_NE(message("y = " + std::string(1000000, '-') + "x").find("longer than 10000"),
            std::string::npos);
  EXPECT_NE(message("y = " + std::string(5000, '-') + "x").find("nested deeper than 400"),
            std::string::npos);
  Expression ok = Expression::Parse("y = " + std::string(150, '(') + "a*x" + std::string(150, ')'));
  ok.Bind({"a"}, {"x"});
  const double a = 2.0, x = 3.0;
  EXPECT_DOUBLE_EQ(ok.Evaluate(&a, &x), 6.0);
}

}  // namespace
}  // namespace mvemcal
