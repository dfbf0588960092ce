"""What the accuracy options of pair disph buy, measured on small cases.

    python -m sphdi.options_study {sedov,noh,contact,sod,kh,mcnally,square} [--set accuracy|switches|paths]
                                  [--out out/options] [--n N] [--only LABEL ...]

Each study runs its cases through the drivers of :mod:`sphdi.extremes` (3-D Sedov
blast, 2-D Noh implosion, equal-mass high-contrast contact) or :mod:`sphdi.validate`
(3-D Sod tube, the sharp 4:1 Kelvin-Helmholtz test in 2-D, the Kelvin-Helmholtz test
of McNally, Lyra & Passy 2012 in 2-D, the 2-D hydrostatic square) once per pair
disph option set of the chosen list of :data:`OPTIONS`, and prints a markdown table
of the numbers the docs quote: the set *accuracy* (conduction, energy exponents;
doc/stability.md, "Strong shocks and contacts: the options measured";
doc/validation.md, "Artificial conduction") and the set *switches* (the viscosity
switches none, balsara, mm97, cd10, their sub-keywords and conduction;
doc/validation.md, "Viscosity switches" and "McNally et al. (2012) with every
viscosity option"), and the set *paths* (the strong-shock paths of DISPH against
SSPH in the 3-D Sedov blast, also with fix disph/kdk; every switch and conduction
option at the equal-mass contacts of 10:1 and 100:1; the sharp 4:1 KH with its
particle-scale break-up; doc/stability.md, "The shock radius, measured without the
kernel's bias" and "Equal-mass contacts", doc/validation.md, "Sharp 4:1
Kelvin-Helmholtz with every option").  A case is (formulation, pair disph
keywords) or (formulation, keywords, run.Options fields such as kernel and nngb,
or integrator for fix disph/kdk).  Each run is a few seconds to ~3 min, except
McNally at n = 256 (~100k particles, ~7 min per option on a free core).
"""
import argparse
import json
import os
import sys

SWITCHES = tuple(("disph", f"switch {s}") for s in ("none", "balsara", "mm97", "cd10"))
# the Wendland C4 kernel with 100 neighbors instead of validate's wendland2/60 (McNally)
W4 = {"kernel": "wendland4", "nngb": 100}
# the time-dependent switches with conduction, and cd10 from alpha_i = 0
QUIET = (("disph", "switch mm97 conduction 1 price"), ("disph", "switch cd10 conduction 1 price"),
         ("disph", "switch cd10 start 0"))
