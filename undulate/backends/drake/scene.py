"""The Drake diagram of one configuration: the core's scene description, translated, and loggers.

Nothing about the robot or the channel is decided here: `undulate.sim.scene.describe_scene`
gives the modules, hinges, servos, floor, walls and boulders, and this module turns them into a
MultibodyPlant. What is Drake's own lives in one named place each:
- contact: `plant_config` (the plant's contact model and solver), `_hydro_roles` and
  `proximity_properties` (each geometry's contact material and pressure field; the bare
  benchmark diagram uses it too), `pair_friction_settings` (Drake's rule for combining two
  coefficients);
- the servos: `_add_servo` (one in-plant PD actuator per hinge, with its effort limit);
- the floor: `_add_floor` (the slab, or a half-space by option; see there).
Every number has its reason in docs/physics/drake.md.

pydrake is imported inside the functions, so importing this module costs nothing.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from undulate.backends.drake.options import DrakeOptions
from undulate.sim.scene import Geometry, Hinge, SceneDescription

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat


@dataclasses.dataclass
class Scene:
    """A built diagram and the handles a trial needs; reused by every trial of a configuration.

    Attributes:
        diagram, plant, scene_graph: the Drake systems.
        desired_source: TrajectorySource feeding the PD controllers' desired state [q*, v*].
        state_logger, actuation_logger: VectorLogSinks of the robot state and the net actuation,
            sampled once per step.
        head_body: the free head module.
        q_quaternion, q_position, q_joints: indices of the head quaternion (w, x, y, z), head
            position and joint angles in the robot's position vector.
        v_joints: indices of the joint rates in the robot's velocity vector.
        n_positions: size of the robot's position vector.
        time_step_s: the plant's step [s].
    """

    diagram: Any
    plant: Any
    scene_graph: Any
    desired_source: Any
    state_logger: Any
    actuation_logger: Any
    head_body: Any
    q_quaternion: NDArray[np.intp]
    q_position: NDArray[np.intp]
    q_joints: NDArray[np.intp]
    v_joints: NDArray[np.intp]
    n_positions: int
    time_step_s: float


def pair_friction_settings(scene: SceneDescription) -> tuple[float, dict[str, float]]:
    """Per-geometry friction so that each robot-terrain pair gets the description's coefficient.

    Drake combines two geometries' coefficients as mu = 2 mu_a mu_b / (mu_a + mu_b). With the
    robot's value mu_r at least every target mu_t, the terrain value
    mu_g = mu_t mu_r / (2 mu_r - mu_t) makes the pair's combination exactly mu_t.

    Returns:
        (robot coefficient, {geometry name: terrain coefficient}).
    """
    robot = max(scene.max_friction, 1e-6)
    return robot, {
        g.name: g.friction * robot / (2.0 * robot - g.friction) for g in scene.geometries
    }


def proximity_properties(
    options: DrakeOptions,
    friction: float,
    hydroelastic: str | None,
    resolution_hint_m: float | None = None,
) -> Any:
    """Proximity properties: contact material, and a rigid or compliant pressure field."""
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        ProximityProperties,
    )
    from pydrake.multibody.plant import CoulombFriction

    props = ProximityProperties()
    AddContactMaterial(
        dissipation=options.hunt_crossley_dissipation_s_per_m,
        point_stiffness=options.point_stiffness_N_per_m,
        friction=CoulombFriction(friction, friction),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", options.relaxation_time_s)
    if hydroelastic == "rigid":
        if resolution_hint_m is None:
            AddRigidHydroelasticProperties(props)
        else:
            AddRigidHydroelasticProperties(resolution_hint_m, props)
    elif hydroelastic == "compliant":
        # Boxes ignore the hint (Drake meshes them by their medial axis); spheres use it.
        hint_m = resolution_hint_m if resolution_hint_m is not None else 1.0
        AddCompliantHydroelasticProperties(hint_m, options.hydroelastic_modulus_Pa, props)
    return props


def _hydro_roles(options: DrakeOptions) -> dict[str, str | None]:
    """Which geometry gets which hydroelastic representation (None: point contact only)."""
    if options.contact_model == "point":
        return {"module": None, "boulder": None, "floor": None, "wall": None}
    compliant_modules = options.compliant_side == "modules"
    surroundings = "rigid" if options.hydroelastic_floor_and_walls else None
    if not compliant_modules and options.hydroelastic_floor_and_walls:
        # A rigid robot against rigid floor/walls would fall back to point contact anyway.
        surroundings = None
    return {
        "module": "compliant" if compliant_modules else "rigid",
        "boulder": "rigid" if compliant_modules else "compliant",
        "floor": surroundings,
        "wall": surroundings,
    }


def plant_config(options: DrakeOptions) -> Any:
    """The plant's step, contact model and discrete contact solver."""
    from pydrake.multibody.plant import MultibodyPlantConfig

    return MultibodyPlantConfig(
        time_step=options.time_step_s,
        discrete_contact_approximation=options.discrete_contact_approximation,
        contact_model="point" if options.contact_model == "point" else "hydroelastic_with_fallback",
        use_sampled_output_ports=True,
    )


