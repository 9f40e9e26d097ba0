"""``flexcreep bench --quick``: the report's structure, and that its errors are measured
against the cached converged references."""

from __future__ import annotations

import json
import math

import pytest

from flexcreep import bench
from flexcreep.cli import main


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One quick bench into a temporary folder (its own reference cache)."""
    root = tmp_path_factory.mktemp("bench")
    assert main(["bench", "--quick", "--out", str(root / "docs"), "--cache", str(root / "cache")]) == 0
    results = json.loads((root / "docs" / "benchmarks" / "benchmarks.json").read_text())
    return root, results


@pytest.mark.slow
def test_document_has_machine_fronts_tables_and_plots(quick):
    """The document names the machine, the versions and the load; has the fronts and the
    acceptance verdicts, one table per sweep with a row per point, and a PNG per scene."""
    root, results = quick
    text = (root / "docs" / "benchmarks.md").read_text()
    for needle in ("**Machine.**", "Load average", "dolfinx", "PETSc", "numba", "## Fronts", "**Acceptance"):
        assert needle in text
    assert text.count("PASS") + text.count("MISS") == len(bench.ACCEPTANCE) * len(bench.CLOCKS)
    sweeps = bench.sweeps(quick=True)
    assert len(results["sweeps"]) == len(sweeps)
    for sweep, points in sweeps:
        assert f"### {sweep.parameter}" in text
        rows = next(
            s["rows"] for s in results["sweeps"] if (s["scene"], s["parameter"]) == (sweep.scene, sweep.parameter)
        )
        assert [r["point"] for r in rows] == [label for label, _ in points]
    for scene in results["scenes"]:
        assert (root / "docs" / "benchmarks" / f"{scene}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"benchmarks/{scene}.png" in text


@pytest.mark.slow
def test_errors_are_against_the_reference(quick):
    """A point at the reference's own discretization has error exactly 0 (the same run); the
    spin-up's dt sweep (smooth, generalized-α is second order) falls by 2^p per halving with
    p = 2 ± 0.3 (the reference's own dt error, 1/16 of the finest point's, biases p up by < 0.1)."""
    _, results = quick
    zero = [r for s in results["sweeps"] for r in s["rows"] if r["error"] == 0.0]
    assert zero, "no point at a reference's own discretization"
    spin = next(s for s in results["sweeps"] if s["scene"] == "spin_up_4" and s["parameter"] == "dt")
    errors = [r["error"] for r in spin["rows"]]
    dts = [float(r["point"]) for r in spin["rows"]]
    for (h0, e0), (h1, e1) in zip(zip(dts, errors), zip(dts[1:], errors[1:])):
        order = math.log(e0 / e1) / math.log(h0 / h1)
        assert order == pytest.approx(2.0, abs=0.3), (h0, h1, e0, e1)


@pytest.mark.slow
def test_references_are_cached_and_keyed_by_the_physics(quick, monkeypatch):
    """A cached reference is read back without running (a run would fail here); a change of
    the physics source gives another key, so it would be computed again."""
    root, results = quick
    sweep, _ = bench.sweeps(quick=True)[0]
    scene = bench.SCENES[sweep.scene]
    overrides = (*scene.quick_case, *scene.quick_reference, *sweep.reference)
    refs = bench.References(root / "cache")
    monkeypatch.setattr(bench, "_run", lambda *a: pytest.fail("the cached reference ran again"))
    assert refs.get(scene, overrides, print)["key"] == results["sweeps"][0]["reference_key"]
    refs.version = "another physics"
    assert refs.key(scene, overrides) != results["sweeps"][0]["reference_key"]
