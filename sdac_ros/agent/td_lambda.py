"""TD(λ) target distribution (supplement Algorithm 1), vectorised over segments and signals.

Shapes: B segments × L steps, S signals (reward + K costs), A next-state atoms per sample
(the atoms of both critics pooled), M' target atoms.

Per step, backwards over t = L−1 … 0 (0-based; the paper's T … 1):
1. one-step target  Ẑ¹_t = r_t + (1 − term_t)·γ·Z(s_{t+1}, a'),  weight 1 − λ;
2. mix with (Ẑ^tot_t, w_tot), sort the atoms, accumulate the weights into a CDF, read off
   M' quantiles at τ_j = (j + 0.5)/M'  →  Ẑ^proj_t. Where the CDF steps exactly at τ_j (e.g.
   equal weights: λ = 0.5, ρ = 1) any value between the two atoms is a quantile; we take the
   midpoint, since always taking the lower one biases the targets downwards step after step;
3. Ẑ^tot_{t−1} = r_{t−1} + (1 − term_{t−1})·γ·Ẑ^proj_t,
   w_tot ← λ·ρ_t·(1 − done_{t−1})·(1 − λ + w_tot).
Bootstrapping is cut only at a true termination; the trace is cut at any episode end
(terminated or truncated), since the next stored step starts a new episode. On truncation
the one-step target bootstraps from the stored final next state. The loop runs over time only.
"""
from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np
import torch

__all__ = ['target_taus', 'td_lambda_targets', 'td_lambda_returns',
           'td_lambda_targets_reference', 'td_lambda_returns_reference']


def target_taus(n: int, dtype: torch.dtype = torch.float32,
                device: torch.device | str | None = None) -> torch.Tensor:
    """Quantile levels τ_j = (j + 0.5)/n, shape (n,)."""
    return (torch.arange(n, dtype=dtype, device=device) + 0.5) / n


@contextlib.contextmanager
def _one_thread(device: torch.device) -> Iterator[None]:
    """Run the time loop single-threaded on CPU (a process-wide setting, restored after).

    Each step works on small tensors (B·S rows × ~100 atoms), where intra-op threads gain
    little; on a busy 2-core machine their per-op barriers made the loop 4–25× slower.
    """
    n = torch.get_num_threads()
    if device.type != 'cpu' or n == 1:
        yield
        return
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(n)


def _tie_tolerance(dtype: torch.dtype) -> float:
    """CDF values within this of a quantile level τ_j count as a tie (rounding of cumsum)."""
    return 64.0 * torch.finfo(dtype).eps


def _check(rewards: torch.Tensor, next_values: torch.Tensor, rho: torch.Tensor,
           terminated: torch.Tensor, done: torch.Tensor, gamma: float, lam: float,
           atoms: bool) -> None:
    if rewards.dim() != 3:
        raise ValueError(f'rewards must be (B, L, S), got shape {tuple(rewards.shape)}')
    b, l, s = rewards.shape
    want = (b, l, s, next_values.shape[-1]) if atoms else (b, l, s)
    if tuple(next_values.shape) != want:
        name = 'next_atoms' if atoms else 'next_values'
        raise ValueError(f'{name} must have shape {want} (B, L, S{", A" if atoms else ""}), '
                         f'got {tuple(next_values.shape)}')
    for name, x in (('rho', rho), ('terminated', terminated), ('done', done)):
        if tuple(x.shape) != (b, l):
            raise ValueError(f'{name} must have shape {(b, l)} (B, L), got {tuple(x.shape)}')
    if not 0.0 < gamma <= 1.0:
        raise ValueError(f'gamma must be in (0, 1], got {gamma}')
    if not 0.0 <= lam <= 1.0:
        raise ValueError(f'lambda must be in [0, 1], got {lam}')


