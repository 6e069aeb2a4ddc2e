"""``tmpd modes``: natural frequencies per configuration, analytic beside FE beside the paper."""
from __future__ import annotations

from tmpd.sim.errors import InputError
from tmpd.sim.fe import fe_modes
from tmpd.sim.parameters import load_inputs, load_results
from tmpd.sim.structure import build

#: (configuration, particle state) rows of the table, and the paper's keys for modes 1 and 2
CASES = (
    ("baseline", "absent", ()),
    ("pd", "fixed", ()),
    ("absorber", "absent", ("modal.absorber_analytic_f1", "modal.absorber_analytic_f2")),
    ("tmpd", "free", ("modal.tmpd_free_f1", "modal.tmpd_free_f2")),
    ("tmpd", "fixed", ("modal.tmpd_fixed_f1", "modal.tmpd_fixed_f2")),
)
#: the structure's particle state (:mod:`sim.configs`) of each row's label, the paper's words kept in
#: the report's ``particles`` field
STATE_OF_LABEL = {"absent": "absent", "free": "detached", "fixed": "glued"}


def compute(n_modes: int = 4, elements_per_segment: int = 40, inputs=None) -> dict:
    """Every case of :data:`CASES`: analytic and FE frequencies, the paper's value, errors, participation."""

    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1:
        raise InputError(f"--modes = {n_modes!r}; valid: an integer >= 1")
    inputs = inputs or load_inputs()
    results = load_results()
    rows = []
    for config, particles, keys in CASES:
        s = build(inputs, config, STATE_OF_LABEL[particles])
        m = s.beam.modes(n_modes)
        fe, _, _ = fe_modes(s.beam, n_modes, elements_per_segment)
        gamma = m.base_participation()
        phi_tip = m.point_participation(s.primary_tip)
        modes = []
        for r in range(n_modes):
            paper = results[keys[r]].value if r < len(keys) else None
            modes.append({
                "mode": r + 1,
                "analytic_hz": float(m.frequency[r]),
                "fe_hz": float(fe[r]),
                "fe_rel_diff": float(fe[r] / m.frequency[r] - 1.0),
                "paper_hz": paper,
                "paper_key": keys[r] if r < len(keys) else None,
                "rel_error": None if paper is None else float(m.frequency[r] / paper - 1.0),
                "base_participation_kg05": float(gamma[r]),
                "phi_primary_tip": float(phi_tip[r]),
            })
        rows.append({"config": config, "particles": particles, "primary_tip_x_m": s.primary_tip,
                     "enclosure_x_m": s.enclosure_x, "total_mass_kg": s.beam.total_mass, "modes": modes})
    return {
        "n_modes": n_modes,
        "fe_elements_per_segment": elements_per_segment,
        "configurations": rows,
        "paper_fe_hz": [results["modal.absorber_fe_f1"].value, results["modal.absorber_fe_f2"].value],
        "inputs": inputs.as_dict(),
        "input_kinds": {e.key: e.kind for e in inputs.entries()},
    }


def format_table(rep: dict) -> str:
    lines = [f"{'configuration':22s} {'mode':>4s} {'analytic Hz':>12s} {'FE Hz':>10s} {'FE diff':>9s} "
             f"{'paper Hz':>9s} {'error':>8s}"]
    for row in rep["configurations"]:
        label = f"{row['config']} (particles {row['particles']})"
        for m in row["modes"]:
            paper = "" if m["paper_hz"] is None else f"{m['paper_hz']:.2f}"
            err = "" if m["rel_error"] is None else f"{100 * m['rel_error']:+.2f} %"
            lines.append(f"{label if m['mode'] == 1 else '':22s} {m['mode']:4d} {m['analytic_hz']:12.4f} "
                         f"{m['fe_hz']:10.4f} {100 * m['fe_rel_diff']:+8.4f}% {paper:>9s} {err:>8s}")
    f1, f2 = rep["paper_fe_hz"]
    lines.append(f"(the paper's own FE gives {f1:.2f} / {f2:.2f} Hz for the absorber, Fig. 2b; "
                 f"FE here: {rep['fe_elements_per_segment']} Hermite elements per segment)")
    kinds = rep["input_kinds"]
    cal = sorted(k for k, v in kinds.items() if v == "calibrated")
    if cal:
        lines.append("calibrated inputs (data/calibrated.toml): " + ", ".join(cal))
    return "\n".join(lines)
