"""``algo: apg``: first-order policy optimisation through the differentiable vector env.

Analytic policy gradients with truncated windows. N copies of the torch vector env
(``differentiable=True``) run the deterministic actor for ``window`` steps; the loss is the
negative mean over copies of the window's discounted reward,

    L = -1/(N H) sum_i [ sum_{k<H} gamma^k r_ik + gamma^H V(s_iH) ],

and its gradient flows back through the rewards, the kinematics (dhkin's FK) and the joint
dynamics into every actor parameter. The joint-limit clip passes the gradient straight through
by default (``clip_gradient: straight_through``: the values are clipped, the gradient is the
identity's), so a joint resting on its limit still tells the actor which way it pushes. After
each update the env state is detached (:meth:`~dhkin_envs.vector.TaskVectorEnv.detach_state`)
and the next window carries on from it: episodes run whole, only the gradient is truncated.

With ``critic: true`` the term V(s_H) is a learned value (SHAC, Xu et al. 2022): an MLP on
the normalised observation, trained after every actor step on TD(lambda) targets of the window
(a Polyak-averaged target critic bootstraps them), and it closes the windows once
``critic_start`` env steps have passed (a young critic's gradient misleads the actor); without
it the window's rewards are all. A
copy whose episode ends inside a window is reset by the env (same-step autoreset); a time-limit
end bootstraps with the value of its final observation, and its next episode starts a new
discount chain.

The run is a :class:`~dhkin_train.run.RunDir` like the SB3 algorithms': config, env spec,
versions, seed, TensorBoard and ``metrics.csv`` (through SB3's logger), periodic atomic
checkpoints, the best model by evaluation, ``--resume``. Evaluation runs the run's seeded
evaluation episodes (episode j reset with ``evaluation.seed + j``) as one batch of the vector
env, without gradients: the same episodes :func:`~dhkin_train._episodes.run_episodes` plays one
by one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode

from ._apg_config import APGParams
from ._apg_model import APGModel, APGPolicy
from ._callbacks import better
from ._metrics import Clock, MetricsCSV
from .config import ConfigError, TrainConfig
from .run import RunDir

__all__ = [
    "APGTrainer",
    "Window",
    "evaluate_vector",
    "load_apg_policy",
    "resume_apg",
    "train_apg",
    "window_loss",
]

_LOG_EVERY = 10
"""Windows between ``metrics.csv`` rows (their losses are averaged)."""

_CRITIC_MINIBATCHES = 4


def _make_vec(cfg: TrainConfig, p: APGParams, n: int, differentiable: bool) -> Any:
    return gym.make_vec(
        cfg.env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        differentiable=differentiable,
        clip_gradient=p.clip_gradient,
        device=p.device,
        **cfg.env_kwargs,
    )


@torch.no_grad()
def evaluate_vector(
    actor: torch.nn.Module, cfg: TrainConfig, p: APGParams
) -> dict[str, float | np.ndarray]:
    """Play the config's evaluation episodes as one batch of the vector env.

    Episode j is reset with ``evaluation.seed + j`` (copy j of a vector env reset with that
    seed), deterministic actions; success is ``is_success`` at the episode's final step, at
    ``evaluation.tolerance`` when set.

    Returns:
        ``success_rate``, ``mean_return`` and ``final_pos_err`` ((E,) m, NaN without it).
    """
    ev = cfg.evaluation
    envs = _make_vec(cfg, p, ev.episodes, differentiable=False)
    if ev.tolerance is not None:
        envs.unwrapped.success_tolerance = ev.tolerance
    obs, _ = envs.reset(seed=ev.seed)
    E = ev.episodes
    done = torch.zeros(E, dtype=torch.bool)
    success = torch.zeros(E, dtype=torch.bool)
    returns = torch.zeros(E, dtype=torch.float64)
    err = torch.full((E,), float("nan"), dtype=torch.float64)
    while not bool(done.all()):
        obs, r, term, trunc, info = envs.step(actor(obs))
        returns += torch.where(done, 0.0, r.double().cpu())
        ended = (term | trunc).cpu() & ~done
        if bool(ended.any()):
            fin = info["final_info"]
            success |= ended & fin["is_success"].cpu()
            if "pos_err" in fin:
                err = torch.where(ended, fin["pos_err"].double().cpu(), err)
            done |= ended
    envs.close()
    return {
        "success_rate": float(success.double().mean()),
        "mean_return": float(returns.mean()),
        "final_pos_err": err.numpy(),
    }


@dataclass
class Window:
    """What a window recorded (detached), for the critic's targets.

    Attributes:
        obs: H + 1 raw observations (N, obs): the window's start, then after each step (the
            next episode's first where an episode ended).
        rewards: H rewards (N,).
        ends: H pairs ``(ended, bootstrap)`` (N,) bool: the episode ended at that step, and it
            ended by the time limit (its final observation's value counts).
        finals: H final observations (N, obs) where some episode ended at that step, else None.
    """

    obs: list[torch.Tensor] = field(default_factory=list)
    rewards: list[torch.Tensor] = field(default_factory=list)
    ends: list[tuple[torch.Tensor, torch.Tensor]] = field(default_factory=list)
    finals: list[torch.Tensor | None] = field(default_factory=list)


def window_loss(
    actor: Callable[[torch.Tensor], torch.Tensor],
    envs: Any,
    obs: torch.Tensor,
    window: int,
    gamma: float,
    value: Callable[[torch.Tensor], torch.Tensor] | None = None,
    on_step: Callable[[torch.Tensor, torch.Tensor, dict[str, Any]], None] | None = None,
) -> tuple[torch.Tensor, Window]:
    """The APG loss of one window, with the graph through the env's differentiable steps.

    ``L = -1/(N H) sum_i [sum_k gamma^k r_ik + gamma^H V(s_iH)]``; an episode that ends inside
    the window adds ``gamma^(k+1) V(final obs)`` for a time-limit end (nothing for a
    termination) and its next episode starts a new discount chain.

    Args:
        actor: Raw observations (N, obs) to actions (N, n).
        envs: A differentiable vector env in ``SAME_STEP`` autoreset mode, already reset.
        obs: Its current observations (N, obs).
        window: H, steps.
        gamma: Discount.
        value: The critic on raw observations (N, obs) -> (N,), or None (rewards only).
        on_step: Called after each step with ``(reward, ended, info)``.

    Returns:
        ``(loss, record)``: the scalar loss and the window's detached record.
    """
    N = obs.shape[0]
    ret = obs.new_zeros(N)
    disc = obs.new_ones(N)
    rec = Window(obs=[obs.detach()])
    ended = torch.zeros(N, dtype=torch.bool, device=obs.device)
    for _ in range(window):
        obs, reward, term, trunc, info = envs.step(actor(obs))
        ret = ret + disc * reward
        ended = term | trunc
        final: torch.Tensor | None = None
        if bool(ended.any()):
            final = info["final_obs"]
            if value is not None:
                boot = torch.where(trunc & ~term, value(final), 0.0)
                ret = ret + torch.where(ended, disc * gamma * boot, 0.0)
            disc = torch.where(ended, torch.ones_like(disc), disc * gamma)
        else:
            disc = disc * gamma
        if on_step is not None:
            on_step(reward, ended, info)
        rec.obs.append(obs.detach())
        rec.rewards.append(reward.detach())
        rec.ends.append((ended.detach(), (trunc & ~term).detach()))
        rec.finals.append(None if final is None else final.detach())
    if value is not None:
        ret = ret + torch.where(ended, 0.0, disc * value(obs))
    return -ret.mean() / window, rec


class APGTrainer:
    """The APG loop over a run folder (see the module docstring).

    Args:
        cfg: The config (``algo: apg``).
        run: The run folder.
        model: The model (fresh, or loaded from a checkpoint).
        env_seed: Seed of the training envs' first reset (copy i gets ``env_seed + i``).
        clock: The run's wall clock.
        best: The best evaluation score so far, or None.
    """

    def __init__(
        self,
        cfg: TrainConfig,
        run: RunDir,
        model: APGModel,
        env_seed: int,
        clock: Clock,
        best: dict[str, Any] | None,
    ) -> None:
        self.cfg, self.run, self.model, self.clock, self.best = cfg, run, model, clock, best
        self.p = APGParams.of(cfg.hyperparams)
        self.lr = self.p.lr_schedule()
        self.envs = _make_vec(cfg, self.p, cfg.n_envs, differentiable=True)
        obs, _ = self.envs.reset(seed=env_seed)
        self.obs: torch.Tensor = obs.detach()
        self.model.normalizer.update(self.obs)
        N = cfg.n_envs
        self.ep_return = torch.zeros(N, dtype=torch.float64)
        self.ep_returns: list[float] = []
        self.ep_success: list[bool] = []
        self.last_eval = -1
        f, e = cfg.checkpoint_freq, cfg.evaluation.frequency
        n = model.num_timesteps
        self.next_checkpoint = (n // f + 1) * f if f else -1
        self.next_eval = (n // e + 1) * e if e else -1
        self._acc: dict[str, list[float]] = {}

    # -- one update ------------------------------------------------------------------------
    def _value(self, obs: torch.Tensor, target: bool = False) -> torch.Tensor:
        m = self.model
        critic = m.critic_target if target else m.critic
        assert critic is not None
        return critic(m.normalizer(obs))

    def window(self) -> dict[str, float]:
        """Roll ``window`` steps, step the actor (and the critic); returns the window's losses."""
        m, p, envs = self.model, self.p, self.envs
        H, N = p.window, self.cfg.n_envs
        use_critic = m.critic is not None
        loss, rec = window_loss(
            m.actor,
            envs,
            self.obs,
            H,
            p.gamma,
            self._value if use_critic and m.num_timesteps >= p.critic_start else None,
            on_step=self._on_step,
        )
        obs = rec.obs[-1]
        m.actor_opt.zero_grad(set_to_none=True)
        loss.backward()
        params = list(m.actor.net.parameters())
        if p.max_grad_norm is not None:
            grad_norm = torch.nn.utils.clip_grad_norm_(params, p.max_grad_norm)
        else:
            grad_norm = torch.linalg.vector_norm(
                torch.stack(
                    [torch.linalg.vector_norm(q.grad) for q in params if q.grad is not None]
                )
            )
        lr = self.lr(1.0 - m.num_timesteps / self.cfg.n_timesteps)
        for group in m.actor_opt.param_groups:
            group["lr"] = lr
        skipped = not bool(torch.isfinite(grad_norm))
        if not skipped:  # a non-finite gradient (a singular pose) skips the step
            m.actor_opt.step()
        envs.detach_state()
        self.obs = obs.detach()
        m.num_timesteps += N * H
        m.n_updates += 1
        out = {
            "train/actor_loss": float(loss.detach()),
            "train/grad_norm": float(grad_norm),
            "train/learning_rate": lr,
            "train/skipped_updates": float(skipped),
        }
        if use_critic:
            out["train/critic_loss"] = self._critic_update(rec)
        m.normalizer.update(torch.cat(rec.obs[1:]))
        return out

    def _critic_update(self, rec: Window) -> float:
        """Fit the critic to TD(lambda) targets of the window, then Polyak the target critic."""
        m, p = self.model, self.p
        assert m.critic is not None and m.critic_target is not None and m.critic_opt is not None
        rec_obs, rec_rew, rec_end, rec_final = rec.obs, rec.rewards, rec.ends, rec.finals
        gamma, lam, H = p.gamma, p.td_lambda, len(rec_rew)
        with torch.no_grad():
            G = self._value(rec_obs[H], target=True)
            targets = [G] * H
            for k in reversed(range(H)):
                ended, boot = rec_end[k]
                next_v = self._value(rec_obs[k + 1], target=True)
                final = rec_final[k]
                if final is not None:
                    v_final = torch.where(boot, self._value(final, target=True), 0.0)
                    next_v = torch.where(ended, v_final, next_v)
                    G = torch.where(ended, next_v, G)
                G = rec_rew[k] + gamma * ((1.0 - lam) * next_v + lam * G)
                targets[k] = G
            x = m.normalizer(torch.cat(rec_obs[:H]))
            y = torch.cat(targets)
        losses = []
        for _ in range(p.critic_iterations):
            perm = torch.randperm(x.shape[0], device=x.device)
            for idx in perm.chunk(_CRITIC_MINIBATCHES):
                loss = torch.mean((m.critic(x[idx]) - y[idx]) ** 2)
                m.critic_opt.zero_grad(set_to_none=True)
                loss.backward()
                m.critic_opt.step()
                losses.append(float(loss.detach()))
        with torch.no_grad():
            for t, s in zip(m.critic_target.parameters(), m.critic.parameters(), strict=True):
                t.lerp_(s, p.critic_tau)
        return float(np.mean(losses))

    def _on_step(self, reward: torch.Tensor, ended: torch.Tensor, info: dict[str, Any]) -> None:
        if bool(ended.any()):
            self._episode_ends(reward, ended, info)
        self.ep_return += reward.detach().double().cpu()

    def _episode_ends(
        self, reward: torch.Tensor, ended: torch.Tensor, info: dict[str, Any]
    ) -> None:
        rows = torch.nonzero(ended.cpu()).flatten()
        done_ret = self.ep_return + reward.detach().double().cpu()
        succ = info["final_info"]["is_success"].cpu()
        for i in rows.tolist():
            self.ep_returns.append(float(done_ret[i]))
            self.ep_success.append(bool(succ[i]))
        self.ep_return[rows] = -reward.detach().double().cpu()[rows]  # += below makes it 0
        del self.ep_returns[:-1000], self.ep_success[:-1000]

    # -- the run ---------------------------------------------------------------------------
    def evaluate(self, logger: Any) -> dict[str, Any]:
        """Evaluate now, log ``eval/*``, and save the best model if this one beats it."""
        m = self.model
        res = evaluate_vector(m.actor, self.cfg, self.p)
        score = {
            "success_rate": res["success_rate"],
            "mean_return": res["mean_return"],
            "episodes": self.cfg.evaluation.episodes,
            "num_timesteps": int(m.num_timesteps),
        }
        self.last_eval = int(m.num_timesteps)
        logger.record("eval/success_rate", res["success_rate"])
        logger.record("eval/mean_return", res["mean_return"])
        logger.dump(m.num_timesteps)
        if better(score, self.best):
            self.best = score
            self.run.save_best(m, None, score)
        return score

    def checkpoint(self) -> None:
        """Write a checkpoint now."""
        state = {
            "num_timesteps": int(self.model.num_timesteps),
            "wall_time_s": self.clock.now(),
            "best": self.best,
        }
        self.run.save_checkpoint(self.model, None, state)

    def _log(self, logger: Any, stats: dict[str, float], flush: bool) -> None:
        for k, v in stats.items():
            self._acc.setdefault(k, []).append(v)
        if not flush:
            return
        for k, vs in self._acc.items():
            logger.record(k, float(np.sum(vs) if k == "train/skipped_updates" else np.mean(vs)))
        self._acc = {}
        if self.ep_returns:
            logger.record("rollout/ep_rew_mean", float(np.mean(self.ep_returns[-100:])))
            logger.record("rollout/success_rate", float(np.mean(self.ep_success[-100:])))
        logger.record("train/n_updates", self.model.n_updates)
        logger.dump(self.model.num_timesteps)

    def learn(self, progress_bar: bool) -> None:
        """Train to ``n_timesteps``, then evaluate (if not just done) and checkpoint."""
        from stable_baselines3.common.logger import Logger, TensorBoardOutputFormat

        metrics = MetricsCSV(self.run.metrics_file, "apg", self.clock)
        tb = TensorBoardOutputFormat(str(self.run.tb_dir))
        logger = Logger(folder=str(self.run.tb_dir), output_formats=[tb, metrics])
        bar = None
        if progress_bar:
            from tqdm.auto import tqdm  # type: ignore[import-untyped]

            bar = tqdm(total=self.cfg.n_timesteps, initial=self.model.num_timesteps, unit="step")
        m, cfg = self.model, self.cfg
        try:
            windows = 0
            while m.num_timesteps < cfg.n_timesteps:
                before = m.num_timesteps
                stats = self.window()
                windows += 1
                self._log(logger, stats, flush=windows % _LOG_EVERY == 0)
                if bar is not None:
                    bar.update(m.num_timesteps - before)
                n = m.num_timesteps
                if self.next_eval > 0 and n >= self.next_eval:
                    self.evaluate(logger)
                    e = cfg.evaluation.frequency
                    self.next_eval = (n // e + 1) * e
                if self.next_checkpoint > 0 and n >= self.next_checkpoint:
                    self.checkpoint()
                    f = cfg.checkpoint_freq
                    self.next_checkpoint = (n // f + 1) * f
            if cfg.evaluation.frequency > 0 and self.last_eval != m.num_timesteps:
                self.evaluate(logger)
            self.checkpoint()
        finally:
            if bar is not None:
                bar.close()
            logger.close()
            self.envs.close()


def _new_model(cfg: TrainConfig, p: APGParams) -> APGModel:
    single = gym.make(cfg.env_id, **cfg.env_kwargs)
    try:
        obs_space, act_space = single.observation_space, single.action_space
    finally:
        single.close()
    if not isinstance(obs_space, gym.spaces.Box) or not isinstance(act_space, gym.spaces.Box):
        raise ConfigError(f"{cfg.source}: env_id: apg needs flat Box observations and actions")
    norm = cfg.normalize
    return APGModel(
        obs_space,
        act_space,
        p.policy_kwargs,
        p.critic_kwargs if p.critic else None,
        (norm is not None and norm.norm_obs, 10.0 if norm is None else norm.clip_obs),
        float(p.lr_schedule()(1.0)),
        p.critic_learning_rate,
    ).to(p.device)


def train_apg(cfg: TrainConfig, run_dir: str | Path, progress_bar: bool = True) -> RunDir:
    """Train an ``algo: apg`` config into a new run folder.

    Args:
        cfg: The validated config.
        run_dir: The run folder; it must not exist or be empty.
        progress_bar: Show a progress bar (tqdm).

    Returns:
        The run folder.
    """
    from .train import _env_spec

    run = RunDir.create(run_dir, cfg.to_dict(), _env_spec(cfg))
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    p = APGParams.of(cfg.hyperparams)
    model = _new_model(cfg, p)
    APGTrainer(cfg, run, model, cfg.seed, Clock(), None).learn(progress_bar)
    return run


def resume_apg(run: RunDir, cfg: TrainConfig, progress_bar: bool = True) -> RunDir:
    """Continue an APG run from its last complete checkpoint (see :func:`~.train.resume`).

    The envs are re-seeded with ``seed + step`` and the episodes in flight at the checkpoint
    are dropped (new ones start), so a resumed run is not bit-identical to an uninterrupted
    one; the networks, the optimisers, the normalisation statistics and the step count are
    restored.
    """
    run.remove_partial()
    ck = run.latest_checkpoint()
    if ck is None:
        raise ConfigError(f"{run.path}: checkpoints: no complete checkpoint to resume from")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed + ck.step)
    p = APGParams.of(cfg.hyperparams)
    model = APGModel.load(ck.model, p.device)
    run.truncate_metrics(ck.step)
    run.record_resume(ck)
    best = run.best_score() or ck.state.get("best")
    clock = Clock(ck.state.get("wall_time_s", 0.0))
    APGTrainer(cfg, run, model, cfg.seed + ck.step, clock, best).learn(progress_bar)
    return run


def load_apg_policy(folder: Path) -> APGPolicy:
    """The policy of an APG model folder (``model.zip`` of a checkpoint or ``best``)."""
    return APGPolicy(APGModel.load(folder / "model.zip"), folder)
