#include "model/params/parameter_set.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "model/common/error.h"
#include "model/common/read_file.h"

namespace mvemcal {

double SlotParameters::value(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return values[i];
  }
  throw InputError(fmt::format("the {} entry ({}) has no parameter {}", slot, form_id, name));
}

const SlotParameters& ParameterSet::at(const std::string& slot) const {
  const auto it = slots.find(slot);
  if (it == slots.end()) {
    std::string present;
    for (const auto& [name, s] : slots) present += (present.empty() ? "" : ", ") + name;
    throw InputError(source, 0, 0,
                     fmt::format("the parameter set has no \"{}\" slot (it has: {})", slot,
                                 present.empty() ? "none" : present));
  }
  return it->second;
}

Eigen::MatrixXd CovarianceOf(const std::vector<double>& std_errors,
                             const Eigen::MatrixXd& correlation) {
  const Eigen::Index k = static_cast<Eigen::Index>(std_errors.size());
  const bool sized = correlation.rows() == k && correlation.cols() == k;
  Eigen::MatrixXd out(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) {
      double r = a == b ? 1.0 : 0.0;
      if (sized && std::isfinite(correlation(a, b))) r = correlation(a, b);
      out(a, b) = r * std_errors[static_cast<size_t>(a)] * std_errors[static_cast<size_t>(b)];
    }
  }
  return out;
}

nlohmann::json GridToJson(const MapGrid& grid) {
  return {{"engine_speed", grid.speed},
          {"manifold_pressure", grid.pressure},
          {"units", {{"engine_speed", "rad/s"}, {"manifold_pressure", "Pa"}}}};
}

MapGrid GridFromJson(const nlohmann::json& j, const std::string& where) {
  auto axis = [&](const char* name, const char* unit) {
    const bool ok = j.is_object() && j.contains(name) && j[name].is_array() &&
                    std::all_of(j[name].begin(), j[name].end(),
                                [](const nlohmann::json& v) { return v.is_number(); });
    if (!ok) {
      throw InputError(
          fmt::format("{}: expected \"{}\", an array of nodes in {}", where, name, unit));
    }
    const std::string given = j.contains("units") && j["units"].is_object()
                                  ? j["units"].value(name, std::string(unit))
                                  : std::string(unit);
    if (given != unit) {
      throw InputError(fmt::format("{}: {} in {}, expected {}", where, name, given, unit));
    }
    return j[name].get<std::vector<double>>();
  };
  return {axis("engine_speed", "rad/s"), axis("manifold_pressure", "Pa")};
}

nlohmann::json TableAxesToJson(const TableAxes& axes) {
  nlohmann::json j = {{"x", axes.x}, {"x_nodes", axes.x_nodes}};
  if (!axes.y.empty()) {
    j["y"] = axes.y;
    j["y_nodes"] = axes.y_nodes;
  }
  return j;
}

TableAxes TableAxesFromJson(const nlohmann::json& j, const std::string& where) {
  auto nodes = [&](const char* key) {
    const bool ok = j.contains(key) && j[key].is_array() && j[key].size() >= 2 &&
                    std::all_of(j[key].begin(), j[key].end(),
                                [](const nlohmann::json& v) { return v.is_number(); });
    if (!ok) throw InputError(fmt::format("{}: expected \"{}\", 2 or more nodes", where, key));
    const std::vector<double> v = j[key].get<std::vector<double>>();
    if (std::adjacent_find(v.begin(), v.end(), std::greater_equal<double>()) != v.end()) {
      throw InputError(fmt::format("{}: the nodes of \"{}\" must ascend", where, key));
    }
    return v;
  };
  if (!j.is_object() || !j.contains("x") || !j["x"].is_string()) {
    throw InputError(
        fmt::format("{}: expected {{\"x\": a signal name, \"x_nodes\": [...]}}", where));
  }
  TableAxes axes;
  axes.x = j["x"].get<std::string>();
  axes.x_nodes = nodes("x_nodes");
  if (j.contains("y")) {
    if (!j["y"].is_string())
      throw InputError(fmt::format("{}: \"y\" must be a signal name", where));
    axes.y = j["y"].get<std::string>();
    axes.y_nodes = nodes("y_nodes");
  }
  return axes;
}

