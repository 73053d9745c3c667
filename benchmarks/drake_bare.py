"""A bare Drake diagram of the project's scene, built with pydrake alone, for speed comparisons.

The same robot (ten box modules of the scenario's size and mass, yaw hinges halfway between the
centers, in-plant PD servos with the scenario's gains, the option's torque limit, rotor inertia
and joint damping), the same channel (floor slab or HalfSpace, 0.5 m wall boxes, the layout's
boulder spheres), the same contact properties (the backend's own `proximity_properties`, so
the two cannot drift apart) and friction pairing, the same step. What it
leaves out is everything the project adds around Drake: the command is Drake's C++ `Sine`
source (no start ramp, no spline), nothing is logged, and a trial is one `AdvanceTo` per gait
cycle. Besides the contact properties, only the layout and the gait's phases are read from the
project, before the clock starts.

Variants for the cost study (docs/physics/drake.md, sections 10 and 11): `floor="halfspace"`,
`module_shape="corner_spheres"` (eight spheres at each module's corners instead of a box),
`collision=False` (no collision geometry at all), `pressure_pairs` (which pairs are
hydroelastic), and `time_step_s=0` (a continuous plant, for the error-controlled integrators;
Drake 1.51 evaluates the in-plant PD servos there too).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from undulate.backends.drake.options import DrakeOptions
from undulate.backends.drake.scene import proximity_properties
from undulate.scenario.configuration import Configuration
from undulate.terrain.layout import TerrainLayout


@dataclasses.dataclass
class BareScene:
    diagram: Any
    plant: Any
    head_body: Any
    period_s: float


def trial_phase_rad(config: Configuration, options: DrakeOptions) -> float:
    """The gait phase of the project's trial 0, so the bare diagram drives the same wave."""
    from undulate.scenario import trial_specs
    from undulate.sim.trial import prepare_trial

    return prepare_trial(
        config, trial_specs(config, 1)[0], "drake", options
    ).start.initial.phase_rad


def gait_sine_parameters(
    config: Configuration, phase_rad: float
) -> tuple[float, float, np.ndarray]:
    """(amplitude [rad], omega [rad/s], phases (N,) [rad]) with q_m(t) = A sin(omega t + p_m)."""
    gait = config.scenario.gait
    n = config.scenario.robot.n_joints
    t = np.array([100.0 * gait.period_s])  # far past any ramp
    q = gait.joint_angles_rad(t, n, phase_rad)[0]
    v = gait.joint_velocities_rad_s(t, n, phase_rad)[0]
    amplitude = math.radians(gait.amplitude_deg)
    omega = 2.0 * math.pi / gait.period_s
    # q = A sin(psi), v = A omega cos(psi) with psi = omega t + p (the sign of omega in v).
    psi = np.arctan2(q / amplitude, v / (amplitude * omega))
    return amplitude, omega, psi - omega * t[0]


