"""`python3 -m pericrack VERB ...`: the one command line of the package (docs/driver.md)."""
import importlib
import sys

# verb: (module, the function taking argv, what it does); the Kalthoff-Winkler verbs share the
# case driver (pericrack.cli), which gets the verb as its first word
VERBS = {
    "run": ("pericrack.cli", "main", "run Kalthoff-Winkler cases (kw = reference), then tables and figures"),
    "sweep": ("pericrack.cli", "main", "run a named Kalthoff-Winkler sweep (reference, densities, areas, ...)"),
    "report": ("pericrack.cli", "main", "tables and figures of finished Kalthoff-Winkler results only"),
    "list": ("pericrack.cli", "main", "the Kalthoff-Winkler cases of a sweep and their state"),
    "gen-crescent": ("pericrack.cli", "main", "rewrite examples/kalthoff-winkler/crescents/arcs.in"),
    "deck": ("pericrack.run.sweep", "main", "any LAMMPS deck over a grid of -var values and seeds"),
    "study": (None, None, "a study: microcrack, accuracy, stability, precision, chains, crescent, convergence, lps, lps-contrasts, tracker"),
    "metrics": ("pericrack.analysis.metrics", "main", "crack metrics of a tips series"),
    "speed": ("pericrack.analysis.speed", "main", "continuous crack speed of a path series"),
    "tips": ("pericrack.analysis.tip_lengths", "main", "tip lengths of a tips series at given times"),
    "untracked": ("pericrack.analysis.untracked", "main", "cracks of the dumps that compute crack/tip missed"),
    "timestep": ("pericrack.analysis.timestep", "main", "the Silling-Askari stable time step"),
    "energy": ("pericrack.analysis.energy", "main", "energy budget: plot a fix's file, or a Kalthoff-Winkler budget"),
    "vtk": ("pericrack.output.vtk", "main", "ParaView files: particles (.vtp + .pvd), crack paths, cracks, impactor"),
    "render": ("pericrack.output.render", "main", "a 3-D picture of one output frame"),
}
STUDIES = {
    "microcrack": ("pericrack.studies.microcrack", "do micro-cracks change the crack speed (docs/microcracks.md)"),
    "accuracy": ("pericrack.studies.accuracy", "metrics against the lattice spacing (docs/accuracy.md)"),
    "stability": ("pericrack.studies.stability", "time step and contact stability (docs/stability.md)"),
    "precision": ("pericrack.studies.precision", "peri/pmb/fast mixed or single against double precision"),
    "chains": ("pericrack.studies.chains", "do micro-cracks chain for compute crack/tip"),
    "crescent": ("pericrack.studies.crescent", "which crescent pattern delays the crack as the paper says"),
    "convergence": ("pericrack.studies.convergence", "the reference to 0.4 mm, extrapolated (docs/convergence.md)"),
    "lps": ("pericrack.studies.lps", "the Kalthoff-Winkler reference under peri/lps at nu 0.25 and 0.3 (docs/lps.md)"),
    "lps-contrasts": ("pericrack.studies.lps_contrasts", "the micro-crack study's two decisive contrasts under LPS at nu 0.3"),
    "tracker": ("pericrack.studies.tracker", "the micro-crack study's slow cracks tracked along the whole notch"),
}


def _usage(title, table):
    width = max(map(len, table))
    return title + "\n\n" + "\n".join(f"  {k:{width}s}  {v[-1]}" for k, v in table.items()) + "\n"


def _call(module, func, verb, argv):
    sys.argv[0] = f"python3 -m pericrack {verb}".strip()       # the prog of the verb's --help
    rc = getattr(importlib.import_module(module), func)(argv)
    return 0 if rc is None else rc


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage("usage: python3 -m pericrack VERB [--help] ...\n\nverbs:", VERBS)
              + "\nEach verb has its own --help. docs/driver.md has the API and worked examples.")
        return 0 if argv else 2
    verb, rest = argv[0], argv[1:]
    if verb == "study":
        if not rest or rest[0] in ("-h", "--help") or rest[0] not in STUDIES:
            print(_usage("usage: python3 -m pericrack study STUDY [--help] ...\n\nstudies:", STUDIES))
            return 0 if rest and rest[0] in ("-h", "--help") else 2
        return _call(STUDIES[rest[0]][0], "main", f"study {rest[0]}", rest[1:])
    if verb not in VERBS:
        print(f"pericrack: no verb {verb!r}; the verbs: {', '.join(VERBS)}", file=sys.stderr)
        return 2
    module, func, _ = VERBS[verb]
    if module == "pericrack.cli":        # its subcommands are the verbs
        return _call(module, func, "", argv)
    return _call(module, func, verb, rest)


if __name__ == "__main__":
    sys.exit(main())
