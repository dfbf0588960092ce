"""The markdown tables of the two campaigns, rendered from their records
(:mod:`sphdi.records`): the stability envelope (doc/stability.md) and the standard
tests (doc/validation.md, doc/glass.md)."""
import numpy as np

from . import analysis
from .records import SCHEMES

# ---------------------------------------------------------------------------
# The stability envelope (sphdi.extremes)
# ---------------------------------------------------------------------------


def fmt(value):
    """A measured number of the envelope's table: 3 significant digits, '-' for none."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    a = abs(value)
    if a != 0 and (a < 1e-2 or a >= 1e4):
        return f"{value:.2e}"
    return f"{value:.3g}"


def _outcome_cell(rec):
    if rec.outcome == "failed":
        cell = f"**failed**: {rec.why}"
    elif rec.outcome == "stable":
        cell = f"stable, inaccurate: {rec.why}"
    else:
        cell = "**accurate**" + (f" ({rec.why})" if rec.why else "")
    for w in rec.warnings[:2]:
        cell += f"; WARNING: {w}"
    return cell


def envelope_summary(records):
    """One row per test and parameter, one column per scheme: the outcome."""
    schemes = list(dict.fromkeys(r.scheme for r in records))
    rows, cells = [], {}
    for r in records:
        key = (r.test, r.param)
        if key not in cells:
            rows.append(key)
            cells[key] = {}
        word = {"accurate": "accurate", "stable": "stable, inaccurate", "failed": "**failed**"}[r.outcome]
        cells[key][r.scheme] = word
    out = ["| test | parameter | " + " | ".join(schemes) + " |", "|---|---|" + "---|" * len(schemes)]
    for key in rows:
        out.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells[key].get(s, "") for s in schemes) + " |")
    return "\n".join(out)


def envelope_table(records):
    """One row per case: what was run, how it ended, what it measured (the names of
    :meth:`sphdi.records.Envelope.numbers`)."""
    rows = ["| test | scheme | parameter | N | outcome | measured | steps | wall (s) |",
            "|---|---|---|---:|---|---|---:|---:|"]
    for r in records:
        numbers = "; ".join(f"{k} {fmt(v)}" for k, v in r.numbers().items())
        rows.append(f"| {r.test} | {r.scheme} | {r.param} | {r.N} | {_outcome_cell(r)} | "
                    f"{numbers} | {r.steps} | {r.wall:.1f} |".replace(" | 0.0 |", " | - |"))
    return "\n".join(rows)


# ---------------------------------------------------------------------------
# The standard tests (sphdi.validate)
# ---------------------------------------------------------------------------


def sod_starts_table(records):
    """Markdown table of :func:`sphdi.validate.sod_starts`: the dense star state's density
    (median over the middle half of its plateau), the pressure step across the
    contact (median P of the right star state minus that of the left one, over
    P*) and the contact blip."""
    rows = ["| n_left | start | scheme | N | star density (exact) | star density error | P step at the contact | "
            "contact blip | L1(rho) | wall [s] |",
            "| ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in sorted(records, key=lambda r: r.n):
        rows.append(_row(r, [r.n, r.start, r.scheme, r.N], 6, lambda r: [
            f"{r.star_density:.3f} ({r.rho_star:.3f})", f"{r.star_density / r.rho_star - 1:+.1%}",
            f"{r.contact_step:+.1%}", f"{r.blip:.3f}", f"{r.l1_rho:.4f}", f"{r.wall:.1f}"]))
    rows += ["", "Wall times: one MPI rank on a 2-core machine shared with other jobs (indicative only)."]
    return "\n".join(rows)


def convergence_orders(records, keys=("l1_rho", "l1_p", "l1_vx")):
    """Observed order (least squares, :func:`sphdi.analysis.observed_order`) per
    scheme and variant for each L1 key: {(variant, scheme): {key: order}}."""
    out = {}
    groups = {}
    for r in records:
        if r.test == "sod" and r.measured:
            groups.setdefault((r.variant, r.scheme), []).append(r)
    for k, rs in groups.items():
        rs = sorted(rs, key=lambda r: r.n)
        if len(rs) < 2:
            continue
        out[k] = {key: analysis.observed_order([r.n for r in rs], [getattr(r, key) for r in rs]) for key in keys}
        out[k]["ns"] = [r.n for r in rs]
    return out


def _f(value, form="{:.4f}"):
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return form.format(value)


def _row(r, lead, blanks, cells):
    """The table row of the run ``r``: the ``lead`` cells, then what it measured
    (``cells(r)``); for a run that is not applicable or failed, the reason and
    ``blanks`` empty cells instead."""
    text = r.not_applicable or r.failed
    rest = cells(r) if text is None else [text] + [""] * blanks
    return "| " + " | ".join(str(c) for c in list(lead) + rest) + " |"


def _run_cells(r):
    """The cells of RUN_COLUMNS."""
    return [r.steps, _f(r.wall, "{:.1f}"), _f(r.energy_error, "{:.1e}")]


def _head(text_columns, number_columns):
    """The header and alignment rows of a markdown table: text columns left,
    number columns right."""
    return ["| " + " | ".join(text_columns + number_columns) + " |",
            "| " + " | ".join(["---"] * len(text_columns) + ["---:"] * len(number_columns)) + " |"]


RUN_COLUMNS = ["steps", "wall [s]", "energy error"]


def sod_table(records):
    rows = _head(["scheme"], ["n_left", "N", "L1(rho)", "L1(P)", "L1(vx)", "contact blip", "P plateau (exact)"]
                 + RUN_COLUMNS)
    for r in sorted((r for r in records if r.test == "sod"),
                    key=lambda r: (r.variant, r.n, SCHEMES.index(r.scheme))):
        rows.append(_row(r, [r.scheme, r.n, r.N], 7, lambda r: [
            _f(r.l1_rho), _f(r.l1_p), _f(r.l1_vx), _f(r.blip, "{:.3f}"),
            f"{_f(r.rarefaction_plateau, '{:.3f}')} ({_f(r.p_star, '{:.3f}')})"] + _run_cells(r)))
    orders = convergence_orders(records)
    if orders:
        rows += ["", "Observed convergence order (least-squares slope of log L1 against log n_left):", ""]
        rows += _head(["scheme", "n_left"], ["order L1(rho)", "order L1(P)", "order L1(vx)"])
        for (_, scheme), o in sorted(orders.items(), key=lambda kv: SCHEMES.index(kv[0][1])):
            rows.append(f"| {scheme} | {', '.join(map(str, o['ns']))} | {o['l1_rho']:.2f} | {o['l1_p']:.2f} | "
                        f"{o['l1_vx']:.2f} |")
    return "\n".join(rows)


def kh_table(records):
    rows = _head(["setup", "scheme"], ["n", "N", "M(0)", "M(1 tau)/M(0)", "M(2 tau)/M(0)", "M(3 tau)/M(0)",
                                       "growth rate / linear"] + RUN_COLUMNS)
    for r in (r for r in records if r.test == "kh"):
        rows.append(_row(r, [r.variant, r.scheme, r.n, r.N], 7, lambda r: [
            _f(r.M0), _f(r.growth_1tau, "{:.2f}"), _f(r.growth_2tau, "{:.2f}"), _f(r.growth_3tau, "{:.2f}"),
            _f(r.growth_rate_measured / r.growth_rate_linear, "{:.2f}")] + _run_cells(r)))
    return "\n".join(rows)


def mcnally_table(records):
    rows = _head(["scheme"], ["n", "N", "max dev. 0.5<=t<=1.5", "dev. at t=1", "M(1.5) (ref 0.148)"] + RUN_COLUMNS)
    for r in (r for r in records if r.test == "mcnally"):
        rows.append(_row(r, [r.scheme, r.n, r.N], 5, lambda r: [
            _f(100 * r.deviation, "{:.0f}%"), _f(100 * r.deviation_t1, "{:.0f}%"), _f(r.M_1_5, "{:.4f}")]
            + _run_cells(r)))
    return "\n".join(rows)


def square_table(records):
    recs = [r for r in records if r.test == "square"]
    times = next((r.times for r in recs if r.times is not None), [1.0, 2.0, 4.0])
    head = "| " + " | ".join(["setup", "scheme", "n", "N"] + [
        f"t={t:g}: inside / corners / intruders / v_rms / L1(P-2.5)" for t in times] + RUN_COLUMNS) + " |"
    rows = [head, "| --- | --- | ---: | ---: | " + " | ".join("---" for _ in times) + " | ---: | ---: | ---: |"]
    for r in recs:
        rows.append(_row(r, [r.variant, r.scheme, r.n, r.N], len(times) + 2, lambda r: [
            f"{s.inside_fraction:.3f} / {s.corner_retention:.2f} / {s.outer_intruders} / {s.v_rms:.4f} / "
            f"{s.p_l1:.4f}" for s in map(r.at, times)] + _run_cells(r)))
    return "\n".join(rows)


def _options_note(records, test):
    """One line per distinct (scheme, variant) parameter set of a test."""
    seen = {}
    for r in records:
        if r.test == test and r.options is not None:
            seen.setdefault((r.scheme, r.options), []).append(r.variant)
    lines = [f"- {scheme} ({', '.join(sorted(set(v)))}): {opts}" for (scheme, opts), v in seen.items()]
    lattices = sorted({str(r.lattice) for r in records if r.test == test})
    return "\n".join(["Parameters:"] + lines + [f"- initial particles: {', '.join(lattices)}"])


def markdown_tables(records):
    """All tables of the records, as markdown sections."""
    parts = []
    sections = (("sod", "Sod shock tube (gamma = 1.4, t = 0.2, 3-D periodic tube, two interfaces)", sod_table),
                ("kh", "Kelvin-Helmholtz, sharp 4:1 setup (rho 4 | 1, P = 2.5, gamma = 5/3, shear +-0.5)", kh_table),
                ("mcnally", "Kelvin-Helmholtz, McNally, Lyra & Passy (2012) (gamma = 5/3, 2-D)", mcnally_table),
                ("square", "Hydrostatic square (rho 4 | 1, P = 2.5, gamma = 5/3)", square_table))
    for test, title, table in sections:
        if any(r.test == test for r in records):
            parts += [f"## {title}", "", table(records), "", _options_note(records, test), ""]
    return "\n".join(parts)


def claims_table(claims):
    """The table of the evaluated claims of :func:`sphdi.validate.claims`: (claim, n, holds, numbers)."""
    rows = ["| claim | n | holds | numbers |", "| --- | ---: | --- | --- |"]
    for claim, n, holds, text in claims:
        rows.append(f"| {claim} | {n} | {'yes' if holds else 'NO'} | {text} |")
    return "\n".join(rows)
