"""The Python module against the command line: the same bits, the same messages.

Run by ctest (python_module) with PYTHONPATH=build/python, ORDINATE_EXE the program and
ORDINATE_SOURCE the repository."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy
import pytest

import ordinate

EXE = os.environ["ORDINATE_EXE"]
SOURCE = pathlib.Path(os.environ["ORDINATE_SOURCE"])
BENCHMARKS = SOURCE / "examples" / "benchmarks"

SLAB = {
    "problem": {"name": "py_slab"},
    "grid": {"cells": [40], "lower": [0.0], "upper": [2.0]},
    "angles": {"n_mu": 8, "n_phi": 4, "polar_axis": "x"},
    "boundary": {"xmin": {"isotropic": 1.0}},
    "region": [{"shape": "box", "lower": [0.0], "upper": [2.0], "sigma_a": 0.3,
                "sigma_s": 0.7}],
}


def cli_run(deck, out, *extra):
    subprocess.run([EXE, "run", str(deck), "--quiet", "--threads", "2", "--out", str(out),
                    *extra], check=True, capture_output=True)


def without_timing(summary):
    """summary.json less what differs between two runs of the same deck: the times (any
    key ending in _seconds, and timing's grind time)."""
    if isinstance(summary, dict):
        return {k: without_timing(v) for k, v in summary.items()
                if not k.endswith("_seconds") and k != "timing"}
    if isinstance(summary, list):
        return [without_timing(v) for v in summary]
    return summary


def same_output(module_dir, cli_dir, deck_named=True):
    """Every .vti, .csv and .pvd equal byte for byte, and the summaries but for timing
    (and the deck's name where the module's deck was a dict)."""
    names = sorted(p.name for p in pathlib.Path(cli_dir).iterdir()
                   if p.suffix in (".vti", ".csv", ".pvd"))
    assert names, f"the command line wrote no fields into {cli_dir}"
    for name in names:
        a = (pathlib.Path(module_dir) / name).read_bytes()
        b = (pathlib.Path(cli_dir) / name).read_bytes()
        assert a == b, f"{name} differs between the module and the command line"
    ours = json.loads((pathlib.Path(module_dir) / "summary.json").read_text())
    theirs = json.loads((pathlib.Path(cli_dir) / "summary.json").read_text())
    if not deck_named:
        ours.pop("deck"), theirs.pop("deck")
    assert without_timing(ours) == without_timing(theirs)


@pytest.mark.parametrize("deck, overrides", [
    ("reed.toml", {}),                                   # 1D, GMRES + DSA
    ("graded_index_box.toml", {}),                       # 2D, refraction
    ("kobayashi1_i.toml", {"grid.cells": [20, 20, 20]}),  # 3D, first collision, threads
])
def test_bitwise_equal_to_the_command_line(deck, overrides, tmp_path):
    sets = [f"{k}={ordinate._toml_value(v, k)}" for k, v in overrides.items()]
    cli_run(BENCHMARKS / deck, tmp_path / "cli", *[a for s in sets for a in ("--set", s)])
    result = ordinate.run(BENCHMARKS / deck, threads=2, out=tmp_path / "module",
                          overrides=overrides)
    assert result.converged
    same_output(tmp_path / "module", tmp_path / "cli")


def test_dict_deck_equals_its_toml_file(tmp_path):
    deck = tmp_path / "slab.toml"
    deck.write_text(ordinate.to_toml(SLAB))
    cli_run(deck, tmp_path / "cli")
    result = ordinate.run(SLAB, threads=2, out=tmp_path / "module")
    same_output(tmp_path / "module", tmp_path / "cli", deck_named=False)
    assert result.summary["deck"] == ordinate.DICT_DECK


def test_overrides_as_dict_and_as_list(tmp_path):
    cli_run(BENCHMARKS / "reed.toml", tmp_path / "cli", "--set", "grid.cells=[400]",
            "--set", "solver.scheme=\"step\"")
    as_dict = ordinate.run(BENCHMARKS / "reed.toml", threads=2, out=tmp_path / "dict",
                           overrides={"grid.cells": [400], "solver.scheme": "step"})
    as_list = ordinate.run(BENCHMARKS / "reed.toml", threads=2, out=tmp_path / "list",
                           overrides=["grid.cells=[400]", 'solver.scheme="step"'])
    assert as_dict.field("incident_radiation").shape == (400,)
    same_output(tmp_path / "dict", tmp_path / "cli")
    same_output(tmp_path / "list", tmp_path / "cli")


def test_fields_in_the_grid_shape_without_copies():
    with ordinate.run(BENCHMARKS / "kobayashi1_i.toml", threads=2,
                      overrides={"grid.cells": [10, 10, 10]}) as result:
        g = result.field("incident_radiation")
        assert g.shape == (10, 10, 10)
        assert not g.flags["OWNDATA"], "the array should view the file's buffer"
        f = result.field("vector_irradiance")
        p = result.field("pressure_tensor")
        assert f.shape == (10, 10, 10, 3) and p.shape == (10, 10, 10, 9)
        # x first: the source sits in the corner at the origin, so G falls along each axis.
        assert g[0, 0, 0] > g[5, 0, 0] and g[0, 0, 0] > g[0, 5, 0] and g[0, 0, 0] > g[0, 0, 5]
        # The trace of P is the energy density (c = 1 in natural units).
        u = result.field("energy_density")
        numpy.testing.assert_allclose(p[..., 0] + p[..., 4] + p[..., 8], u, rtol=1e-12)
        with pytest.raises(KeyError):
            result.field("no_such_field")
        out = result.out
        assert os.path.isdir(out)
    assert not os.path.exists(out), "close() removes the temporary output directory"
    assert numpy.isfinite(g).all(), "arrays stay valid after the directory is gone"


def test_bins_and_time_levels():
    result = ordinate.run(BENCHMARKS / "dispersive_pulse.toml", threads=2)
    times = result.times()
    assert len(times) > 1 and times == sorted(times)
    first = result.field("energy_density", bin=0, time=times[0])
    last = result.field("energy_density", bin=0)
    assert first.shape == last.shape and not numpy.array_equal(first, last)
    with pytest.raises(ValueError):
        result.field("energy_density", time=times[-1] + 123.0)
    with pytest.raises(KeyError):
        result.field("energy_density", bin=999)


def test_deck_errors_name_file_key_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(ordinate.to_toml(SLAB).replace("sigma_a = 0.3", 'sigma_a = "oops"'))
    line = next(n for n, text in enumerate(bad.read_text().splitlines(), 1) if "oops" in text)
    cli = subprocess.run([EXE, "run", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert cli.returncode == 1
    for command in (ordinate.run, ordinate.check):
        with pytest.raises(ordinate.DeckError) as error:
            command(bad)
        message = str(error.value)
        assert message.startswith(f"{bad}:{line}:") and "sigma_a" in message
        assert cli.stderr.strip() == f"error: {message}"
    assert not (tmp_path / "o").exists()


def test_dict_deck_errors_and_a_bad_override():
    deck = json.loads(json.dumps(SLAB))
    deck["solver"] = {"tolerance": "tight"}
    with pytest.raises(ordinate.DeckError, match=r"<dict deck>:\d+: key 'solver.tolerance'"):
        ordinate.run(deck)
    with pytest.raises(ordinate.DeckError, match="solver.nonsense"):
        ordinate.check(SLAB, overrides={"solver.nonsense": 1})
    with pytest.raises(ordinate.DeckError, match="no_such_deck.toml"):
        ordinate.run("no_such_deck.toml")
    with pytest.raises(ordinate.DeckError, match="'problem.name'"):
        ordinate.run({"problem": {"name": object()}})
    # The interpreter is still here, and a good deck still runs.
    assert ordinate.run(SLAB).converged


def test_check_plan():
    plan = ordinate.check(BENCHMARKS / "reed.toml", threads=1)
    assert plan.valid and plan.refusal == ""
    assert plan.unknowns == plan.cells * plan.ordinates * plan.bins == 800 * 64
    assert plan.dimension == 1 and plan.threads == 1
    effects = {e["name"]: e for e in plan.effects}
    assert effects["scattering"]["on"] and not effects["refraction"]["on"]
    assert effects["refraction"]["reason"]
    assert plan.estimated_seconds > 0 and plan.sweeps >= 1


def test_unconverged_run_returns_a_result(tmp_path):
    result = ordinate.run(SLAB, overrides={"solver.max_iterations": 1, "solver.tolerance": 1e-14},
                          out=tmp_path / "o")
    assert not result.converged and not result.interrupted
    assert result.exit_code == 2 and "unconverged" in result.message


def test_ctrl_c_interrupts_cleanly(tmp_path):
    """SIGINT mid-run: KeyboardInterrupt, output labelled interrupted, Python's own
    SIGINT handler back afterwards."""
    script = textwrap.dedent(f"""
        import signal, sys, ordinate
        print("starting", flush=True)
        try:
            ordinate.run({str(BENCHMARKS / 'line_source.toml')!r}, threads=2,
                         out={str(tmp_path / 'o')!r},
                         overrides={{"time.end": 100.0, "output.vtk": False}})
        except KeyboardInterrupt as e:
            assert e.result is not None and e.result.interrupted, e
            assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
            print("interrupted", flush=True)
            sys.exit(0)
        sys.exit("not interrupted")
    """)
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "starting"
    time.sleep(1.5)  # into the run (its handler is set first thing)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert "interrupted" in stdout
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["iteration"]["interrupted"]


def test_the_output_lock_ends_with_the_run(tmp_path):
    """The directory lock lasts for one run: after a Python run into a directory, the
    command line (another process) may run into it too."""
    out = tmp_path / "o"
    ordinate.run(BENCHMARKS / "reed.toml", threads=2, out=out)
    cli_run(BENCHMARKS / "reed.toml", out)
    assert ordinate.run(BENCHMARKS / "reed.toml", threads=2, out=out).converged


def test_a_dict_deck_gets_error_bars():
    """Companion runs re-read a dict deck from its text, not from a file named <dict deck>."""
    with ordinate.run(SLAB, threads=2, estimate_error=True) as result:
        estimate = result.error_estimate
        assert estimate, "no error estimate for a dict deck"
        assert estimate["axes_not_estimated"] == []
        assert {c["axis"] for c in estimate["companions"]} == {"space", "angle"}
        assert all(c["converged"] for c in estimate["companions"])
