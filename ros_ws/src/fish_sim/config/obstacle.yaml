# Scenario `obstacle` (§5.2): a plate of height 1 and width 0.1 at offset (b, d) upstream of the
# leading edge of a NACA 0018 of unit chord pinned there with k = 6, c = 2 (eq. 5.3); U_inf = 10,
# unit density; 10 lateral-line sensors at 40 Hz.
/**:
  ros__parameters:
    scenario: obstacle
    obstacle:
      b: 6.0
      d: 0.5
      U_inf: 10.0
      k: 6.0
      c: 2.0
      n_sensors: 10
      dt: 0.0125
      coupling: lagged       # implicit | lagged: added mass of the foil near the plate (as the shipped data)
