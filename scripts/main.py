#!/usr/bin/env python3
"""The README's main job: the soft-shadow study of the shipped scenes (scripts/compare.py),
then the generalization study on the scene corpus (scripts/generalize.py).

    python scripts/main.py                      # both, about 10 minutes on 2 cores
    python scripts/main.py --readme README.md   # and their sections of the README
    python scripts/main.py --full               # the corpus study with its ablations, 24 seeds

Other arguments go to compare.py (``python scripts/compare.py --help``).
"""
import argparse
import sys


def main(argv=None):
    import compare
    import generalize

    from softshadow import corpus, study
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--readme", default=None)
    ap.add_argument("--full", action="store_true")
    a, rest = ap.parse_known_args(argv)
    if "-h" in rest or "--help" in rest:
        print(__doc__)
        return compare.main(["--help"])
    readme = ["--readme", a.readme] if a.readme else []
    if a.readme:  # both sections, before anything renders
        study.check_readme(a.readme)
        study.check_readme(a.readme, markers=corpus.README_MARKERS)
    rc = compare.main(rest + readme)
    return rc or generalize.main(readme + (["--full"] if a.full else []))


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main, sys.argv[1:]))
