#pragma once
// User-defined model expressions for `mvemcal fit custom` and candidate forms:
//   "y = b1*(1-exp(-b2*x))",  "g = a0 + a1*cos(phi) + a2*cos(phi)^2".
// The text is parsed once into a compact postfix program and evaluated by a small stack
// machine templated on the scalar, so under ceres::Jet the derivatives are exact (forward-
// mode automatic differentiation through the same program), not finite differences.
//
// Written by hand rather than with GiNaC + muParser: one program serves value and exact
// derivatives of any order Ceres asks for, without a second library for symbolic
// derivatives or the growth of differentiated expression trees, and it evaluates in bulk
// over data columns without per-call parsing.
//
// Grammar: sums and products, unary minus, powers (^ or **, right associative), parentheses
// or brackets, numbers (1, 2.5, 1e-4, .5), names, and the functions exp log ln log10 sqrt
// sin cos tan asin acos atan arctan sinh cosh tanh abs pow atan2 min max; the constant pi.
// A name is a parameter or a data column, decided when the expression is bound.

#include <ceres/jet.h>

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace mvemcal {

class Expression {
 public:
  enum class Op : unsigned char {
    kConst,
    kParam,
    kVar,
    kAdd,
    kSub,
    kMul,
    kDiv,
    kNeg,
    kPow,
    kPowInt,
    kCall1,
    kCall2
  };
  enum class Function : unsigned char {
    kExp,
    kLog,
    kLog10,
    kSqrt,
    kSin,
    kCos,
    kTan,
    kAsin,
    kAcos,
    kAtan,
    kSinh,
    kCosh,
    kTanh,
    kAbs,
    kPow,
    kAtan2,
    kMin,
    kMax
  };
  struct Instruction {
    Op op;
    Function function = Function::kExp;
    int index = 0;       // parameter / variable index, or integer exponent
    double value = 0.0;  // constant
  };

  // Parses "target = expression" (the target is optional: "b1*x" has target ""). Throws
  // InputError naming `source` and the column of the offending character.
  static Expression Parse(std::string_view text, const std::string& source = "--expr");

  const std::string& target() const { return target_; }
  const std::string& text() const { return text_; }
  // Every name the expression uses, in order of first appearance.
  const std::vector<std::string>& names() const { return names_; }

  // Decides which names are parameters (indices into the parameter array) and which are data
  // variables (indices into the variable array). Every name must be one or the other
  // (InputError otherwise).
  void Bind(const std::vector<std::string>& parameters, const std::vector<std::string>& variables);

  // Evaluates at one data point. T is double or ceres::Jet; variables are data (double).
  template <typename T, typename V = double>
  T Evaluate(const T* parameters, const V* variables) const;

  size_t stack_depth() const { return depth_; }

 private:
  std::string text_;
  std::string target_;
  std::vector<std::string> names_;
  std::vector<Instruction> program_;  // postfix; kParam/kVar refer to names_ until bound
  std::vector<int> name_of_;          // for kParam / kVar instructions: index into names_
  size_t depth_ = 0;
  bool bound_ = false;
};

namespace expression_internal {

template <typename T>
T Call1(Expression::Function f, const T& a) {
  using std::abs;
  using std::acos;
  using std::asin;
  using std::atan;
  using std::cos;
  using std::cosh;
  using std::exp;
  using std::log;
  using std::log10;
  using std::sin;
  using std::sinh;
  using std::sqrt;
  using std::tan;
  using std::tanh;
  switch (f) {
    case Expression::Function::kExp:
      return exp(a);
    case Expression::Function::kLog:
      return log(a);
    case Expression::Function::kLog10:
      return log10(a);
    case Expression::Function::kSqrt:
      return sqrt(a);
    case Expression::Function::kSin:
      return sin(a);
    case Expression::Function::kCos:
      return cos(a);
    case Expression::Function::kTan:
      return tan(a);
    case Expression::Function::kAsin:
      return asin(a);
    case Expression::Function::kAcos:
      return acos(a);
    case Expression::Function::kAtan:
      return atan(a);
    case Expression::Function::kSinh:
      return sinh(a);
    case Expression::Function::kCosh:
      return cosh(a);
    case Expression::Function::kTanh:
      return tanh(a);
    case Expression::Function::kAbs:
      return abs(a);
    default:
      return a;
  }
}

template <typename T>
T Call2(Expression::Function f, const T& a, const T& b) {
  using std::atan2;
  using std::pow;
  switch (f) {
    case Expression::Function::kPow:
      return pow(a, b);
    case Expression::Function::kAtan2:
      return atan2(a, b);
    case Expression::Function::kMin:
      return a < b ? a : b;
    case Expression::Function::kMax:
      return a < b ? b : a;
    default:
      return a;
  }
}

// a^n for an integer n by repeated squaring (exact for Jets, no log of a negative base).
template <typename T>
T PowInt(T a, int n) {
  const bool invert = n < 0;
  unsigned m = static_cast<unsigned>(invert ? -n : n);
  T result = T(1.0);
  while (m != 0) {
    if (m & 1u) result = result * a;
    a = a * a;
    m >>= 1u;
  }
  return invert ? T(1.0) / result : result;
}

}  // namespace expression_internal

template <typename T, typename V>
T Expression::Evaluate(const T* parameters, const V* variables) const {
  using std::pow;
  // Expressions of practical size fit a fixed stack; the parser refuses deeper ones.
  std::array<T, 64> stack;
  size_t top = 0;
  for (const Instruction& in : program_) {
    switch (in.op) {
      case Op::kConst:
        stack[top++] = T(in.value);
        break;
      case Op::kParam:
        stack[top++] = parameters[in.index];
        break;
      case Op::kVar:
        stack[top++] = T(variables[in.index]);
        break;
      case Op::kAdd:
        --top;
        stack[top - 1] = stack[top - 1] + stack[top];
        break;
      case Op::kSub:
        --top;
        stack[top - 1] = stack[top - 1] - stack[top];
        break;
      case Op::kMul:
        --top;
        stack[top - 1] = stack[top - 1] * stack[top];
        break;
      case Op::kDiv:
        --top;
        stack[top - 1] = stack[top - 1] / stack[top];
        break;
      case Op::kNeg:
        stack[top - 1] = -stack[top - 1];
        break;
      case Op::kPow:
        --top;
        stack[top - 1] = pow(stack[top - 1], stack[top]);
        break;
      case Op::kPowInt:
        stack[top - 1] = expression_internal::PowInt(stack[top - 1], in.index);
        break;
      case Op::kCall1:
        stack[top - 1] = expression_internal::Call1(in.function, stack[top - 1]);
        break;
      case Op::kCall2:
        --top;
        stack[top - 1] = expression_internal::Call2(in.function, stack[top - 1], stack[top]);
        break;
    }
  }
  return stack[0];
}

}  // namespace mvemcal
