# Scenario `swim`: the free NACA 0018 swimmer of §2.3.2 on the vortex panel method, driven by
# /fish/torque_cmd (the reaction-wheel torque), carrying a lateral line of pressure sensors.
/**:
  ros__parameters:
    scenario: swim
    swim:
      chord: 1.0
      density: 16.0          # fluid and (neutrally buoyant) body [kg/m^3]; tau = sin t swims at 0.70 BL/s
      n_panels: 64
      max_vortices: 120
      n_sensors: 10
      pressure_noise: 0.0    # [Pa]
      dt: 0.025              # [s]; 40 Hz kinematics and lateral line
