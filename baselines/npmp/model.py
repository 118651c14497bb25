"""The NPMP motor module (paper, Section 3.2, Eq. "ELBO"; Merel et al. 2019).

* encoder q(z_t | z_{t-1}, x_{t+1:t+k}): MLP (2x1024 in the paper) on
  [z_{t-1}, normalised reference future] to a diagonal Gaussian over the
  60-d latent;
* decoder pi(a_t | x_t, z_t): MLP (3x1024) on [normalised proprioception, z_t]
  to the action mean (tanh, controls in [-1, 1]), a Gaussian of fixed variance,
  so log pi = -||a - mu||^2 / 2 sigma^2 + const; the loss uses the sum of squares;
* prior p(z_t | z_{t-1}) = N(alpha z_{t-1}, (1 - alpha^2) I), the AR(1) process
  of Merel et al. whose stationary marginal is N(0, I) (z_{-1} ~ N(0, I)).

Loss per step (negated ELBO, KL in closed form given the sampled z_{t-1}):
``||a_t - mu_t||^2 + beta KL(q(z_t | ...) || p(z_t | z_{t-1}))``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(inputs: int, hidden: Sequence[int], outputs: int) -> nn.Sequential:
    """Linear-ELU stack followed by a linear output layer."""
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(inputs, h), nn.ELU()]
        inputs = h
    layers.append(nn.Linear(inputs, outputs))
    return nn.Sequential(*layers)


class NPMP(nn.Module):
    """Encoder, decoder, AR(1) prior and the normalisation statistics of their inputs."""

    def __init__(self, proprio_dim: int, reference_dim: int, action_dim: int,
                 latent_size: int = 60, encoder_hidden: Sequence[int] = (1024, 1024),
                 decoder_hidden: Sequence[int] = (1024, 1024, 1024), ar_alpha: float = 0.95):
        super().__init__()
        if not 0.0 <= ar_alpha < 1.0:
            raise ValueError("ar_alpha must be in [0, 1)")
        self.latent_size, self.ar_alpha = latent_size, ar_alpha
        self.encoder = mlp(latent_size + reference_dim, encoder_hidden, 2 * latent_size)
        self.decoder = mlp(proprio_dim + latent_size, decoder_hidden, action_dim)
        for name, dim in (("proprio", proprio_dim), ("reference", reference_dim)):
            self.register_buffer(f"{name}_mean", torch.zeros(dim))
            self.register_buffer(f"{name}_std", torch.ones(dim))

    def set_normalisation(self, proprio: torch.Tensor, reference: torch.Tensor) -> None:
        """Mean and std (floored at 1e-3) of the training inputs (N, dim)."""
        for name, x in (("proprio", proprio), ("reference", reference)):
            getattr(self, f"{name}_mean").copy_(x.mean(0))
            getattr(self, f"{name}_std").copy_(x.std(0).clamp_min(1e-3))

    def encode(self, z_prev: torch.Tensor, reference: torch.Tensor):
        """Mean and log-std of q(z_t | z_{t-1}, x_{t+1:t+k}) (reference un-normalised)."""
        ref = (reference - self.reference_mean) / self.reference_std
        mean, log_std = self.encoder(torch.cat([z_prev, ref], -1)).chunk(2, -1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    def decode(self, proprio: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """Action mean of pi(a_t | x_t, z_t) in [-1, 1] (proprioception un-normalised)."""
        x = (proprio - self.proprio_mean) / self.proprio_std
        return torch.tanh(self.decoder(torch.cat([x, z], -1)))

    def prior(self, z_prev: torch.Tensor) -> tuple[torch.Tensor, float]:
        """Mean and std of the AR(1) prior p(z_t | z_{t-1})."""
        return self.ar_alpha * z_prev, (1.0 - self.ar_alpha ** 2) ** 0.5

    def loss(self, proprio: torch.Tensor, reference: torch.Tensor, action: torch.Tensor,
             mask: torch.Tensor, beta: float) -> tuple[torch.Tensor, dict[str, float]]:
        """Negated ELBO averaged over the valid steps of (B, W, .) windows."""
        B, W = mask.shape
        z = torch.randn(B, self.latent_size, device=mask.device)
        recon_terms, kl_terms = [], []
        for t in range(W):
            mean, log_std = self.encode(z, reference[:, t])
            prior_mean, prior_std = self.prior(z)
            std = log_std.exp()
            kl = (torch.log(torch.as_tensor(prior_std)) - log_std
                  + (std ** 2 + (mean - prior_mean) ** 2) / (2 * prior_std ** 2) - 0.5).sum(-1)
            z = mean + std * torch.randn_like(std)
            recon = ((self.decode(proprio[:, t], z) - action[:, t]) ** 2).sum(-1)
            recon_terms.append(recon)
            kl_terms.append(kl)
        recon, kl = torch.stack(recon_terms, 1), torch.stack(kl_terms, 1)
        n = mask.sum().clamp_min(1.0)
        recon_mean, kl_mean = (recon * mask).sum() / n, (kl * mask).sum() / n
        loss = recon_mean + beta * kl_mean
        stats = {"loss": loss.item(), "recon": recon_mean.item(), "kl": kl_mean.item()}
        return loss, stats
