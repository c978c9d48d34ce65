"""The runner, the one LAMMPS launcher and version probe, the Kalthoff-Winkler worker."""
