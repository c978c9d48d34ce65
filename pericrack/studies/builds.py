"""Which plugin build a study's finished runs stand for.

A finished run records the build it was made with (kw_worker.build_id: the plugin's sources,
its bytes, the host LAMMPS), and a resumed study reuses it only under the same build: any change
to src-plugin/ makes every archived run "another build". A change that does not move a single
result (a faster code path with the same arithmetic) need not cost the whole study again: a
study folder's builds.json records plugin sources shown to give the same results as earlier
ones, and the study then counts runs of the earlier sources as made with the later ones.

Shown means: archived runs rerun with the new build reproduced their result.json (everything but
run time, memory and the build itself) and their path.txt byte for byte
(microcrack_study.py check-build). A build that changes any of them is not recorded; its runs are
another build, as before.

builds.json: {"same_results": {<new sources sha256>: {"as": <earlier sources sha256>,
"runs": [<run folders rerun>], "lammps_version": <host>, "checked": <date>}}, "same_decks":
{<new deck hash>: {"as": <earlier deck hash>, ...}}}. A deck change (kw.in, its includes) is
recorded the same way: the reruns' result.json and path.txt the same, their parameters the same
but for the deck hash; the study then runs with the earlier hash as its deck parameter. Each run
has its own deck (a crescent pattern's include is part of it), so one check may record several
deck hashes; an entry with "inferred": [runs] stands for archived runs not rerun, whose decks
differ from the reruns' only in their own unchanged include (the crescent study's variants).
"""
import json
import pathlib
import time

FILE = "builds.json"
SOURCES, DECKS = "same_results", "same_decks"
# result.json keys that differ between two runs of one simulation (or name the build itself)
VOLATILE = ("wall_s", "peak_rss_mb_per_rank", "peak_rss_mb_total", "build")


def _load(folder, key):
    f = pathlib.Path(folder) / FILE
    if not f.exists():
        return {}
    try:
        data = json.loads(f.read_text())
        if not isinstance(data, dict) or not (SOURCES in data or DECKS in data):
            raise KeyError(f"neither {SOURCES!r} nor {DECKS!r}")
        return {new: entry["as"] for new, entry in data.get(key, {}).items()}
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise RuntimeError(f"{f}: not a builds file ({e}); expected {{\"{key}\": {{new: {{\"as\": earlier, ...}}}}}}")


def load(folder):
    """{new sources: earlier sources} of a study folder ({} without builds.json)."""
    return _load(folder, SOURCES)


def load_decks(folder):
    """{new deck hash: earlier deck hash} of a study folder: decks shown to give the same results
    (a change of the deck's files that moves no number of the study's runs)."""
    return _load(folder, DECKS)


def _canonical(value, same, what):
    seen = {value}
    while value in same:
        value = same[value]
        if value in seen:
            raise RuntimeError(f"{FILE}: the {what} {value[:12]} are recorded as the same as themselves (a cycle)")
        seen.add(value)
    return value


def canonical_sources(src, same):
    """The earliest sources src was shown to give the same results as (src itself if none)."""
    return _canonical(src, same, "sources")


def canonical_deck(deck, same_decks):
    """The earliest deck hash deck was shown to give the same results as (deck itself if none)."""
    return _canonical(deck, same_decks, "deck hashes")


def recorded_canon(same):
    """The canon for run_cases: a finished result's recorded build with canonical sources, so that
    a run made by sources that builds.json equates with the archive's is the archive's build."""
    return lambda build: canonical_build(build, same)


def recorded_deck_canon(same_decks):
    """The canon_params for run_cases: a finished result's recorded parameters with their deck
    hash canonical, so that a run recorded under a deck shown to give the same results as the
    study's is the study's deck."""
    return lambda params: dict(params, deck=canonical_deck(params["deck"], same_decks)) if "deck" in params else params


def canonical_build(build, same):
    """build (kw_worker.build_id) with its plugin sources replaced by their canonical ones: a run
    of those sources is then the same build (sweep.build_difference compares the sources, not
    the bytes, when both are recorded)."""
    src = build.get("plugin_source_sha256")
    if src is None or src not in same:
        return build
    return dict(build, plugin_source_sha256=canonical_sources(src, same))


def result_difference(recorded, rerun):
    """The result.json keys (outside VOLATILE) whose values differ between two runs, sorted."""
    keys = (set(recorded) | set(rerun)) - set(VOLATILE)
    return sorted(k for k in keys if recorded.get(k) != rerun.get(k))


def record(folder, new, earlier, runs, lammps_version, key=SOURCES, inferred=None):
    """Add 'new gives the same results as earlier' (plugin sources, or with key DECKS deck hashes)
    to the folder's builds.json; runs: the run folders rerun; inferred: the archived runs (not
    rerun) the entry was inferred for from those reruns."""
    f = pathlib.Path(folder) / FILE
    data = json.loads(f.read_text()) if f.exists() else {SOURCES: {}}
    entry = {"as": earlier, "runs": list(runs), "lammps_version": lammps_version, "checked": time.strftime("%Y-%m-%d")}
    if inferred:
        entry["inferred"] = list(inferred)
    data.setdefault(key, {})[new] = entry
    f.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    return f
