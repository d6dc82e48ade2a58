#pragma once
// Engine constants a form may read: geometry and gas properties that are known, not
// fitted. All SI. Built from engine.json by EngineSpec::FormConstants(); the defaults are the
// seed's engine (thesis chapter 6: 4 cylinders, bore 85 mm, stroke 100 mm, throttle bore
// 64 mm, pin 8 mm, closed at 7 degrees, open at 90).

namespace mvemcal {

struct Constants {
  int cylinders = 4;
  double bore = 0.085;                        // m
  double stroke = 0.100;                      // m
  double compression_ratio = 9.8;             // -
  double gas_constant = 287.0;                // J/(kg*K)
  double gamma = 1.4;                         // -
  double throttle_bore = 0.064;               // m
  double pin_diameter = 0.008;                // m
  double closed_angle = 0.12217304763960307;  // rad (7 deg)
  double open_angle = 1.5707963267948966;     // rad (90 deg)
  double lower_heating_value = 43e6;          // J/kg
  double stoichiometric_afr = 14.67;          // -

  // Swept volume of one cylinder, pi/4 * B^2 * S [m^3].
  double DisplacementPerCylinder() const {
    return 3.14159265358979323846 / 4.0 * bore * bore * stroke;
  }
};

}  // namespace mvemcal