def td_lambda_targets(rewards: torch.Tensor, next_atoms: torch.Tensor, rho: torch.Tensor,
                      terminated: torch.Tensor, done: torch.Tensor, gamma: float, lam: float,
                      n_target_atoms: int | None = None, loop: str = 'auto') -> torch.Tensor:
    """TD(λ) target distributions for every step of every segment and signal.

    Args:
        rewards: (B, L, S) per-step signals (reward, costs).
        next_atoms: (B, L, S, A) atoms of Z(s_{t+1}, a' ~ π), both critics pooled.
        rho: (B, L) ρ_t = π(a_t|s_t)/μ(a_t|s_t), already clipped.
        terminated: (B, L) true failure at step t (no bootstrap).
        done: (B, L) any episode end at step t (terminated or truncated): cuts the trace.
        gamma, lam: discount γ and trace decay λ.
        n_target_atoms: M' (default A).
        loop: the time loop's implementation: 'numpy' (CPU tensors only), 'torch', or
            'auto' = numpy on CPU (quicker there, see `_project_backwards_numpy`), torch on
            other devices. Both are the same recursion (equal in float64).
    Returns:
        (B, L, S, M') sorted target atoms Ẑ^proj_t.
    """
    _check(rewards, next_atoms, rho, terminated, done, gamma, lam, atoms=True)
    if loop not in ('auto', 'numpy', 'torch'):
        raise ValueError(f"loop must be 'auto', 'numpy' or 'torch', got {loop!r}")
    if loop == 'numpy' and next_atoms.device.type != 'cpu':
        raise ValueError(f"loop='numpy' needs CPU tensors, got {next_atoms.device}")
    b, l, s, a1 = next_atoms.shape
    m_out = a1 if n_target_atoms is None else int(n_target_atoms)
    dt, dev = next_atoms.dtype, next_atoms.device
    rewards = rewards.to(dt)
    keep = (1.0 - terminated.to(dt)) * gamma                    # (B, L) γ(1 − term_t)
    trace = 1.0 - done.to(dt)                                    # (B, L) 1 − done_t
    rho = rho.to(dt)
    # one-step targets of all steps at once: Ẑ¹_t = r_t + γ(1 − term_t)Z'   (B, L, S, A)
    z1_all = rewards.unsqueeze(-1) + keep[:, :, None, None] * next_atoms
    # the weights do not depend on the atoms: w_tot_t for every t first          (B, L)
    w_tot_all = torch.empty(b, l, dtype=dt, device=dev)
    w_tot = torch.full((b,), lam, dtype=dt, device=dev)          # w_tot = λ at t = T
    for t in range(l - 1, -1, -1):
        w_tot_all[:, t] = w_tot
        if t > 0:
            # w_tot ← λ ρ_t (1 − done_{t−1})(1 − λ + w_tot)
            w_tot = lam * rho[:, t] * trace[:, t - 1] * ((1.0 - lam) + w_tot)
    total = (1.0 - lam) + w_tot_all                              # mixture mass (B, L)
    # λ = 1 with a cut trace leaves no mass: fall back to the one-step target
    empty = total <= 0.0
    safe_total = torch.where(empty, torch.ones_like(total), total)
    w1 = torch.where(empty, torch.ones_like(total), torch.full_like(total, 1.0 - lam))
    w1 = w1 / safe_total                                         # Ẑ¹ share of the mass
    wt = torch.where(empty, torch.zeros_like(total), w_tot_all / safe_total)   # Ẑ^tot share
    tol = _tie_tolerance(dt)
    out = torch.empty(b, l, s, m_out, dtype=dt, device=dev)
    if loop == 'numpy' or (loop == 'auto' and dev.type == 'cpu'):
        _project_backwards_numpy(z1_all, rewards, keep, w1, wt, tol, out)
    else:
        taus = target_taus(m_out, dt, dev)
        # first atom with CDF ≥ τ_j − tol and first with CDF ≥ τ_j + tol: the same atom
        # unless the CDF steps within tol of τ_j (a tie), where the midpoint is taken
        queries = torch.cat([taus - tol, taus + tol]).expand(b, s, 2 * m_out).contiguous()
        with _one_thread(dev):
            _project_backwards(z1_all, rewards, keep, w1, wt, queries, out)
    return out


