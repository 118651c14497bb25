"""Stage 2: drill experts by population-based MPO in the NPMP latent space, distilled into
transferable drill priors (paper Section 3.3; ``python -m baselines.stage2``).

Public API: ``run_stage2(config, workdir, decoder)``, ``Stage2Config`` / ``tiny_config`` /
``default_config``, ``load_prior(path, decoder=None) -> DrillPrior`` (a
``baselines.mpo.priors.PriorPolicy`` for Stage 3), ``prior_path(workdir, drill)``,
``DRILL_IDS``. They are imported on first use and need torch (the train extra).
"""

from baselines.common.extras import lazy_exports

# imported on first use: most submodules need torch (the train extra)
__getattr__, __dir__ = lazy_exports(__name__, {
    "DRILL_IDS": "config",
    "DistillConfig": "config",
    "PopulationConfig": "config",
    "Stage2Config": "config",
    "default_config": "config",
    "tiny_config": "config",
    "DrillPrior": "priors",
    "file_sha256": "priors",
    "load_prior": "priors",
    "prior_path": "priors",
    "run_stage2": "run",
})

__all__ = ["DRILL_IDS", "DistillConfig", "DrillPrior", "PopulationConfig", "Stage2Config",
           "default_config", "file_sha256", "load_prior", "prior_path", "run_stage2",
           "tiny_config"]
