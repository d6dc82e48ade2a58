#include "model/forms/form_parts.h"

#include "model/common/demand.h"
#include "model/expression/expression_form.h"

namespace mvemcal {
namespace {

char Separator(FormParts::Kind kind) {
  switch (kind) {
    case FormParts::Kind::kThrottleProduct:
    case FormParts::Kind::kThrottlePhysical:
      return '*';
    case FormParts::Kind::kThermalWithLosses:
      return '-';
    case FormParts::Kind::kLosses:
      return '+';
    case FormParts::Kind::kSingle:
      break;
  }
  return '\0';
}

}  // namespace

FormParts FormParts::Parse(const std::string& id) {
  if (std::vector<std::string> p = SplitFormId(id, '*'); p.size() > 1) {
    return {p[0].rfind("cd.", 0) == 0 ? Kind::kThrottlePhysical : Kind::kThrottleProduct,
            std::move(p)};
  }
  if (std::vector<std::string> p = SplitFormId(id, '-'); p.size() > 1) {
    return {Kind::kThermalWithLosses, std::move(p)};
  }
  if (std::vector<std::string> p = SplitFormId(id, '+'); p.size() > 1) {
    return {Kind::kLosses, std::move(p)};
  }
  return {Kind::kSingle, {id}};
}

FormParts FormParts::Throttle(const std::string& first, const std::string& second) {
  return {first.rfind("cd.", 0) == 0 ? Kind::kThrottlePhysical : Kind::kThrottleProduct,
          {first, second}};
}

FormParts FormParts::ThermalWithLosses(const std::string& eta, const std::string& friction,
                                       const std::string& pumping) {
  return {Kind::kThermalWithLosses, {eta, friction, pumping}};
}

FormParts FormParts::Losses(const std::string& friction, const std::string& pumping) {
  return {Kind::kLosses, {friction, pumping}};
}

std::string FormParts::id() const {
  MVEMCAL_DEMAND(!ids.empty() && (kind == Kind::kSingle) == (ids.size() == 1));
  std::string out = ids.front();
  for (size_t i = 1; i < ids.size(); ++i) out += Separator(kind) + ids[i];
  return out;
}

}  // namespace mvemcal
