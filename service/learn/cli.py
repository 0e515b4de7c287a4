"""The ``clothstrata learn`` subcommand (its parser and what it runs); see :mod:`service.learn.model`."""

from __future__ import annotations

__all__ = ["add_learn_parser", "cmd_learn"]


def add_learn_parser(sub) -> None:
    lp = sub.add_parser("learn", help="train the baseline state models on a `clothstrata simulate` dataset")
    lp.add_argument("--data", required=True, metavar="DATA.parquet")
    lp.add_argument("--out", required=True, metavar="MODEL", help="the model file; its metrics go to MODEL.metrics.json")
    lp.add_argument("--test-fraction", type=float, default=0.25, help="share of the episodes held out (default 0.25)")
    lp.add_argument("--seed", type=int, default=0, help="seeds the split and the trees (default 0)")
    lp.add_argument("--estimators", type=int, default=200, help="trees per model (default 200)")
    lp.add_argument("--include-unsettled", action="store_true", help="train on poses that did not settle too")
    lp.add_argument("--quiet", action="store_true")


def cmd_learn(args) -> int:
    from ..core.errors import InvalidInput
    from .model import train

    if args.estimators < 1:
        raise InvalidInput(f"--estimators must be >= 1; got {args.estimators}")
    m = train(args.data, args.out, test_fraction=args.test_fraction, seed=args.seed,
              include_unsettled=args.include_unsettled, estimators=args.estimators)
    if not args.quiet:
        left = ", ".join(f"{v} {k}" for k, v in m["left_out"].items() if v)
        print(f"trained on {m['n_train']} poses, held out {m['n_test']}" + (f" (left out: {left})" if left else ""))
        print(f"{m['kind']} distribution, mean L1 error: model {m['l1_model']:.4f}, constant {m['l1_constant']:.4f}")
        print(f"most populated state, accuracy: model {m['accuracy_model']:.3f}, constant {m['accuracy_constant']:.3f}")
        print(f"wrote {args.out} and {args.out}.metrics.json")
    return 0
