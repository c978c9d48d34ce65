"""README's minimal deck runs as printed (with the checkout for /path/to/pericrack): the notch
opens into a crack that runs into the plate, and the impactor gives up part of its speed."""
import pathlib

from test_impactor import thermo_rows

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_readme_deck_runs_and_cracks(run, plugin):
    text = (ROOT / "README.md").read_text()
    deck = text.split("## A minimal deck of your own", 1)[1].split("```")[1]
    deck = deck.replace("/path/to/pericrack/build/pericrackplugin.so", plugin).replace("/path/to/pericrack", str(ROOT))
    rows = thermo_rows(run(deck, nprocs=2)[0])
    assert rows[-1]["Step"] == 500
    assert rows[0]["c_tip[4]"] == 0.0
    assert rows[-1]["c_tip[4]"] > 0.02                      # a crack of centimetres from the notch tip
    assert -32.0 < rows[-1]["f_imp[5]"] < -1.0              # the impactor slowed, still moving in -y