def _project_backwards(z1_all: torch.Tensor, rewards: torch.Tensor, keep: torch.Tensor,
                       w1: torch.Tensor, wt: torch.Tensor, queries: torch.Tensor,
                       out: torch.Tensor) -> None:
    """The time loop of Algorithm 1 (steps 1–3), writing Ẑ^proj_t into out (B, L, S, M')."""
    b, l, s, a1 = z1_all.shape
    m_out = out.shape[-1]
    dt, dev = z1_all.dtype, z1_all.device
    z_tot = z1_all[:, l - 1]                                     # Ẑ^tot_T = Ẑ¹_T
    for t in range(l - 1, -1, -1):
        a2 = z_tot.shape[-1]
        n = a1 + a2
        # combine Ẑ¹_t (A atoms, share w1/A each) and Ẑ^tot_t (A2 atoms, wt/A2 each), sort
        # (stable: merge-based, quick on the already sorted Ẑ^tot run)
        sorted_atoms, order = torch.sort(torch.cat([z1_all[:, t], z_tot], dim=-1), dim=-1,
                                         stable=True)
        # CDF after k + 1 atoms, c of them from Ẑ^tot: (k + 1 − c)·w1/A + c·wt/A2
        c = torch.cumsum(order >= a1, dim=-1, dtype=dt)
        p1 = (w1[:, t] / a1)[:, None, None]
        pt = (wt[:, t] / a2)[:, None, None]
        cdf = torch.arange(1, n + 1, dtype=dt, device=dev) * p1 + c * (pt - p1)
        # quantile τ_j: the first atom whose CDF reaches τ_j (midpoint on a tie)
        idx = torch.searchsorted(cdf, queries).clamp_max_(n - 1)
        lo_hi = torch.gather(sorted_atoms, -1, idx)
        z_proj = 0.5 * (lo_hi[..., :m_out] + lo_hi[..., m_out:])    # (B, S, M')
        out[:, t] = z_proj
        if t > 0:
            # Ẑ^tot_{t−1} = r_{t−1} + γ(1 − term_{t−1})Ẑ^proj_t
            z_tot = rewards[:, t - 1].unsqueeze(-1) + keep[:, t - 1, None, None] * z_proj


