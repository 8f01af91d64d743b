"""The tool file (models/glue_gun_1_5kg.yaml): schema, checks, and its
reading into the SI :class:`~irb_drake.robot.tool.Tool` (docs/method.md §6.1).

The file spells RAPID's tooldata in millimetres and degrees: ``tcp_mm`` and
``rpy_deg`` the TCP frame in the flange frame (Drake's roll-pitch-yaw: about
the flange's x, then y, then z axis), ``mass_kg`` and ``com_mm``.
"""

import dataclasses
from pathlib import Path
from typing import Optional

import numpy as np
import yaml

from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.tool import Tool
from irb_drake.robot.typed_yaml import POSITIVE, Checker, Range, declared, load_checked
from irb_drake.robot.units import file_value, pose_from_file, pose_record, si

DEFAULT_TOOL_FILE = MODELS_DIR / "glue_gun_1_5kg.yaml"
KG_MM2 = 1e-6   # [kg m^2] a kg mm^2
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
    # The tool's rotational inertia about its centre of mass in flange axes
    # (3 rows of 3) [kg mm^2]; left out: a point mass.
    inertia_kg_mm2: Optional[list[list[float]]] = None


def _validate(data: ToolData, check: Checker) -> None:
    if not data.name.strip():
        check.fail("name", "must not be empty")
    for field in ("tcp_mm", "rpy_deg", "com_mm"):
        check.length(field, getattr(data, field), 3)
    if data.inertia_kg_mm2:
        check.inertia("inertia_kg_mm2", data.inertia_kg_mm2, positive=False)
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
    inertia = (np.array(data.inertia_kg_mm2, float) * KG_MM2 if data.inertia_kg_mm2
               else np.zeros((3, 3)))
    return Tool(name=data.name, X_flange_tcp=pose_from_file(data.tcp_mm, data.rpy_deg),
                mass=float(data.mass_kg), com=si(data, "com_mm"), inertia=inertia)


def tool_file_text(tool: Tool, comment: str) -> str:
    """A tool file of ``tool`` (SI), ``comment`` its first lines (what it is)."""
    tcp_mm, rpy_deg = pose_record(tool.X_flange_tcp)
    data = ToolData(name=tool.name, tcp_mm=tcp_mm, rpy_deg=rpy_deg, mass_kg=float(tool.mass),
                    com_mm=file_value("com_mm", tool.com),
                    inertia_kg_mm2=([[float(v) / KG_MM2 for v in row] for row in tool.inertia]
                                    if np.any(tool.inertia) else None))
    lines = "".join(f"# {line}\n" for line in comment.splitlines())
    fields = {k: v for k, v in dataclasses.asdict(data).items() if v is not None}
    return lines + yaml.safe_dump(fields, sort_keys=False, width=100)
