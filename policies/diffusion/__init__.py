"""Diffusion Policy (Chi et al. 2023) with tactile conditioning: config, networks, scheduler, model."""