# fix disph/kdk with individual time steps and the wake-up limiter
KDK = {"integrator": "bins 8 limiter 2"}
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
        "mcnally": (("disph", ""), ("disph", "conduction 1 price"), ("ssph", ""), ("ssph", "conduction 1 price")),
    },
    # the Sedov blast also with the other switch's alpha_max: what keeps DISPH running
    # the quiet flows and the McNally layer: the time-dependent switches against the
    # Balsara switch, also with conduction (the McNally runs keep its wendland2/60)
    "switches": {"sedov": SWITCHES + (("disph", "switch mm97 alpha_max 2"), ("disph", "switch cd10 alpha_max 1")),
                 "contact": SWITCHES, "sod": SWITCHES + QUIET, "kh": SWITCHES, "noh": SWITCHES + QUIET,
                 "square": SWITCHES + QUIET,
                 "mcnally": (("disph", "switch balsara"), ("disph", "switch mm97"), ("disph", "switch cd10"),
                             ("disph", "switch cd10 conduction 1 price"), ("ssph", "switch cd10"),
                             ("disph", "switch mm97 alpha_min 0 balsara yes"), ("disph", "switch cd10 start 0"),
                             ("disph", "switch cd10 start 0 conduction 1 price"), ("ssph", "switch cd10 start 0"),
                             ("disph", "switch mm97 alpha_min 0 start 0 balsara yes"),
                             ("disph", "switch cd10 start 0", W4), ("ssph", "switch cd10 start 0", W4))},
    # the strong-shock paths of DISPH against SSPH (Sedov at n = 16 .. 48), and every
    # viscosity and conduction option at the equal-mass contacts of both ratios
    "paths": {"sedov": (("ssph", ""), ("ssph", "conduction 1 price"), ("disph", "exponent auto 100"),
                        ("disph", "exponent auto 100 conduction 1 price"), ("disph", "", KDK),
                        ("disph", "conduction 1 price", KDK), ("disph", "exponent auto 100", KDK)),
              "contact": tuple((scheme, extra) for scheme in ("disph", "ssph") for extra in (
                  "switch none", "switch balsara", "switch mm97", "switch cd10", "conduction 1 price",
                  "conduction 1 velocity", "switch balsara conduction 1 price", "switch mm97 conduction 1 price",
                  "switch cd10 conduction 1 price", "switch cd10 conduction 1 velocity")),
              "kh": SWITCHES + (("disph", "switch cd10 start 0"), ("disph", "conduction 1 price"),
                                ("disph", "switch cd10 start 0 conduction 1 price"),
                                ("disph", "switch cd10 start 0", W4), ("ssph", "switch balsara"),
                                ("ssph", "switch cd10 start 0"))},
}
DEFAULT_N = {"accuracy": {"sedov": 32, "contact": 48, "sod": 48, "kh": 32, "mcnally": 64},
             "switches": {"sedov": 32, "contact": 32, "sod": 32, "kh": 32, "noh": 48, "square": 32, "mcnally": 64},
             "paths": {"sedov": 32, "contact": 48, "kh": 32}}
# the contacts of each set: (density ratio, resolution as a fraction of n), and their end
CONTACTS = {"accuracy": (((10, 1), (100, 2)), 1.0), "switches": (((10, 1),), 0.5), "paths": (((10, 1), (100, 2)), 1.0)}


def _label(scheme, extra, overrides=None):
    """The table's name of a case; ``overrides`` of run.Options shown as
    kernel/nngb and, for fix disph/kdk, as kdk(its keywords)."""
    overrides = overrides or {}
    kernel = f" {overrides['kernel']}/{overrides['nngb']}" if "kernel" in overrides else ""
    kdk = f" kdk({overrides['integrator']})" if "integrator" in overrides else ""
    return f"{scheme}{kernel} {extra}{kdk}".replace("  ", " ").strip()


def _g(value):
    return "" if value is None else f"{value:.3g}"


def sedov(n, out, option_set, cases):
    """3-D Sedov blast (doc/stability.md's scene at n particles per unit length).
    The radius is the peak of the binned kernel density, against the exact R and
    against R_smooth, the peak of the exact profile smoothed with the same kernel
    at the particles' h (:func:`sphdi.analysis.smoothed_radial`)."""
    from . import extremes, run

    def case(scheme, extra, overrides=None):
        options = run.Options(**overrides) if overrides else None
        return extremes.sedov_case(3, n, scheme, extra, out, options=options)

    rows = _extremes_rows(cases, case, ("radius_error", "radius_error_smoothed", "estimator_bias",
                                        "radius_error_mass", "l1_rho",
                                        "l1_rho_smoothed", "internal_rho_max", "energy_error"))
    head = ["option", "survives", "R/R_exact - 1", "R/R_smooth - 1", "R_smooth/R_exact - 1", "R_mass/R_exact - 1",
            "L1(rho)",
            "L1(rho) vs smoothed", "max rho/rho2", "dE/E", "steps", "wall [s]", "failure"]
    return head, rows


