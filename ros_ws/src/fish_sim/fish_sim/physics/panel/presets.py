"""Body arrangements of the sensing scenarios: the pinned foil behind a plate (§5.2) and the wake tunnel
with a pitching upstream foil and a downstream pinned body, optionally with a passive tail (§4.2).

World frame: the free stream runs along +x; foils face it (leading edge towards -x, angle pi).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .dynamics import PinnedChain, Prescribed, fixed, pitch, pitching
from .errors import finite, nonnegative, positive
from .flow import FlowParams
from .geometry import Outline, ellipse, naca4, rectangle
from .simulation import RigidBody, Simulation


def leading_edge(outline: Outline) -> np.ndarray:
    """Body-frame leading-edge point (the vertex farthest forward)."""
    return outline.vertices[np.argmax(outline.vertices[:, 0])].copy()


@dataclass
class ObstacleParams:
    """§5.2: NACA 0018 of unit chord pinned at its leading edge (origin) with spring k and damper c,
    downstream of a plate of width 0.1 m and height 1 m centred at (-b, d); SI units.

    The plate sheds from its two upstream corners, a street at a Strouhal number near 0.15.  Its inviscid
    vortices are strong (about U_inf^2 dt / 2 each) and hit the weakly sprung foil hard; steps of
    dt <= 0.005 s at U_inf = 10 m/s keep the blob dynamics resolved.
    """

    b: float = 6.0
    d: float = 0.5
    u_inf: float = 10.0
    stiffness: float = 6.0
    damping: float = 2.0
    chord: float = 1.0
    density: float = 1.0
    foil_panels: int = 64
    plate_panels_per_side: int = 10
    blob_radius: float = 0.1
    max_vortices: int = 150

    def __post_init__(self):
        self.b = positive("b", self.b)
        self.d = float(finite("d", self.d))
        self.u_inf = positive("u_inf", self.u_inf)
        self.stiffness = nonnegative("stiffness", self.stiffness)
        self.damping = nonnegative("damping", self.damping)
        self.chord = positive("chord", self.chord)
        self.density = positive("density", self.density)


def make_obstacle(p: ObstacleParams | None = None, initial_angle: float = 0.0) -> Simulation:
    """The obstacle scenario: body 0 the pinned foil (eq. 5.3), body 1 the fixed plate shedding from its
    two upstream corners.  ``initial_angle`` is the foil's deflection from the spring's rest (rad)."""
    p = p or ObstacleParams()
    foil = naca4("0018", p.chord, p.foil_panels)
    plate = rectangle(0.1, 1.0, p.plate_panels_per_side, shed_from="-x")
    le = leading_edge(foil)
    bodies = [RigidBody(foil, density=p.density, name="foil"), RigidBody(plate, name="plate")]
    mech = [PinnedChain([0], [((0.0, 0.0), le)], [np.pi + initial_angle], stiffness=[p.stiffness],
                        damping=[p.damping], rest=[np.pi]),
            Prescribed(1, fixed((-p.b, p.d, 0.0)))]
    flow = FlowParams(density=p.density, free_stream=(p.u_inf, 0.0), blob_radius=p.blob_radius,
                      max_vortices=p.max_vortices, merge_distance=3.0 * p.chord)
    return Simulation(bodies, mech, flow)


@dataclass
class WakeTunnelParams:
    """§4.2 water tunnel (SI units): upstream foil pitching about its centroid, downstream body pinned at
    its leading point a distance ``distance`` behind the upstream leading edge.

    ``body`` is "single" (one NACA 0045 of the head's length... a foil), "hinged" (elliptic head with a
    free NACA 0045 tail on a hinge, the pinned assembly), "head" or "tail" (either part alone).
    """

    body: str = "hinged"
    amplitude: float = np.radians(30.0)
    period: float = 2.0
    u_inf: float = 0.10
    distance: float = 0.30
    upstream_chord: float = 0.0724
    head_length: float = 0.070
    head_width: float = 0.0554
    tail_chord: float = 0.0539
    hinge_gap: float = 0.004
    pin_damping: float = 1e-6
    hinge_damping: float = 1e-6
    density: float = 1000.0
    upstream_panels: int = 48
    body_panels: int = 48
    blob_radius: float = 0.004
    max_vortices: int = 150
    law: Callable | None = None  # optional angle law t -> (angle, rate, acceleration); else A sin(2 pi t / T)

    def __post_init__(self):
        if self.body not in ("single", "hinged", "head", "tail"):
            raise ValueError(f"body must be 'single', 'hinged', 'head' or 'tail', got {self.body!r}")
        for k in ("period", "u_inf", "distance", "upstream_chord", "head_length", "head_width", "tail_chord",
                  "hinge_gap", "density", "blob_radius"):
            setattr(self, k, positive(k, getattr(self, k)))
        self.amplitude = float(finite("amplitude", self.amplitude))
        self.pin_damping = nonnegative("pin_damping", self.pin_damping)
        self.hinge_damping = nonnegative("hinge_damping", self.hinge_damping)


def make_wake_tunnel(p: WakeTunnelParams | None = None) -> Simulation:
    """Body 0: the pitching upstream NACA 0012 (prescribed); bodies 1.. the downstream pinned body."""
    p = p or WakeTunnelParams()
    up = naca4("0012", p.upstream_chord, p.upstream_panels)
    le_up = leading_edge(up)
    # upstream leading edge at the world origin, pivot at its centroid
    pivot = np.array([le_up[0], 0.0])
    if p.law is None:
        motion = pitch(p.amplitude, 2 * np.pi / p.period, pivot, (0.0, 0.0), mean_angle=np.pi)
    else:
        motion = pitching(p.law, pivot, (0.0, 0.0), mean_angle=np.pi)
    bodies = [RigidBody(up, density=p.density, name="upstream")]
    mechs = [Prescribed(0, motion)]
    pin_world = (p.distance, 0.0)
    head = ellipse(0.5 * p.head_length, 0.5 * p.head_width, p.body_panels)
    tail = naca4("0045", p.tail_chord, p.body_panels)
    if p.body == "hinged":
        bodies += [RigidBody(head, density=p.density, name="head"), RigidBody(tail, density=p.density, name="tail")]
        hinge_head = np.array([-0.5 * p.head_length - 0.5 * p.hinge_gap, 0.0])
        hinge_tail = leading_edge(tail) + np.array([0.5 * p.hinge_gap, 0.0])
        mechs.append(PinnedChain([1, 2], [(pin_world, leading_edge(head)), (hinge_head, hinge_tail)],
                                 [np.pi, np.pi], damping=[p.pin_damping, p.hinge_damping]))
    else:
        o = {"single": naca4("0045", p.head_length + p.tail_chord, p.body_panels), "head": head, "tail": tail}[p.body]
        bodies.append(RigidBody(o, density=p.density, name=p.body))
        mechs.append(PinnedChain([1], [(pin_world, leading_edge(o))], [np.pi], damping=[p.pin_damping]))
    flow = FlowParams(density=p.density, free_stream=(p.u_inf, 0.0), blob_radius=p.blob_radius,
                      max_vortices=p.max_vortices, merge_distance=3.0 * p.upstream_chord, reflect_depth=0.005)
    return Simulation(bodies, mechs, flow)
