"""A simulated test of each policy step (TrainConfig.step_check_robots; outside the paper).

SDAC's line search accepts a step on the critics' surrogates J and F_k. On Cassie those
surrogates miss the falls a step leads to: the reward critics' ascent tips the robots more
than a random push does while F_tilt ≈ 0 on the current states (session 38). The check asks
MuJoCo instead: `StepCheck(agent)` runs the agent's actor for `steps` control steps on
`robots` robots from a reset, with commands from the robot's full ranges and eq. 20's tilt
indicator (the evaluation's task), and returns how many fell. `SDAC.set_step_check` calls it
for ψ_old and for the line search's step ψ and takes the step only if ψ lets no more robots
fall. Both calls of one update share one seed (`seed`, set by the training loop before each
update), so they see the same commands, the same reset poses and the same action noise.
"""
from __future__ import annotations

import numpy as np
import torch

__all__ = ['StepCheck']


class StepCheck:
    """Callable agent → robots fallen in a seeded rollout of its actor (see the module)."""

    def __init__(self, robot: str, task: dict, robots: int, steps: int,
                 noise: float = 0.0, num_threads: int = 1) -> None:
        """robot: name or YAML path; task: the run's TaskConfig fields (curricula, pushes
        and harness are turned off as in evaluation); robots ≥ 1; steps ≥ 1 control steps;
        noise ≥ 0: the actions are tanh(mean + noise·σ·z), z ~ N(0, I) from the seed (0: the
        deterministic policy, 1: the training noise)."""
        for name, v in (('robots', robots), ('steps', steps)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f'step check: {name} must be an integer >= 1, got {v!r}')
        if not np.isfinite(noise) or noise < 0:
            raise ValueError(f'step check: noise must be finite and >= 0, got {noise!r}')
        self.robot, self.task, self.num_threads = robot, dict(task), num_threads
        self.robots, self.steps, self.noise = robots, steps, float(noise)
        self.seed = 0          # the training loop sets one per update
        self.calls = 0

    def __call__(self, agent) -> int:
        """Robots fallen within `steps` steps of the agent's actor as it is now: the
        evaluation's rollout (sdac_ros.training.evaluate) on this seed, with its noise."""
        from sdac_ros.training import evaluate as ev
        gen = torch.Generator().manual_seed(int(self.seed))

        def act(obs: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                o = agent.normalizer.normalize(torch.as_tensor(obs, dtype=torch.float32,
                                                               device=agent.device))
                mean, log_std = agent.actor.dist_params(o)
                z = torch.randn(mean.shape, generator=gen).to(agent.device)
                return torch.tanh(mean + self.noise * torch.exp(log_std) * z).cpu().numpy()
        res = ev.evaluate(act, robot=self.robot, episodes=self.robots, steps=self.steps,
                          seed=int(self.seed), task_overrides=self.task,
                          num_threads=self.num_threads)
        self.calls += 1
        return sum(row['fell'] for row in res.per_episode)