def _add_servo(plant: Any, joint: Any, hinge: Hinge, options: DrakeOptions) -> Any:
    """The hinge's actuator: an in-plant PD servo with the description's gains.

    The effort limit is the servo's own (`servo_torque_limit_Nm`) where the options give one,
    else the controller's; the motor's rotor reflects into the joint as
    rotor_inertia * gear_ratio^2 (docs/physics/drake.md, the servo as it is).
    """
    from pydrake.multibody.tree import PdControllerGains

    servo = hinge.servo
    limit_Nm = options.servo_torque_limit_Nm or servo.torque_limit_Nm
    actuator = plant.AddJointActuator(f"servo_{hinge.child}", joint, limit_Nm)
    actuator.set_controller_gains(PdControllerGains(p=servo.kp_Nm_per_rad, d=servo.kd_Nm_s_per_rad))
    actuator.set_default_rotor_inertia(options.rotor_inertia_kg_m2)
    actuator.set_default_gear_ratio(options.gear_ratio)
    return actuator


def _add_floor(plant: Any, floor: Geometry, props: Any, visual: bool, shape: str) -> None:
    """The floor: the description's slab box, or a HalfSpace with the same top face z = 0.

    A HalfSpace registered on the world body is anchored and never moved, so Drake issue
    #19263 (a half-space on a moving body) does not apply (docs/physics/drake.md, section 10).
    Its contact with a module is the same point contact with normal +z as the slab's top face
    gives; it reaches beyond the slab's overhang, where no trial goes before a rule ends it.
    The view draws the slab either way.
    """
    from pydrake.geometry import Box, HalfSpace, Rgba
    from pydrake.math import RigidTransform

    pose, box = translation(floor.center_m), Box(*floor.size_m)
    if shape == "halfspace":
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), HalfSpace(), floor.name, props
        )
    else:
        plant.RegisterCollisionGeometry(plant.world_body(), pose, box, floor.name, props)
    if visual:
        plant.RegisterVisualGeometry(
            plant.world_body(), pose, box, f"{floor.name}_visual", Rgba(0.9, 0.9, 0.9, 1.0).rgba
        )