def _extremes_rows(cases, run, keys):
    """One row per (scheme, keywords[, run.Options fields]) of ``cases``:
    ``run(scheme, keywords[, fields])`` gives the record of :mod:`sphdi.extremes`;
    the row has its fields ``keys``."""
    rows = []
    for scheme, extra, *overrides in cases:
        rec = run(scheme, extra, *overrides) if overrides else run(scheme, extra)
        failed = rec.outcome == "failed"
        rows.append([_label(scheme, extra, *overrides), "no" if failed else "yes"]
                    + [_g(getattr(rec, k)) for k in keys]
                    + [str(rec.steps), f"{rec.wall:.0f}", rec.why[:90] if failed else ""])
        print("| " + " | ".join(rows[-1]) + " |", file=sys.stderr, flush=True)    # progress
    return rows


def contact(n, out, option_set, cases):
    """The equal-mass square at the density ratios of the set (accuracy: 10 with n
    outside and 100 with n/2, to t = 1; switches: 10 with n, to t = 0.5)."""
    from . import extremes
    rows = []
    ratios, t_end = CONTACTS[option_set]
    for ratio, fraction in ratios:
        for scheme, extra in cases:
            rec = extremes.contact_case(n // fraction, ratio, "spacing", scheme, out, t_end=t_end, pair_extra=extra)
            rows.append([f"{ratio}:1", _label(scheme, extra), _g(rec.blip0), _g(rec.blip_end),
                         _g(rec.corner_retention), _g(rec.v_rms), f"{rec.wall:.0f}"])
    head = ["ratio", "option", "blip t=0", f"blip t={t_end:g}", "corner retention", "v_rms/c_out", "wall [s]"]
    return head, rows


def _validation_rows(cases, out, run, row):
    """One row per (scheme, keywords[, run.Options fields]) of ``cases``: ``run(scheme,
    {"extra_pair": keywords, ...}, out_dir)`` gives the record of :mod:`sphdi.validate`,
    ``row(record)`` its cells."""
    rows = []
    for scheme, extra, *overrides in cases:
        label = _label(scheme, extra, *overrides)
        options = dict(extra_pair=extra, **(overrides[0] if overrides else {}))
        rec = run(scheme, options, os.path.join(out, label.replace(" ", "_").replace("/", "_")))
        rows.append([label] + row(rec))
        print("| " + " | ".join(rows[-1]) + " |", file=sys.stderr, flush=True)    # progress
    return rows


def sod(n, out, option_set, cases):
    """The 3-D Sod tube (gamma 1.4, glass, t = 0.2) at n_left = n."""
    from . import validate

    def run(scheme, options, where):
        return validate.sod((n,), schemes=(scheme,), out=where, options=options, log=lambda *a: None,
                            keep_snapshots=False)[0]

    def row(rec):
        return [_g(rec.l1_rho), _g(rec.l1_p), _g(rec.l1_vx), _g(rec.blip), _g(rec.energy_error),
                f"{rec.wall or 0:.0f}"]

    head = ["option", "L1(rho)", "L1(P)", "L1(vx)", "contact blip", "energy error", "wall [s]"]
    return head, _validation_rows(cases, out, run, row)


def kh(n, out, option_set, cases):
    """The sharp 4:1 Kelvin-Helmholtz test in 2-D (glass), to 2 tau_KH: the mode's
    growth and the particle-scale break-up of the interfaces (particles detached
    per interface row, :func:`sphdi.analysis.detached_fraction`)."""
    from . import analysis, validate

    def run(scheme, options, where):
        return validate.kh({"2d": (n,)}, schemes=(scheme,), out=where, t_end_tau=2.0, every_tau=0.1,
                           options=options, log=lambda *a: None)[0]

    def row(rec):
        if rec.failed:
            return ["failed: " + rec.failed[:80]] + [""] * 8
        rate = rec.growth_rate_measured
        detached = [_g(analysis.detached_fraction(rec.maps[k], rec.scene)) for k in (0, 1, 2)]
        return [_g(rec.M0), _g(rec.growth_1tau), _g(rec.growth_2tau),
                _g(rate / rec.growth_rate_linear if rate else None)] + detached + [_g(rec.energy_error),
                                                                                  f"{rec.wall or 0:.0f}"]

    head = ["option", "M(0)", "M(1 tau)/M(0)", "M(2 tau)/M(0)", "max growth rate / linear", "detached t=0",
            "detached 1 tau", "detached 2 tau", "energy error", "wall [s]"]
    return head, _validation_rows(cases, out, run, row)


def mcnally(n, out, option_set, cases):
    """The Kelvin-Helmholtz test of McNally, Lyra & Passy (2012) in 2-D at n
    (validate's scene, options wendland2/60 and deviation from their reference)."""
    from . import validate

    def run(scheme, options, where):
        return validate.mcnally((n,), schemes=(scheme,), out=where, options=options, log=lambda *a: None)[0]

    def row(rec):
        if rec.failed:
            return ["failed: " + rec.failed[:80], "", "", "", ""]
        return [f"{100 * rec.deviation:.0f}%", f"{100 * rec.deviation_t1:.0f}%", f"{rec.M_1_5:.4f}",
                _g(rec.energy_error), f"{rec.wall or 0:.0f}"]

    head = ["option", "max dev. 0.5<=t<=1.5", "dev. at t=1", "M(1.5) (ref 0.148)", "energy error", "wall [s]"]
    return head, _validation_rows(cases, out, run, row)


def noh(n, out, option_set, cases):
    """The 2-D Noh implosion (cold gas falling in at v0 = 1) at n, to t = 0.6."""
    from . import extremes
    rows = _extremes_rows(cases, lambda scheme, extra: extremes.noh_case(2, n, scheme, extra, out),
                          ("post_rho_error", "centre_u_error", "pre_rho_error", "energy_error"))
    head = ["option", "survives", "post-shock rho/rho_post - 1", "centre u err", "pre-shock rho err", "dE/E",
            "steps", "wall [s]", "failure"]
    return head, rows


def square(n, out, option_set, cases):
    """The 2-D hydrostatic square (rho 4 | 1, P = 2.5, glass) at n, to t = 2."""
    from . import validate
    times = (1.0, 2.0)

    def run(scheme, options, where):
        return validate.square({"2d": (n,)}, schemes=(scheme,), out=where, times=times, options=options,
                               log=lambda *a: None)[0]

    def row(rec):
        if rec.failed:
            return ["failed: " + rec.failed[:80], "", "", "", "", ""]
        end = rec.at(times[-1])
        return [_g(end.inside_fraction), _g(end.corner_retention), _g(end.v_rms), _g(end.p_l1),
                _g(rec.energy_error), f"{rec.wall or 0:.0f}"]

    head = ["option", "inside t=2", "corner retention t=2", "v_rms t=2", "L1(P-2.5) t=2", "energy error", "wall [s]"]
    return head, _validation_rows(cases, out, run, row)


STUDIES = {"sedov": sedov, "noh": noh, "contact": contact, "sod": sod, "kh": kh, "mcnally": mcnally,
           "square": square}


def select(cases, labels=None):
    """The (scheme, keywords) of ``cases`` whose label is one of ``labels`` (all
    without labels); an unknown label is an error that lists the known ones."""
    if not labels:
        return cases
    known = {_label(*c): c for c in cases}
    missing = [label for label in labels if label not in known]
    if missing:
        raise SystemExit(f"unknown option(s) {missing}; the set has {sorted(known)}")
    return tuple(known[label] for label in labels)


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
    parser.add_argument("--only", nargs="+", metavar="LABEL",
                        help="run only these options of the set (labels as in the table, e.g. 'disph switch mm97')")
    args = parser.parse_args(argv)
    n = args.n or DEFAULT_N[args.option_set][args.study]
    out = os.path.join(args.out, f"{args.option_set}_{args.study}_n{n}")
    cases = select(OPTIONS[args.option_set][args.study], args.only)
    head, rows = STUDIES[args.study](n, out, args.option_set, cases)
    text = markdown(head, rows)
    print(text)
    with open(os.path.join(out, "table.json"), "w") as fh:
        json.dump(dict(head=head, rows=rows), fh)


if __name__ == "__main__":
    main()
