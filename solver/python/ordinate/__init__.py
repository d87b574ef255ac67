"""Ordinate from Python: run and check decks, read their fields as numpy arrays.

    import ordinate
    result = ordinate.run("examples/benchmarks/reed.toml", threads=2)
    G = result.field("incident_radiation")          # numpy, shape (800,)
    plan = ordinate.check({"problem": {...}, ...})   # a dict shaped like the TOML

A run takes the command line's own path (`ordinate run`): the same deck reading, solve
and files, so its numbers equal the command line's bit for bit. A bad deck raises
DeckError with the command line's message (file, key, line); a run stopped by Ctrl-C
writes what it has, labelled interrupted, and raises KeyboardInterrupt.
"""

import json
import math
import os
import shutil
import tempfile
import weakref
import xml.etree.ElementTree as ElementTree

import numpy

from . import _native

__all__ = ["run", "check", "to_toml", "Result", "Plan", "DeckError", "RunError", "__version__"]
__version__ = _native.version
commit = _native.commit

# What messages call a deck given as a dict; its line numbers are those of to_toml(deck).
DICT_DECK = "<dict deck>"


class DeckError(ValueError):
    """A deck (or an override, or an input field) that Ordinate refuses: the message names
    the file, the key and the line, as on the command line."""


class RunError(RuntimeError):
    """A run that failed for another reason than its deck (exit code 3 on the command line)."""


# ---------------------------------------------------------------- decks as dicts

def _toml_value(value, key):
    if isinstance(value, numpy.generic):  # before float: numpy.float64 is a float
        return _toml_value(value.item(), key)
    if isinstance(value, numpy.ndarray):
        return _toml_value(value.tolist(), key)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return float.__repr__(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v, key + '.' + str(k))}"
                                for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, key) for v in value) + "]"
    raise DeckError(f"{DICT_DECK}: key '{key}': a {type(value).__name__} has no TOML form "
                    "(use numbers, strings, booleans, lists and dicts)")


def _toml_string(text):
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for c in text:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04X}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _toml_key(key):
    key = str(key)
    bare = key and all(c in "_-" or (c.isascii() and c.isalnum()) for c in key)
    return key if bare else _toml_string(key)


def _table_rows(table, key):
    return [f"{_toml_key(k)} = {_toml_value(v, key + str(k))}" for k, v in table.items()]


def to_toml(deck):
    """The TOML text of a dict deck, as run() and check() read it: top-level dicts become
    [sections], lists of dicts [[arrays of tables]] (also inside a section:
    [[output.average]]), deeper dicts inline tables. The line numbers in a DeckError
    about a dict deck are this text's."""
    if not isinstance(deck, dict):
        raise TypeError("to_toml takes a dict shaped like a deck's TOML")
    lines = _table_rows({k: v for k, v in deck.items() if not _is_section(v)}, "")
    for name, value in deck.items():
        if isinstance(value, dict):
            lines += ["", f"[{_toml_key(name)}]"]
            lines += _table_rows({k: v for k, v in value.items() if not _is_array_of_tables(v)},
                                 f"{name}.")
            for key, tables in value.items():
                if _is_array_of_tables(tables):
                    for table in tables:
                        lines += ["", f"[[{_toml_key(name)}.{_toml_key(key)}]]"]
                        lines += _table_rows(table, f"{name}.{key}.")
        elif _is_section(value):
            for table in value:
                lines += ["", f"[[{_toml_key(name)}]]"] + _table_rows(table, f"{name}.")
    return "\n".join(lines).lstrip("\n") + "\n"


def _is_array_of_tables(value):
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, dict) for v in value))


def _is_section(value):
    return isinstance(value, dict) or _is_array_of_tables(value)


def _deck_source(deck):
    """(path the messages name, text or "" for a file)."""
    if isinstance(deck, dict):
        return DICT_DECK, to_toml(deck)
    if isinstance(deck, (str, os.PathLike)):
        return os.fspath(deck), ""
    raise TypeError("deck: a path to a TOML file or a dict shaped like one")


