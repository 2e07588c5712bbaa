"""The project's exception types: a user's mistake, and a CUDA graph that could not be recorded."""

from __future__ import annotations


class UserError(Exception):
    """A mistake in what the user gave: a task, config key or value, robot file, run or checkpoint.

    Raised where input is checked, with a message that names the problem and the fix. The scripts print
    it as one line and exit with code 2; any other exception is a bug and keeps its traceback.
    """


class GraphCaptureError(RuntimeError):
    """Recording a stage (the env step or reset, the PPO update) as a CUDA graph failed: a bug, not a user error.

    The usual cause is a host read inside the stage (``.item()``, ``bool(tensor)``, a Python ``if`` on a
    tensor, ``torch.tensor(list)`` on the GPU, printing a tensor) in a term or a subclass.
    """

    def __init__(self, stage: str, switch: str | None, cause: BaseException) -> None:
        first = (str(cause).strip().splitlines() or [type(cause).__name__])[0][:300]
        eagerly = f" To run this stage eagerly, set --set {switch}=False" if switch else ""
        super().__init__(
            f"capturing {stage} as a CUDA graph failed ({type(cause).__name__}: {first}). The usual cause is a "
            "host read in it (.item(), bool(tensor), an if on a tensor, torch.tensor(list) on the GPU); "
            f"torch.cuda.set_sync_debug_mode('error') finds it.{eagerly}")
