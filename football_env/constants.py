"""Game constants, each taken from the paper or from dm_control's soccer.

References:
  * Paper, Section 2 "Environment" (footnotes on ball, goal and pitch sizes).
  * ``dm_control.locomotion.soccer`` (``pitch.py``, ``soccer_ball.py``,
    ``initializers.py``, ``task.py``, ``__init__.py``), the open-sourced
    environment the paper released.
"""

from __future__ import annotations

from dm_control.locomotion.soccer import pitch as _dm_pitch

#: Physics timestep (s): dm_control soccer ``Task.set_timesteps(physics_timestep=0.005)``.
PHYSICS_TIMESTEP = 0.005
#: Control timestep (s): "Every 30ms of simulation time, each agent perceives ..." (Section 2).
CONTROL_TIMESTEP = 0.030
#: Training episode length (s): "training matches last 45 seconds" (Section 2).
TRAINING_TIME_LIMIT = 45.0
#: Evaluation episode length (s): 3000 steps = 90 s (appendix "Collecting Behavioral Statistics").
EVALUATION_TIME_LIMIT = 90.0

#: Goal half-extents (depth, width, height) in metres: dm_control ``MINI_FOOTBALL_GOAL_SIZE``.
GOAL_SIZE = tuple(float(v) for v in _dm_pitch.MINI_FOOTBALL_GOAL_SIZE)
#: Area per player (m^2) sampled per episode: dm_control MINI_FOOTBALL range, paper footnote.
MIN_AREA_PER_PLAYER = float(_dm_pitch.MINI_FOOTBALL_MIN_AREA_PER_HUMANOID)
MAX_AREA_PER_PLAYER = float(_dm_pitch.MINI_FOOTBALL_MAX_AREA_PER_HUMANOID)
#: Pitch aspect ratio (width / length): dm_control ``soccer._area_to_size``.
PITCH_ASPECT_RATIO = 0.75
#: Arena size used at build time (half extents); every episode resizes it in place.
BUILD_HALF_SIZE = (24.0, 18.0)

#: Regulation ball (dm_control ``regulation_soccer_ball``): radius (m) and mass (kg).
BALL_RADIUS = 0.117
BALL_MASS = 0.45

#: Spawn region as a fraction of the arena half extents: dm_control ``_SPAWN_RATIO``.
SPAWN_RATIO = 0.6
#: Initial ball height (m): dm_control ``_INIT_BALL_Z``.
INIT_BALL_Z = 0.5
#: Retries of the uniform initializer before giving up (dm_control default).
MAX_SPAWN_RETRIES = 100

#: Steps a fallen player must stay off the ground to count as upright again
#: (appendix "Behavior Statistics", footnote on *Upright*).
FALLEN_RECOVERY_STEPS = 10
