"""SDAC learning core (torch only): actor, quantile critics, TD(λ) targets, risk measures,
trust-region policy step, replay, normaliser, checkpoints, inference policy."""
from sdac_ros.agent.config import PRESETS, SDACConfig
from sdac_ros.agent.policy import Policy
from sdac_ros.agent.sdac import SDAC

__all__ = ['SDAC', 'SDACConfig', 'PRESETS', 'Policy']
