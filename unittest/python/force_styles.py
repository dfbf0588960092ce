"""The SPH-DI styles in the YAML test format of LAMMPS' unittest/force-styles.

Each ``unittest/force-styles/tests/*.yaml`` file holds what LAMMPS' own
``test_pair_style`` harness reads: prerequisites, pre/post commands, the input
template, pair_style and pair_coeff, and the reference energies, virial stress and
per-atom forces after ``run 0`` (init_*) and after 4 steps of ``fix nve`` (run_*).
This module runs the same stages as that harness, in-process through the Python
module with the plugin loaded, so that the files could join LAMMPS' tests
unchanged:

* init and run with ``newton on`` and with ``newton off`` against the references;
* the state written by ``write_restart`` after the init, read back (``clear``,
  ``read_restart``, the post commands again), against the init references, and
  once more with ``pair_modify nofdotr``;
* the ``write_data`` file read back through the input template, against them;
* the pair energy against the sum of ``compute pe/atom pair``.

Errors are measured as the harness does: |a - b| / min(|a|, |b|), or |a - b| where
either is zero, against the file's ``epsilon`` (5 epsilon for the run forces).

Regenerate a file's references (after a deliberate change of the physics, never to
make a failing test pass):

    .venv/bin/python unittest/python/force_styles.py --generate unittest/force-styles/tests/NAME.yaml
"""
import argparse
import datetime
import os
import tempfile

import numpy as np
import yaml

import sphdi

TESTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "force-styles", "tests")
QUIET = ["-log", "none", "-echo", "none", "-nocite", "-screen", "none"]


def yaml_files():
    return sorted(f for f in os.listdir(TESTS) if f.endswith(".yaml"))


def load(name):
    with open(os.path.join(TESTS, name)) as f:
        cfg = yaml.safe_load(f)
    cfg["basename"] = os.path.splitext(name)[0]
    return cfg


def _lines(block):
    return [line for line in (block or "").splitlines() if line.strip()]


def _per_atom(block):
    rows = [line.split() for line in _lines(block)]
    return {int(r[0]): np.array([float(v) for v in r[1:4]]) for r in rows}


def _stress(block):
    return np.array([float(v) for v in block.split()])


class Stages:
    """One LAMMPS instance going through the harness' stages for a config."""

    def __init__(self, cfg, workdir):
        self.cfg = cfg
        self.base = os.path.join(workdir, cfg["basename"])
        self.style = cfg["pair_style"].split()[0]
        self.lmp = sphdi.lammps(cmdargs=QUIET)

    def command(self, line):
        self.lmp.command(line)

    def _template(self):
        self.lmp.file(os.path.join(TESTS, self.cfg["input_file"]))

    def _measure_setup(self):
        # the virial of the pair alone (compute pressure NULL pair is virial/(3V) terms)
        self.command("compute sphdi_pv all pressure NULL pair")
        self.command(f"compute sphdi_evdwl all pair {self.style} evdwl")
        self.command(f"compute sphdi_ecoul all pair {self.style} ecoul")
        self.command("thermo_style custom step vol c_sphdi_pv[*] c_sphdi_evdwl c_sphdi_ecoul")
        self.command("thermo_modify norm no")    # after thermo_style, which resets it

    def init(self, newton):
        cfg = self.cfg
        self.command(f"variable newton_pair index {'on' if newton else 'off'}")
        self.command(f"variable input_dir index {TESTS}")
        for line in _lines(cfg.get("pre_commands")):
            self.command(line)
        self._template()
        self.command(f"pair_style {cfg['pair_style']}")
        for line in _lines(cfg.get("pair_coeff")):
            self.command(f"pair_coeff {line}")
        self.command("pair_modify table 0")
        self.command("pair_modify table/disp 0")
        for line in _lines(cfg.get("post_commands")):
            self.command(line)
        self._measure_setup()
        self.command("run 0 post no")
        self.command(f"write_restart {self.base}.restart")
        self.command(f"write_data {self.base}.data pair ii")
        return self.measure()

    def run(self):
        self.command("compute sphdi_pe all pe/atom pair")
        self.command("compute sphdi_sum all reduce sum c_sphdi_pe")
        self.command("thermo_style custom step vol c_sphdi_pv[*] c_sphdi_evdwl c_sphdi_ecoul c_sphdi_sum")
        self.command("thermo_modify norm no")
        self.command("thermo 2")
        self.command("fix 1 all nve")
        self.command("run 4 post no")
        out = self.measure()
        out["pe_atom_sum"] = self.lmp.last_thermo()["c_sphdi_sum"]
        return out

    def restart(self, nofdotr=False):
        self.command("clear")
        self.command("newton on")
        self.command(f"read_restart {self.base}.restart")
        for line in _lines(self.cfg.get("pair_coeff")):
            self.command(f"pair_coeff {line}")
        for line in _lines(self.cfg.get("post_commands")):
            self.command(line)
        if nofdotr:
            self.command("pair_modify nofdotr")
        self._measure_setup()
        self.command("run 0 post no")
        return self.measure()

    def data(self):
        cfg = self.cfg
        self.command("clear")
        self.command("variable pair_style delete")
        self.command("variable data_file delete")
        self.command("variable newton_pair delete")
        self.command("variable newton_pair index on")
        for line in _lines(cfg.get("pre_commands")):
            self.command(line)
        self.command(f"variable pair_style index '{cfg['pair_style']}'")
        self.command(f"variable data_file index {self.base}.data")
        self._template()
        for line in _lines(cfg.get("pair_coeff")):
            self.command(f"pair_coeff {line}")
        for line in _lines(cfg.get("post_commands")):
            self.command(line)
        self._measure_setup()
        self.command("run 0 post no")
        return self.measure()

    def measure(self):
        lmp = self.lmp
        nlocal = lmp.extract_global("nlocal")
        tags = lmp.numpy.extract_atom("id")[:nlocal]
        f = np.array(lmp.numpy.extract_atom("f")[:nlocal])
        # the values of the last thermo line (get_thermo would invoke the computes
        # again, outside the step that tallied the energy and virial)
        thermo = lmp.last_thermo()
        nktv2p = lmp.extract_global("nktv2p")
        # compute pressure NULL pair reports the pair virial / V * nktv2p per component
        pv = np.array([thermo[f"c_sphdi_pv[{k}]"] for k in range(1, 7)])
        return {"forces": {int(t): f[k] for k, t in enumerate(tags)},
                "stress": pv * thermo["Volume"] / nktv2p,
                "vdwl": thermo["c_sphdi_evdwl"],
                "coul": thermo["c_sphdi_ecoul"]}

    def close(self):
        self.lmp.close()


