"""pericrack's Python tools as a package, importable without installing anything: put the checkout
(the folder holding tools/) on sys.path, e.g. `PYTHONPATH=/path/to/pericrack`, then

    from tools import sweep              # run any LAMMPS deck over a grid of -var values and seeds
    from tools import pericrack_driver   # the Kalthoff-Winkler cases of the paper (command line)
    from tools import kw_cases, kw_worker, kw_results, kw_report   # its parts: cases, the LAMMPS
                                         # worker, the metrics of a result, tables and figures
    from tools import crack_speed, crack_metrics

Each module is also a command-line script (`/usr/bin/python3 tools/sweep.py --help`). See
docs/driver.md."""
