"""What the accuracy options of pair disph buy, measured on small cases.

    python -m sphdi.options_study {sedov,contact,sod,kh} [--set accuracy|switches] [--out out/options] [--n N]

Each study runs its cases through the drivers of :mod:`sphdi.extremes` (3-D Sedov
blast, equal-mass high-contrast contact) or :mod:`sphdi.validate` (3-D Sod tube, the
sharp 4:1 Kelvin-Helmholtz test in 2-D) once per pair disph option set of the
chosen list of :data:`OPTIONS`, and prints a markdown table of the numbers the docs
quote: the set *accuracy* (conduction, energy exponents; doc/stability.md, "Strong
shocks and contacts: the options measured"; doc/validation.md, "Artificial
conduction") and the set *switches* (the viscosity switches none, balsara, mm97,
cd10 of DISPH; doc/validation.md, "Viscosity switches").  Each run is a few seconds
to ~2 min.
"""
import argparse
import json
import os

SWITCHES = tuple(("disph", f"switch {s}") for s in ("none", "balsara", "mm97", "cd10"))
# (formulation, pair disph keywords) of each study, per option set
OPTIONS = {
    "accuracy": {
        "sedov": (("disph", ""), ("disph", "conduction 1 price"), ("disph", "conduction 1 velocity"),
                  ("disph", "exponent 0.5"), ("disph", "exponent 0.3"), ("disph", "exponent 0.2"),
                  ("disph", "exponent 0.1"), ("disph", "exponent auto 100"),
                  ("disph", "exponent 0.3 conduction 1 price"), ("disph", "exponent auto 100 conduction 1 price"),
                  ("ssph", ""), ("ssph", "conduction 1 price")),
        "contact": (("disph", ""), ("disph", "conduction 1 price"), ("disph", "conduction 1 velocity"),
                    ("ssph", ""), ("ssph", "conduction 1 price")),
        "sod": (("disph", ""), ("disph", "conduction 1 price"), ("ssph", ""), ("ssph", "conduction 1 price")),
        "kh": (("disph", ""), ("disph", "conduction 1 price"), ("ssph", ""), ("ssph", "conduction 1 price")),
    },
    # the Sedov blast also with the other switch's alpha_max: what keeps DISPH running
    "switches": {"sedov": SWITCHES + (("disph", "switch mm97 alpha_max 2"), ("disph", "switch cd10 alpha_max 1")),
                 "contact": SWITCHES, "sod": SWITCHES, "kh": SWITCHES},
}
DEFAULT_N = {"accuracy": {"sedov": 32, "contact": 48, "sod": 48, "kh": 32},
             "switches": {"sedov": 32, "contact": 32, "sod": 32, "kh": 32}}
# the contacts of each set: (density ratio, resolution as a fraction of n), and their end
CONTACTS = {"accuracy": (((10, 1), (100, 2)), 1.0), "switches": (((10, 1),), 0.5)}


def _label(scheme, extra):
    return f"{scheme} {extra}".strip()


def _g(value):
    return "" if value is None else f"{value:.3g}"


def sedov(n, out, option_set):
    """3-D Sedov blast (doc/stability.md's scene at n particles per unit length)."""
    from . import extremes
    rows = []
    for scheme, extra in OPTIONS[option_set]["sedov"]:
        rec = extremes.sedov_case(3, n, scheme, extra, out)
        rows.append([_label(scheme, extra), "no" if rec.outcome == "failed" else "yes",
                     _g(rec.radius_error), _g(rec.l1_rho), _g(rec.internal_rho_max), _g(rec.energy_error),
                     str(rec.steps), f"{rec.wall:.0f}", rec.why[:90] if rec.outcome == "failed" else ""])
    head = ["option", "survives", "R/R_exact - 1", "L1(rho)", "max rho/rho2", "dE/E", "steps", "wall [s]", "failure"]
    return head, rows


