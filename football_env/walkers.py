"""Walker entities: the CMU humanoid (V2020 or V2019 gains) and the BoxHead.

The humanoid is dm_control's soccer ``Humanoid`` (jersey visuals) built on
``CMUHumanoidPositionControlled``: 56 position actuators with the gains and
force limits of ``_POSITION_ACTUATORS_V2020`` (default, the model the paper's
successors use) or ``_POSITION_ACTUATORS`` ("2019", dm_control soccer's
default). No initializer is attached: poses are written by ``Scene`` directly,
so nothing (in particular no mocap file) is downloaded.
"""

from __future__ import annotations

from dm_control.locomotion import soccer
from dm_control.locomotion.walkers import base as walker_base
from dm_control.locomotion.walkers import cmu_humanoid

WALKER_KINDS = ("humanoid", "boxhead")
WALKER_VERSIONS = ("2020", "2019")


class _V2020Model(cmu_humanoid.CMUHumanoidPositionControlled):
    """Injects dm_control's V2020 model options below soccer's ``Humanoid``."""

    def _build(self, **kwargs):  # noqa: D401 - dm_control build hook
        super()._build(model_version="2020", scale_default=True, **kwargs)

    @property
    def upright_pose(self):
        return walker_base.WalkerPose(
            xpos=cmu_humanoid._UPRIGHT_POS_V2020, xquat=cmu_humanoid._UPRIGHT_QUAT
        )


class SoccerHumanoidV2020(soccer.Humanoid, _V2020Model):
    """dm_control soccer ``Humanoid`` on the V2020 CMU model (V2020 gains, actuator filter)."""


def make_walker(kind: str, version: str, team: str, index: int, name: str):
    """Builds one walker entity.

    Args:
      kind: "humanoid" or "boxhead".
      version: "2020" or "2019" (humanoid only; ignored for boxhead).
      team: "home" (blue) or "away" (red).
      index: shirt number - 1, in [0, 10].
      name: MJCF model name (prefix of every element).
    """
    if kind not in WALKER_KINDS:
        raise ValueError(f"walker must be one of {WALKER_KINDS}, got {kind!r}")
    rgba = soccer.RGBA_BLUE if team == "home" else soccer.RGBA_RED
    if kind == "boxhead":
        return soccer.BoxHead(walker_id=index, marker_rgba=rgba, name=name)
    if version not in WALKER_VERSIONS:
        raise ValueError(f"walker_version must be one of {WALKER_VERSIONS}, got {version!r}")
    cls = SoccerHumanoidV2020 if version == "2020" else soccer.Humanoid
    visual = soccer.Humanoid.Visual.JERSEY if version == "2019" else soccer.Humanoid.Visual.GEOM
    return cls(
        visual=visual,
        marker_rgba=list(rgba),
        walker_id=index,
        initializer=None,
        name=name,
    )