def build_bare(
    config: Configuration,
    layout: TerrainLayout,
    options: DrakeOptions,
    *,
    floor: str = "slab",
    module_shape: str = "box",
    collision: bool = True,
    pressure_pairs: str = "boulders",
    command: str = "sine",
    loggers: bool | str = False,
) -> BareScene:
    """Build the bare diagram. pressure_pairs: 'none', 'boulders' (project default) or 'all'.

    The command is the gait at the phase of the project's trial 0. command='sine' (default) is
    Drake's C++ `Sine` at full amplitude from t = 0; 'sine_spline' is the same command through
    a `TrajectorySource` of a cubic Hermite spline, knots every 40 ms (the source's cost, the
    physics unchanged to the spline's 1e-6 rad); 'spline' is the project's own command, ramped
    in over the start ramp, through the same source (the project's physics). loggers=True adds
    the project's two per-step LogVectorOutput sinks ('per_step': per-step publishing instead
    of periodic; 'state_only': the state sink alone): the per-step costs the project adds
    inside Drake, measured one at a time.
    """
    from pydrake.geometry import Box, HalfSpace, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import (
        FixedOffsetFrame,
        PdControllerGains,
        RevoluteJoint,
        SpatialInertia,
    )
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, Multiplexer, Sine, TrajectorySource

    robot = config.scenario.robot
    controller = config.scenario.controller
    builder = DiagramBuilder()
    hydro = options.contact_model == "hydroelastic" and pressure_pairs != "none"
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=options.time_step_s,
            discrete_contact_approximation=options.discrete_contact_approximation,
            contact_model="hydroelastic_with_fallback" if hydro else "point",
        ),
        builder,
    )
    targets = [layout.floor_friction, layout.boulder_friction, layout.wall_friction]
    mu_r = max(max(targets), 1e-6)

    def pair(mu_t: float) -> float:
        return mu_t * mu_r / (2.0 * mu_r - mu_t)

    module_role = "compliant" if hydro and options.compliant_side == "modules" else None
    boulder_role = None
    if hydro:
        boulder_role = "rigid" if options.compliant_side == "modules" else "compliant"
        if module_role is None:
            module_role = "rigid"
    surround_role = "rigid" if hydro and pressure_pairs == "all" else None

    size = (robot.module_length_m, robot.module_width_m, robot.module_height_m)
    inertia = SpatialInertia.SolidBoxWithMass(robot.module_mass_kg, *size)
    module_props = proximity_properties(options, mu_r, module_role)
    corner_radius_m = 0.25 * robot.module_width_m
    bodies = []
    for m in range(robot.n_modules):
        body = plant.AddRigidBody(f"module_{m}", inertia)
        if collision and module_shape == "box":
            plant.RegisterCollisionGeometry(
                body, RigidTransform(), Box(*size), f"c{m}", module_props
            )
        elif collision:
            # Eight spheres whose outer surfaces touch the box's faces at its corners.
            half = np.array(size) / 2.0 - corner_radius_m
            for k, signs in enumerate(
                np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)
            ):
                plant.RegisterCollisionGeometry(
                    body,
                    RigidTransform(signs * half),
                    Sphere(corner_radius_m),
                    f"c{m}_{k}",
                    proximity_properties(options, mu_r, module_role, corner_radius_m),
                )
        bodies.append(body)
    gains = PdControllerGains(p=controller.kp_Nm_per_rad, d=controller.kd_Nm_s_per_rad)
    limit_Nm = options.servo_torque_limit_Nm or controller.torque_limit_Nm
    half_pitch = 0.5 * robot.link_pitch_m
    for m in range(1, robot.n_modules):
        parent = plant.AddFrame(
            FixedOffsetFrame(
                f"p{m}", bodies[m - 1].body_frame(), RigidTransform([-half_pitch, 0, 0])
            )
        )
        child = plant.AddFrame(
            FixedOffsetFrame(f"c{m}", bodies[m].body_frame(), RigidTransform([half_pitch, 0, 0]))
        )
        joint = plant.AddJoint(
            RevoluteJoint(
                f"j{m}", parent, child, [0.0, 0.0, 1.0], options.joint_damping_Nm_s_per_rad
            )
        )
        actuator = plant.AddJointActuator(f"a{m}", joint, limit_Nm)
        actuator.set_controller_gains(gains)
        actuator.set_default_rotor_inertia(options.rotor_inertia_kg_m2)
        actuator.set_default_gear_ratio(options.gear_ratio)

    world = plant.world_body()
    if collision:
        floor_props = proximity_properties(options, pair(layout.floor_friction), surround_role)
        if floor == "halfspace":
            plant.RegisterCollisionGeometry(
                world, RigidTransform(), HalfSpace(), "floor", floor_props
            )
        else:
            plant.RegisterCollisionGeometry(
                world,
                RigidTransform([0.5 * layout.channel_length_m, 0.0, -0.5]),
                Box(layout.channel_length_m + 2.0, layout.channel_width_m + 2.0, 1.0),
                "floor",
                floor_props,
            )
        wall_props = proximity_properties(options, pair(layout.wall_friction), surround_role)
        for side, sign in (("l", 1.0), ("r", -1.0)):
            plant.RegisterCollisionGeometry(
                world,
                RigidTransform(
                    [
                        0.5 * layout.channel_length_m,
                        sign * (0.5 * layout.channel_width_m + 0.25),
                        0.5 * layout.wall_height_m,
                    ]
                ),
                Box(layout.channel_length_m, 0.5, layout.wall_height_m),
                f"wall_{side}",
                wall_props,
            )
        boulder_props = proximity_properties(
            options, pair(layout.boulder_friction), boulder_role, options.boulder_resolution_hint_m
        )
        for i, (center, radius) in enumerate(
            zip(layout.boulder_centers_m, layout.boulder_radii_m, strict=True)
        ):
            plant.RegisterCollisionGeometry(
                world,
                RigidTransform(np.asarray(center, float)),
                Sphere(float(radius)),
                f"b{i}",
                boulder_props,
            )
    plant.Finalize()

    n = robot.n_joints
    desired_port = plant.get_desired_state_input_port(bodies[0].model_instance())
    phase_rad = trial_phase_rad(config, options)
    if command in ("spline", "sine_spline"):
        spline = _command_spline(config, options, phase_rad, ramped=command == "spline")
        builder.Connect(
            builder.AddSystem(
                TrajectorySource(spline, output_derivative_order=1)
            ).get_output_port(),
            desired_port,
        )
    else:
        amplitude, omega, phases = gait_sine_parameters(config, phase_rad)
        sine = builder.AddSystem(Sine(np.full(n, amplitude), np.full(n, omega), phases))
        mux = builder.AddSystem(Multiplexer([n, n]))
        builder.Connect(sine.get_output_port(0), mux.get_input_port(0))
        builder.Connect(sine.get_output_port(1), mux.get_input_port(1))
        builder.Connect(mux.get_output_port(0), desired_port)
    if loggers:
        step_s = 0.0 if loggers == "per_step" else options.time_step_s
        LogVectorOutput(plant.get_state_output_port(bodies[0].model_instance()), builder, step_s)
        if loggers != "state_only":
            LogVectorOutput(
                plant.get_net_actuation_output_port(bodies[0].model_instance()), builder, step_s
            )
    diagram = builder.Build()
    return BareScene(diagram, plant, bodies[0], config.period_s)


