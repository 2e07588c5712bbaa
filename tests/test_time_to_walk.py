"""legged_lab.runs.time_to_walk reads the first iteration at each threshold, its wall time and env steps from a run."""

import json

from torch.utils.tensorboard import SummaryWriter

from legged_lab.runs.time_to_walk import first_crossings


def test_first_crossings_of_a_logged_run(tmp_path):
    # A run of 8 envs x 24 steps per iteration whose tracking term (scale 1.5) climbs 0.15 per iteration.
    (tmp_path / "env_cfg.json").write_text(json.dumps({"env": {"num_envs": 8},
                                                       "rewards": {"scales": {"tracking_lin_vel": 1.5}}}))
    (tmp_path / "train_cfg.json").write_text(json.dumps({"runner": {"num_steps_per_env": 24}}))
    writer = SummaryWriter(tmp_path)
    start = 1000.0
    for it in range(10):
        writer.add_scalar("Episode_Reward/tracking_lin_vel", 0.15 * it, it, walltime=start + 10.0 + 2.0 * it)
    writer.close()

    out = first_crossings(tmp_path, start, [0.65, 0.75, 0.95])
    # fraction 0.1 per iteration: 0.65 -> iteration 7, 0.75 -> iteration 8, 0.95 never.
    assert out["0.65"] == {"iteration": 7, "wall_s": 24.0, "env_steps": 8 * 8 * 24}
    assert out["0.75"]["iteration"] == 8 and out["0.75"]["wall_s"] == 26.0
    assert out["0.95"] is None
    assert out["iterations"] == 10 and abs(out["final_fraction"] - 0.9) < 1e-6
