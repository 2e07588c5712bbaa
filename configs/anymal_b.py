"""ANYmal B (ANYbotics): legged_gym's anymal_b task, ANYmal C's rough task with ANYmal B's description, and
its flat-ground variant anymal_b_flat, ANYmal C's flat task with ANYmal B's description."""

from legged_lab.configs.anymal_c import AnymalCFlatCfg, AnymalCFlatCfgPPO, AnymalCRoughCfg, AnymalCRoughCfgPPO
from legged_lab.envs.base.legged_robot import LeggedRobot
from legged_lab.task_registry import register


class AnymalBRoughCfg(AnymalCRoughCfg):
    """legged_gym's AnymalBRoughCfg: ANYmal C's rough config, ANYmal B's robot (same joint and link names)."""

    class asset(AnymalCRoughCfg.asset):
        file = "{LEGGED_LAB_ROBOTS}/anymal_b/anymal_b.urdf.xacro"  # our ANYmal B description from legged_gym's numbers
        name = "anymal_b"  # MuJoCo model name


class AnymalBRoughCfgPPO(AnymalCRoughCfgPPO):
    class runner(AnymalCRoughCfgPPO.runner):
        experiment_name = "rough_anymal_b"  # legged_gym's log folder of the task


register("anymal_b", LeggedRobot, AnymalBRoughCfg, AnymalBRoughCfgPPO, aliases=("anymal_b_rough",))


class AnymalBFlatCfg(AnymalCFlatCfg):
    """ANYmal C's flat task (legged_gym's anymal_c_flat) with ANYmal B's robot."""

    asset = AnymalBRoughCfg.asset  # ANYmal B's description, as in the rough task


class AnymalBFlatCfgPPO(AnymalCFlatCfgPPO):
    class runner(AnymalCFlatCfgPPO.runner):
        experiment_name = "flat_anymal_b"  # log folder of the flat task


register("anymal_b_flat", LeggedRobot, AnymalBFlatCfg, AnymalBFlatCfgPPO)
