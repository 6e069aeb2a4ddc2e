"""Shared fixtures and the test tiers.

Tiers (markers, registered in pyproject.toml):

* ``invariant``: what must hold whatever the data: balance laws and ledgers, closed-form limits,
  convergence as the step shrinks, input validation, determinism, the house's import rules.
* ``reference``: agreement with a reference: the paper's numbers, an independent method (FE
  against the analytic modes, Verlet lists against brute force, LAMMPS-like closed forms), a
  stored or re-run reference setting.
* ``slow``: long studies (tens of seconds to minutes each); deselected by default, run by CI
  (``.ci/run``) as a second pass: ``pytest -m slow``.
* ``fuzz``: property-based fuzzing (hypothesis, tests/fuzz/) of the console's options and of the data,
  campaign and result files, each generated case judged by the console's contract (no traceback; exit 0
  with a valid result, or a one-line error naming the field); every case cheap (a few thousand in 2-3
  minutes, the same ones every run); deselected by default, run by CI as its own pass: ``pytest -m fuzz``
  (docs/house.md, "The fuzz tier").

Every test module is in :data:`TIERS` (a test of a module not listed fails collection, so each new
file chooses its tier); a test marked ``slow`` itself keeps that mark on top of its module's tier.
"""
from __future__ import annotations

from pathlib import Path

import pytest

#: test module (path under tests/) -> its tier
TIERS: dict[str, str] = {
    "analysis/test_accuracy.py": "reference",
    "analysis/test_attribution.py": "invariant",
    "analysis/test_ensemble.py": "invariant",
    "analysis/test_ensemble_headline.py": "invariant",
    "analysis/test_energy_tables.py": "invariant",
    "analysis/test_figures_layering.py": "invariant",
    "analysis/test_frf_peaks.py": "invariant",
    "analysis/test_report.py": "reference",
    "analysis/test_report_robust.py": "invariant",
    "analysis/test_sensitivity.py": "reference",
    "analysis/test_steady_bench.py": "invariant",
    "analysis/test_uncertainty.py": "invariant",
    "campaign/test_campaign_chain.py": "invariant",
    "campaign/test_campaign_cli.py": "invariant",
    "campaign/test_campaign_context.py": "invariant",
    "campaign/test_campaign_dask.py": "invariant",
    "campaign/test_campaign_faults.py": "invariant",
    "campaign/test_campaign_kill.py": "invariant",
    "campaign/test_campaign_priority.py": "invariant",
    "campaign/test_campaign_progress.py": "invariant",
    "campaign/test_campaign_replicates.py": "invariant",
    "campaign/test_campaign_runner.py": "invariant",
    "campaign/test_campaign_sdof.py": "reference",
    "campaign/test_campaign_shared.py": "invariant",
    "campaign/test_campaign_spec.py": "invariant",
    "campaign/test_campaign_stale.py": "invariant",
    "campaign/test_campaign_store.py": "invariant",
    "dem/test_dem_contact.py": "reference",
    "dem/test_dem_energy.py": "invariant",
    "dem/test_dem_friction.py": "invariant",
    "dem/test_dem_neighbours.py": "reference",
    "dem/test_dem_robust.py": "invariant",
    "dem/test_dem_rotation.py": "invariant",
    "dem/test_dem_shake.py": "invariant",
    "dem/test_dem_step_change.py": "invariant",
    "fuzz/test_fuzz_cli.py": "fuzz",
    "fuzz/test_fuzz_files.py": "fuzz",
    "fuzz/test_fuzz_regressions.py": "invariant",
    "rig/test_check_peaks.py": "reference",
    "rig/test_points.py": "invariant",
    "rig/test_rig_controller.py": "invariant",
    "rig/test_rig_sensors.py": "invariant",
    "rig/test_rig_shaker.py": "reference",
    "rig/test_rig_sine_test.py": "reference",
    "rig/test_rig_specimen.py": "reference",
    "rig/test_sec3_campaign.py": "reference",
    "rig/test_sec3_plan.py": "reference",
    "rig/test_sec3_specimen.py": "reference",
    "rig/test_sensitivity_study.py": "invariant",
    "test_beam.py": "reference",
    "test_cli_modes.py": "invariant",
    "test_cli_run.py": "invariant",
    "test_validity.py": "invariant",
    "test_configs.py": "invariant",
    "test_coupled.py": "invariant",
    "test_default_fidelity.py": "reference",
    "test_house.py": "invariant",
    "test_parameters.py": "invariant",
    "test_peaks.py": "invariant",
    "test_readme.py": "invariant",
    "test_signal.py": "invariant",
    "test_steady.py": "invariant",
}

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items):
    for item in items:
        rel = Path(str(item.fspath)).resolve().relative_to(HERE).as_posix()
        tier = TIERS.get(rel)
        if tier is None:
            raise pytest.UsageError(f"tests/{rel}: not in tests/conftest.py TIERS; valid tiers: invariant, reference, fuzz")
        item.add_marker(getattr(pytest.mark, tier))


@pytest.fixture(scope="session", autouse=True)
def bed_cache(tmp_path_factory):
    """One settled-bed cache (``$TMPD_CACHE_DIR``) for the whole session, apart from the user's
    ``~/.cache/tmpd``: a bed settled by one test is read by the next that needs the same bed (the
    cache is keyed by everything the settled bed depends on), subprocesses inherit it."""
    path = tmp_path_factory.mktemp("bed-cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("TMPD_CACHE_DIR", str(path))
    yield path
    mp.undo()
