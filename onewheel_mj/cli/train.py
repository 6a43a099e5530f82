"""``onewheel train``: a learned controller (SAC, TD3 or PPO) on a task, to a policy file."""

from __future__ import annotations

import importlib.util
import sys

from onewheel_mj.params import ParameterError

RL_EXTRA = "pip install \"onewheel-mj[rl]\""


def add_subcommand(sub) -> None:
    from onewheel_mj.training.config import ALGOS, OBS_NORMS, REWARDS, TrainConfig

    d = TrainConfig()
    p = sub.add_parser(
        "train", help="train a learned controller (SAC, TD3, PPO) to a policy file",
        description="Train a controller on a task's vector environment (JAX; "
                    f"{RL_EXTRA}), with progress lines, atomic checkpoints and --resume; "
                    "the policy file runs with NumPy alone as --method policy:FILE.")
    p.add_argument("--algo", default=d.algo, help=f"{', '.join(ALGOS)} (default: {d.algo})")
    p.add_argument("--task", default=d.task, help=f"a Gymnasium id (default: {d.task})")
    p.add_argument("--steps", type=int, default=d.steps,
                   help=f"environment steps (default: {d.steps})")
    p.add_argument("--out", default=d.out, help=f"the policy file (default: {d.out})")
    p.add_argument("--checkpoint", default="", help="the checkpoint (default: OUT.ckpt)")
    p.add_argument("--resume", action="store_true", help="go on from the checkpoint")
    p.add_argument("--num-envs", type=int, default=d.num_envs,
                   help=f"environments of the vector environment (default: {d.num_envs})")
    p.add_argument("--seed", type=int, default=d.seed, help=f"(default: {d.seed})")
    p.add_argument("--reward", default=d.reward,
                   help=f"{', '.join(REWARDS)}: -j/J_ref, -(Wk-weighted body acc)^2, or the "
                        f"task's 1/(1+j/J_ref) (default: {d.reward})")
    p.add_argument("--obs-norm", default=d.obs_norm,
                   help=f"{', '.join(OBS_NORMS)}: by the passive RMS, running mean and std, "
                        f"none (default: {d.obs_norm})")
    p.add_argument("--action-scale", type=float, default=d.action_scale, metavar="VOLTS",
                   help=f"volts of an action of 1 (default: {d.action_scale:g})")
    p.add_argument("--action-history", type=int, default=d.action_history, metavar="K",
                   help=f"the last K actions observed beside the sensors: the valve's dead "
                        f"time and filter hold their force (default: {d.action_history})")
    p.add_argument("--hidden", type=int, nargs="+", default=list(d.hidden),
                   help=f"hidden layer sizes (default: {' '.join(map(str, d.hidden))})")
    for name, kind in (("learning_rate", float), ("gamma", float), ("batch_size", int),
                       ("updates_per_step", float), ("learning_starts", int),
                       ("rollout", int), ("checkpoint_every", int), ("log_every", int)):
        p.add_argument("--" + name.replace("_", "-"), type=kind, default=getattr(d, name),
                       help=f"(default: {getattr(d, name)})")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_train)


def config_from_args(args):
    """The :class:`TrainConfig` of the arguments, checked (task, output paths too)."""
    from onewheel_mj.outputs import check_output
    from onewheel_mj.training.config import TrainConfig, check_task

    config = TrainConfig(
        algo=args.algo, task=args.task, steps=args.steps, out=args.out,
        checkpoint=args.checkpoint, num_envs=args.num_envs, seed=args.seed,
        reward=args.reward, obs_norm=args.obs_norm, action_scale=args.action_scale,
        action_history=args.action_history, hidden=tuple(args.hidden),
        learning_rate=args.learning_rate, gamma=args.gamma,
        batch_size=args.batch_size, updates_per_step=args.updates_per_step,
        learning_starts=args.learning_starts, rollout=args.rollout,
        checkpoint_every=args.checkpoint_every, log_every=args.log_every)
    check_task(config)
    check_output(config.out, "--out")
    check_output(config.checkpoint_path(), "--checkpoint")
    if config.checkpoint_path() == config.out:
        raise ParameterError(f"--checkpoint and --out name the same file {config.out!r}")
    missing = [m for m in ("jax", "optax") if importlib.util.find_spec(m) is None]
    if missing:
        raise ParameterError(f"onewheel train needs {', '.join(missing)}: {RL_EXTRA}")
    return config


def cmd_train(args) -> int:
    from onewheel_mj.training.loop import train

    config = config_from_args(args)
    say = (lambda message: None) if args.quiet else (
        lambda message: print(message, file=sys.stderr, flush=True))
    summary = train(config, say, resume=args.resume)
    print(f"wrote {config.out} ({summary.get('steps', config.steps)} steps; last episodes: "
          f"return {summary['return']:.4g}, J {summary['J']:.4g})")
    return 0
