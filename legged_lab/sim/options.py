"""MuJoCo's physics options from the config's ``sim`` section, and what MuJoCo Warp needs besides.

``apply_options`` writes the solver and integrator settings into the scene before it is compiled
(``legged_lab.scene.build_scene`` calls it, so that the compiled model and its MJCF export run the
same physics); ``adapt_to_mujoco_warp`` is applied by the Simulator to the compiled model it is given.
"""

from __future__ import annotations

import mujoco

from legged_lab.utils.config import choice

CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST, "euler": mujoco.mjtIntegrator.mjINT_EULER}


def apply_options(option, sim_cfg) -> None:
    """Set time step, gravity, solver, friction cone and integrator of ``option`` (an ``MjSpec.option``,
    or a compiled ``MjModel.opt``: the fields are named alike) from ``sim_cfg``."""
    option.timestep = sim_cfg.dt
    option.gravity = list(sim_cfg.gravity)
    option.iterations = sim_cfg.iterations
    option.ls_iterations = sim_cfg.ls_iterations
    option.tolerance = sim_cfg.tolerance
    option.ls_tolerance = sim_cfg.ls_tolerance
    option.cone = choice("sim.cone", sim_cfg.cone, CONES)
    option.impratio = sim_cfg.impratio
    option.integrator = choice("sim.integrator", sim_cfg.integrator, INTEGRATORS)


def adapt_to_mujoco_warp(model: mujoco.MjModel) -> None:
    """Flags of the compiled model that MuJoCo derives by itself and MuJoCo Warp does not."""
    if model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and not (model.dof_damping > 0).any():
        # MuJoCo's Euler skips its implicit damping when no dof is damped; MuJoCo Warp does not check and
        # would factor the mass matrix a second time every step for nothing.
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
