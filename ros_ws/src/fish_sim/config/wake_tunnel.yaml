# Scenario `wake_tunnel` (§4.2): a foil of chord 7.24 cm pitching theta = A(t) F(t) (eq. 4.1: square
# wave, rate limited to 200 deg/s, small jitter) upstream of a body pinned at its leading edge a
# distance D downstream, in a tunnel flow u_inf. Body cases: pinned (ellipse head + NACA 0045
# tail on a free hinge at the centre of its nose circle, its leading edge hinge_gap behind the head),
# fixed (hinge locked), head (ellipse alone), tail (NACA 0045 alone).
/**:
  ros__parameters:
    scenario: wake_tunnel
    wake_tunnel:
      A_deg: 30.0            # {20, 30, 40}
      T: 2.0                 # {1.5, 2.0, 2.5} s
      u_inf: 0.10            # {0.08, 0.10, 0.12} m/s
      D: 0.165               # {0.165, 0.30} m
      body_case: pinned      # pinned | fixed | head | tail
      hinge_gap: 0.004       # m between the head's rear and the tail's leading edge
      dt: 0.016666666666666666
      coupling: implicit     # implicit | lagged: added mass between head and tail (lagged pumps energy)