def _overrides(overrides):
    """--set's strings from a dict {"solver.tolerance": 1e-8} or a list of "key=value"."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        return [f"{k}={_toml_value(v, k)}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        return [overrides]
    return [str(o) for o in overrides]


def _threads(threads):
    if threads is None:
        return 0
    if int(threads) < 0:
        raise ValueError("threads must be positive (None: all)")
    return int(threads)


# ---------------------------------------------------------------- results

class Result:
    """A finished run: its summary (summary.json as a dict), fields and probes.

    `out` is the output directory. Where run() chose it (out=None), it is a temporary
    directory that this object removes when it is closed or garbage collected; arrays
    already returned by field() stay valid."""

    def __init__(self, out, code, message, temporary):
        self.out = out
        self.exit_code = code
        self.message = message
        with open(os.path.join(out, "summary.json")) as f:
            self.summary = json.load(f)
        self._remove = weakref.finalize(self, shutil.rmtree, out, True) if temporary else None

    def close(self):
        """Removes the temporary output directory now (a no-op for out given to run())."""
        if self._remove:
            self._remove()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def converged(self):
        return self.summary["iteration"]["converged"]

    @property
    def interrupted(self):
        return self.summary["iteration"]["interrupted"]

    @property
    def probes(self):
        return self.summary.get("probes", [])

    @property
    def error_estimate(self):
        """summary.json's error estimate, or None where the run made none (set
        estimate_error=True, or solver.error_estimate = "companions" in the deck)."""
        return self.summary.get("error_estimate")

    def times(self):
        """The times of the written levels, in order."""
        return [t for t, _ in self._levels()]

    def _levels(self):
        pvd = os.path.join(self.out, self.summary["name"] + ".pvd")
        if not os.path.exists(pvd):  # output.vtk = false
            return []
        root = ElementTree.parse(pvd).getroot()
        return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]

    def field(self, name, bin=None, time=None):
        """A cell field as a numpy array in the grid's shape, indexed [i], [i, j] or
        [i, j, k] (x first; Fortran order over the file's buffer, no copy), with a last
        axis for vectors (3) and the pressure tensor (9). `bin`: that frequency bin's
        field (the deck's output.per_bin); `time`: the level written at that time (default
        the last)."""
        levels = self._levels()
        if not levels:
            raise ValueError(f"{self.out}: no fields written (the deck's output.vtk is false)")
        if time is None:
            file = levels[-1][1]
        else:
            at = [f for t, f in levels if math.isclose(t, time, rel_tol=1e-9, abs_tol=1e-12)]
            if not at:
                raise ValueError(f"no level at t = {time}; written: {[t for t, _ in levels]}")
            file = at[0]
        array_name = name if bin is None else f"{name}_bin{int(bin):03d}"
        path = os.path.join(self.out, file)
        try:
            values = _native.read_cell_array(path, array_name)
        except ValueError:
            raise KeyError(f"no field '{array_name}' in {path}") from None
        dims = self.summary["problem_size"]["dimension"]
        values = values.reshape(values.shape[:dims] + values.shape[3:], order="A")
        return values[..., 0] if values.shape[-1] == 1 else values

    def __repr__(self):
        state = ("converged" if self.converged else
                 "interrupted" if self.interrupted else "unconverged")
        return f"<ordinate.Result {self.summary['name']} {state} in {self.out}>"


class Plan:
    """What check() found: the size, the effects with their reasons, the memory and the
    time estimate; `valid` is False where the run would not fit in memory (`refusal`)."""

    def __init__(self, data):
        self.__dict__.update(data)
        self.valid = not data["refusal"]

    def __repr__(self):
        return (f"<ordinate.Plan {self.name}: {self.unknowns} unknowns, "
                f"~{self.memory_bytes / 2**20:.1f} MiB, ~{self.estimated_seconds:.3g} s>")


# ---------------------------------------------------------------- commands

def run(deck, overrides=None, threads=None, out=None, quiet=True, estimate_error=False):
    """Solves `deck` (a TOML path, or a dict shaped like one) as `ordinate run` does and
    returns its Result. `overrides`: {"key.path": value} or ["key.path=value", ...], as
    --set; `threads`: OpenMP threads (None: all); `out`: the output directory (None: a
    temporary one that the Result removes); `quiet=False` prints the command line's
    progress and summary. A run that does not converge returns a Result with
    converged False (its message in Result.message)."""
    path, text = _deck_source(deck)
    temporary = out is None
    out_dir = tempfile.mkdtemp(prefix="ordinate-") if temporary else os.fspath(out)

    def discard():
        if temporary:
            shutil.rmtree(out_dir, ignore_errors=True)

    try:
        code, message, interrupted = _native.run(path, text, _overrides(overrides),
                                                 _threads(threads), out_dir, bool(quiet),
                                                 bool(estimate_error))
    except BaseException:
        discard()
        raise
    written = os.path.exists(os.path.join(out_dir, "summary.json"))
    if interrupted:
        result = Result(out_dir, code, message, temporary) if written else None
        if result is None:
            discard()
        error = KeyboardInterrupt(f"run interrupted; output labelled interrupted in {out_dir}")
        error.result = result
        raise error
    if code == 1:
        discard()
        raise DeckError(message)
    if code == 3 or not written:
        discard()
        raise RunError(message or f"the run wrote no summary into {out_dir}")
    return Result(out_dir, code, message, temporary)


def check(deck, overrides=None, threads=None):
    """Validates and sizes `deck` as `ordinate check` does, without running it: a Plan."""
    path, text = _deck_source(deck)
    try:
        return Plan(_native.check(path, text, _overrides(overrides), _threads(threads)))
    except _native.DeckFailure as e:
        raise DeckError(str(e)) from None
