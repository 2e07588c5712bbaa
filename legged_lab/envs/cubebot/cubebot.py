"""CubeBot: a 0.3 m cube with a velocity-controlled reaction wheel on each face.

Rewarded for the height of its first corner bumper, it learns to stand on an edge and then on a
corner. The base class does the control, resets and bookkeeping; this class adds its terms
(legged_lab.envs.cubebot.terms), changes the reset pose (uniformly random orientation, resting on the floor) and
reports the corner's height.
"""

from __future__ import annotations

import math

import torch

from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.envs.base.task_report import TaskReport
from legged_lab.envs.cubebot import terms as cubebot_terms
from legged_lab.utils.config import ConfigError
from legged_lab.utils.math import quat_mul_matrix, quat_rotate, where_into
from legged_lab.utils.validation import FRACTION, NON_NEGATIVE, one_of


class CubeBotReport(TaskReport):
    """CubeBot is judged by the height of its rewarded corner."""

    # learned once corner 0 stays at 0.5 m or higher (an edge holds it near 0.45 m) over the episodes' second halves
    evaluation_measure = ("corner_height/second_half_mean", "m", 0.5)

    @classmethod
    def without_training_aids(cls, cfg) -> None:
        super().without_training_aids(cfg)
        cfg.init_state.corner_start_fraction = 0.0  # judged from the task's uniformly random resets

    def task_metrics(self) -> dict[str, torch.Tensor]:
        env = self.env
        return {"corner_height": env.corner_height, "wheel_speed_penalty": env.reward_term("wheel_speed")}

    def episode_summary(self, episode: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        # Face 0.33 m, edge about 0.45 m, corner about 0.55 m: 0.5 m separates a corner from an edge.
        return {"standing_on_corner": (episode["corner_height/second_half_mean"] >= 0.5).float()}

    def judged_bodies(self) -> dict[str, str]:
        return {"corner height": self.env.cfg.asset.reward_corner}

    def play_traces(self, num_worlds: int = 3) -> dict[str, dict[str, torch.Tensor]]:
        env = self.env
        k = min(num_worlds, env.num_envs)
        wheels = {f"env{w} {name.replace('_joint', '')}": env.dof_vel[w, i]
                  for w in range(k) for i, name in enumerate(env.dof_names)}
        return {
            "wheel velocities (rad/s)": wheels,
            "first corner height (m)": {f"env{w}": env.corner_height[w] for w in range(k)},
        }


class CubeBot(LeggedRobot):
    """A cube with a reaction wheel on each face, rewarded for the height of one corner (module docstring)."""

    config_rules = LeggedRobot.config_rules + (
        ("commands.num_commands", one_of(0)),  # the cube is commanded nothing: no term reads a command
        ("init_state.corner_start_fraction", FRACTION),  # a share of the resets
        ("init_state.corner_start_tilt", NON_NEGATIVE),
        ("init_state.drop_height", NON_NEGATIVE),
    )
    terms = LeggedRobot.terms + (cubebot_terms,)
    report_class = CubeBotReport

    def build_task(self) -> None:
        """The corner bodies (asset.reward_corner must be one), their offsets and the corner-up pose."""
        names, corner = self.robot.body_names, self.cfg.asset.reward_corner
        corners = sorted((n for n in names if n.startswith("corner_")), key=lambda n: int(n.split("_")[1]))
        if corner not in corners:
            raise ConfigError(f"asset.reward_corner {corner!r} is not a corner body of the robot; corner bodies: "
                              f"{', '.join(corners) or 'none'}")
        self.corner_indices = torch.tensor([names.index(n) for n in corners], dtype=torch.long, device=self.device)
        self.first_corner = names.index(corner)
        # Corner centres in the cube's frame (they are children of the root body), for the reset pose.
        self.corner_offsets = torch.tensor(self.mj_model.body_pos[self.corner_indices.cpu().numpy()],
                                           dtype=torch.float32, device=self.device)
        self.bumper_radius = float(self.mj_model.geom_size[self.mj_model.body_geomadr[self.first_corner], 0])
        self.corner_up_quat = self._quat_corner_up()
        self._times_corner_up = quat_mul_matrix(self.corner_up_quat)  # q @ this == quat_mul(q, corner_up_quat)
        tilt = self.cfg.init_state.corner_start_tilt
        self._tilt_std = torch.tensor([tilt, tilt, 0.0], device=self.device)  # no yaw: it only turns the cube
        self.max_wheel_speed = self.cfg.control.action_scale

    def reset_root_states(self, mask: torch.Tensor) -> None:
        super().reset_root_states(mask)
        share = self.cfg.init_state.corner_start_fraction
        if share > 0.0:  # some resets start on the corner pose instead (reference-state initialization)
            on_corner = mask & (torch.rand(self.num_envs, device=self.device) < share)
            tilt = torch.randn(self.num_envs, 3, device=self.device) * self._tilt_std
            where_into(on_corner.unsqueeze(1), self._corner_quat(tilt), self.root_quat)
        self._rest_on_floor(mask, self.cfg.init_state.drop_height)

    def _rest_on_floor(self, mask: torch.Tensor, gap: float) -> None:
        """Lift each cube in ``mask`` so that its lowest bumper is ``gap`` above the floor."""
        quat = self.root_quat
        lowest = quat_rotate(quat.unsqueeze(1).expand(-1, len(self.corner_offsets), 4),
                             self.corner_offsets.unsqueeze(0).expand(self.num_envs, -1, 3))[..., 2].min(dim=1).values
        z = -lowest + self.bumper_radius + gap
        where_into(mask, z, self.root_pos[:, 2])

    def _quat_corner_up(self) -> torch.Tensor:
        """The orientation with corner 0 straight above the opposite corner (computed once: no host reads
        in the resets, which may run inside the captured env step)."""
        up = (self.corner_offsets[0] / self.corner_offsets[0].norm()).cpu()
        axis = torch.linalg.cross(up, torch.tensor([0.0, 0.0, 1.0]))
        half = 0.5 * math.atan2(float(axis.norm()), float(up[2]))
        return torch.cat([torch.tensor([math.cos(half)]), axis / axis.norm() * math.sin(half)]).to(self.device)

    def _corner_quat(self, tilt: torch.Tensor) -> torch.Tensor:
        """The corner-up orientation tilted by the axis-angle vectors ``tilt`` (worlds, 3)."""
        angle = torch.linalg.vector_norm(tilt, dim=1, keepdim=True).clamp(min=1e-9)
        half = 0.5 * angle
        return torch.cat([torch.cos(half), tilt * (torch.sin(half) / angle)], dim=1) @ self._times_corner_up

    def place_on_corner(self, tilt: torch.Tensor) -> None:
        """Every world at rest on the corner pose tilted by ``tilt`` (see _corner_quat), the lowest bumper
        touching the floor: the pose the task rewards, for tests and analyses."""
        self.root_quat[:] = self._corner_quat(tilt)
        self.root_pos[:] = 0.0
        self._rest_on_floor(torch.ones(self.num_envs, dtype=torch.bool, device=self.device), 5e-4)
        self.sim.qvel.zero_()
        self.sim.forward()
        self.refresh_base_state()

    @property
    def wheel_speed_normalized(self) -> torch.Tensor:
        return self.dof_vel / self.max_wheel_speed

    @property
    def corner_height(self) -> torch.Tensor:
        return self.body_pos[:, self.first_corner, 2]