def _project_backwards_numpy(z1_all: torch.Tensor, rewards: torch.Tensor, keep: torch.Tensor,
                             w1: torch.Tensor, wt: torch.Tensor, tol: float,
                             out: torch.Tensor) -> None:
    """`_project_backwards` on CPU tensors, in numpy (same steps, same tie rule).

    Each step works on B·S rows of ~100 atoms, where a torch op's dispatch and its batched
    sort and searchsorted cost more than the arithmetic; numpy's (SIMD) argsort is ~3x
    quicker there, and the quantile read-off needs no search: τ_j ± tol are a regular grid,
    so the first atom k with CDF_k ≥ q_j is #{k : CDF_k < q_j} = #{k : m_k ≤ j} with
    m_k = ⌊CDF_k·M' − ½ ∓ tol·M'⌋ + 1 (the first level above CDF_k), a histogram of m_k and
    its running sum. Writes Ẑ^proj_t into out (B, L, S, M')."""
    z1, rew, kp = (x.detach().numpy() for x in (z1_all, rewards, keep))
    w1n, wtn = w1.detach().numpy(), wt.detach().numpy()
    res = out.numpy()                                            # a view: writes go to out
    b, l, s, a1 = z1.shape
    m_out = res.shape[-1]
    rows = b * s
    bins = m_out + 1
    offset = (np.arange(rows, dtype=np.int32) * bins)[:, None]   # one histogram per row
    z_tot = z1[:, l - 1]
    for t in range(l - 1, -1, -1):
        a2 = z_tot.shape[-1]
        n = a1 + a2
        atoms = np.concatenate([z1[:, t], z_tot], axis=-1).reshape(rows, n)
        order = np.argsort(atoms, axis=-1)         # ties in any order: equal atoms, same value
        sorted_atoms = np.take_along_axis(atoms, order, axis=-1)
        # CDF after k + 1 atoms, c of them from Ẑ^tot: (k + 1 − c)·w1/A + c·wt/A2
        c = np.cumsum(order >= a1, axis=-1, dtype=z1.dtype)
        ks = np.arange(1, n + 1, dtype=z1.dtype)
        p1 = np.repeat(w1n[:, t] / a1, s)[:, None]
        pt = np.repeat(wtn[:, t] / a2, s)[:, None]
        # CDF·M' − ½ in the atoms' dtype, as torch's loop forms the CDF (the tie window
        # 2·tol·M' is far wider than its rounding)
        level = ks * (p1 * m_out) + c * ((pt - p1) * m_out) - 0.5
        # query τ_j − tol: m_k = ⌊level_k + tol·M'⌋ + 1 (clipped; m_k = M' counts for no j)
        m_lo = np.clip(np.floor(level + tol * m_out).astype(np.int32) + 1, 0, m_out)
        hist = np.bincount((m_lo + offset).ravel(), minlength=rows * bins).reshape(rows, bins)
        first = np.cumsum(hist[:, :m_out], axis=-1)              # #{k : CDF_k < τ_j − tol}
        lo = np.take_along_axis(sorted_atoms, np.minimum(first, n - 1), axis=-1)
        # query τ_j + tol: the same count plus the atoms whose CDF lies within tol of τ_j
        # (m_k one lower there, never more since 2·tol·M' ≪ 1: a tie, where the midpoint
        # of the two atoms is taken)
        m_hi = np.clip(np.floor(level - tol * m_out).astype(np.int32) + 1, 0, m_out)
        tie = m_hi < m_lo
        if tie.any():
            extra = np.bincount((m_hi + offset)[tie], minlength=rows * bins).reshape(rows, bins)
            hi = np.take_along_axis(sorted_atoms, np.minimum(first + extra[:, :m_out], n - 1),
                                    axis=-1)
            lo = 0.5 * (lo + hi)
        z_proj = lo.reshape(b, s, m_out).astype(z1.dtype, copy=False)
        res[:, t] = z_proj
        if t > 0:
            # Ẑ^tot_{t−1} = r_{t−1} + γ(1 − term_{t−1})Ẑ^proj_t
            z_tot = rew[:, t - 1, :, None] + kp[:, t - 1, None, None] * z_proj


def td_lambda_returns(rewards: torch.Tensor, next_values: torch.Tensor, rho: torch.Tensor,
                      terminated: torch.Tensor, done: torch.Tensor, gamma: float,
                      lam: float) -> torch.Tensor:
    """Expected-value version (the mean of Algorithm 1's mixture): the ρ-weighted λ-return.

    next_values: (B, L, S) Q(s_{t+1}, a'). Returns (B, L, S).
    G_t = mix(Ĝ¹_t, 1 − λ; Ĝ^tot_t, w_tot), with the same recursions as Algorithm 1.
    """
    _check(rewards, next_values, rho, terminated, done, gamma, lam, atoms=False)
    b, l, s = rewards.shape
    dt = next_values.dtype
    rewards = rewards.to(dt)
    keep = (1.0 - terminated.to(dt)) * gamma
    trace = 1.0 - done.to(dt)
    rho = rho.to(dt)
    g1_all = rewards + keep[:, :, None] * next_values            # one-step returns (B, L, S)
    out = torch.empty_like(g1_all)
    with _one_thread(next_values.device):
        _returns_backwards(g1_all, rewards, keep, trace, rho, lam, out)
    return out


def _returns_backwards(g1_all: torch.Tensor, rewards: torch.Tensor, keep: torch.Tensor,
                       trace: torch.Tensor, rho: torch.Tensor, lam: float,
                       out: torch.Tensor) -> None:
    """The time loop of the expected-value recursion, writing G_t into out (B, L, S)."""
    b, l, _ = g1_all.shape
    g_tot = g1_all[:, l - 1]
    w_tot = torch.full((b,), lam, dtype=g1_all.dtype, device=g1_all.device)
    for t in range(l - 1, -1, -1):
        total = (1.0 - lam) + w_tot
        empty = total <= 0.0
        w1 = torch.where(empty, torch.ones_like(w_tot), torch.full_like(w_tot, 1.0 - lam))
        total = torch.where(empty, torch.ones_like(total), total)
        # weighted mean of the mixture
        g = (w1[:, None] * g1_all[:, t] + w_tot[:, None] * g_tot) / total[:, None]
        out[:, t] = g
        if t > 0:
            g_tot = rewards[:, t - 1] + keep[:, t - 1, None] * g
            w_tot = lam * rho[:, t] * trace[:, t - 1] * ((1.0 - lam) + w_tot)