def relative_error(a, b):
    """The harness' error of a value against its reference."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    diff = np.abs(a - b)
    div = np.minimum(np.abs(a), np.abs(b))
    return np.where(div == 0.0, diff, diff / np.where(div == 0.0, 1.0, div))


def compare(measured, cfg, prefix, epsilon, force_epsilon=None):
    """The list of (what, largest error) that exceed their tolerance."""
    force_epsilon = force_epsilon or epsilon
    failures = []
    ref_f = _per_atom(cfg[f"{prefix}_forces"])
    err_f = max(float(relative_error(measured["forces"][t], ref_f[t]).max()) for t in ref_f)
    if err_f > force_epsilon:
        failures.append((f"{prefix}_forces", err_f))
    # the harness zeroes stresses below 1e-13 when it writes them
    stress = np.where(np.abs(measured["stress"]) < 1e-13, 0.0, measured["stress"])
    err_s = float(relative_error(stress, _stress(cfg[f"{prefix}_stress"])).max())
    if err_s > epsilon:
        failures.append((f"{prefix}_stress", err_s))
    for kind in ("vdwl", "coul"):
        err = float(relative_error(measured[kind], float(cfg[f"{prefix}_{kind}"])))
        if err > epsilon:
            failures.append((f"{prefix}_{kind}", err))
    return failures


def _block(name, text):
    body = "".join(f"  {line}\n" for line in text.splitlines())
    # an explicit indentation (|2) where the text itself starts with blanks
    header = "! |2" if text[:1] == " " else "! |"
    return f"{name}: {header}\n{body}" if text else f'{name}: ! ""\n'


def _forces_block(forces):
    return "\n".join(f"{t:3d} {f[0]:23.16e} {f[1]:23.16e} {f[2]:23.16e}" for t, f in sorted(forces.items()))


def _stress_block(stress):
    s = np.where(np.abs(stress) < 1e-13, 0.0, stress)
    return " ".join(f"{v:23.16e}" for v in s)


def generate(path):
    """Rewrite the references of a YAML file from the current build (newton on)."""
    with open(path) as f:
        cfg = yaml.safe_load(f)
    cfg["basename"] = os.path.splitext(os.path.basename(path))[0]
    with tempfile.TemporaryDirectory() as work:
        stages = Stages(cfg, work)
        init = stages.init(newton=True)
        natoms = len(init["forces"])
        run = stages.run()
        version = stages.lmp.version()
        stages.close()
    text = "---\n"
    text += f"lammps_version: {version}\n"
    text += f"date_generated: {datetime.date.today().isoformat()}\n"
    text += f"epsilon: {cfg['epsilon']}\n"
    for key in ("prerequisites", "pre_commands", "post_commands"):
        text += _block(key, (cfg.get(key) or "").rstrip("\n"))
    text += f"input_file: {cfg['input_file']}\n"
    text += f"pair_style: {cfg['pair_style']}\n"
    text += _block("pair_coeff", (cfg.get("pair_coeff") or "").rstrip("\n"))
    text += _block("extract", (cfg.get("extract") or "").rstrip("\n"))
    text += f"natoms: {natoms}\n"
    for prefix, m in (("init", init), ("run", run)):
        text += f"{prefix}_vdwl: {m['vdwl']!r}\n{prefix}_coul: {m['coul']!r}\n"
        text += _block(f"{prefix}_stress", _stress_block(m["stress"]))
        text += _block(f"{prefix}_forces", _forces_block(m["forces"]))
    text += "...\n"
    with open(path, "w") as f:
        f.write(text)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generate", nargs="+", metavar="YAML", required=True)
    args = parser.parse_args(argv)
    for path in args.generate:
        generate(path)
        print("wrote", path)


if __name__ == "__main__":
    main()
