#include "model/expression/expression.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <optional>

#include "model/common/error.h"

namespace mvemcal {
namespace {

constexpr size_t kMaxDepth = 64;
// The parser's own recursion: sums (each parenthesis and argument opens one) and unary
// terms (each sign and exponent) nested deeper than this, about 200 parentheses, or a text
// longer than kMaxLength, are refused, never a stack overflow.
constexpr int kMaxNesting = 400;
constexpr size_t kMaxLength = 10000;

struct FunctionName {
  const char* name;
  Expression::Function function;
  int arity;
};

constexpr FunctionName kFunctions[] = {
    {"exp", Expression::Function::kExp, 1},   {"log", Expression::Function::kLog, 1},
    {"ln", Expression::Function::kLog, 1},    {"log10", Expression::Function::kLog10, 1},
    {"sqrt", Expression::Function::kSqrt, 1}, {"sin", Expression::Function::kSin, 1},
    {"cos", Expression::Function::kCos, 1},   {"tan", Expression::Function::kTan, 1},
    {"asin", Expression::Function::kAsin, 1}, {"acos", Expression::Function::kAcos, 1},
    {"atan", Expression::Function::kAtan, 1}, {"arctan", Expression::Function::kAtan, 1},
    {"sinh", Expression::Function::kSinh, 1}, {"cosh", Expression::Function::kCosh, 1},
    {"tanh", Expression::Function::kTanh, 1}, {"abs", Expression::Function::kAbs, 1},
    {"pow", Expression::Function::kPow, 2},   {"atan2", Expression::Function::kAtan2, 2},
    {"min", Expression::Function::kMin, 2},   {"max", Expression::Function::kMax, 2},
};

// Recursive-descent parser emitting postfix instructions.
class Parser {
 public:
  Parser(std::string_view text, const std::string& source, size_t offset)
      : text_(text), source_(source), offset_(offset) {}

  void ParseAll(std::vector<Expression::Instruction>* program, std::vector<int>* name_of,
                std::vector<std::string>* names) {
    program_ = program;
    name_of_ = name_of;
    names_ = names;
    Skip();
    if (pos_ == text_.size()) Fail("empty expression: expected e.g. b1*(1-exp(-b2*x))");
    if (text_.size() > kMaxLength) {
      Fail(fmt::format("expression longer than {} characters (the limit)", kMaxLength));
    }
    ParseSum();
    Skip();
    if (pos_ != text_.size()) Fail(fmt::format("unexpected '{}'", text_[pos_]));
  }
  size_t max_depth() const { return max_depth_; }

