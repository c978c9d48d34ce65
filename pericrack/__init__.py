"""pericrack's Python side: peridynamic fracture runs of LAMMPS with the pericrack plugin.

  pericrack.run       the runner (resume, one writer per folder, progress, build identity),
                      the one LAMMPS launcher and version probe, the Kalthoff-Winkler worker
  pericrack.cases     the Kalthoff-Winkler cases of the paper
  pericrack.analysis  the readers of the decks' files, crack metrics, crack speed, energy
  pericrack.studies   the micro-crack, accuracy, stability and precision studies
  pericrack.output    tables, figures, VTK for ParaView, 3-D pictures

The command line: `python3 -m pericrack --help` (docs/driver.md)."""
import os
import pathlib

__version__ = "0.1.0"

# The checkout (or the installed data: cmake --install puts examples/ and potentials/ under
# PREFIX/share/pericrack): the folder of examples/kalthoff-winkler and potentials/.
# $PERICRACK_ROOT sets it; by default the folder holding this package.
ROOT = pathlib.Path(os.environ.get("PERICRACK_ROOT") or pathlib.Path(__file__).resolve().parents[1])
