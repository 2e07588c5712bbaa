"""Fit an actuator network to an actuator log and save it as TorchScript for the "mlp" or "lstm" actuator.

    python scripts/train_actuator_net.py --log logs/actuator_logs/anymal_c.npz --kind mlp --out anymal_c_mlp.pt
    python scripts/train_actuator_net.py --log my_robot.csv --kind lstm --out my_robot_lstm.pt --epochs 60

The log's format is documented in legged_lab/actuators/log.py and docs/actuator_networks.md. Its last rows
(--validation_share) are held out; every epoch prints the RMS torque error on the training and the held-out rows.
Writes the network (--out) and a plot of predicted vs measured torque on the held-out rows (--out with .png).
Use the network with ``--set control.actuator=mlp --set control.actuator_network=<file>`` (history: the
``control.actuator_history`` the network was fitted with).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from legged_lab.actuators.figures import plot_fit
from legged_lab.actuators.fitting import fit_lstm, fit_mlp, save_network
from legged_lab.actuators.log import ActuatorLog
from legged_lab.utils.cli import (
    ArgumentParser,
    fail,
    non_negative_int,
    open_share,
    positive_float,
    positive_int,
    run_or_exit,
)


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--log", required=True, help="actuator log, .npz or .csv (scripts/record_actuator_log.py)")
    p.add_argument("--kind", choices=("mlp", "lstm"), default="mlp", help="network kind (the actuator's name)")
    p.add_argument("--out", required=True, help="TorchScript file to write (.pt)")
    p.add_argument("--history", type=positive_int, default=3, help="mlp: physics steps of error and velocity it reads")
    p.add_argument("--hidden", type=positive_int, nargs="+",
                   help="hidden units: mlp 32 32 32 (per layer), lstm 8 (state size)")
    p.add_argument("--layers", type=positive_int, default=2, help="lstm: stacked LSTM layers")
    p.add_argument("--epochs", type=positive_int, default=30, help="passes over the training rows")
    p.add_argument("--batch_size", type=positive_int,
                   help="samples (mlp, default 1024) or windows (lstm, default 64) per step")
    p.add_argument("--learning_rate", type=positive_float, default=3e-3, help="Adam's initial learning rate")
    p.add_argument("--validation_share", type=open_share, default=0.2, help="share of the log's last rows held out")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the initial weights and the batch order")
    p.add_argument("--plot", help="PNG of predicted vs measured torque (default: --out with .png)")
    return p


def main(argv=None) -> None:
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    if out.suffix != ".pt":
        fail(f"--out {out}: write a .pt file (TorchScript)")
    log = run_or_exit(lambda: ActuatorLog.load(args.log))
    print(f"{args.log}: {log.num_steps} rows of {log.dt * 1e3:g} ms x {len(log.joint_names)} columns, "
          f"torque RMS {np.sqrt(np.mean(log.tau ** 2)):.2f} N m")
    torch.set_num_threads(1)  # networks this small train fastest on one thread
    common = {"epochs": args.epochs, "learning_rate": args.learning_rate, "validation_share": args.validation_share,
              "seed": args.seed}
    if args.batch_size:
        common["batch_size"] = args.batch_size
    if args.kind == "mlp":
        hidden = tuple(args.hidden) if args.hidden else (32, 32, 32)
        fit = run_or_exit(lambda: fit_mlp(log, history=args.history, hidden_dims=hidden, **common))
    else:
        hidden = args.hidden[0] if args.hidden else 8
        fit = run_or_exit(lambda: fit_lstm(log, hidden=hidden, layers=args.layers, **common))
    save_network(fit, log, out)
    plot = plot_fit(log, fit, args.plot or out.with_suffix(".png"))
    print(f"{args.kind} network: RMS torque error {fit.train_rms:.3f} N m on the training rows, "
          f"{fit.validation_rms:.3f} N m on the held-out rows (stepped as the actuator runs)")
    setting = f"--set control.actuator={args.kind} --set control.actuator_network={out}"
    if args.kind == "mlp":
        setting += f" --set control.actuator_history={args.history}"
    print(f"wrote {out} and {plot}\nuse it with: {setting}")


if __name__ == "__main__":
    main()
