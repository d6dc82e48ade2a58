#include "app/cli/option_checks.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "model/common/error.h"

namespace mvemcal {

CLI::Validator FiniteIn(double low, double high, OpenEnds open) {
  const bool low_open = open == OpenEnds::kLow || open == OpenEnds::kBoth;
  const bool high_open = open == OpenEnds::kHigh || open == OpenEnds::kBoth;
  const std::string interval = high == kNoUpperLimit
                                   ? fmt::format("{} {:g}", low_open ? ">" : ">=", low)
                                   : fmt::format("in {}{:g}, {:g}{}", low_open ? "(" : "[", low,
                                                 high, high_open ? ")" : "]");
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && *end == '\0';
        const bool inside = (low_open ? x > low : x >= low) && (high_open ? x < high : x <= high);
        if (number && std::isfinite(x) && inside) return "";
        return fmt::format("'{}': expected a finite number {}", Printable(text), interval);
      },
      interval, "FiniteIn");
}

void RequireUtf8Arguments(CLI::App* app) {
  const CLI::Validator utf8(
      [](std::string& text) -> std::string {
        if (IsUtf8(text)) return "";
        return fmt::format(
            "'{}' is not UTF-8: give names and values in UTF-8 (rename a file "
            "whose name is in another encoding)",
            Printable(text));
      },
      "", "Utf8");
  for (CLI::Option* option : app->get_options()) option->check(utf8);
  for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; })) {
    RequireUtf8Arguments(sub);
  }
}

}  // namespace mvemcal
