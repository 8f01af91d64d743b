"""A small RAPID grammar, for the tests: the subset irb_drake writes, parsed
by recursive descent into declarations and procedures.

    module      := MODULE name {comment | declaration | procedure} ENDMODULE
    declaration := [LOCAL] (CONST | PERS | VAR) type name ":=" value ";"
    procedure   := PROC name "(" ")" {statement} ENDPROC
    statement   := move | WHILE TRUE DO {statement} ENDWHILE | WaitTime number ";"
                 | name ";"
    move        := (MoveJ | MoveL | MoveAbsJ) name "," speed "," zone "," tool ";"
                 | MoveC name "," name "," speed "," zone "," tool ";"
    speed       := name ["\\T:=" number]          tool := name ["\\WObj:=" name]
    value       := "[" value {"," value} "]" | number | string | TRUE | FALSE

Anything else is a ParseError naming the line. Identifiers are RAPID's: a
letter, then letters, digits and underscores, at most 32 characters.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_TOKEN = re.compile(r"""\s*(?:(?P<comment>!.*)|(?P<assign>:=)|(?P<option>\\[A-Za-z]+:=)
                    |(?P<number>[-+]?(?:\d+\.?\d*|\.\d+)(?:[Ee][-+]?\d+)?)
                    |(?P<string>"[^"]*")|(?P<name>[A-Za-z][A-Za-z0-9_]*)|(?P<symbol>[\[\](),;]))""",
                    re.X)
MAX_IDENTIFIER = 32
DECLARATIONS = ("CONST", "PERS", "VAR")


class ParseError(ValueError):
    pass


@dataclasses.dataclass
class Move:
    instruction: str          # MoveJ, MoveL, MoveC
    targets: list             # [to] or [via, to]
    speed: str
    time: float | None        # \T [s]
    zone: str
    tool: str
    wobj: str | None


@dataclasses.dataclass
class While:
    body: list


@dataclasses.dataclass
class Call:
    name: str


@dataclasses.dataclass
class Wait:
    seconds: float


@dataclasses.dataclass
class Module:
    name: str
    declarations: dict        # name -> (storage, type, value)
    procedures: dict          # name -> list of statements


def _tokens(text: str) -> list[tuple]:
    """(kind, text, line) of every token but comments."""
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        position = 0
        while position < len(line):
            if not line[position:].strip():
                break
            m = _TOKEN.match(line, position)
            if not m or m.end() == position:
                raise ParseError(f"line {number}: cannot read {line[position:]!r}")
            position = m.end()
            kind = m.lastgroup
            if kind != "comment":
                out.append((kind, m.group(kind), number))
    return out


class _Parser:
    def __init__(self, text: str):
        self.tokens = _tokens(text)
        self.i = 0

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else ("end", "", -1)

    def take(self, kind: str | None = None, text: str | None = None) -> str:
        token = self.peek()
        if (kind and token[0] != kind) or (text and token[1] != text):
            raise ParseError(f"line {token[2]}: expected {text or kind}, got {token[1]!r}")
        self.i += 1
        return token[1]

    def name(self) -> str:
        name = self.take("name")
        if len(name) > MAX_IDENTIFIER:
            raise ParseError(f"{name}: longer than {MAX_IDENTIFIER} characters")
        return name

    def value(self):
        kind, text, _ = self.peek()
        if text == "[":
            self.take(text="[")
            items = [self.value()]
            while self.peek()[1] == ",":
                self.take(text=",")
                items.append(self.value())
            self.take(text="]")
            return items
        if kind == "number":
            return float(self.take())
        if kind == "string":
            return self.take()[1:-1]
        if text in ("TRUE", "FALSE"):
            return self.take() == "TRUE"
        raise ParseError(f"line {self.peek()[2]}: expected a value, got {text!r}")

    def statement(self):
        word = self.peek()[1]
        if word == "WHILE":
            self.take(text="WHILE")
            self.take(text="TRUE")
            self.take(text="DO")
            body = []
            while self.peek()[1] != "ENDWHILE":
                body.append(self.statement())
            self.take(text="ENDWHILE")
            return While(body)
        if word == "WaitTime":
            self.take()
            seconds = float(self.take("number"))
            self.take(text=";")
            return Wait(seconds)
        if word in ("MoveJ", "MoveL", "MoveC", "MoveAbsJ"):
            self.take()
            targets = [self.name()]
            if word == "MoveC":
                self.take(text=",")
                targets.append(self.name())
            self.take(text=",")
            speed, time = self.name(), None
            if self.peek()[1] == "\\T:=":
                self.take()
                time = float(self.take("number"))
            self.take(text=",")
            zone = self.name()
            self.take(text=",")
            tool, wobj = self.name(), None
            if self.peek()[1] == "\\WObj:=":
                self.take()
                wobj = self.name()
            self.take(text=";")
            return Move(word, targets, speed, time, zone, tool, wobj)
        name = self.name()
        self.take(text=";")
        return Call(name)

    def module(self) -> Module:
        self.take(text="MODULE")
        module = Module(self.name(), {}, {})
        while self.peek()[1] != "ENDMODULE":
            word = self.peek()[1]
            if word == "LOCAL":
                self.take()
                word = self.peek()[1]
            if word in DECLARATIONS:
                storage, kind = self.take(), self.name()
                name = self.name()
                self.take("assign")
                value = self.value()
                self.take(text=";")
                if name in module.declarations:
                    raise ParseError(f"{name}: declared twice")
                module.declarations[name] = (storage, kind, value)
            elif word == "PROC":
                self.take()
                name = self.name()
                self.take(text="(")
                self.take(text=")")
                body = []
                while self.peek()[1] != "ENDPROC":
                    body.append(self.statement())
                self.take(text="ENDPROC")
                if name in module.procedures:
                    raise ParseError(f"{name}: declared twice")
                module.procedures[name] = body
            else:
                raise ParseError(f"line {self.peek()[2]}: unexpected {word!r}")
        self.take(text="ENDMODULE")
        if self.peek()[0] != "end":
            raise ParseError("text after ENDMODULE")
        return module


def parse(text: str) -> Module:
    """The module of ``text``.

    Raises:
        ParseError: naming the line.
    """
    return _Parser(text).module()


def robtarget_position(module: Module, name: str) -> np.ndarray:
    """The position [mm] of robtarget ``name``."""
    storage, kind, value = module.declarations[name]
    if kind != "robtarget":
        raise ParseError(f"{name}: a {kind}, not a robtarget")
    return np.array(value[0], float)