 private:
  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(source_, 1, static_cast<int>(offset_ + pos_) + 1, message);
  }
  void Skip() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool Accept(char c) {
    Skip();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void Emit(Expression::Instruction in, int stack_change) {
    program_->push_back(in);
    name_of_->push_back(-1);
    depth_ += stack_change;
    max_depth_ = std::max(max_depth_, depth_);
    if (max_depth_ > kMaxDepth) Fail("expression too deeply nested");
  }
  void EmitName(const std::string& name) {
    auto it = std::find(names_->begin(), names_->end(), name);
    int index = static_cast<int>(it - names_->begin());
    if (it == names_->end()) names_->push_back(name);
    Emit({Expression::Op::kParam, Expression::Function::kExp, 0, 0.0}, +1);
    name_of_->back() = index;
  }

  // Counts the parser's recursion (a guard per ParseSum and ParseUnary level).
  struct Nested {
    explicit Nested(Parser* p) : parser(p) {
      if (++parser->nesting_ > kMaxNesting) {
        parser->Fail(fmt::format("expression nested deeper than {} levels (the limit: about 200 parentheses)",
                                 kMaxNesting));
      }
    }
    ~Nested() { --parser->nesting_; }
    Parser* parser;
  };
  void ParseSum() {
    const Nested nested(this);
    ParseProduct();
    while (true) {
      if (Accept('+')) {
        ParseProduct();
        Emit({Expression::Op::kAdd}, -1);
      } else if (Accept('-')) {
        ParseProduct();
        Emit({Expression::Op::kSub}, -1);
      } else {
        return;
      }
    }
  }
  void ParseProduct() {
    ParseUnary();
    while (true) {
      Skip();
      if (pos_ + 1 < text_.size() && text_[pos_] == '*' && text_[pos_ + 1] == '*') return;
      if (Accept('*')) {
        ParseUnary();
        Emit({Expression::Op::kMul}, -1);
      } else if (Accept('/')) {
        ParseUnary();
        Emit({Expression::Op::kDiv}, -1);
      } else {
        return;
      }
    }
  }
  void ParseUnary() {
    const Nested nested(this);
    if (Accept('-')) {
      ParseUnary();
      Emit({Expression::Op::kNeg}, 0);
      return;
    }
    if (Accept('+')) {
      ParseUnary();
      return;
    }
    ParsePower();
  }
  bool AcceptPowerOperator() {
    Skip();
    if (Accept('^')) return true;
    if (pos_ + 1 < text_.size() && text_[pos_] == '*' && text_[pos_ + 1] == '*') {
      pos_ += 2;
      return true;
    }
    return false;
  }
  // power := primary [('^' | '**') unary]   (right associative; -x^2 = -(x^2))
  void ParsePower() {
    ParsePrimary();
    if (!AcceptPowerOperator()) return;
    const size_t exponent_start = program_->size();
    ParseUnary();
    // An integer constant exponent becomes repeated multiplication.
    if (program_->size() == exponent_start + 1 &&
        (*program_)[exponent_start].op == Expression::Op::kConst) {
      const double e = (*program_)[exponent_start].value;
      if (e == std::floor(e) && std::abs(e) <= 64) {
        program_->pop_back();
        name_of_->pop_back();
        depth_ -= 1;
        Emit({Expression::Op::kPowInt, Expression::Function::kExp, static_cast<int>(e)}, 0);
        return;
      }
    }
    // -(constant) exponents: the parser emitted kConst, kNeg.
    if (program_->size() == exponent_start + 2 &&
        (*program_)[exponent_start].op == Expression::Op::kConst &&
        (*program_)[exponent_start + 1].op == Expression::Op::kNeg) {
      const double e = -(*program_)[exponent_start].value;
      program_->resize(exponent_start);
      name_of_->resize(exponent_start);
      depth_ -= 1;
      if (e == std::floor(e) && std::abs(e) <= 64) {
        Emit({Expression::Op::kPowInt, Expression::Function::kExp, static_cast<int>(e)}, 0);
      } else {
        Emit({Expression::Op::kConst, Expression::Function::kExp, 0, e}, +1);
        Emit({Expression::Op::kPow}, -1);
      }
      return;
    }
    Emit({Expression::Op::kPow}, -1);
  }
  void ParsePrimary() {
    Skip();
    if (pos_ >= text_.size()) Fail("unexpected end of the expression: expected a value");
    const char c = text_[pos_];
    if (c == '(' || c == '[') {
      ++pos_;
      ParseSum();
      if (!Accept(c == '(' ? ')' : ']')) Fail(fmt::format("expected '{}'", c == '(' ? ')' : ']'));
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* begin = text_.data() + pos_;
      char* end = nullptr;
      const std::string number(begin, std::min<size_t>(64, text_.size() - pos_));
      const double v = std::strtod(number.c_str(), &end);
      if (end == number.c_str()) Fail("malformed number");
      pos_ += static_cast<size_t>(end - number.c_str());
      Emit({Expression::Op::kConst, Expression::Function::kExp, 0, v}, +1);
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const size_t start = pos_;
      while (pos_ < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) {
        ++pos_;
      }
      const std::string name(text_.substr(start, pos_ - start));
      Skip();
      if (pos_ < text_.size() && (text_[pos_] == '(' || text_[pos_] == '[')) {
        const FunctionName* f = nullptr;
        for (const FunctionName& candidate : kFunctions) {
          if (name == candidate.name) f = &candidate;
        }
        if (f == nullptr) {
          pos_ = start;
          Fail(fmt::format("unknown function '{}'", name));
        }
        const char open = text_[pos_++];
        ParseSum();
        for (int k = 1; k < f->arity; ++k) {
          if (!Accept(',')) Fail(fmt::format("{} takes {} arguments", name, f->arity));
          ParseSum();
        }
        if (!Accept(open == '(' ? ')' : ']'))
          Fail(fmt::format("expected ')' after the arguments of {}", name));
        Emit({f->arity == 1 ? Expression::Op::kCall1 : Expression::Op::kCall2, f->function},
             f->arity == 1 ? 0 : -1);
        return;
      }
      if (name == "pi") {
        Emit({Expression::Op::kConst, Expression::Function::kExp, 0, 3.14159265358979323846}, +1);
        return;
      }
      EmitName(name);
      return;
    }
    Fail(fmt::format("unexpected '{}': expected a number, a name or '('", c));
  }

  std::string_view text_;
  const std::string& source_;
  size_t offset_;
  size_t pos_ = 0;
  int nesting_ = 0;
  size_t depth_ = 0;
  size_t max_depth_ = 0;
  std::vector<Expression::Instruction>* program_ = nullptr;
  std::vector<int>* name_of_ = nullptr;
  std::vector<std::string>* names_ = nullptr;
};

}  // namespace

Expression Expression::Parse(std::string_view text, const std::string& source) {
  Expression e;
  e.text_ = std::string(text);
  size_t offset = 0;
  const size_t eq = text.find('=');
  if (eq != std::string_view::npos) {
    std::string_view lhs = text.substr(0, eq);
    while (!lhs.empty() && std::isspace(static_cast<unsigned char>(lhs.front())))
      lhs.remove_prefix(1);
    while (!lhs.empty() && std::isspace(static_cast<unsigned char>(lhs.back())))
      lhs.remove_suffix(1);
    e.target_ = std::string(lhs);
    // log[y] = ... (NIST Nelson) keeps the whole left side as the target's expression text.
    offset = eq + 1;
  }
  Parser parser(text.substr(offset), source, offset);
  parser.ParseAll(&e.program_, &e.name_of_, &e.names_);
  e.depth_ = parser.max_depth();
  return e;
}

void Expression::Bind(const std::vector<std::string>& parameters,
                      const std::vector<std::string>& variables) {
  for (size_t k = 0; k < program_.size(); ++k) {
    if (name_of_[k] < 0) continue;
    const std::string& name = names_[static_cast<size_t>(name_of_[k])];
    const auto p = std::find(parameters.begin(), parameters.end(), name);
    const auto v = std::find(variables.begin(), variables.end(), name);
    if (p != parameters.end()) {
      program_[k].op = Op::kParam;
      program_[k].index = static_cast<int>(p - parameters.begin());
    } else if (v != variables.end()) {
      program_[k].op = Op::kVar;
      program_[k].index = static_cast<int>(v - variables.begin());
    } else {
      std::string have;
      for (const std::string& n : parameters) have += (have.empty() ? "" : ", ") + n;
      for (const std::string& n : variables) have += (have.empty() ? "" : ", ") + n;
      throw InputError(
          fmt::format("--expr: '{}' is neither a parameter (give it in --start) nor "
                      "a data column; known: {}",
                      name, have));
    }
  }
  bound_ = true;
}

}  // namespace mvemcal
