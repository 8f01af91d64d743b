"""Typed YAML configuration: Drake's ``yaml_load_typed`` plus clear error lines.

Every configuration file of the project (robot data, tasks, execution
settings) is a dataclass schema read by :func:`load_checked`: Drake's loader
(:func:`load_typed`), then every range its fields declare (:func:`declared`,
checked by :func:`check_declared`), then the file's own checks of what
relates fields to each other, on a :class:`Checker`. A field's unit is its
name's (robot/units.py). Schema modules must not use ``from __future__
import annotations``: Drake's loader reads the field types. Anything wrong
with a file raises :class:`ConfigError` (or the file's subclass of it) whose
message is one line naming the file and the field.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import enum
import io
import math
import typing
from pathlib import Path
from typing import Callable

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed


class ConfigError(ValueError):
    """A configuration file is missing, malformed or out of range (one line)."""


@dataclasses.dataclass(frozen=True)
class Range:
    """The values a field may take, in its file's unit: ``low`` .. ``high``
    (inclusive, or above ``low`` where ``above``); every value finite."""
    low: float = -math.inf
    high: float = math.inf
    above: bool = False

    def problem(self, value: float) -> str | None:
        """What is wrong with ``value``, as Checker says it, or None."""
        if not math.isfinite(value):
            return f"must be finite, got {value}"
        if self.above and not value > self.low:
            return f"must be > {self.low:g}, got {value}"
        if math.isfinite(self.high):
            if not self.low <= value <= self.high:
                return f"must be in [{self.low}, {self.high}], got {value}"
        elif not value >= self.low:
            return f"must be >= {self.low:g}, got {value}"
        return None


#: the ranges most fields declare
POSITIVE = Range(0.0, above=True)
NON_NEGATIVE = Range(0.0)
FINITE = Range()


def declared(default, values: Range = FINITE):
    """A schema field with its default and the range of its values, declared
    once: a number, or each number of a list or a mapping (a list's or a
    mapping's default is copied for each instance)."""
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default),
                                 metadata={"range": values})
    return dataclasses.field(default=default, metadata={"range": values})


def check_declared(data, check: "Checker", where: str = "") -> None:
    """Every range the fields of the dataclass ``data`` declare, at any depth
    (into nested dataclasses and lists of them).

    Raises:
        check.error: the first value out of its range, naming its field.
    """
    for f in dataclasses.fields(data):
        value, name = getattr(data, f.name), _join(where, f.name)
        if dataclasses.is_dataclass(value):
            check_declared(value, check, name)
            continue
        if isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
            for i, item in enumerate(value):
                check_declared(item, check, f"{name}[{i}]")
            continue
        values = f.metadata.get("range")
        if values is None or value is None:
            continue
        items = (value.items() if isinstance(value, dict) else enumerate(value)
                 if isinstance(value, list) else [(None, value)])
        for key, x in items:
            check.in_range(name if key is None else f"{name}.{key}" if isinstance(value, dict)
                           else f"{name}[{key}]", x, values)


def load_typed(schema: type, filename: str | Path, defaults=None, required: bool = True,
               renamed: dict[str, str] | None = None, text: str | None = None):
    """Loads ``filename`` (or ``text``, which ``filename`` then only names
    in messages) into the dataclass ``schema``.

    Without ``defaults`` every field must be present and known, except an
    ``Optional`` one, which may be left out (it is then None). With
    ``defaults`` (a ``schema`` instance) a file gives only what it changes:
    a field it leaves out, at any depth, keeps its value in ``defaults``,
    except the fields a dataclass lists in its ``REQUIRED`` (unless not
    ``required``: a file of defaults). Types are Drake's yaml rules. On
    failure the message names the file and the first offending field; a
    field of an earlier version of the file (``renamed``: its path -> where
    it is now) is named with where it went.
    """
    path = Path(filename)
    text = read_text(path) if text is None else text
    raw = read_mapping(path, text)
    problem = _find_problem(raw, schema, "", defaults is not None, required)
    if problem:
        field = problem.split(": ", 1)[0]
        if problem.startswith(f"{field}: unknown field") and field in (renamed or {}):
            problem = f"{field}: now {renamed[field]} (this file is of an earlier version)"
        raise ConfigError(f"{path}: {problem}")
    try:
        # Missing required fields were refused above; the others keep their defaults.
        return yaml_load_typed(schema=schema, data=text, defaults=defaults,
                               allow_schema_with_no_yaml=True)
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise ConfigError(f"{path}: {' '.join(str(e).split())}")


