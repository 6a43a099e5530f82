"""Training a learned controller (``onewheel train``; ``pip install "onewheel-mj[rl]"``).

SAC, TD3 and PPO written on JAX and optax (:mod:`.offpolicy`, :mod:`.ppo`), trained on the
vector environment (:mod:`onewheel_mj.tasks.gym_vector`), the result written as a policy
file that runs with NumPy alone (:mod:`onewheel_mj.controllers.policy`). The run's options:
:mod:`.config`; the loop, progress and resume: :mod:`.loop`, :mod:`.learners`,
:mod:`.checkpoint`; the observation normalisation and the reward: :mod:`.signals`.
"""

import os


def single_threaded_jax() -> None:
    """XLA on the CPU, on the calling thread (set before JAX is imported; kept if the caller
    set them): the networks are small, and on a shared 2-core machine XLA's thread pool
    costs more in hand-offs than it computes."""
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false "
                                       "intra_op_parallelism_threads=1")
