"""The command line's outputs equal the golden ones recorded with tests/golden/record.py (every
robot × law for simulate, linearize and observability, rendered, omnidirectional and dynamic
runs, a seeded Monte Carlo study and the resumption of its interrupted database): numbers to
1e-12, wall times and paths aside. A change that alters a result must re-record them and say why."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "golden_record", Path(__file__).parent / "golden" / "record.py"
)
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

pytestmark = pytest.mark.skipif(
    not golden.HERE.is_dir(), reason=f"no golden outputs for this drake ({golden.HERE.name})"
)


@pytest.mark.parametrize("name", sorted(golden.cases()))
def test_command_output_is_unchanged(name):
    assert golden.check(name, golden.run(golden.cases()[name])) == []


def test_montecarlo_study_and_its_resumption_are_unchanged(tmp_path):
    whole, _ = golden.montecarlo(tmp_path)
    assert golden.check("montecarlo", whole) == []
    assert golden.check("montecarlo-resumed", golden.resumed(golden.PARTIAL, tmp_path)) == []