def read_mapping(path: Path, text: str) -> dict:
    """The YAML mapping ``text`` holds (``path`` names it in messages); a
    key given twice is an error.

    Raises:
        ConfigError: not valid YAML (naming the line), or not a mapping.
    """
    try:
        raw = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as e:
        where = f"line {e.problem_mark.line + 1}: " if e.problem_mark else ""
        raise ConfigError(f"{path}: {where}not valid YAML: {e.problem}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top level")
    return raw


def read_text(path: Path) -> str:
    """The text of a UTF-8 file (with or without a byte-order mark).

    Raises:
        ConfigError: no such file, or a byte that is not UTF-8 (naming its line).
    """
    if not path.is_file():
        raise ConfigError(f"{path}: file not found")
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise ConfigError(f"{path}: line {line}: not UTF-8 text (byte 0x{data[e.start]:02x}); "
                          f"save the file as UTF-8") from None


def file_digest(path: Path) -> str:
    """The SHA-256 of ``path``'s bytes (what a result was made from)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_csv_rows(path: Path) -> list[list[str]]:
    """The rows of a UTF-8 CSV file (read_text's rules).

    Raises:
        ConfigError: as read_text, or a row the csv module cannot read
            (an unclosed quote, a field longer than its limit), naming the line.
    """
    text = read_text(path)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return list(reader)
    except csv.Error as e:
        raise ConfigError(f"{path}: line {reader.line_num}: not a CSV row ({e})") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, but a key given twice in one mapping is an
    error (PyYAML keeps the last without a word)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _find_problem(raw, schema, where: str, partial: bool = False,
                  required: bool = True) -> str | None:
    """The first mismatch between ``raw`` YAML data and ``schema``, or None;
    ``partial``: only the fields of each dataclass's ``REQUIRED`` must be
    there (load_typed with defaults), and not even those unless ``required``.

    Only a diagnosis for the error message (Drake's own loader does the
    loading); it names the field path, e.g. ``links[1].mass_g``.
    """
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:  # Optional[X]
        if raw is None:
            return None
        return _find_problem(raw, next(a for a in args if a is not type(None)), where, partial,
                             required)
    if dataclasses.is_dataclass(schema):
        if not isinstance(raw, dict):
            return f"{where or 'top level'}: expected a mapping, got {raw!r}"
        hints = typing.get_type_hints(schema)
        names = [f.name for f in dataclasses.fields(schema)]
        for key in raw:
            if key not in names:
                return f"{_join(where, key)}: unknown field"
        needed = getattr(schema, "REQUIRED", ()) if required else ()
        for name in names:
            if name not in raw:
                if _optional(hints[name]) or (partial and name not in needed):
                    continue
                return f"{_join(where, name)}: missing field"
            problem = _find_problem(raw[name], hints[name], _join(where, name), partial,
                                    required)
            if problem:
                return problem
        return None
    if hasattr(schema, "__fields__"):   # a Drake struct (SimulatorConfig): its fields by name
        if not isinstance(raw, dict):
            return f"{where}: expected a mapping, got {raw!r}"
        fields = {f.name: f.type for f in schema.__fields__}
        for key in raw:
            if key not in fields:
                return f"{_join(where, key)}: unknown field (one of {', '.join(fields)})"
            problem = _find_problem(raw[key], fields[key], _join(where, key), partial, required)
            if problem:
                return problem
        return None
    if origin in (list, typing.List):
        if not isinstance(raw, list):
            return f"{where}: expected a list, got {raw!r}"
        for i, item in enumerate(raw):
            problem = _find_problem(item, args[0], f"{where}[{i}]", partial, required)
            if problem:
                return problem
        return None
    if schema is float:
        if isinstance(raw, str) and _number(raw):
            # YAML 1.1 (PyYAML) reads 1.5e2 as a string; Drake's loader reads it
            # as the number it is (float()), and so does this check.
            return None
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            return f"{where}: expected a number, got {raw!r}"
        return None
    if schema is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            return f"{where}: expected an integer, got {raw!r}"
        return None
    if schema is str:
        if not isinstance(raw, str):
            return f"{where}: expected a string, got {raw!r}"
        return None
    if schema is bool:
        if not isinstance(raw, bool):
            return f"{where}: expected true or false, got {raw!r}"
        return None
    return None


def _number(text: str) -> bool:
    """Whether ``text`` is a number float() reads (1.5e2, -3E+1, 150)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _optional(hint) -> bool:
    return typing.get_origin(hint) is typing.Union and type(None) in typing.get_args(hint)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def load_checked(schema: type, filename: str | Path,
                 validate: Callable[[object, "Checker"], None],
                 error: type[ConfigError] = ConfigError, defaults=None,
                 renamed: dict[str, str] | None = None, text: str | None = None):
    """``filename`` (or ``text``, as :func:`load_typed`) loaded into
    ``schema`` (over ``defaults`` if given), its fields' declared ranges
    checked (:func:`check_declared`), then ``validate(data, checker)``; every
    failure raises ``error``, one line naming the file and the field."""
    try:
        data = load_typed(schema, filename, defaults, renamed=renamed, text=text)
    except ConfigError as e:
        if error is ConfigError:
            raise
        raise error(str(e)) from None
    check = Checker(filename, error)
    check_declared(data, check)
    validate(data, check)
    return data


class Checker:
    """Range checks on a loaded configuration; raises ``error`` on the first."""

    def __init__(self, filename: str | Path, error: type[ConfigError] = ConfigError):
        self.filename = str(filename)
        self.error = error

    def fail(self, field: str, message: str) -> typing.NoReturn:
        raise self.error(f"{self.filename}: {field}: {message}")

    def finite(self, field: str, value) -> None:
        """Every number in ``value`` (a number or nested list) is finite."""
        for x in _flatten(value):
            if not math.isfinite(x):
                self.fail(field, f"must be finite, got {x}")

    def in_range(self, field: str, value: float, values: Range) -> None:
        """``value`` is within ``values`` (what a field's declaration checks)."""
        problem = values.problem(value)
        if problem:
            self.fail(field, problem)

    def positive(self, field: str, value: float) -> None:
        self.in_range(field, value, POSITIVE)

    def non_negative(self, field: str, value: float) -> None:
        self.in_range(field, value, NON_NEGATIVE)

    def length(self, field: str, value: list, n: int) -> None:
        if len(value) != n:
            self.fail(field, f"must have {n} entries, got {len(value)}")

    def vector(self, field: str, value: list, n: int) -> None:
        """``value`` has ``n`` entries, each finite."""
        self.length(field, value, n)
        self.finite(field, value)

    def ordered(self, field_lo: str, lo: float, field_hi: str, hi: float) -> None:
        self.finite(field_lo, lo)
        self.finite(field_hi, hi)
        if not lo <= hi:
            self.fail(field_lo, f"{lo} exceeds {field_hi} = {hi}")

    def inertia(self, field: str, rows, positive: bool = True) -> None:
        """A 3 x 3 rotational inertia about a centre of mass, physically valid
        (as Drake's RotationalInertia::CouldBePhysicallyValid): symmetric,
        principal moments positive (or, not ``positive``, non-negative) and
        satisfying the triangle inequality."""
        self.length(field, rows, 3)
        for r, row in enumerate(rows):
            self.length(f"{field}[{r}]", row, 3)
        self.finite(field, rows)
        inertia = np.array(rows, float)
        if not np.allclose(inertia, inertia.T, rtol=1e-12, atol=0.0):
            self.fail(field, "must be symmetric")
        moments = np.linalg.eigvalsh(inertia)
        tol = 1e-12 * moments.max(initial=0.0)
        low = moments.min() <= 0 if positive else moments.min() < -tol
        if low or moments[0] + moments[1] < moments[2] - tol:
            self.fail(field, f"not physically valid (principal moments {moments.tolist()})")

    def one_of(self, field: str, value, choices) -> None:
        """``value`` is one of ``choices`` (a sequence, or an Enum class: its values)."""
        if isinstance(choices, type) and issubclass(choices, enum.Enum):
            choices = tuple(m.value for m in choices)
        choices = tuple(choices)
        if value not in choices:
            self.fail(field, f"must be one of {choices}, got {value!r}")

    def within(self, field: str, value: float, lo: float, hi: float) -> None:
        self.in_range(field, value, Range(lo, hi))


def _flatten(value):
    if isinstance(value, (list, tuple)):
        for v in value:
            yield from _flatten(v)
    else:
        yield float(value)
