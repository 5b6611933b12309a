"""Make a tuning study's best hyperparameters the shipped ones (training/hyperparams/ALGO.yml).

    python scripts/adopt_hyperparams.py runs/tune/ppo/hyperparams.yml --algo ppo --timesteps 1500000

The study's file (written by ``buv-gym tune --controller ALGO``) is checked as ``buv-gym train`` checks
it, given the run length ``--timesteps`` (the tuning trials are shorter than a shipped run), and
written over the shipped file with a header naming its source.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from training.config import HYPERPARAMS_DIR, ConfigError, load_hyperparams, resolve_config, zoo_document  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    import yaml

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study_file", type=Path)
    ap.add_argument("--algo", required=True)
    ap.add_argument("--timesteps", type=int, required=True)
    args = ap.parse_args(argv)
    try:
        hp = load_hyperparams(args.algo, args.study_file)
        hp["n_timesteps"] = args.timesteps
        tmp = HYPERPARAMS_DIR / f".{args.algo}.yml.tmp"
        header = "".join(line + "\n" for line in args.study_file.read_text().splitlines() if line.startswith("#"))
        header += (
            f"# adopted with: python scripts/adopt_hyperparams.py {args.study_file} --algo {args.algo} "
            f"--timesteps {args.timesteps}\n"
        )
        tmp.write_text(header + yaml.safe_dump(zoo_document(hp), sort_keys=False))
        resolve_config(args.algo, 0, None, tmp, {})  # checked whole before it replaces the shipped file
        tmp.replace(HYPERPARAMS_DIR / f"{args.algo}.yml")
    except (ConfigError, OSError) as exc:
        print(f"adopt_hyperparams: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {HYPERPARAMS_DIR / (args.algo + '.yml')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
