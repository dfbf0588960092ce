"""The viscosity switches of pair disph measured on the small cases where they matter:
the 3-D Sod tube (L1 of the density, the contact blip), the 3-D Sedov blast with
plain DISPH (k = 1; also with mm97 and cd10 given each other's alpha_max), the
equal-mass 10:1 contact square and the sharp 4:1 Kelvin-Helmholtz layer of
doc/validation.md (2-D, n = 32), each with switch none, balsara, mm97 and cd10
(their defaults). Every run is small (< 2-3 min on one core).

    .venv/bin/python bench/viscosity_switches.py [--only sod sedov contact kh] [--out DIR]

prints a Markdown table (doc/validation.md, section "Viscosity switches" has it).
"""
import argparse
import json
import os

from sphdi import extremes, validate

SWITCHES = ("none", "balsara", "mm97", "cd10")
CASES = ("sod", "sedov", "contact", "kh")
# the Sedov blast also with the other switch's alpha_max: what keeps DISPH running
SEDOV_VARIANTS = ("mm97 alpha_max 2", "cd10 alpha_max 1")


def sod(switch, out):
    rec = validate.sod(ns=(32,), schemes=("disph",), out=os.path.join(out, f"sod_{switch}"),
                       options={"switch": switch}, keep_snapshots=False)[0]
    if "l1_rho" not in rec:
        return {"outcome": "failed"}
    return {"L1(rho)": rec["l1_rho"], "L1(P)": rec["l1_p"], "blip": rec["blip"], "steps": rec.get("steps")}


def sedov(switch, out):
    rec = extremes.sedov_case(3, 32, "disph", f"switch {switch}", out)
    return {"outcome": rec["outcome"], **{k: rec["numbers"].get(k) for k in ("R_sim/R-1", "L1(rho)", "dE/E")},
            "why": rec["why"][:120]}


def contact(switch, out):
    rec = extremes.contact_case(32, 10, "spacing", "disph", out, t_end=0.5, pair_extra=f"switch {switch}")
    return {"outcome": rec["outcome"],
            **{k: rec["numbers"].get(k) for k in ("blip t=0", "blip t=0.5", "corner retention", "v_rms/c_out")}}


def kh(switch, out):
    opts = dict(validate.KH_OPTIONS_2D, switch=switch)
    rec = validate.kh(variants={"2d": (32,)}, schemes=("disph",), out=os.path.join(out, f"kh_{switch}"),
                      t_end_tau=2.0, options=opts)[0]
    return {"M(1 tau)/M0": rec.get("growth_1tau"), "M(2 tau)/M0": rec.get("growth_2tau")}


def table(results):
    lines = []
    for case in CASES:
        rows = [(s, r) for s, r in results.get(case, {}).items()]
        if not rows:
            continue
        keys = [k for k in rows[0][1] if k not in ("steps", "why")]
        lines += [f"**{case}**", "", "| switch | " + " | ".join(keys) + " |",
                  "| --- |" + " --- |" * len(keys)]
        for s, r in rows:
            cells = [f"{r.get(k):.3g}" if isinstance(r.get(k), float) else str(r.get(k)) for k in keys]
            lines.append(f"| {s} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="*", choices=CASES, default=list(CASES))
    parser.add_argument("--switches", nargs="*", choices=SWITCHES, default=list(SWITCHES))
    parser.add_argument("--out", default="out/viscosity_switches")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "results.json")
    results = json.load(open(path)) if os.path.exists(path) else {}
    for case in args.only:
        for switch in args.switches + (list(SEDOV_VARIANTS) if case == "sedov" else []):
            try:
                r = globals()[case](switch, args.out)
            except Exception as exc:    # a run that stops is a result
                r = {"outcome": f"failed: {' '.join(str(exc).split())[:200]}"}
            results.setdefault(case, {})[switch] = r
            print(case, switch, r, flush=True)
            with open(path, "w") as fh:
                json.dump(results, fh, indent=1)
    print(table(results))


if __name__ == "__main__":
    main()
