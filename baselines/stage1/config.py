"""Stage 1 configuration: one dataclass per step, ``paper()`` and ``tiny()`` presets.

The paper-scale values follow Section 3.2 and the appendix "Motion Capture and
NPMP Training Details" (4-8 s snippets, 30 ms control, encoder MLP 2x1024 to a
60-d latent, decoder MLP 3x1024, AR(1) prior); what the paper leaves open
(expert RL budget, rollouts per expert, beta, the AR coefficient) follows
MoCapAct / Merel et al. (2019) and is marked as such in docs/stage1.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

from baselines.mocap.paths import SHIPPED_CLIPS
from baselines.npmp.config import NPMPConfig

#: The clips of the ``football`` preset (Stage 1 v2, measured, not shipped): 31 of the
#: football set's 104 trials (``baselines.mocap.download.FOOTBALL_CLIPS``), 53 snippets of at
#: most 2.5 s: walks (02, 07, 16, 35, 69), slow and brisk walks, veers and 90-degree turns both
#: ways (16), runs and jogs (02, 09, 16, 35, 143), two soccer kicks (10_01, 11_01) and the
#: get-up 140_03.
FOOTBALL_RECIPE_CLIPS: tuple[str, ...] = (
    "02_01", "02_03", "07_02", "07_04", "07_06", "07_08", "07_10", "07_12", "09_02", "09_04",
    "09_06", "09_08", "09_10", "10_01", "11_01", "140_03", "143_01", "16_11", "16_13", "16_17",
    "16_19", "16_21", "16_35", "35_01", "35_05", "35_09", "35_13", "35_17", "35_21", "35_28",
    "69_01",
)


@dataclass
class DataConfig:
    min_seconds: float = 4.0
    max_seconds: float = 8.0
    clips: tuple[str, ...] = ()  # empty: every AMC file in the mocap folder


@dataclass
class TrackConfig:
    ref_steps: tuple[int, ...] = (1, 2, 3, 4, 5)
    termination_threshold: float = 0.3
    timesteps: int = 2_000_000
    n_envs: int = 1
    n_steps: int = 4096
    batch_size: int = 512
    n_epochs: int = 10
    learning_rate: float = 1e-4
    gamma: float = 0.95
    gae_lambda: float = 0.95
    net_arch: tuple[int, ...] = (1024, 1024)
    log_std_init: float = -1.5
    residual_scale: float = 0.3
    checkpoint_every: int = 50_000
    eval_episodes: int = 5
    normalize_observations: bool = False
    normalize_rewards: bool = False
    select_every: int = 0  # 0: keep the last policy; N: keep the best evaluated every N steps
    stop_at_fraction: float | None = None  # with select_every: stop once the best tracks this


@dataclass
class RolloutConfig:
    rollouts_per_expert: int = 100
    action_noise: float = 0.1
    #: DAgger rounds of ``all`` after the first distillation (``stage1 dagger``), each
    #: followed by ``dagger_distill_steps`` more NPMP steps.
    dagger_rounds: int = 0
    dagger_distill_steps: int = 0


@dataclass
class EvalConfig:
    episodes_per_snippet: int = 5
    random_episodes: int = 10
    max_steps: int = 300


@dataclass
class Stage1Config:
    data: DataConfig = field(default_factory=DataConfig)
    track: TrackConfig = field(default_factory=TrackConfig)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    npmp: NPMPConfig = field(default_factory=NPMPConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    #: The paper's body (dm_control soccer's 2019 CMU humanoid); "2020" (1.2x, MoCapAct /
    #: CoMic) stays an option.
    walker_version: str = "2019"
    control_timestep: float = 0.03
    seed: int = 0

    def as_dict(self) -> dict:
        return asdict(self)


def paper() -> Stage1Config:
    """Paper-scale configuration (Section 3.2 and appendix; days of compute)."""
    return Stage1Config()


def tiny() -> Stage1Config:
    """Minutes on 2 CPUs: two short clips, a few thousand PPO steps, small networks."""
    return Stage1Config(
        data=DataConfig(min_seconds=1.0, max_seconds=3.0, clips=SHIPPED_CLIPS),
        track=TrackConfig(timesteps=2048, n_steps=512, batch_size=128, n_epochs=2,
                          learning_rate=3e-4, net_arch=(64, 64), checkpoint_every=1024,
                          eval_episodes=2),
        rollout=RolloutConfig(rollouts_per_expert=3, action_noise=0.1, dagger_rounds=1,
                              dagger_distill_steps=10),
        npmp=NPMPConfig(latent_size=60, encoder_hidden=(64, 64), decoder_hidden=(64, 64, 64),
                        window=8, batch_size=32, steps=150, learning_rate=1e-3,
                        checkpoint_every=50, holdout_fraction=0.3),
        eval=EvalConfig(episodes_per_snippet=1, random_episodes=2, max_steps=60),
    )


def small() -> Stage1Config:
    """An hour on 2 CPUs: short snippets, 256-unit PPO experts, 256-unit NPMP."""
    return Stage1Config(
        data=DataConfig(min_seconds=2.0, max_seconds=4.0, clips=("02_01", "02_02", "35_01")),
        track=TrackConfig(timesteps=40_000, n_steps=2048, batch_size=256, n_epochs=5,
                          learning_rate=3e-4, net_arch=(256, 256), checkpoint_every=10_000,
                          eval_episodes=3),
        rollout=RolloutConfig(rollouts_per_expert=20, action_noise=0.1, dagger_rounds=1,
                              dagger_distill_steps=15_000),
        npmp=NPMPConfig(encoder_hidden=(256, 256), decoder_hidden=(256, 256, 256), window=16,
                        batch_size=64, steps=3_000, learning_rate=3e-4, checkpoint_every=500,
                        holdout_fraction=0.2),
        eval=EvalConfig(episodes_per_snippet=2, random_episodes=10, max_steps=300),
    )


def recipe() -> Stage1Config:
    """The 2.5-hour recipe on 2 CPUs (docs/stage1.md "The 2.5-hour recipe"): every clip in the
    mocap folder, snippets of at most 2.5 s, one fast PPO expert per snippet, a 256-unit NPMP.

    Why these expert settings (measured on the 02_01 walk, V2019 body, one shared core; the
    runs are tabulated in docs/stage1.md; tracked fraction from the snippet's start):

    * ``max_seconds=2.5``: on the 2019 body (knee servo kp 80, half the V2020's) holding
      the reference pose falls after about 1.3 s wherever the snippet starts, so it tracks
      0.51 of 4-8 s snippets, 0.60 of 3 s, 0.69 of 2.5 s, 0.85 of 2 s. 2.5 s leaves the
      expert a margin to earn over the hold-pose baseline (a documented deviation from the
      paper's 4-8 s).
    * ``normalize_observations`` (VecNormalize; the 1063-d observation mixes metres, radians
      and velocities), ``n_envs=4`` x ``n_steps=512``, ``batch_size=512``, ``n_epochs=10``,
      ``log_std_init=-1``, ``residual_scale=0.5``: best 0.78 within 61 k steps, against 0.62
      within 120 k with one env, 2048-step rollouts, 5 epochs, std e^-1.5, residual 0.3;
      4 envs step 25 % faster than one. Residual 1.0, gamma 0.98, a 128x128 net at lr 1e-3
      and starting half the episodes at step 0 all did worse; SAC ran at 29 steps/s.
    * ``select_every=5000``: the tracked fraction oscillates between PPO updates (0.78 at
      50 k steps, 0.48 at 61 k), so the expert kept is the best one evaluated, starting
      with the initial zero-residual policy; ``stop_at_fraction=0.95`` ends training there
      (7 of the 23 development snippets stop at once or within 6 k steps).

    NPMP: 30 k steps, then one DAgger round (the NPMP in the loop, labelled by the experts)
    and 15 k more steps: the shipped decoder (``wrappers/data``). Fraction tracked on
    training / held-out snippets: 5 k steps 0.70 / 0.60, 30 k 0.75 / 0.65, 45 k without
    DAgger 0.75 / 0.61, 45 k with it 0.79 / 0.66 (hold pose 0.71 / 0.61).
    """
    return Stage1Config(
        data=DataConfig(min_seconds=1.0, max_seconds=2.5, clips=()),
        track=TrackConfig(timesteps=61_440, n_envs=4, n_steps=512, batch_size=512, n_epochs=10,
                          learning_rate=3e-4, gamma=0.95, net_arch=(256, 256),
                          log_std_init=-1.0, residual_scale=0.5, normalize_observations=True,
                          select_every=5_000, stop_at_fraction=0.95, checkpoint_every=10_240,
                          eval_episodes=1),
        rollout=RolloutConfig(rollouts_per_expert=20, action_noise=0.1, dagger_rounds=1,
                              dagger_distill_steps=15_000),
        npmp=NPMPConfig(encoder_hidden=(256, 256), decoder_hidden=(256, 256, 256), window=16,
                        batch_size=64, steps=30_000, learning_rate=3e-4,
                        checkpoint_every=500, holdout_fraction=0.2),
        eval=EvalConfig(episodes_per_snippet=1, random_episodes=20, max_steps=333),
    )


def football() -> Stage1Config:
    """Stage 1 v2 (issue 32): the recipe's settings on 31 trials of the football set
    (``FOOTBALL_RECIPE_CLIPS``, 53 snippets), in one working session on 2 CPUs.

    The recipe over all 104 trials (170 snippets) would take ~8 h of experts on 2 cores; the 31
    keep every motion type. Experts get 24,576 PPO steps (12 rollouts of 4 x 512; the
    recipe: 61,440): on snippets of at most 2.5 s most experts stop early at the 0.95 bar
    (``stop_at_fraction``). NPMP: 20 k steps, one DAgger round, 10 k more (recipe: 30 k + 15 k),
    since the data are 4x the recipe's. Measured in docs/stage1.md ("Motor prior v2"): its
    decoder tracks as well as holding the pose and falls sooner under random latents than the
    shipped ``recipe`` decoder, so it is not shipped.
    """
    cfg = recipe()
    cfg.data = replace(cfg.data, clips=FOOTBALL_RECIPE_CLIPS)
    cfg.track = replace(cfg.track, timesteps=24_576)
    cfg.rollout = replace(cfg.rollout, dagger_distill_steps=10_000)
    cfg.npmp = replace(cfg.npmp, steps=20_000)
    return cfg


PRESETS = {"paper": paper, "recipe": recipe, "football": football, "small": small,
           "tiny": tiny}
