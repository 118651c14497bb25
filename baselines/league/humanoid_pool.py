"""The held-out evaluator pool of humanoid runs (paper Sec. 4.2, appendix "Evaluation Agents").

The paper measures Elo against fixed evaluators of graded skill that training never sees.
For the BoxHead the pool is ``random``, three scripted bots and the shipped trained team
(``baselines.league.evaluators``). The humanoid has no scripted bots, so its pool is

* ``random`` (the Elo anchor, fixed at 1000; in the NPMP latent space latents drawn from
  N(0, I), which the decoder turns into random human-like movement);
* every trained humanoid player shipped in ``football_env/data`` that fits the team size
  (``football_env.policies.SHIPPED``: a frozen agent file added there joins the pool);
* frozen agent files of earlier runs named with ``--evaluators FILE``.

It is *not* the population's own rolling snapshots: Stage 3 freezes snapshots into the pool
only for the BoxHead, so a humanoid Elo never measures a population against itself. Today no
trained humanoid player ships (``docs/league.md``, "Evaluators"), so the default humanoid pool
is ``random`` alone: Elo then says how far an agent is above random, no more.
"""

from __future__ import annotations


def humanoid_evaluators(team_size: int) -> list[str]:
    """The default held-out pool for humanoid runs in teams of ``team_size``."""
    from football_env.policies import SHIPPED, shipped_policy_fits

    return ["random", *(n for n in SHIPPED if shipped_policy_fits(n, "humanoid", team_size))]


def snapshots_join_pool(walker: str) -> bool:
    """Whether a run's rolling snapshots of its top agent join its evaluator pool: BoxHead
    runs (beside the bots) yes, humanoid runs no (module docstring)."""
    return walker == "boxhead"
