"""The MJCF model of the robot in the boulder channel, written from the scenario's parameters.

Nothing is read from a file: the chain, the channel and the boulders come from the
configuration and its `TerrainLayout` (the layout every backend shares), so MuJoCo sees the
same course as the other backends. The frame is the project's: channel along +x from x = 0,
floor at z = 0, centerline y = 0, module 0 (the head) first.

Choices that MuJoCo would otherwise make silently (docs/plugins.md, "The MuJoCo backend"):
- angles in radians (``<compiler angle="radian">``; MJCF's default is degrees);
- the terrain's geoms have a higher ``priority`` than the robot's, so a contact takes the
  terrain's friction coefficient (floor, boulder or wall) instead of the larger of the two;
- robot geoms collide with the terrain only (contype/conaffinity), as the other backends do;
- each joint carries an armature (reflected rotor inertia) so the stiff PD servo is stable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np

from undulate.scenario import Configuration
from undulate.scenario.schema import PDPositionController
from undulate.terrain.layout import TerrainLayout
from undulate_mujoco.options import MuJoCoOptions

#: Collision bits: robot geoms touch terrain geoms, and neither touches its own kind.
ROBOT_BITS = 'contype="1" conaffinity="2"'
TERRAIN_BITS = 'contype="2" conaffinity="1"'
#: How far the walls and floor reach beyond the channel's ends, so an exiting robot stays held [m].
CHANNEL_MARGIN_M = 1.0
#: Lift of the start pose above resting contact, so the first step starts without penetration [m].
START_CLEARANCE_M = 1e-4


def widest_boulder_half_width_m(layout: TerrainLayout) -> float:
    """Largest horizontal radius of any boulder's part above the floor [m] (0 without boulders).

    A cap (center below the floor) is widest at the floor, its footprint; a boulder whose center
    is at or above the floor is widest at its equator, its radius.
    """
    if layout.n_boulders == 0:
        return 0.0
    above = layout.boulder_centers_m[:, 2] >= 0
    widths = np.where(above, layout.boulder_radii_m, layout.footprint_radii_m())
    return float(widths.max())


def start_lateral_offset_m(
    config: Configuration, layout: TerrainLayout, options: MuJoCoOptions
) -> float:
    """The y of the straight start: beside the boulder row, touching no boulder [m].

    The serpenoid shape is wider than the channel (docs/physics/drake.md), so the robot starts
    straight, midway between the widest boulder and the +y wall, and the command ramps in.
    """
    if options.start_lateral_offset_m is not None:
        return options.start_lateral_offset_m
    return 0.5 * (widest_boulder_half_width_m(layout) + 0.5 * layout.channel_width_m)


def _attrs(values: Mapping[str, object]) -> str:
    return " ".join(f"{key}={quoteattr(str(value))}" for key, value in values.items())


def _vec(*values: float) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def build_mjcf(
    config: Configuration, layout: TerrainLayout, options: MuJoCoOptions, com_x_m: float
) -> str:
    """MJCF of the robot (straight, centered at `com_x_m` [m]) in the channel of `layout`."""
    robot = config.scenario.robot
    controller = config.scenario.controller
    if not isinstance(controller, PDPositionController):
        raise TypeError(f"the MuJoCo backend runs pd_position controllers, not {controller.kind!r}")
    pitch = robot.link_pitch_m
    half = (robot.module_length_m / 2, robot.module_width_m / 2, robot.module_height_m / 2)
    y0 = start_lateral_offset_m(config, layout, options)
    head_x = com_x_m + pitch * robot.n_joints / 2  # equal masses: the centroid is the CoM
    head_z = half[2] + START_CLEARANCE_M
    solref = _vec(options.contact_time_constant_s, options.contact_damping_ratio)

    def terrain_geom(name: str, shape: str, size: str, pos: str, friction: float) -> str:
        # condim 1 (frictionless) where the coefficient is zero, else 3 (sliding friction).
        attrs = {
            "name": name,
            "type": shape,
            "size": size,
            "pos": pos,
            "friction": _vec(friction, 0.0, 0.0),
            "condim": 3 if friction > 0 else 1,
            "priority": 1,
        }
        return f'<geom {_attrs(attrs)} {TERRAIN_BITS} solref="{solref}"/>'

    length = layout.channel_length_m
    x_mid, x_half = length / 2, length / 2 + CHANNEL_MARGIN_M
    wall_t = 0.01
    world = [
        terrain_geom(
            "floor", "plane", _vec(x_half, 1.0, 0.05), _vec(x_mid, 0, 0), layout.floor_friction
        )
    ]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        y = sign * (layout.channel_width_m / 2 + wall_t / 2)
        world.append(
            terrain_geom(
                f"wall_{side}",
                "box",
                _vec(x_half, wall_t / 2, layout.wall_height_m / 2),
                _vec(x_mid, y, layout.wall_height_m / 2),
                layout.wall_friction,
            )
        )
    for i, (center, radius) in enumerate(
        zip(layout.boulder_centers_m, layout.boulder_radii_m, strict=True)
    ):
        world.append(
            terrain_geom(
                f"boulder{i}", "sphere", _vec(radius), _vec(*center), layout.boulder_friction
            )
        )

    geom = (
        f'<geom type="box" size="{_vec(*half)}" mass="{robot.module_mass_kg:.9g}" {ROBOT_BITS} '
        f'friction="1 0 0" solref="{solref}"/>'
    )
    chain = f'<body name="module0" pos="{_vec(head_x, y0, head_z)}"><freejoint name="base"/>{geom}'
    for m in range(1, robot.n_joints + 1):
        chain += (
            f'<body name="module{m}" pos="{_vec(-pitch, 0, 0)}">'
            f'<joint name="joint{m}" type="hinge" axis="0 0 1" pos="{_vec(pitch / 2, 0, 0)}" '
            f'armature="{options.joint_armature_kg_m2:.9g}"/>{geom}'
        )
    chain += "</body>" * (robot.n_joints + 1)

    kp, kd, limit = controller.kp_Nm_per_rad, controller.kd_Nm_s_per_rad, controller.torque_limit_Nm
    # force = kp * ctrl - kp * q - kd * qdot: with ctrl = q* + (kd/kp) v* this is the PD law
    # kp (q* - q) + kd (v* - qdot) of the scenario's controller, clamped to +-limit.
    actuators = "".join(
        f'<general name="servo{m}" joint="joint{m}" gaintype="fixed" biastype="affine" '
        f'gainprm="{kp:.9g}" biasprm="{_vec(0.0, -kp, -kd)}" '
        f'forcelimited="true" forcerange="{_vec(-limit, limit)}"/>'
        for m in range(1, robot.n_joints + 1)
    )
    return (
        '<mujoco model="undulate">'
        '<compiler angle="radian" autolimits="true"/>'
        f'<option timestep="{options.time_step_s:.9g}" integrator="{options.integrator}" '
        f'cone="{options.cone}" solver="Newton" iterations="{options.solver_iterations}" '
        f'tolerance="{options.solver_tolerance:.9g}"/>'
        f"<worldbody>{''.join(world)}{chain}</worldbody>"
        f"<actuator>{actuators}</actuator>"
        "</mujoco>"
    )


def servo_control(
    command_rad: np.ndarray, command_rate_rad_s: np.ndarray, controller: PDPositionController
) -> np.ndarray:
    """(T, N) actuator controls q* + (kd/kp) v* for commanded angles and rates (see build_mjcf)."""
    return (
        command_rad + (controller.kd_Nm_s_per_rad / controller.kp_Nm_per_rad) * command_rate_rad_s
    )


def ramp(time_s: np.ndarray, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Half-cosine amplitude envelope r(t) from 0 to 1 over `ramp_s` [s], and dr/dt [1/s]."""
    if ramp_s <= 0:
        return np.ones_like(time_s), np.zeros_like(time_s)
    u = np.clip(time_s / ramp_s, 0.0, 1.0)
    inside = (time_s > 0) & (time_s < ramp_s)
    rate = np.where(inside, 0.5 * math.pi / ramp_s * np.sin(math.pi * u), 0.0)
    return 0.5 - 0.5 * np.cos(math.pi * u), rate
