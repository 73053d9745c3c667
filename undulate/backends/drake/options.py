"""The scenario's ``backends.drake`` section: step, contact model, materials, start, viewing.

Every default is a measured choice; docs/physics/drake.md gives the reason and the numbers.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from undulate.sim.start import MultibodyStartOptions


class DrakeOptions(MultibodyStartOptions):
    """Options of the Drake backend (scenario section ``backends.drake``).

    The start's options (`start_ramp_cycles`, `start_lateral_offset_m`, `check_interval_s`)
    are the multibody core's, shared with every multibody backend (`undulate.sim.start`).
    """

    time_step_s: float = Field(
        0.0015,
        gt=0,
        le=0.02,
        description="discrete step of the plant [s]; 1.5 ms is the fastest step that passes the "
        "strict convergence test against a 1 ms reference (2 ms fails at h/d = 0.3 and 0.65, "
        "and costs 1/1.23 as much), though a 0.5 ms check moves the trapped creep at h = d "
        "(docs/physics/drake.md, section 12.3); the paper's 10 ms flips every trial at "
        "h/d = 0.65 within one period",
    )
    discrete_contact_approximation: Literal["lagged", "similar", "sap"] = Field(
        "sap",
        description="Drake's convex contact approximation; all three are solved by SAP, which "
        "the in-plant PD controllers and their effort limits need",
    )
    contact_model: Literal["hydroelastic", "point"] = Field(
        "hydroelastic",
        description="hydroelastic: module-boulder contact by pressure fields, floor and walls by "
        "point contact (Drake's hydroelastic_with_fallback); point: point contact everywhere",
    )
    floor_shape: Literal["slab", "halfspace"] = Field(
        "slab",
        description="the floor's collision geometry: the scene's slab box (default), or a "
        "HalfSpace on the world body with the same top face z = 0 and friction, cheaper per "
        "step (docs/physics/drake.md, section 14)",
    )
    hydroelastic_floor_and_walls: bool = Field(
        False, description="also give the floor and walls hydroelastic properties (slower)"
    )
    compliant_side: Literal["modules", "boulders"] = Field(
        "modules", description="which side of a module-boulder contact carries the pressure field"
    )
    hydroelastic_modulus_Pa: float = Field(
        5.0e7, gt=0, description="hydroelastic modulus of the compliant side [Pa]"
    )
    boulder_resolution_hint_m: float = Field(
        0.01, gt=0, description="edge length of the boulders' hydroelastic sphere mesh [m]"
    )
    point_stiffness_N_per_m: float = Field(
        1.0e5, gt=0, description="point-contact stiffness of every geometry [N/m]"
    )
    hunt_crossley_dissipation_s_per_m: float = Field(
        5.0, ge=0, description="Hunt-Crossley dissipation (lagged/similar approximations) [s/m]"
    )
    relaxation_time_s: float = Field(
        0.01, ge=0, description="Kelvin-Voigt relaxation time (sap approximation) [s]"
    )
    rotor_inertia_kg_m2: float = Field(
        0.0,
        ge=0,
        description="inertia of each servo's motor rotor [kg m^2]; Drake adds rotor_inertia * "
        "gear_ratio^2 to the joint's inertia. Default 0: massless servos, as in the paper's "
        "simulation; the XC330-M288-T is 1e-8 (8.3e-4 kg m^2 reflected; "
        "docs/physics/drake.md, section 9; scenarios/aa_golden_xc330.yaml)",
    )
    gear_ratio: float = Field(
        288.35, gt=0, description="servo gearbox ratio (XC330-M288-T: 288.35:1) [-]"
    )
    joint_damping_Nm_s_per_rad: float = Field(
        0.0,
        ge=0,
        description="viscous damping of each joint [N m s/rad]; default 0, as in the paper's "
        "simulation; the XC330-M288-T's back-EMF damping at 5 V is stall torque / no-load "
        "speed = 0.93 / 8.48 = 0.110 (docs/physics/drake.md, section 9)",
    )
    servo_torque_limit_Nm: float | None = Field(
        None,
        gt=0,
        description="effort limit of each servo [N m]; default None: the scenario's "
        "controller.torque_limit_Nm (the paper's 20 N m); the XC330-M288-T stalls at 0.93 N m "
        "at 5 V",
    )
    visualize: bool = Field(
        False, description="show the run live in Meshcat (main process only; prints the URL)"
    )
    visualize_realtime_rate: float = Field(
        1.0, gt=0, description="pace of a visualized run relative to real time [-]"
    )
