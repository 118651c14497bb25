"""Match recording, behaviour statistics, OBSO and match reports.

Everything here works on recorded match files (:class:`Recording`), not on training code,
so the statistics of Section 5 / Appendix "Behavior Statistics" of the paper can be computed
for any agent produced by any learner. Only :mod:`.recorder`, :mod:`.video` and the ``record``
command need the simulator.
"""

from baselines.analysis.recording import Recording, load_recording, save_recording

__all__ = ["Recording", "load_recording", "save_recording"]