def contact(n, out, option_set):
    """The equal-mass square at the density ratios of the set (accuracy: 10 with n
    outside and 100 with n/2, to t = 1; switches: 10 with n, to t = 0.5)."""
    from . import extremes
    rows = []
    ratios, t_end = CONTACTS[option_set]
    for ratio, fraction in ratios:
        for scheme, extra in OPTIONS[option_set]["contact"]:
            rec = extremes.contact_case(n // fraction, ratio, "spacing", scheme, out, t_end=t_end, pair_extra=extra)
            rows.append([f"{ratio}:1", _label(scheme, extra), _g(rec.blip0), _g(rec.blip_end),
                         _g(rec.corner_retention), _g(rec.v_rms), f"{rec.wall:.0f}"])
    head = ["ratio", "option", "blip t=0", f"blip t={t_end:g}", "corner retention", "v_rms/c_out", "wall [s]"]
    return head, rows


def _validation_rows(study, option_set, out, run, row):
    """One row per option of ``study`` in ``option_set``: ``run(scheme, {"extra_pair":
    keywords}, out_dir)`` gives the record of :mod:`sphdi.validate`, ``row(record)`` its cells."""
    rows = []
    for scheme, extra in OPTIONS[option_set][study]:
        label = _label(scheme, extra)
        rec = run(scheme, {"extra_pair": extra}, os.path.join(out, label.replace(" ", "_")))
        rows.append([label] + row(rec))
    return rows


def sod(n, out, option_set):
    """The 3-D Sod tube (gamma 1.4, glass, t = 0.2) at n_left = n."""
    from . import validate

    def run(scheme, options, where):
        return validate.sod((n,), schemes=(scheme,), out=where, options=options, log=lambda *a: None,
                            keep_snapshots=False)[0]

    def row(rec):
        return [_g(rec.l1_rho), _g(rec.l1_p), _g(rec.l1_vx), _g(rec.blip), _g(rec.energy_error),
                f"{rec.wall or 0:.0f}"]

    head = ["option", "L1(rho)", "L1(P)", "L1(vx)", "contact blip", "energy error", "wall [s]"]
    return head, _validation_rows("sod", option_set, out, run, row)


def kh(n, out, option_set):
    """The sharp 4:1 Kelvin-Helmholtz test in 2-D (glass), to 2 tau_KH."""
    from . import validate

    def run(scheme, options, where):
        return validate.kh({"2d": (n,)}, schemes=(scheme,), out=where, t_end_tau=2.0, every_tau=0.1,
                           options=options, log=lambda *a: None)[0]

    def row(rec):
        rate = rec.growth_rate_measured
        return [_g(rec.M0), _g(rec.growth_1tau), _g(rec.growth_2tau),
                _g(rate / rec.growth_rate_linear if rate else None), _g(rec.energy_error), f"{rec.wall or 0:.0f}"]

    head = ["option", "M(0)", "M(1 tau)/M(0)", "M(2 tau)/M(0)", "max growth rate / linear", "energy error",
            "wall [s]"]
    return head, _validation_rows("kh", option_set, out, run, row)


STUDIES = {"sedov": sedov, "contact": contact, "sod": sod, "kh": kh}


def markdown(head, rows):
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sphdi.options_study", description=__doc__.split("\n\n")[0])
    parser.add_argument("study", choices=sorted(STUDIES))
    parser.add_argument("--set", default="accuracy", choices=sorted(OPTIONS), dest="option_set",
                        help="the list of options compared (default accuracy)")
    parser.add_argument("--out", default="out/options")
    parser.add_argument("--n", type=int, default=None, help="resolution (default: %s)" % DEFAULT_N)
    args = parser.parse_args(argv)
    n = args.n or DEFAULT_N[args.option_set][args.study]
    out = os.path.join(args.out, f"{args.option_set}_{args.study}_n{n}")
    head, rows = STUDIES[args.study](n, out, args.option_set)
    text = markdown(head, rows)
    print(text)
    with open(os.path.join(out, "table.json"), "w") as fh:
        json.dump(dict(head=head, rows=rows), fh)


if __name__ == "__main__":
    main()
