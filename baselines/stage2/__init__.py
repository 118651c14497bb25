"""Stage 2: drill experts by population-based MPO in the NPMP latent space, distilled into
transferable drill priors (paper Section 3.3; ``python -m baselines.stage2``).

Public API: ``run_stage2(config, workdir, decoder)``, ``Stage2Config`` / ``tiny_config`` /
``default_config``, ``load_prior(path, decoder=None) -> DrillPrior`` (a
``baselines.mpo.priors.PriorPolicy`` for Stage 3), ``prior_path(workdir, drill)``,
``DRILL_IDS``. Importing this package needs torch.
"""

from baselines.stage2.config import (
    DRILL_IDS,
    DistillConfig,
    PopulationConfig,
    Stage2Config,
    default_config,
    tiny_config,
)
from baselines.stage2.priors import DrillPrior, file_sha256, load_prior, prior_path
from baselines.stage2.run import run_stage2

__all__ = ["DRILL_IDS", "DistillConfig", "DrillPrior", "PopulationConfig", "Stage2Config",
           "default_config", "file_sha256", "load_prior", "prior_path", "run_stage2",
           "tiny_config"]
