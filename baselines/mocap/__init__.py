"""Motion capture for Stage 1 (paper, Section 3.2 and appendix "Motion Capture and NPMP ...").

CMU ASF/AMC and dm_control HDF5 trajectories to CMU-humanoid :class:`Clip` s at
the control timestep, cut into snippets.
"""

from baselines.mocap.asf_amc import LENGTH_TO_METRES, parse_amc, parse_asf
from baselines.mocap.clip import Clip, cut_snippets, load_clips, save_clips
from baselines.mocap.cmu import find_amc_files, load_amc_clip
from baselines.mocap.hdf5 import dm_control_test_file, load_hdf5_clips
from baselines.mocap.humanoid import HumanoidKinematics

__all__ = ["LENGTH_TO_METRES", "Clip", "HumanoidKinematics", "cut_snippets", "dm_control_test_file",
           "find_amc_files", "load_amc_clip", "load_clips", "load_hdf5_clips", "parse_amc",
           "parse_asf", "save_clips"]
