"""Typed reads of one mapping from a creature file, one problem message per bad field."""

from __future__ import annotations

import difflib
import math
from collections.abc import Collection, Mapping, Sequence


def show(value: object) -> str:
    """A value as the user wrote it (true, not True), for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    return str(value)


def did_you_mean(word: str, choices: Collection[str]) -> str:
    """` (did you mean 'x'?)` for the closest choice, or nothing."""
    close = difflib.get_close_matches(word, sorted(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def is_number(value: object) -> bool:
    """int or float, but never bool (YAML and JSON both make true a bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


class Reader:
    """Reads the fields of one mapping, appending one message per problem to `problems`.

    Every getter returns None when the field is missing (and optional) or bad; the
    caller only builds an object when nothing was reported.
    """

    def __init__(self, data: Mapping[str, object], where: str, problems: list[str]) -> None:
        self.data = data
        self.where = where
        self.problems = problems
        # Required keys not to report as missing, because a misplaced key already
        # explains their absence (dxl_id on a servo says "use pin").
        self.quiet: set[str] = set()

    def problem(self, text: str) -> None:
        self.problems.append(f"{self.where}: {text}")

    def reject_unknown(
        self, known: Collection[str], hints: Mapping[str, tuple[str, str]] | None = None
    ) -> None:
        """One message per key not in `known`; `hints` map misplaced keys to (why, instead)."""
        for key in self.data:
            name = str(key)
            if name in known:
                continue
            if hints and name in hints:
                self.problem(f"{name} {hints[name][0]}")
                self.quiet.add(hints[name][1])
            else:
                self.problem(f"unknown field {name!r}{did_you_mean(name, known)}")

    def has(self, key: str) -> bool:
        return key in self.data

    def _get(self, key: str, required: bool) -> object:
        if key not in self.data:
            if required and key not in self.quiet:
                self.problem(f"{key} is missing")
            return None
        return self.data[key]

    def text(self, key: str, *, required: bool = False, empty: bool = False) -> str | None:
        """A string, non-empty unless `empty`."""
        value = self._get(key, required)
        if value is None and key not in self.data:
            return None
        if not isinstance(value, str) or not (empty or value.strip()):
            self.problem(f"{key} must be a non-empty string, not {show(value)}")
            return None
        return value

    def whole(self, key: str, lo: int, hi: int, *, required: bool = False) -> int | None:
        """An int (never a bool, never 1500.0) within lo..hi."""
        value = self._get(key, required)
        if value is None and key not in self.data:
            return None
        if not isinstance(value, int) or isinstance(value, bool):
            self.problem(f"{key} must be a whole number, not {show(value)}")
            return None
        if not lo <= value <= hi:
            self.problem(f"{key} {value} is outside {lo}-{hi}")
            return None
        return value

    def number(self, key: str, lo: float, hi: float, *, required: bool = False) -> float | None:
        """A finite int or float (never a bool) within lo..hi."""
        value = self._get(key, required)
        if value is None and key not in self.data:
            return None
        if not is_number(value) or not math.isfinite(float(value)):  # type: ignore[arg-type]
            self.problem(f"{key} must be a number, not {show(value)}")
            return None
        number = float(value)  # type: ignore[arg-type]
        if not lo <= number <= hi:
            self.problem(f"{key} {show(value)} is outside {_bound(lo)}-{_bound(hi)}")
            return None
        return number

    def flag(self, key: str) -> bool | None:
        """true or false, nothing else (1 and "yes" are refused)."""
        value = self._get(key, False)
        if value is None and key not in self.data:
            return None
        if not isinstance(value, bool):
            self.problem(f"{key} must be true or false, not {show(value)}")
            return None
        return value

    def choice(self, key: str, choices: Sequence[str], *, required: bool = False) -> str | None:
        """One of `choices`, spelled exactly."""
        value = self._get(key, required)
        if value is None and key not in self.data:
            return None
        if not isinstance(value, str) or value not in choices:
            hint = did_you_mean(value, choices) if isinstance(value, str) else ""
            options = ", ".join(choices)
            self.problem(f"{key} must be one of {options}, not {show(value)}{hint}")
            return None
        return value

    def mapping(self, key: str) -> Mapping[str, object] | None:
        """A nested mapping; absent or empty (`ports:` with every entry commented out) is None."""
        value = self._get(key, False)
        if value is None:
            return None
        if not isinstance(value, Mapping):
            self.problem(f"{key} must be a mapping, not {show(value)}")
            return None
        return value


def _bound(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else str(value)
