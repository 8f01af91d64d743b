"""Placement map of a task: the least energy per lap with the placement held
at each cell of an x_c-z_c grid, per tilt alpha.

    python scripts/placement_map.py --x-c A:B:N --z-c A:B:N [--task NAME|FILE]
                                    [--alpha-deg LIST | --alpha-deg A:B:N]
                                    [--profile optimised|constant] [--lap-time S]
                                    [--alpha-z-map N] [--result DIR] [--out DIR]
                                    [--jobs J] [--scheduler tcp://HOST:PORT]

Per cell, the energy-optimal profile within the task's lap window
(optimised, the default) or constant speed at --lap-time (default: the free
optimum's lap time); cells with no feasible lap are masked with the limit
they violate. The variables not mapped (beta, gamma, y_c) are held at the
task's free optimum, the plan of DIR/result.yaml (default results/<task>;
planned first if there is none). The default alphas are 0 and the free
optimum's. Then the alpha-z_c map at the best cell's x_c, N alphas over the
task's alpha range (default 19; 0: none). Lengths in metres, angles in
degrees; a range that starts below zero needs the = form,
--z-c=-0.3:0.6:41. Writes OUT/map.yaml and OUT/map.png (default OUT:
DIR/map_<profile>), each atomically. Exit 0 done; 1 no feasible cell or planning failed; 2 bad
input; 130 interrupted (nothing written).
"""

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

from irb_drake.commands.arguments import (
    add_backend_arguments,
    add_result_argument,
    add_task_argument,
    backend,
    exit_codes,
    grid_range,
    non_negative_int,
    result_folder,
    writing,
)
from irb_drake.execution.motions import horizontal
from irb_drake.formats.result_file import read_plan
from irb_drake.formats.task_file import load_task
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.map_report import NEAR_OPTIMUM, map_dict, near_region, plot_map
from irb_drake.output.progress import ProgressLine
from irb_drake.planning.optimiser.search import PlanningError
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.planning.problem.placement import COORDINATES
from irb_drake.planning.studies.placement_map import MapProfile, placement_map
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.plans import plan_folder, plan_unless_present

ALPHA_Z_POINTS = 19       # 5 deg steps over 0-90 deg


def alpha_list(text: str) -> np.ndarray:
    """A,B,... or A:B:N [deg]."""
    if ":" in text:
        return grid_range(text)
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A,B,... or A:B:N, got {text!r}") from None
    if not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"not finite: {text!r}")
    return values


def _in_si(name: str, values: np.ndarray) -> np.ndarray:
    """Placement variable ``name``'s ``values`` given in its file unit, in SI
    (the placement's one conversion, placement.COORDINATES)."""
    return np.array([COORDINATES[name].to_si(v) for v in values])


