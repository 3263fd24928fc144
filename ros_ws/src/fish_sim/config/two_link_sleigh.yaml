# Scenario `two_link_sleigh`: the flexible sleigh of chapter 3 (rescaled units of §3.2),
# its joint forced by A sin(Omega t) (eq. 3.10) on the turning branch of Figs. 3.5-3.6.
/**:
  ros__parameters:
    scenario: two_link_sleigh
    two_link_sleigh:
      eps: 0.15
      c: 0.001
      A: 1.0
      Omega: 21.0
      u0: 0.0
      delta0: 0.01
      dt: 0.005