namespace {

double NumberOr(const nlohmann::json& j, double fallback) {
  return j.is_number() ? j.get<double>() : fallback;
}

SlotParameters ParseSlot(const std::string& name, const nlohmann::json& j,
                         const std::string& source) {
  auto fail = [&](const std::string& what) {
    throw InputError(source, 0, 0, fmt::format("slots.{}: {}", name, what));
  };
  if (!j.is_object()) fail("expected a fit result object");
  SlotParameters s;
  s.slot = name;
  s.fit = j;
  if (!j.contains("form") || !j["form"].is_string()) fail("expected \"form\" (a form id)");
  s.form_id = j["form"].get<std::string>();
  if (j.contains("expression") && j["expression"].is_string()) {
    s.expression = j["expression"].get<std::string>();
  }
  if (j.contains("grid")) s.grid = GridFromJson(j["grid"], fmt::format("slots.{}.grid", name));
  if (s.form_id == kTableFormId) {
    if (!j.contains("table")) fail("a \"table\" form needs its \"table\" axes");
    s.table = TableAxesFromJson(j["table"], fmt::format("slots.{}.table", name));
  }
  if (!j.contains("parameters") || !j["parameters"].is_array()) {
    fail("expected a \"parameters\" array");
  }
  std::vector<double> se;
  for (const auto& p : j["parameters"]) {
    if (!p.contains("name") || !p.contains("value") || !p["value"].is_number()) {
      fail("every parameter needs a \"name\" and a numeric \"value\"");
    }
    s.names.push_back(p["name"].get<std::string>());
    s.values.push_back(p["value"].get<double>());
    const bool fixed = p.value("fixed", false);
    const double e = p.contains("std_error") ? NumberOr(p["std_error"], NAN) : NAN;
    if (!fixed && !std::isfinite(e)) s.undetermined.push_back(s.names.back());
    if (!fixed && p.value("at_bound", false)) s.at_bound.push_back(s.names.back());
    se.push_back(fixed || !std::isfinite(e) ? 0.0 : e);
  }
  const Eigen::Index k = static_cast<Eigen::Index>(se.size());
  const nlohmann::json corr = j.value("correlation", nlohmann::json::array());
  Eigen::MatrixXd r = Eigen::MatrixXd::Identity(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) {
      if (corr.is_array() && static_cast<Eigen::Index>(corr.size()) == k &&
          corr[static_cast<size_t>(a)].is_array() &&
          static_cast<Eigen::Index>(corr[static_cast<size_t>(a)].size()) == k) {
        r(a, b) = NumberOr(corr[static_cast<size_t>(a)][static_cast<size_t>(b)], r(a, b));
      }
    }
  }
  s.covariance = CovarianceOf(se, r);
  if (!s.table.empty() && s.table.cells() != s.values.size()) {
    fail(fmt::format("the table has {} cells and {} values", s.table.cells(), s.values.size()));
  }
  if (!s.table.empty()) {
    // A table is a reference (the lookup-table model), not an estimate: no +/- to propagate.
    s.undetermined.clear();
    s.covariance.setZero();
  }
  return s;
}

}  // namespace

ParameterSet ParseParameterSet(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("engine") || !j.contains("slots") || !j["slots"].is_object()) {
    throw InputError(source, 0, 0,
                     "expected a parameter set: {\"engine\": {...}, \"slots\": {...}} as "
                     "`mvemcal fit all` writes it");
  }
  ParameterSet set;
  set.source = source;
  set.engine = ParseEngineSpec(j["engine"].dump(), source + " (engine)");
  for (const auto& [name, entry] : j["slots"].items()) {
    try {
      set.slots[name] = ParseSlot(name, entry, source);
    } catch (const nlohmann::json::exception& e) {  // a value of the wrong JSON type
      std::string what = e.what();
      const size_t bracket = what.find("] ");
      if (bracket != std::string::npos) what = what.substr(bracket + 2);
      throw InputError(source, 0, 0, fmt::format("slots.{}: a value of the wrong type: {}", name, what));
    }
  }
  if (j.contains("provenance")) set.provenance = j["provenance"];
  return set;
}

ParameterSet LoadParameterSet(const std::string& path) {
  const std::string text = ReadInputFile(path, "parameter set", kMaxJsonFileBytes);
  return ParseParameterSet(ParseJsonText(text, path), path);
}

nlohmann::json ParameterSetToJson(const ParameterSet& set) {
  nlohmann::json slots = nlohmann::json::object();
  for (const auto& [name, s] : set.slots) {
    nlohmann::json entry = s.fit.is_object() ? s.fit : nlohmann::json::object();
    entry["slot"] = name;
    entry["form"] = s.form_id;
    if (!s.expression.empty()) entry["expression"] = s.expression;
    if (!s.grid.empty()) entry["grid"] = GridToJson(s.grid);
    if (!s.table.empty()) entry["table"] = TableAxesToJson(s.table);
    nlohmann::json& params = entry["parameters"];
    if (!params.is_array() || params.size() != s.values.size()) params = nlohmann::json::array();
    for (size_t i = 0; i < s.values.size(); ++i) {
      if (i == params.size()) params.push_back(nlohmann::json::object());
      nlohmann::json& p = params[i];
      p["name"] = i < s.names.size() ? s.names[i] : fmt::format("p{}", i);
      if (!std::isfinite(s.values[i])) {
        throw InputError(fmt::format("the {} entry's parameter {} is {}: a parameter set holds "
                                     "finite values only",
                                     name, Printable(p["name"].get<std::string>()), s.values[i]));
      }
      p["value"] = s.values[i];
    }
    slots[name] = entry;
  }
  nlohmann::json j = {{"engine", EngineSpecToJson(set.engine)}, {"slots", slots}};
  if (!set.provenance.is_null()) j["provenance"] = set.provenance;
  return j;
}

}  // namespace mvemcal
