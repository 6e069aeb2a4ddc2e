"""analysis.energy: Tables 3 and 4 in the paper's layout from per-run ledgers."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.analysis.energy import QUANTITY_LABELS, ledger_table, table3, table4
from tmpd.sim.errors import InputError

# The paper's Table 3 (WE, RE in J; RE/WE) at A = 0.08, 0.11, 0.13, 0.24, 0.30 N
LEVELS = [0.08, 0.11, 0.13, 0.24, 0.30]
PAPER_TABLE3 = {
    ("pd", 1): ([0.107, 0.190, 0.263, 0.928, 1.50], [0.0209, 0.0309, 0.0457, 0.198, 0.340],
                [0.195, 0.163, 0.174, 0.213, 0.227]),
    ("tmpd", 1): ([0.0318, 0.0500, 0.0673, 0.273, 0.490], [0.00261, 0.00331, 0.00346, 0.0246, 0.0557],
                  [0.0821, 0.0662, 0.0514, 0.0901, 0.114]),
    ("tmpd", 2): ([0.0295, 0.0487, 0.0652, 0.177, 0.284], [0.000970, 0.00104, 0.00111, 0.00209, 0.00538],
                  [0.0329, 0.0214, 0.0170, 0.0118, 0.0189]),
}
# Table 4: RE/WE per gamma
PAPER_TABLE4 = {1: {1.0: 0.0160, 2.0: 0.0044, 3.0: 0.0036}, 2: {0.5: 0.0115, 1.0: 0.0065, 2.0: 0.0078}}


def _paper_ledgers():
    rows = []
    for (config, mode), (we, re, _) in PAPER_TABLE3.items():
        for level, w, r in zip(LEVELS, we, re):
            rows.append({"config": config, "mode": mode, "level": level, "work_external": w,
                         "remaining_primary": r, "frequency": 5.7 if mode == 1 else 10.0, "seed": 0})
    return rows


def test_table3_layout_reproduces_the_paper_from_its_own_we_and_re():
    t = table3(_paper_ledgers()[::-1])
    assert t.index.name == "A (N)" and list(t.index) == LEVELS
    assert list(t.columns.get_level_values(0).unique()) == ["PD", "TMPD (mode 1)", "TMPD (mode 2)"]
    assert list(t.columns.get_level_values(1)[:3]) == ["WE (J)", "RE (J)", "RE/WE"]
    assert t.columns.names == ["configuration", "quantity"]
    for (config, mode), (we, re, ratio) in PAPER_TABLE3.items():
        label = "PD" if config == "pd" else f"TMPD (mode {mode})"
        np.testing.assert_allclose(t[(label, "WE (J)")], we)
        np.testing.assert_allclose(t[(label, "RE (J)")], re)
        # the paper's RE/WE is RE / WE rounded to three significant digits
        np.testing.assert_allclose(t[(label, "RE/WE")], ratio, rtol=0.006)


def test_table3_groups_levels_and_holes():
    rows = _paper_ledgers()
    t = table3(rows, groups={("tmpd", 2): "TMPD 2nd", ("pd", 1): "PD"}, levels=[0.11, 0.2, 0.1 + 0.01 + 0.02])
    assert list(t.columns.get_level_values(0).unique()) == ["TMPD 2nd", "PD"]
    assert list(t.index) == [0.11, 0.2, 0.13]
    assert t.loc[0.2].isna().all()  # no run at 0.2 N: a hole, not an error
    assert t.loc[0.13, ("PD", "WE (J)")] == 0.263
    partial = table3([r for r in rows if not (r["config"] == "pd" and r["level"] == 0.24)])
    assert np.isnan(partial.loc[0.24, ("PD", "RE/WE")]) and not np.isnan(partial.loc[0.24, ("TMPD (mode 1)", "RE/WE")])
    with pytest.raises(InputError, match=r"groups names \(config, mode\) \('pd', 2\) with no run"):
        table3(rows, groups={("pd", 2): "PD 2"})


def test_table4_layout():
    rows = []
    for mode, by_gamma in PAPER_TABLE4.items():
        for gamma, ratio in by_gamma.items():
            for level in (0.20, 0.24):
                rows.append({"config": "tmpd", "mode": mode, "gamma": gamma, "level": level,
                             "work_external": 0.2, "remaining_primary": 0.2 * ratio * (1 + (level == 0.20))})
    with pytest.raises(InputError, match=r"level = None but the ledgers hold levels \[0.2, 0.24\]"):
        table4(rows)
    t = table4(rows, level=0.24)
    assert list(t.index) == ["RE/WE"]
    assert list(t.columns) == [("Mode 1", 1.0), ("Mode 1", 2.0), ("Mode 1", 3.0),
                               ("Mode 2", 0.5), ("Mode 2", 1.0), ("Mode 2", 2.0)]
    np.testing.assert_allclose(t.loc["RE/WE"].to_numpy(),
                               [0.0160, 0.0044, 0.0036, 0.0115, 0.0065, 0.0078], rtol=1e-12)
    full = table4(rows, level=0.24, quantities=("WE (J)", "RE (J)", "RE/WE"))
    assert list(full.index) == ["WE (J)", "RE (J)", "RE/WE"]
    with pytest.raises(InputError, match="level = 0.3 N has no run"):
        table4(rows, level=0.3)
    with pytest.raises(InputError, match="quantities"):
        table4(rows, level=0.24, quantities=("RE",))
    mixed = rows + [{**rows[0], "config": "pd"}]
    with pytest.raises(InputError, match="config = None but the ledgers hold"):
        table4(mixed, level=0.24)
    assert table4(mixed, level=0.24, config="tmpd").shape == (1, 6)


def test_ledger_table_columns_mapping_and_validation():
    rows = _paper_ledgers()
    long = ledger_table(rows)
    assert list(long.columns) == ["config", "mode", "level", "work_external", "remaining_primary", "re_we"]
    assert long.iloc[0]["config"] == "pd" and long.iloc[0]["level"] == 0.08
    assert set(QUANTITY_LABELS) == {"work_external", "remaining_primary", "re_we"}
    mapped = ledger_table(pd.DataFrame(rows).rename(columns={"work_external": "WE", "remaining_primary": "RE"}),
                          work="WE", remaining="RE")
    pd.testing.assert_frame_equal(mapped, long)
    one = ledger_table(pd.Series(rows[0]))
    assert len(one) == 1
    with pytest.raises(InputError, match="lacks column.*'remaining_primary'"):
        ledger_table([{"config": "pd", "mode": 1, "level": 0.1, "work_external": 1.0}])
    with pytest.raises(InputError, match=r"'work_external' = 0.0 in row 0 \(config = 'pd', mode = 1, level = 0.08\)"):
        ledger_table([{**rows[0], "work_external": 0.0}])
    with pytest.raises(InputError, match=r"'remaining_primary' = -0.1"):
        ledger_table([{**rows[0], "remaining_primary": -0.1}])
    with pytest.raises(InputError, match=r"'remaining_primary' = nan"):
        ledger_table([{**rows[0], "remaining_primary": float("nan")}])
    with pytest.raises(InputError, match="same keys"):
        ledger_table(rows + [{**rows[0], "level": 0.07 + 0.01}])
    assert len(ledger_table(rows + [{**rows[0], "seed": 1}], keys=("config", "mode", "level", "seed"))) == 16
    with pytest.raises(InputError, match="is empty"):
        ledger_table([])
    with pytest.raises(InputError, match="not numeric"):
        ledger_table([{**rows[0], "work_external": "a lot"}])


@settings(max_examples=30, deadline=None)
@given(
    we=st.lists(st.floats(1e-6, 1e3), min_size=1, max_size=6),
    frac=st.floats(0.0, 1.0),
    scale=st.floats(1e-3, 1e3),
)
def test_re_we_is_scale_free(we, frac, scale):
    """RE/WE is unchanged when both energies are scaled (e.g. J vs mJ)."""
    rows = [{"config": "tmpd", "mode": 1, "level": 0.01 * (i + 1), "work_external": w,
             "remaining_primary": frac * w} for i, w in enumerate(we)]
    scaled = [{**r, "work_external": r["work_external"] * scale, "remaining_primary": r["remaining_primary"] * scale}
              for r in rows]
    a, b = table3(rows), table3(scaled)
    np.testing.assert_allclose(a[("TMPD", "RE/WE")], frac, atol=1e-15)
    np.testing.assert_allclose(b[("TMPD", "RE/WE")], a[("TMPD", "RE/WE")], rtol=1e-12, atol=1e-15)
