"""Errors a user can act on: every fault names the file, line, component and
port, quotes the offending line with a caret, and suggests a fix where one
exists. Faults are collected and raised together (Cantera's convention)."""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field


@dataclass
class Location:
    """Where a value came from: file, 1-based line and column."""
    file: str | None = None
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        if self.file is None and self.line is None:
            return "<input>"
        s = self.file or "<string>"
        if self.line is not None:
            s += f":{self.line}"
            if self.column is not None:
                s += f":{self.column}"
        return s


@dataclass
class Diagnostic:
    """One fault: where, what, and what to do about it."""
    message: str
    location: Location = field(default_factory=Location)
    suggestion: str | None = None
    source_line: str | None = None

    def format(self) -> str:
        loc = self.location
        out = [self.message if loc.file is None and loc.line is None else f"{loc}: {self.message}"]
        if self.source_line is not None and self.location.line is not None:
            out.append(f"    {self.source_line.rstrip()}")
            if self.location.column is not None:
                out.append("    " + " " * max(self.location.column - 1, 0) + "^")
        if self.suggestion:
            out.append(f"    hint: {self.suggestion}")
        return "\n".join(out)


class HydrasimError(Exception):
    """A problem with the user's input or model, explained. Holds one or more
    :class:`Diagnostic`; ``str(err)`` lists them all."""

    def __init__(self, diagnostics, title: str | None = None):
        if isinstance(diagnostics, (str, Diagnostic)):
            diagnostics = [diagnostics]
        self.diagnostics = [d if isinstance(d, Diagnostic) else Diagnostic(str(d))
                            for d in diagnostics]
        self.title = title
        super().__init__(self._text())

    def __str__(self) -> str:          # diagnostics may be extended after raising
        return self._text()

    def _text(self) -> str:
        body = "\n".join(d.format() for d in self.diagnostics)
        if self.title:
            n = len(self.diagnostics)
            head = f"{self.title} ({n} problem{'s' if n != 1 else ''})"
            return head + "\n" + body
        return body


class SolverError(HydrasimError):
    """IDA failed: carries the time of failure, the states involved and the
    partial result up to the failure (``partial``)."""

    def __init__(self, message: str, t_fail: float, states: list[str], partial=None):
        self.t_fail = t_fail
        self.states = states
        self.partial = partial
        super().__init__([Diagnostic(message)])


class Interrupted(SolverError):
    """The user stopped a run (Ctrl-C); ``partial`` holds the results so far."""

    def __init__(self, t_stop: float, partial=None):
        super().__init__(f"interrupted (Ctrl-C) at t = {t_stop:.6g} s; results up to then "
                         "are kept (error.partial)", t_stop, [], partial)


def suggest(word: str, choices, n: int = 3) -> str | None:
    """Close-match suggestion text for an unknown name, or None."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=n, cutoff=0.6)
    if not close:
        return None
    return "did you mean " + " or ".join(repr(c) for c in close) + "?"


class Collector:
    """Collects diagnostics so that all faults of a file are reported together.

    A circuit that ``extends`` others is read as one document whose lines run
    on from file to file: ``segments`` (first line - 1, file, its lines) map a
    line of that document back to its file; ``files`` holds the lines of
    every file read, for diagnostics that name their file."""

    def __init__(self, source_lines: list[str] | None = None, file: str | None = None):
        self.items: list[Diagnostic] = []
        self.lines = source_lines or []
        self.file = file
        self.segments: list[tuple[int, str | None, list[str]]] = []
        self.files: dict = {}

    def locate(self, line: int | None, column: int | None = None,
               file: str | None = None) -> tuple[Location, str | None]:
        """(Location, the source line) of ``line`` (of ``file``, or of the
        document the segments make)."""
        if file is not None and file != self.file:
            lines = self.files.get(file, [])
            src = lines[line - 1] if line is not None and 1 <= line <= len(lines) else None
            return Location(file, line, column), src
        if line is not None and self.segments:
            for off, f, lines in self.segments:
                if off < line <= off + len(lines):
                    return Location(f, line - off, column), lines[line - off - 1]
        src = self.lines[line - 1] if line is not None and 1 <= line <= len(self.lines) else None
        return Location(self.file, line, column), src

    def add(self, message: str, line: int | None = None, column: int | None = None,
            suggestion: str | None = None, file: str | None = None) -> None:
        loc, src = self.locate(line, column, file)
        self.items.append(Diagnostic(message, loc, suggestion, src))

    def raise_if_any(self, title: str) -> None:
        if self.items:
            raise HydrasimError(self.items, title=title)

    def __bool__(self) -> bool:
        return bool(self.items)