def _within(task, option: str, name: str, values: np.ndarray) -> None:
    """Raises ConfigError when ``values`` (SI) leave the task's range of ``name``."""
    v = task.placement[name]
    c = v.coordinate
    if values.min() < v.lower - 1e-12 or values.max() > v.upper + 1e-12:
        raise ConfigError(f"{option}: {c.to_file(values.min()):g} to {c.to_file(values.max()):g} "
                          f"{c.unit} leaves the task's placement.{c.key} range "
                          f"[{c.to_file(v.lower):g}, {c.to_file(v.upper):g}]")


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Placement map: the least energy per lap with the placement held at "
                    "each cell.")
    add_task_argument(parser)
    parser.add_argument("--x-c", type=grid_range, required=True, metavar="A:B:N",
                        help="x_c values [m]")
    parser.add_argument("--z-c", type=grid_range, required=True, metavar="A:B:N",
                        help="z_c values [m] (below zero: --z-c=-0.3:0.6:41)")
    parser.add_argument("--alpha-deg", type=alpha_list, metavar="LIST|A:B:N",
                        help="tilts [deg], one panel each (default 0 and the free optimum's)")
    parser.add_argument("--profile", choices=[p.value for p in MapProfile],
                        default=MapProfile.OPTIMISED.value,
                        help="the profile per cell: optimised (default) or constant speed")
    parser.add_argument("--lap-time", type=float, metavar="S",
                        help="the constant-speed lap [s] (default: the free optimum's)")
    parser.add_argument("--alpha-z-map", type=non_negative_int, default=ALPHA_Z_POINTS, metavar="N",
                        help=f"alphas of the alpha-z_c map at the best x_c (default "
                             f"{ALPHA_Z_POINTS}; 0: none)")
    add_result_argument(parser, planned_first=True, what="the free optimum's result.yaml")
    parser.add_argument("--out", type=Path,
                        help="output folder (default <result>/map_<profile>)")
    add_backend_arguments(parser, "map's rows")
    args = parser.parse_args()
    profile = MapProfile(args.profile)
    with exit_codes(bad_input=(ConfigError, OutputError, BackendError),
                    failed=(PlanningError, SweepError)):
        task = load_task(args.task)
        if args.lap_time is not None and not (np.isfinite(args.lap_time) and args.lap_time > 0):
            raise ConfigError(f"--lap-time: must be a positive number of seconds, got "
                              f"{args.lap_time:g}")
        if args.lap_time is not None and profile is MapProfile.OPTIMISED:
            raise ConfigError("--lap-time: only for --profile constant (the optimised "
                              "profile keeps the task's lap window)")
        x_c, z_c = _in_si("x_c", args.x_c), _in_si("z_c", args.z_c)
        _within(task, "--x-c", "x_c", x_c)
        _within(task, "--z-c", "z_c", z_c)
        given_alphas = None if args.alpha_deg is None else _in_si("alpha", args.alpha_deg)
        if given_alphas is not None:
            _within(task, "--alpha-deg", "alpha", given_alphas)
        result_dir = result_folder(args.result, task)
        out = ResultFolder(args.out or result_dir / f"map_{profile.value}").claim()
        with Sweeper(backend(args)) as sweeper:
            plan_unless_present(task, result_dir, plan_folder(result_dir, task), sweeper)
            record = read_plan(result_dir, task)
            free = record.placement
            alphas = (given_alphas if given_alphas is not None
                      else np.unique([0.0, free.alpha]))
            lap_time = args.lap_time or record.lap_time
            xz = placement_map(task, profile, free, alphas, x_c, z_c, sweeper,
                               lap_time, ProgressLine("x_c-z_c map"))
            best = xz.best()
            alpha_z = None
            if best is not None and args.alpha_z_map:
                alpha = task.placement["alpha"]
                alpha_z = placement_map(
                    task, profile, free, np.linspace(alpha.lower, alpha.upper, args.alpha_z_map),
                    np.array([best.x_c]), z_c, sweeper, lap_time,
                    ProgressLine("alpha-z_c map"))
    print(f"x_c-z_c map: {len(xz.flat())} cells in {xz.wall_time:.1f} s on "
          f"{sweeper.backend.describe()}" + (f"; alpha-z_c map: {len(alpha_z.flat())} cells in "
                                             f"{alpha_z.wall_time:.1f} s" if alpha_z else ""))
    if best is None:
        print("error: no cell of the map has a feasible lap", file=sys.stderr)
        return 1
    print(f"best cell: alpha {np.degrees(best.alpha):.2f} deg, x_c {best.x_c:.4f} m, z_c "
          f"{best.z_c:.4f} m: {best.energy:.3f} J, lap {best.lap_time:.3f} s "
          f"({100 * (best.energy / record.energy - 1):+.2f} % against the free optimum's "
          f"{record.energy:.3f} J)")
    for entry in near_region(xz, record.energy):
        span = (f": x_c {entry['x_c_m'][0]:.3f}-{entry['x_c_m'][1]:.3f} m, z_c "
                f"{entry['z_c_m'][0]:.3f}-{entry['z_c_m'][1]:.3f} m" if entry["cells"] else "")
        print(f"  alpha {entry['alpha_deg']:.1f} deg: {entry['cells']} cells within "
              f"{100 * NEAR_OPTIMUM:.0f} % of the free optimum{span}")
    table = map_dict(task, xz, alpha_z, free, record.energy, record.lap_time,
                     sweeper.backend.describe())
    print("masked: " + (", ".join(f"{r} {n}" for r, n in table["masked"].items()) or "none"))
    flat = horizontal(free)
    with writing(out):
        out.write_text("map.yaml", yaml.safe_dump(table, sort_keys=False))
        out.write_with("map.png", lambda path: plot_map(xz, alpha_z, free, record.energy,
                                                        flat, path))
    print(f"wrote {out.path / 'map.yaml'} and map.png")
    return 0