# --------------------------------------------------------------------------------------------
# Literal references (slow; tests only)
# --------------------------------------------------------------------------------------------
def td_lambda_targets_reference(rewards, next_atoms, rho, terminated, done, gamma: float,
                                lam: float, n_target_atoms: int | None = None) -> np.ndarray:
    """Algorithm 1 written out per segment, per signal and per atom (float64 numpy)."""
    r = np.asarray(rewards, dtype=np.float64)
    z = np.asarray(next_atoms, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    term = np.asarray(terminated, dtype=bool)
    done = np.asarray(done, dtype=bool)
    b, l, s, a1 = z.shape
    m_out = a1 if n_target_atoms is None else int(n_target_atoms)
    tol = _tie_tolerance(torch.float64)
    out = np.zeros((b, l, s, m_out))
    for i in range(b):
        for k in range(s):
            def one_step(t: int) -> list[float]:
                return [r[i, t, k] + (0.0 if term[i, t] else gamma) * x for x in z[i, t, k]]
            z_tot = one_step(l - 1)
            w_tot = lam
            for t in range(l - 1, -1, -1):
                z1 = one_step(t)
                w1 = 1.0 - lam
                if w1 + w_tot <= 0.0:
                    w1 = 1.0
                pairs = [(x, w1 / len(z1)) for x in z1] + [(x, w_tot / len(z_tot)) for x in z_tot]
                pairs.sort(key=lambda p: p[0])
                total = w1 + w_tot
                cdf = np.cumsum([p[1] for p in pairs]) / total
                proj = []
                for j in range(m_out):
                    tau = (j + 0.5) / m_out
                    n = 0                        # first atom with CDF ≥ τ
                    while n < len(pairs) - 1 and cdf[n] < tau - tol:
                        n += 1
                    n2 = n                       # first atom with CDF ≥ τ + tol (a tie: next)
                    while n2 < len(pairs) - 1 and cdf[n2] < tau + tol:
                        n2 += 1
                    proj.append(0.5 * (pairs[n][0] + pairs[n2][0]))
                out[i, t, k] = proj
                if t > 0:
                    z_tot = [r[i, t - 1, k] + (0.0 if term[i, t - 1] else gamma) * x
                             for x in proj]
                    w_tot = lam * rho[i, t] * (0.0 if done[i, t - 1] else 1.0) * (1 - lam + w_tot)
    return out


def td_lambda_returns_reference(rewards, next_values, rho, terminated, done, gamma: float,
                                lam: float) -> np.ndarray:
    """ρ-weighted λ-return written out per segment and signal (float64 numpy)."""
    r = np.asarray(rewards, dtype=np.float64)
    q = np.asarray(next_values, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    term = np.asarray(terminated, dtype=bool)
    done = np.asarray(done, dtype=bool)
    b, l, s = r.shape
    out = np.zeros((b, l, s))
    for i in range(b):
        for k in range(s):
            g_tot = r[i, l - 1, k] + (0.0 if term[i, l - 1] else gamma) * q[i, l - 1, k]
            w_tot = lam
            for t in range(l - 1, -1, -1):
                g1 = r[i, t, k] + (0.0 if term[i, t] else gamma) * q[i, t, k]
                w1 = 1.0 - lam
                if w1 + w_tot <= 0.0:
                    w1 = 1.0
                g = (w1 * g1 + w_tot * g_tot) / (w1 + w_tot)
                out[i, t, k] = g
                if t > 0:
                    g_tot = r[i, t - 1, k] + (0.0 if term[i, t - 1] else gamma) * g
                    w_tot = lam * rho[i, t] * (0.0 if done[i, t - 1] else 1.0) * (1 - lam + w_tot)
    return out