def _command_spline(
    config: Configuration, options: DrakeOptions, phase_rad: float, *, ramped: bool
) -> Any:
    """The servo command q*(t + dt) as a spline: the project's own (ramped) or the plain gait."""
    from pydrake.trajectories import PiecewisePolynomial

    from undulate.backends.drake.backend import COMMAND_KNOT_S, command_spline
    from undulate.scenario import trial_specs
    from undulate.sim.command import commanded_state
    from undulate.sim.trial import prepare_trial

    if ramped:
        prepared = prepare_trial(config, trial_specs(config, 1)[0], "drake", options)
        return command_spline(prepared, options.time_step_s)
    dt_s = options.time_step_s
    knots_s = np.arange(0.0, config.scenario.gait.duration_s + 3 * COMMAND_KNOT_S, COMMAND_KNOT_S)
    q, v = commanded_state(config, 0.0, knots_s + dt_s, phase_rad)
    return PiecewisePolynomial.CubicHermite(knots_s, q.T, v.T)


def start_pose_m(
    config: Configuration, layout: TerrainLayout, options: DrakeOptions
) -> list[float]:
    """The project's straight start for trial 0: head position [x, y, z] [m]."""
    from undulate.scenario import trial_specs
    from undulate.sim.trial import prepare_trial

    prepared = prepare_trial(config, trial_specs(config, 1)[0], "drake", options)
    return [float(x) for x in prepared.head_position_m]


def run_bare(
    scene: BareScene,
    head_xyz_m: list[float],
    duration_s: float,
    simulator_config: Any = None,
    on_cycle: Any = None,
) -> float:
    """One trial: a fresh context, the straight start, one AdvanceTo per gait cycle; wall [s].

    `simulator_config` (a SimulatorConfig) chooses the integrator of a continuous plant;
    `on_cycle(plant_context)` is called after every cycle, outside the timed Drake work only
    in the sense that it is cheap (a few position reads).
    """
    import time

    from pydrake.math import RigidTransform
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    context = scene.diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    scene.plant.SetFreeBodyPose(plant_context, scene.head_body, RigidTransform(head_xyz_m))
    simulator = Simulator(scene.diagram, context)
    if simulator_config is not None:
        ApplySimulatorConfig(simulator_config, simulator)
    start = time.perf_counter()
    simulator.Initialize()
    t = 0.0
    while t < duration_s - 1e-9:
        t = min(t + scene.period_s, duration_s)
        simulator.AdvanceTo(t)
        if on_cycle is not None:
            on_cycle(plant_context)
    return time.perf_counter() - start
