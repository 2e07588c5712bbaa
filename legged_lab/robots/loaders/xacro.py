"""xacro files: expanded to URDF text with the ``xacro`` package."""

from __future__ import annotations

from pathlib import Path

from legged_lab.robots.loaders.description import RobotDescriptionError


def expand_xacro(path: Path, xacro_args: dict | None = None) -> str:
    """The URDF text of a xacro file, its arguments set from ``xacro_args`` (``asset.xacro_args``)."""
    import xacro  # the package (absolute import): a second of imports that URDF files do without

    try:
        doc = xacro.process_file(str(path), mappings={k: str(v) for k, v in (xacro_args or {}).items()})
    except Exception as exc:  # xacro raises many types; all mean the same to a user
        raise RobotDescriptionError(f"cannot expand xacro file {path}: {exc}") from exc
    return doc.toprettyxml(indent="  ")
