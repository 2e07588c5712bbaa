"""Robot description loaders: a robot file (``asset.file``) -> Description, the robot as the file says it.

One module per format; FORMATS says which file each loader takes, by its name's suffix or else by its XML root
element. A second format (MJCF: ``<mujoco>``) is one more loader module and one more DescriptionFormat here.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Callable

from legged_lab.robots.loaders.description import (
    Description,
    JointLimits,
    RobotDescriptionError,
    UnlimitedJointWarning,
)
from legged_lab.robots.loaders.urdf import load_urdf
from legged_lab.utils.paths import config_file_path


@dataclasses.dataclass(frozen=True)
class DescriptionFormat:
    """A robot file format and its loader."""

    name: str
    suffixes: tuple[str, ...]  # a file whose name ends in one of these is of this format
    root: str  # else: the XML root element of this format's files
    load: Callable[[Path, object], Description]  # (the file, the asset config) -> Description

    def describe(self) -> str:
        """The format as a message names it: its suffixes and root element."""
        return f"{self.name} ({', '.join(self.suffixes)}, or XML whose root is <{self.root}>)"


FORMATS = (DescriptionFormat("URDF", (".urdf", ".xacro"), "robot", load_urdf),)  # .xacro: expanded to URDF first


def asset_path(asset_cfg) -> Path:
    """The robot file of an asset config: ``asset.file`` (config_file_path)."""
    if not asset_cfg.file:
        raise RobotDescriptionError("asset.file is not set: give the robot's .urdf or .urdf.xacro file")
    return config_file_path(asset_cfg, "file")


def description_format(path: Path) -> DescriptionFormat:
    """The format of a robot file: by its name's suffix, else by its XML root element."""
    for fmt in FORMATS:
        if path.name.endswith(fmt.suffixes):
            return fmt
    root = _root_element(path)
    for fmt in FORMATS:
        if root == fmt.root:
            return fmt
    found = f"its root element is <{root}>" if root else f"it is a {path.suffix or 'suffix-less'} file, not XML"
    raise RobotDescriptionError(f"robot file {path} is in no format legged_lab reads ({found}); asset.file takes "
                                f"{' or '.join(fmt.describe() for fmt in FORMATS)}")


def _root_element(path: Path) -> str | None:
    """The tag of the file's XML root element, None when it is not XML."""
    try:
        for _, element in ET.iterparse(path, events=("start",)):
            return element.tag
    except ET.ParseError:
        return None
    return None


def load_description(asset_cfg) -> Description:
    """Read ``asset.file`` with the loader of its format."""
    path = asset_path(asset_cfg)
    if not path.is_file():
        raise RobotDescriptionError(
            f"robot file not found: {path} (set asset.file to an existing .urdf or .urdf.xacro file)")
    return description_format(path).load(path, asset_cfg)


__all__ = ["FORMATS", "Description", "DescriptionFormat", "JointLimits", "RobotDescriptionError",
           "UnlimitedJointWarning", "asset_path", "description_format", "load_description"]
