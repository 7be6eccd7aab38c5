"""A whole supervised session, headless, in virtual time: the shipped scenario, its scripted child and
the expert supervisor bot, then the per-round figures from the log.

    python examples/01_headless_session.py [--rounds N] [--seed S]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import sandtray


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    scenario, path = sandtray.load_scenario("default")
    # A scenario is a validated, frozen model: a changed copy is validated like the file itself.
    scenario = sandtray.with_overrides(scenario, rounds=args.rounds, seed=args.seed)

    out = Path(tempfile.mkdtemp(prefix="sandtray-example-"))
    log = sandtray.EventLog(out / "events.jsonl")  # the log is the single source of truth
    session = sandtray.build_session(scenario, scenario_file=path, log=log)
    session.run()
    log.close()

    summary = sandtray.summarise(sandtray.read_events(out / "events.jsonl"))
    for r in summary["rounds"]:
        print(
            f"round {r['round']}: {r['proposals']} proposals, acceptance {r['acceptance_ratio']:.2f}, "
            f"{r['unique_eatings']} unique eatings, {r['points']:.0f} points"
        )
    print(f"log: {out / 'events.jsonl'}")


if __name__ == "__main__":
    main()
