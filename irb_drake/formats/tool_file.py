"""The tool file (models/glue_gun_1_5kg.yaml): schema, checks, and its
reading into the SI :class:`~irb_drake.robot.tool.Tool` (docs/method.md §6.1).

The file spells RAPID's tooldata in millimetres and degrees: ``tcp_mm`` and
``rpy_deg`` the TCP frame in the flange frame (Drake's roll-pitch-yaw: about
the flange's x, then y, then z axis), ``mass_kg`` and ``com_mm``.
"""

import dataclasses
from pathlib import Path

import numpy as np
import yaml

from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.tool import Tool
from irb_drake.robot.typed_yaml import POSITIVE, Checker, Range, declared, load_checked
from irb_drake.robot.units import file_value, pose_from_file, pose_record, si

DEFAULT_TOOL_FILE = MODELS_DIR / "glue_gun_1_5kg.yaml"
# The schema's sanity range: a TCP or centre of mass farther than this from
# the flange is a typo (metres for millimetres), not a hand-held process tool.
MAX_OFFSET_MM = 1000.0


@dataclasses.dataclass
class ToolData:
    """A tool file as written (module docstring)."""
    name: str = ""
    tcp_mm: list[float] = declared([])
    # A turn beyond a whole one in either sense is a typing error, not a pose.
    rpy_deg: list[float] = declared([], Range(-360.0, 360.0))
    mass_kg: float = declared(0.0, POSITIVE)
    com_mm: list[float] = declared([])


def _validate(data: ToolData, check: Checker) -> None:
    if not data.name.strip():
        check.fail("name", "must not be empty")
    for field in ("tcp_mm", "rpy_deg", "com_mm"):
        check.length(field, getattr(data, field), 3)
    for field in ("tcp_mm", "com_mm"):
        distance = float(np.linalg.norm(getattr(data, field)))
        if distance > MAX_OFFSET_MM:
            check.fail(field, f"is {distance:g} mm from the flange; at most {MAX_OFFSET_MM:g} "
                              f"(millimetres, not metres?)")


def load_tool(filename: "str | Path" = DEFAULT_TOOL_FILE) -> Tool:
    """Reads, validates and converts a tool file to a :class:`Tool` (SI).

    Raises:
        ConfigError: one line naming the file and field.
    """
    data = load_checked(ToolData, filename, _validate)
    return Tool(name=data.name, X_flange_tcp=pose_from_file(data.tcp_mm, data.rpy_deg),
                mass=float(data.mass_kg), com=si(data, "com_mm"))


def tool_file_text(tool: Tool, comment: str) -> str:
    """A tool file of ``tool`` (SI), ``comment`` its first lines (what it is)."""
    tcp_mm, rpy_deg = pose_record(tool.X_flange_tcp)
    data = ToolData(name=tool.name, tcp_mm=tcp_mm, rpy_deg=rpy_deg, mass_kg=float(tool.mass),
                    com_mm=file_value("com_mm", tool.com))
    lines = "".join(f"# {line}\n" for line in comment.splitlines())
    return lines + yaml.safe_dump(dataclasses.asdict(data), sort_keys=False, width=100)