def build_scene(
    scene: SceneDescription,
    options: DrakeOptions,
    meshcat: Meshcat | None = None,
) -> Scene:
    """Build the diagram of a scene description (robot, channel, boulders, PD servos, loggers)."""
    from pydrake.geometry import Box, Rgba, Role, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.multibody.tree import RevoluteJoint, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(plant_config(options), builder)
    roles = _hydro_roles(options)
    mu_robot, mu_terrain = pair_friction_settings(scene)
    visual = meshcat is not None

    # The robot: module 0 is the head and the free body; joint m hinges module m to module m-1.
    instance = plant.AddModelInstance("robot")
    # A compliant box's pressure field is built on Drake's fixed box mesh; no resolution needed.
    module_props = proximity_properties(options, mu_robot, roles["module"])
    bodies = []
    for m, module in enumerate(scene.bodies):
        # Drake's solid box is the description's inertia (ModuleBody.inertia_kg_m2).
        inertia = SpatialInertia.SolidBoxWithMass(module.mass_kg, *module.size_m)
        body = plant.AddRigidBody(module.name, instance, inertia)
        plant.RegisterCollisionGeometry(
            body, RigidTransform(), Box(*module.size_m), module.name, module_props
        )
        if visual:
            color = Rgba(0.85, 0.3, 0.1, 1.0) if m == 0 else Rgba(0.15, 0.3, 0.75, 1.0)
            plant.RegisterVisualGeometry(
                body, RigidTransform(), Box(*module.size_m), f"{module.name}_visual", color.rgba
            )
        bodies.append(body)
    joints = []
    for hinge in scene.hinges:
        parent, child = bodies[hinge.parent], bodies[hinge.child]
        frame_on_parent = plant.AddFrame(
            _offset_frame(f"{hinge.name}_parent", parent.body_frame(), hinge.parent_offset_m)
        )
        frame_on_child = plant.AddFrame(
            _offset_frame(f"{hinge.name}_child", child.body_frame(), hinge.child_offset_m)
        )
        joint = plant.AddJoint(
            RevoluteJoint(  # type: ignore[call-overload]  # the stubs reject a list axis
                hinge.name,
                frame_on_parent,
                frame_on_child,
                list(hinge.axis),
                hinge.lower_limit_rad,
                hinge.upper_limit_rad,
                options.joint_damping_Nm_s_per_rad,
            )
        )
        _add_servo(plant, joint, hinge, options)
        joints.append(joint)

    # The channel, on the world body: floor, two walls, boulders.
    world = plant.world_body()
    _add_floor(
        plant,
        scene.floor,
        proximity_properties(options, mu_terrain[scene.floor.name], roles["floor"]),
        visual,
        options.floor_shape,
    )
    for wall in scene.walls:
        pose, box = translation(wall.center_m), Box(*wall.size_m)
        wall_props = proximity_properties(options, mu_terrain[wall.name], roles["wall"])
        plant.RegisterCollisionGeometry(world, pose, box, wall.name, wall_props)
        if visual:
            plant.RegisterVisualGeometry(
                world, pose, box, f"{wall.name}_visual", Rgba(0.6, 0.6, 0.6, 0.3).rgba
            )
    for boulder in scene.boulders:
        pose, sphere = translation(boulder.center_m), Sphere(boulder.size_m[0])
        boulder_props = proximity_properties(
            options, mu_terrain[boulder.name], roles["boulder"], options.boulder_resolution_hint_m
        )
        plant.RegisterCollisionGeometry(world, pose, sphere, boulder.name, boulder_props)
        if visual:
            color = Rgba(0.9, 0.8, 0.5, 1.0) if boulder.row == 0 else Rgba(0.5, 0.7, 0.4, 1.0)
            plant.RegisterVisualGeometry(world, pose, sphere, f"{boulder.name}_visual", color.rgba)
    plant.Finalize()

    # The servos' desired state [q*, v*]: a trajectory of q* and its derivative, replaced per trial.
    n_joints = len(scene.hinges)
    placeholder = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.zeros((n_joints, 2)))
    desired = builder.AddSystem(TrajectorySource(placeholder, output_derivative_order=1))
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))
    state_logger = LogVectorOutput(
        plant.get_state_output_port(instance), builder, options.time_step_s
    )
    actuation_logger = LogVectorOutput(
        plant.get_net_actuation_output_port(instance), builder, options.time_step_s
    )
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        params = MeshcatVisualizerParams()
        params.role = Role.kIllustration
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()

    head = bodies[0]
    q0 = head.floating_positions_start()
    return Scene(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        desired_source=desired,
        state_logger=state_logger,
        actuation_logger=actuation_logger,
        head_body=head,
        q_quaternion=_instance_indices(plant, instance, list(range(q0, q0 + 4)), positions=True),
        q_position=_instance_indices(plant, instance, list(range(q0 + 4, q0 + 7)), positions=True),
        q_joints=_instance_indices(
            plant, instance, [j.position_start() for j in joints], positions=True
        ),
        v_joints=_instance_indices(
            plant, instance, [j.velocity_start() for j in joints], positions=False
        ),
        n_positions=plant.num_positions(instance),
        time_step_s=options.time_step_s,
    )


def translation(xyz_m: Any) -> Any:
    """A RigidTransform that only translates by `xyz_m` (3,) [m]."""
    from pydrake.math import RigidTransform

    # pydrake's stubs spell the vector type in a way no numpy array matches.
    return RigidTransform(np.asarray(xyz_m, dtype=float))  # type: ignore[arg-type]


def _offset_frame(name: str, frame: Any, x_m: float) -> Any:
    from pydrake.multibody.tree import FixedOffsetFrame

    return FixedOffsetFrame(name, frame, translation([x_m, 0.0, 0.0]))


def _instance_indices(
    plant: Any, instance: Any, starts: list[int], *, positions: bool
) -> NDArray[np.intp]:
    """Indices into the robot's own position (or velocity) vector of whole-plant indices."""
    n = plant.num_positions() if positions else plant.num_velocities()
    marker = np.arange(n, dtype=float)
    local = (plant.GetPositionsFromArray if positions else plant.GetVelocitiesFromArray)(
        instance, marker
    )
    lookup = {int(v): i for i, v in enumerate(local)}
    return np.array([lookup[s] for s in starts], dtype=np.intp)
