"""docs/driver.md, the package's API page: its examples run as doctests (a 2-sample 4 mm
Kalthoff-Winkler run through the command line, the cases, the readers and metrics, a deck sweep,
the ParaView collection)."""
import doctest

from conftest import ROOT


def test_the_api_page_examples_run():
    r = doctest.testfile(str(ROOT / "docs" / "driver.md"), module_relative=False, verbose=False,
                         optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert r.attempted >= 25 and r.failed == 0, r
