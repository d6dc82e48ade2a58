#pragma once
// A user-defined candidate form for a slot, from an expression, the way the seed edits the
// symbolic equations of its MapleSim components:
//   throttle angle:  "g = a0 + a1*cos(phi) + a2*cos(phi)^2"   (phi in rad, phi_deg in deg)
//   pressure:        "f = 1 - exp(k*(pr - 1))"                 (pr = Pm/P0)
//   engine slots:    "eta_v = e0 + e1*n + e2*pm", "eta_i = ...", "friction_power = ..." (kW),
//                    "pumping_power = ..." (kW), "load_power = p6*n_krpm^3" (kW), over
//                    n [rpm], n_krpm, w [rad/s], pm [kPa], pm_bar, tm [K], lambda, spark [deg]
// Every other name is a parameter (start values from `start`, 1 when not given). The form is
// evaluated by the expression program in double and under the fitters' Jet (exact
// derivatives) and plugs into the slot fitters like a built-in form.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model/forms/registry.h"

namespace mvemcal {

// A user form's id is its text in braces, "expr{eta_v = e0 + e1*n}", so composite slot ids
// ("G*F", "F+P", "E-F-P") split at the separators outside braces.
std::string ExpressionFormId(const std::string& text);
std::string ExpressionOfFormId(const std::string& id);  // "" unless an expression's id
std::vector<std::string> SplitFormId(const std::string& id, char sep);

// --start serves every --expr: the values of the parameters this expression has; and a check
// that each given name belongs to one of the expressions (InputError otherwise).
std::map<std::string, double> StartValuesFor(const std::string& text,
                                             const std::map<std::string, double>& start);
void CheckStartValues(const std::vector<std::string>& texts,
                      const std::map<std::string, double>& start);

// The variables and outputs, for --help texts.
std::string ExpressionVariablesHelp();

std::shared_ptr<FormInfo> MakeExpressionForm(const std::string& text, Slot slot,
                                             const std::map<std::string, double>& start);

}  // namespace mvemcal
