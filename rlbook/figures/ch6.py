r"""Chapter 6 (thesis pp.47-65): eligibility traces and the sigmoidal credit assignment.

========  =========================================================================================
6.1       the lambda-return's credit assignment distribution f(n) = (1 - lambda) lambda^(n-1) for
          lambda = 0.7, 0.75, ..., 0.95 (``fig_6_1``)
6.4       the normalised sigmoidal CAD G_hat(n - 1; lambda, theta) and the credit its trace carries,
          against the lambda trace (``fig_6_4``, ``sigmoid_credit``, ``geometric_fit``)
6.5       the forward and the backward view: the weight matrix of both, and the measured
          differences on random episodes (``equivalence_check``, ``fig_6_5``)
6.6       a lambda sweep of SARSA(lambda) with replacing traces and Max-Boltzmann exploration on a
          random 15x15 maze (``lambda_sweep``, ``fig_6_6``)
6.7       the delayed-reward hill, its three drains and the credit each trace gives the route's
          steps when the fuel is reached (``fig_6_7``, ``route_credit``)
6.8       SARSA(lambda, theta) and Q(lambda, theta) against SARSA(lambda), Q(lambda) and Q-learning
          on the hill (``hill_experiment``, ``fig_6_8``)
6.9       accumulating, replacing and aggressive replacing traces, SARSA(0.9) on the 15x15 maze
          (``trace_rules``, ``fig_6_9``)
6.10      Watkins Q(lambda) with and without the delta == 0 check on a random 10x10 maze with the
          binary reward, cost counted in value updates (``delta_check``, ``fig_6_10``)
========  =========================================================================================

What the readings are and why (the extracted text lost digits and minus signs; the notebook says
the same next to each figure):

* the thesis's standard settings (sec. 3.2): alpha = 0.2, gamma = 0.99, the standard reward; the
  hill's gamma is 1 (the problem library's setting: no step cost, nothing to discount);
* fig 6.6: Max-Boltzmann with epsilon = 0.5 and T = 15 ("epsilon = .5", "T = 15"), replacing traces,
  SARSA(lambda) for lambda in {0.5, 0.7, 0.8, 0.9, 0.95, 0.99}; 1,000 episodes and 100 runs
  ("1 runs": 10 or 100; the later phase in which lambda = 0.8 leads needs a few hundred episodes);
* fig 6.8: theta = 4 and the sigmoidal lambda in {-1, -5, -10, -100} (the legend's "1, 5, 1, 1";
  the library caps lambda at -50, which stands in for -100: from |lambda| = 10 on the CAD is a step
  to within 5e-5); SARSA(lambda) 0.6-0.9, Q(lambda) 0.5-0.7 and Q-learning; Max-Boltzmann
  exploration as in fig 6.6 (the text does not name the hill's strategy); 1,000 episodes (the
  accumulated-reward axis is scaled by 10^4);
* fig 6.9: SARSA(0.9), 100 runs of 200 episodes ("1 runs of 2 episodes"), Max-Boltzmann as in 6.6;
* fig 6.10: Watkins Q(0.9), epsilon-greedy 0.1, 100 episodes on the 10x10 maze ("1x1").

Every thesis figure above has its findings registered with ``replication.findings`` (the
``*_findings`` functions at the end; fig 6.9's combine the main run and an alpha sensitivity run,
``trace_rule_study``): the chapter shows them with ``rl.figures.verdicts("6.6", sweep)``, the
replication report at the thesis's scale.

Everything these functions return is deterministic (seeded); CPU time is never used.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import plot
from ..agents import credit
from ..agents.traces import normalised_sigmoid_cad, sigmoid_cad
from ..worlds import problems
from . import colours, new_figure, recipe
from .replication import Finding, findings, judge, no, partly, yes

__all__ = [
    "CAD_LAMBDAS",
    "SIGMOID_SETTINGS",
    "lambda_credit",
    "sigmoid_credit",
    "normalisation_constant",
    "geometric_fit",
    "fig_6_1",
    "fig_6_4",
    "trace_episode",
    "EquivalenceCheck",
    "equivalence_check",
    "weight_matrix",
    "fig_6_5",
    "SWEEP_LAMBDAS",
    "MAX_BOLTZMANN_6",
    "STANDARD",
    "lambda_sweep",
    "window_means",
    "takes_lead",
    "fig_6_6",
    "HILL",
    "HILL_THETA",
    "HILL_SIGMOID_LAMBDAS",
    "HILL_SARSA_LAMBDAS",
    "HILL_Q_LAMBDAS",
    "HILL_CHECKPOINTS",
    "hill_world",
    "hill_points",
    "hill_agents",
    "prefers_fuel",
    "HillExperiment",
    "hill_experiment",
    "route_credit",
    "fig_6_7",
    "fig_6_8",
    "TRACE_RULES",
    "trace_rules",
    "TraceRuleStudy",
    "trace_rule_study",
    "fig_6_9",
    "delta_check",
    "fig_6_10",
    "smoothed",
]


# =============================================================================================
# Figs 6.1 and 6.4: two credit assignment distributions
# =============================================================================================
CAD_LAMBDAS = (0.7, 0.75, 0.8, 0.85, 0.9, 0.95)  # fig 6.1: "6 lambda values [.7, .75, .8, .., .95]"

#: Fig 6.4's curves: one colour per theta, several lambda each (the thesis's values are lost).
SIGMOID_SETTINGS = {0.0: (-0.3, -1.0, -5.0), 3.0: (-0.3, -1.0, -5.0), 6.0: (-0.3, -1.0, -5.0)}


def lambda_credit(lam, n) -> np.ndarray:
    """The credit a lambda trace still carries m = 0, 1, ..., n-1 steps after its visit: lambda^m
    (gamma = 1). It is the weight the lambda-return gives to the rewards m steps later, the tail
    sum of the CAD f."""
    return float(lam) ** np.arange(n)


def sigmoid_credit(lam, theta, n) -> np.ndarray:
    """The credit a sigmoidal trace carries m = 0, 1, ..., n-1 steps after its visit (gamma = 1):
    1 - sum_{p < m} G_hat(p), the part of the CAD not yet used up (eq. 6.24), clipped at 0."""
    G = normalised_sigmoid_cad(lam, theta)
    G = np.concatenate([G, np.zeros(max(0, n - G.size))])[:n]
    return np.maximum(1.0 - np.concatenate([[0.0], np.cumsum(G)[:-1]]), 0.0)  # no -1e-17 from rounding


def normalisation_constant(lam, theta) -> float:
    """C_N = sum_{k >= 0} G_sig(k; lambda, theta), the sum that normalises the CAD (eq. 6.7)."""
    return float(sigmoid_cad(lam, theta, 1)[0] / normalised_sigmoid_cad(lam, theta)[0])


def geometric_fit(curve) -> float:
    """The lambda whose trace lambda^m (m = 0, 1, ...) is closest to ``curve`` in least squares."""
    curve = np.asarray(curve, dtype=np.float64)
    m = np.arange(curve.size)
    grid = np.linspace(0.0, 1.0, 10001)
    err = ((grid[:, None] ** m[None, :] - curve[None, :]) ** 2).sum(axis=1)
    return float(grid[int(np.argmin(err))])


@recipe("6.1")
def fig_6_1(lams=CAD_LAMBDAS, n=30):
    """Fig 6.1: the lambda-return's credit assignment distribution f(n) = (1 - lambda) lambda^(n-1)
    for lambda = 0.7 ... 0.95, on a linear and a log axis."""
    fig, (left, right) = new_figure(1, 2, figsize=(11, 3.8))
    x = np.arange(1, n + 1)
    for lam, colour in zip(lams, colours(len(lams))):
        f = credit.lambda_cad(lam, n)
        for ax in (left, right):
            ax.plot(x, f, ".-", color=colour, label=f"lambda = {lam:g}")
    left.set_ylabel("normalised weight f(n) of the n-step return")
    right.set_ylabel("f(n), log scale")
    right.set_yscale("log")
    for ax in (left, right):
        ax.set_xlabel("n (steps from the update to the reward; n-step return)")
        ax.grid(True, alpha=0.3)
    left.legend(fontsize="small")
    left.set_title("linear: a larger lambda flattens the distribution", fontsize="medium")
    right.set_title("log: each step back multiplies the weight by lambda", fontsize="medium")
    fig.suptitle("Fig 6.1: the lambda CAD, f(n) = (1 - lambda) lambda^(n-1); every curve sums to 1")
    return fig


@recipe("6.4")
def fig_6_4(settings=None, n=16, compare=((-0.6, 3.0),)):
    """Fig 6.4: the normalised sigmoidal CAD G_hat(n - 1; lambda, theta), one colour per theta,
    one line style per lambda; right, the credit the trace carries against lambda traces, with
    the geometric fit of the ``compare`` settings (the thesis's "TD(-.6, 3) ~ TD(.95)")."""
    settings = SIGMOID_SETTINGS if settings is None else settings
    fig, (left, right) = new_figure(1, 2, figsize=(12, 4.2))
    x = np.arange(1, n + 1)
    styles = ["-", "--", "-.", ":"]
    palette = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for (theta, lams), colour in zip(settings.items(), palette):
        for lam, style in zip(lams, styles):
            G = normalised_sigmoid_cad(lam, theta)
            G = np.concatenate([G, np.zeros(max(0, n - G.size))])[:n]
            left.plot(x, G, style, color=colour, marker=".", label=f"theta = {theta:g}, lambda = {lam:g}")
    left.set_xlabel("n (the n-step return; G_hat is read at n - 1)")
    left.set_ylabel("normalised weight G_hat(n - 1)")
    left.set_title("sigmoidal CAD: theta moves the drop, |lambda| its steepness", fontsize="medium")
    left.legend(fontsize="x-small", ncol=2)
    m = np.arange(n)
    for lam, colour in ((0.95, "black"), (0.8, "gray")):
        right.plot(m, lambda_credit(lam, n), "-", color=colour, lw=2, alpha=0.6, label=f"TD({lam:g}): lambda^m")
    for (lam, theta), colour in zip(compare, ("tab:orange", "tab:purple", "tab:green")):
        c = sigmoid_credit(lam, theta, n)
        fit = geometric_fit(c[:8])
        right.plot(m, c, "o-", color=colour, label=f"TD({lam:g}, {theta:g}): 1 - sum G_hat")
        right.plot(m, lambda_credit(fit, n), ":", color=colour, lw=2, label=f"its closest lambda trace: TD({fit:.2f})")
    right.set_xlabel("m (steps since the pair was visited)")
    right.set_ylabel("credit the trace carries (gamma = 1)")
    right.set_title("the trace: what a reward m steps later gives the pair", fontsize="medium")
    right.legend(fontsize="x-small")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    fig.suptitle("Fig 6.4: the sigmoidal CAD G_sig(t; lambda, theta) = 1 / (1 + exp(-lambda (t - theta))), normalised")
    return fig


# =============================================================================================
# Fig 6.5: forward view = backward view (sec. 6.3), and where the sigmoidal derivation approximates
# =============================================================================================
def trace_episode(rng, n_states, T, revisits=True):
    """A random episode of ``T`` steps ``(s, r, s2)`` with Gaussian rewards; without revisits every
    state appears once (``n_states`` > T)."""
    states = rng.integers(0, n_states, size=T + 1) if revisits else rng.permutation(n_states)[: T + 1]
    return [(int(states[t]), float(rng.normal()), int(states[t + 1])) for t in range(T)]


@dataclass
class EquivalenceCheck:
    """Per comparison, per random episode: the largest difference of the two views' updates and the
    relative gap (||backward - forward|| / ||forward||, on the update vectors)."""

    max_abs: dict = field(default_factory=dict)  # name -> (episodes,) array
    relative: dict = field(default_factory=dict)  # name -> (episodes,) array
    tail_residual: float = 0.0  # max | (backward - literal) - alpha (1 - W) R^MC | over the visits
    settings: dict = field(default_factory=dict)
    sigmoid: dict = field(default_factory=dict)  # name -> (episodes,) index into settings["sigmoid"]

    def table(self) -> list:
        """``(name, worst |diff|, median relative gap)`` per comparison."""
        return [(n, float(self.max_abs[n].max()), float(np.median(self.relative[n]))) for n in self.max_abs]

    def by_setting(self, name) -> dict:
        """For a sigmoidal comparison: ``{(lambda, theta): (episodes, worst |diff|, median relative
        gap)}``."""
        out = {}
        for i, setting in enumerate(self.settings["sigmoid"]):
            pick = self.sigmoid[name] == i
            if pick.any():
                out[setting] = (
                    int(pick.sum()),
                    float(self.max_abs[name][pick].max()),
                    float(np.median(self.relative[name][pick])),
                )
        return out


SIGMOID_CHECKS = ((-1.0, 4.0), (-0.5, 0.0), (-5.0, 4.0), (-0.6, 3.0), (-0.1, 10.0))


def equivalence_check(episodes=200, *, max_T=20, alpha=0.1, seed=0, sigmoid=SIGMOID_CHECKS) -> EquivalenceCheck:
    """The offline forward and backward views on random episodes (``rlbook.agents.credit``):

    * ``"TD(lambda) vs lambda-return"``: accumulating traces, revisits allowed, lambda in
      {0, 1, U(0, 1)}, gamma 1 or U(0.05, 1): the proof of sec. 6.3, exact;
    * ``"replacing TD(lambda) vs lambda-return"``: the same with replacing traces (not equal when a
      state is revisited);
    * ``"TD(lambda,theta) vs tail-to-MC return"``: no revisits, each (lambda, theta) of ``sigmoid``:
      exact (the return the derivation (6.20)-(6.21) implements);
    * ``"TD(lambda,theta) vs eq. 6.8 as printed"``: the same against the literal sigmoidal return;
      the gap is alpha (1 - W) R^MC per visit (``tail_residual`` is what is left of it);
    * ``"TD(lambda,theta) vs tail-to-MC, revisits"``: the backward view with revisits.
    """
    rng = np.random.default_rng(seed)
    out = EquivalenceCheck(settings=dict(episodes=episodes, max_T=max_T, alpha=alpha, seed=seed, sigmoid=sigmoid))
    names = (
        "TD(lambda) vs lambda-return",
        "replacing TD(lambda) vs lambda-return",
        "TD(lambda,theta) vs tail-to-MC return",
        "TD(lambda,theta) vs eq. 6.8 as printed",
        "TD(lambda,theta) vs tail-to-MC, revisits",
    )
    rows = {n: ([], [], []) for n in names}

    def add(name, V, backward, forward, which=-1):
        b, f = backward - V, forward - V
        rows[name][0].append(float(np.abs(b - f).max()))
        rows[name][1].append(float(np.linalg.norm(b - f) / max(np.linalg.norm(f), 1e-300)))
        rows[name][2].append(which)

    residual = 0.0
    for _ in range(episodes):
        T = int(rng.integers(1, max_T + 1))
        gamma = 1.0 if rng.random() < 0.5 else float(rng.uniform(0.05, 1.0))
        # lambda traces, revisits (7 states)
        episode = trace_episode(rng, 7, T)
        V = rng.normal(size=7)
        lam = float(rng.choice([0.0, 1.0, rng.uniform()]))
        forward = credit.offline(episode, V, alpha, credit.lambda_returns(episode, V, lam, gamma))
        add(names[0], V, credit.td_lambda(episode, V, alpha, lam, gamma), forward)
        if len({s for s, _, _ in episode}) < T:  # only episodes with a revisit can tell the rules apart
            add(names[1], V, credit.td_lambda(episode, V, alpha, lam, gamma, trace="replacing"), forward)
        # sigmoidal traces
        which = int(rng.integers(len(sigmoid)))
        lam_s, theta = sigmoid[which]
        episode = trace_episode(rng, 2 * max_T + 2, T, revisits=False)
        V = rng.normal(size=2 * max_T + 2)
        backward = credit.td_lambda_theta(episode, V, alpha, lam_s, theta, gamma)
        tail = credit.offline(episode, V, alpha, credit.sigmoid_returns(episode, V, lam_s, theta, gamma, tail="mc"))
        literal = credit.offline(
            episode, V, alpha, credit.sigmoid_returns(episode, V, lam_s, theta, gamma, tail="literal")
        )
        add(names[2], V, backward, tail, which)
        add(names[3], V, backward, literal, which)
        G = normalised_sigmoid_cad(lam_s, theta)
        for t, (s, _, _) in enumerate(episode):
            left = T - t
            missing = 1.0 - G[:left].sum()
            mc = credit.n_step_return(episode, V, t, left, gamma)
            residual = max(residual, abs((backward[s] - literal[s]) - alpha * missing * mc))
        episode = trace_episode(rng, 6, T)
        if len({s for s, _, _ in episode}) < T:
            V = rng.normal(size=6)
            backward = credit.td_lambda_theta(episode, V, alpha, lam_s, theta, gamma)
            tail = credit.offline(episode, V, alpha, credit.sigmoid_returns(episode, V, lam_s, theta, gamma, tail="mc"))
            add(names[4], V, backward, tail, which)
    out.max_abs = {n: np.array(rows[n][0]) for n in names}
    out.relative = {n: np.array(rows[n][1]) for n in names}
    out.sigmoid = {n: np.array(rows[n][2], dtype=np.int64) for n in names[2:]}
    out.tail_residual = residual
    return out


def weight_matrix(T, *, lam=None, theta=None, gamma=1.0) -> np.ndarray:
    """The weight of delta_k in the offline update of the state visited at t (rows t, columns k):
    (gamma lambda)^(k - t) for TD(lambda) (eq. 6.17), gamma^(k - t) (1 - sum_{p < k-t} G_hat(p))
    for TD(lambda, theta) (eq. 6.22, ``theta`` given); 0 below the diagonal."""
    W = np.zeros((T, T))
    for t in range(T):
        for k in range(t, T):
            if theta is None:
                W[t, k] = (gamma * lam) ** (k - t)
            else:
                W[t, k] = gamma ** (k - t) * sigmoid_credit(lam, theta, k - t + 1)[-1]
    return W


@recipe("6.5")
def fig_6_5(check=None, *, T=7, lam=0.8, sig=(-1.0, 4.0), row=1, column=4, **kwargs):
    """Fig 6.5: the forward view reads the weight matrix by rows (one state, all later TD errors),
    the backward view by columns (one TD error, all earlier states through their traces); right,
    the measured differences between the two views on random episodes (log axis)."""
    from matplotlib.patches import Rectangle

    check = equivalence_check(**kwargs) if check is None else check
    fig, axes = new_figure(1, 3, figsize=(15.5, 4.8), width_ratios=(1, 1, 1.25))
    for ax, W, title in (
        (axes[0], weight_matrix(T, lam=lam), f"TD({lam:g}): weight (gamma lambda)^(k - t)"),
        (axes[1], weight_matrix(T, lam=sig[0], theta=sig[1]),
         f"TD({sig[0]:g}, {sig[1]:g}): weight 1 - sum_(p < k-t) G_hat(p)"),
    ):  # fmt: skip
        shown = np.ma.masked_where(np.tril(np.ones_like(W), -1) > 0, W)
        im = ax.imshow(shown, cmap="Blues", vmin=0, vmax=1)
        for t in range(T):
            for k in range(t, T):
                ax.text(k, t, f"{W[t, k]:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if W[t, k] > 0.6 else "black")  # fmt: skip
        ax.add_patch(Rectangle((row - 0.5, row - 0.5), T - row, 1, fill=False, ec="tab:red", lw=2.2))
        ax.add_patch(Rectangle((column - 0.5, -0.5), 1, column + 1, fill=False, ec="tab:green", lw=2.2, ls="--"))
        ax.set_xticks(range(T), [f"d{k}" for k in range(T)])
        ax.set_yticks(range(T), [f"s{t}" for t in range(T)])
        ax.set_xlabel("TD error delta_k of time k")
        ax.set_ylabel("state s_t visited at time t")
        ax.set_title(f"{title}\nred row: forward view of s{row}; green column: backward view at time {column}",
                     fontsize="small")  # fmt: skip
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03).set_label("weight of delta_k in the update of s_t")
    ax = axes[2]
    names = list(check.max_abs)
    floor = 1e-18
    for i, name in enumerate(names):
        values = np.maximum(check.max_abs[name], floor)
        jitter = np.random.default_rng(i).uniform(-0.25, 0.25, size=values.size)
        ax.scatter(values, np.full(values.size, i) + jitter, s=6, alpha=0.5)
        ax.plot([values.max()] * 2, [i - 0.35, i + 0.35], color="black", lw=1.5)
    ax.axvline(1e-12, color="tab:red", ls=":", lw=1.2, label="the tests' tolerance, 1e-12")
    ax.set_xscale("log")
    ax.set_xlim(floor / 2, 10)
    ax.set_yticks(range(len(names)), [n.replace(" vs ", "\nvs ") for n in names], fontsize="x-small")
    ax.set_xlabel("max |backward - forward| over the states, one episode (log)")
    settings = check.settings
    ax.set_title(
        f"{settings['episodes']} random episodes, T <= {settings['max_T']}, alpha = {settings['alpha']:g};"
        f"\nblack bar: the worst episode; exact zeros drawn at {floor:g}",
        fontsize="small",
    )
    ax.legend(fontsize="x-small", loc="lower right")
    ax.grid(True, axis="x", alpha=0.3)
    fig.suptitle("Fig 6.5: the offline forward view and the backward view give the same updates (where they do)")
    return fig


# =============================================================================================
# Fig 6.6: the lambda sweep
# =============================================================================================
SWEEP_LAMBDAS = (0.5, 0.7, 0.8, 0.9, 0.95, 0.99)
MAX_BOLTZMANN_6 = dict(epsilon=0.5, T=15.0)  # sec. 6.6: "epsilon = .5 and T = 15"
STANDARD = dict(alpha=0.2, gamma=0.99)  # sec. 3.2's standard settings


def _strategy_text(explore) -> str:
    kind = type(explore).__name__
    if kind == "MaxBoltzmann":
        return f"Max-Boltzmann (epsilon = {explore.epsilon:g}, T = {explore.T:g})"
    if kind == "EpsilonGreedy":
        return f"epsilon-greedy (epsilon = {explore.epsilon:g})"
    return kind


def _max_boltzmann():
    from ..explore import MaxBoltzmann

    return MaxBoltzmann(**MAX_BOLTZMANN_6)


def lambda_sweep(world=None, lams=SWEEP_LAMBDAS, *, episodes=1000, runs=100, seed=0, n_jobs=-1, explore=None):
    """SARSA(lambda) with replacing traces for each lambda on ``world`` (default: "random-15x15"),
    Max-Boltzmann (0.5, 15) unless ``explore`` is given, the standard alpha and gamma. Returns a
    Comparison named "lambda = 0.8", ...; every agent gets the same per-run seeds."""
    from ..agents.traces import SarsaLambda
    from ..run import compare

    world = problems.load("random-15x15") if world is None else world
    explore = _max_boltzmann() if explore is None else explore
    agents = {f"lambda = {lam:g}": SarsaLambda(**STANDARD, lam=lam, trace="replacing", explore=explore) for lam in lams}
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs)


def window_means(cmp, edges, record="steps") -> dict:
    """``{name: [(mean, standard error), ...]}`` of a record per block of episodes ``edges[i]``
    ... ``edges[i + 1]`` (each run's block mean, then mean and SE over the runs)."""
    out = {}
    for name, res in cmp.items():
        data = res.steps if record == "steps" else np.asarray(getattr(res, record))
        row = []
        for a, b in zip(edges[:-1], edges[1:]):
            per_run = data[:, a:b].mean(axis=1)
            row.append((float(per_run.mean()), float(per_run.std() / np.sqrt(per_run.size))))
        out[name] = row
    return out


def smoothed(data, window) -> np.ndarray:
    """Trailing mean over ``window`` episodes (fewer at the start), per run: (runs, episodes)."""
    data = np.asarray(data, dtype=np.float64)
    c = np.cumsum(data, axis=1)
    out = c.copy()
    out[:, window:] = c[:, window:] - c[:, :-window]
    return out / np.minimum(np.arange(1, data.shape[1] + 1), window)


def takes_lead(cmp, name, over, *, window=50) -> int | None:
    """The first episode from which ``name``'s mean steps over the trailing ``window`` episodes stay
    below ``over``'s until the end (None if they never do)."""
    a = smoothed(cmp[name].steps, window).mean(axis=0)
    b = smoothed(cmp[over].steps, window).mean(axis=0)
    behind = np.flatnonzero(a >= b)
    if behind.size == 0:
        return 1
    if behind[-1] == a.size - 1:
        return None
    return int(behind[-1]) + 2


@recipe("6.6")
def fig_6_6(comparison=None, *, smooth=20, reference="lambda = 0.8", **kwargs):
    """Fig 6.6: SARSA(lambda), replacing traces, Max-Boltzmann (0.5, 15) on the random 15x15 maze:
    steps per episode (log), their ratio to lambda = 0.8, accumulated steps and value updates."""
    cmp = lambda_sweep(**kwargs) if comparison is None else comparison
    fig, grid = new_figure(2, 2, figsize=(12, 7.4))
    axes = list(grid.ravel())
    names = list(cmp.names())
    cols = colours(len(names))
    curves = {n: cmp[n].curves() for n in names}
    plot.learning_curves(
        curves,
        axes=[axes[0], axes[2], axes[3]],
        panels=("steps", "cum_steps", "cum_updates"),
        spread="sem",
        smooth=smooth,
        colors=cols,
        log=("steps", "cum_updates"),
    )
    for legend in list(fig.legends):
        legend.remove()
    ax = axes[1]
    base = smoothed(cmp[reference].steps, smooth).mean(axis=0)
    x = np.arange(1, base.size + 1)
    for name, colour in zip(names, cols):
        data = smoothed(cmp[name].steps, smooth) / base
        mean, se = data.mean(axis=0), data.std(axis=0) / np.sqrt(data.shape[0])
        ax.plot(x, mean, color=colour, lw=1.4)
        ax.fill_between(x, mean - se, mean + se, color=colour, alpha=0.2, lw=0)
    ax.axhline(1.0, color="black", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylim(0.25, 2.5)
    ax.set_yticks([0.3, 0.5, 0.7, 1.0, 1.5, 2.0], ["0.3", "0.5", "0.7", "1", "1.5", "2"])
    ax.minorticks_off()
    ax.text(0.98, 0.03, "log axis, clipped to 0.25-2.5", transform=ax.transAxes, ha="right", fontsize="x-small",
            color="#444444")  # fmt: skip
    ax.set_xlabel("episode")
    ax.set_ylabel(f"steps per episode / those of {reference.replace('lambda = ', 'lambda=')}")
    ax.set_title(f"Relative to {reference}: below 1 = fewer steps", fontsize="medium")
    ax.grid(True, alpha=0.3)
    world = cmp[names[0]].world
    runs = cmp[names[0]].runs
    fig.legend(
        axes[2].lines[: len(names)],
        names,
        loc="outside lower center",
        ncol=len(names),
        frameon=False,
        title=f"SARSA(lambda); per-episode panels: trailing mean over {smooth} episodes; bands: ±1 SE of {runs} runs",
    )
    fig.suptitle(
        f"Fig 6.6: the lambda sweep on {world}: SARSA(lambda), replacing traces, Max-Boltzmann "
        f"(epsilon={MAX_BOLTZMANN_6['epsilon']:g}, T={MAX_BOLTZMANN_6['T']:g}), alpha={STANDARD['alpha']:g}, "
        f"gamma={STANDARD['gamma']:g}",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Figs 6.7-6.8: the delayed-reward hill
# =============================================================================================
HILL = "delayed-reward-hill"
HILL_THETA = 4.0
HILL_SIGMOID_LAMBDAS = (-1.0, -5.0, -10.0, -50.0)  # "1, 5, 1, 1": -1, -5, -10, -100 (capped at -50)
HILL_SARSA_LAMBDAS = (0.6, 0.7, 0.8, 0.9)
HILL_Q_LAMBDAS = (0.5, 0.6, 0.7)
#: The episodes after which the greedy choice is read: every episode to 10, then sparser.
HILL_CHECKPOINTS = tuple(range(1, 11)) + (12, 14, 16, 18, 20, 25, 30, 35, 40, 50, 60, 70, 80, 90, 100)


def hill_world(**overrides):
    """The delayed-reward hill (thesis fig 6.7), from the problem library."""
    return problems.load(HILL, **overrides)


def hill_points(world) -> dict:
    """The hill's states that matter: ``start`` (S), ``junction`` (the cell after the first step
    forward), ``fuel`` (G), ``drain`` (g), ``crash`` (A), and the actions ``forward`` (E), ``left``
    (N, into the drain) and ``down`` (S, from the junction into the crash)."""
    names = world.action_names
    start = int(world.states_of("S")[0])
    mdp = world.to_mdp()
    E, N, S = names.index("E"), names.index("N"), names.index("S")
    return dict(
        start=start,
        junction=int(mdp.next_state[start, E, 0]),
        fuel=int(world.states_of("G")[0]),
        drain=int(world.states_of("g")[0]),
        crash=int(world.states_of("A")[0]),
        forward=E,
        left=N,
        down=S,
    )


def prefers_fuel(world, Q) -> np.ndarray:
    """Per Q table (runs, S, A): whether the greedy choices at the two decisions lead to the fuel:
    forward over left at the start and forward over down at the junction (strictly larger). Bumps
    into a wall and the step back are not drains: with gamma = 1 and no step cost they cost nothing,
    so they are left out of the comparison."""
    p = hill_points(world)
    Q = np.asarray(Q)
    if Q.ndim == 2:
        Q = Q[None]
    at_start = Q[:, p["start"], p["forward"]] > Q[:, p["start"], p["left"]]
    at_junction = Q[:, p["junction"], p["forward"]] > Q[:, p["junction"], p["down"]]
    return at_start & at_junction


def hill_agents(explore=None, *, alpha=0.2, gamma=1.0, theta=HILL_THETA, sigmoid=HILL_SIGMOID_LAMBDAS,
                sarsa=HILL_SARSA_LAMBDAS, q=HILL_Q_LAMBDAS) -> dict:  # fmt: skip
    """The agents of fig 6.8, by name: SARSA(lambda, theta), Q(lambda, theta), SARSA(lambda),
    Q(lambda) and Q-learning, all with the same strategy (default Max-Boltzmann 0.5, 15)."""
    from ..agents.onestep import QLearning
    from ..agents.traces import QLambda, QLambdaTheta, SarsaLambda, SarsaLambdaTheta

    explore = _max_boltzmann() if explore is None else explore
    common = dict(alpha=alpha, gamma=gamma, explore=explore)
    agents = {}
    for lam in sigmoid:
        agents[f"SARSA({lam:g}, {theta:g})"] = SarsaLambdaTheta(**common, lam=lam, theta=theta)
    for lam in sigmoid:
        agents[f"Q({lam:g}, {theta:g})"] = QLambdaTheta(**common, lam=lam, theta=theta)
    for lam in sarsa:
        agents[f"SARSA({lam:g})"] = SarsaLambda(**common, lam=lam)
    for lam in q:
        agents[f"Q({lam:g})"] = QLambda(**common, lam=lam)
    agents["Q-learning"] = QLearning(**common)
    return agents


def _family(name) -> str:
    if name == "Q-learning":
        return "Q-learning"
    sigmoidal = ", " in name
    return ("SARSA" if name.startswith("SARSA") else "Q") + ("(lambda, theta)" if sigmoidal else "(lambda)")


_FAMILY_MAPS = {"SARSA(lambda, theta)": "Greens", "Q(lambda, theta)": "Blues", "SARSA(lambda)": "Oranges",
                "Q(lambda)": "Purples"}  # fmt: skip


def _hill_colours(names) -> list:
    import matplotlib as mpl

    out = []
    for name in names:
        fam = _family(name)
        if fam == "Q-learning":
            out.append("black")
            continue
        members = [n for n in names if _family(n) == fam]
        shade = np.linspace(0.45, 0.95, len(members))[members.index(name)]
        out.append(mpl.colormaps[_FAMILY_MAPS[fam]](shade))
    return out


@dataclass
class HillExperiment:
    """The agents of fig 6.8 on the hill: the full runs (``comparison``) and, at each checkpoint
    episode, whether each run's greedy choices lead to the fuel (``prefers``)."""

    world: object
    explore: object
    comparison: object
    checkpoints: np.ndarray
    prefers: dict  # name -> (runs, len(checkpoints)) bool

    @property
    def names(self) -> list:
        return list(self.comparison.names())

    def first_fuel(self, name) -> np.ndarray:
        """Per run, the first checkpoint from which on the greedy choices lead to the fuel at every
        later checkpoint (inf if they do not at the last one)."""
        ok = self.prefers[name]
        out = np.full(ok.shape[0], np.inf)
        for r, row in enumerate(ok):
            if row[-1]:
                bad = np.flatnonzero(~row)
                out[r] = self.checkpoints[bad[-1] + 1] if bad.size else self.checkpoints[0]
        return out

    def summary(self) -> dict:
        """Per agent: median and mean of ``first_fuel`` (never counted as the last checkpoint + 1,
        with its standard error), the share of runs on the fuel by episode 10 and 20, the runs
        that never settle on it, and the share of episodes that ended in the fuel."""
        out = {}
        last = int(self.checkpoints[-1])
        for name in self.names:
            first = self.first_fuel(name)
            capped = np.minimum(first, last + 1)
            reward = self.comparison[name].reward
            out[name] = dict(
                median=float(np.median(first)),
                mean=float(capped.mean()),
                se=float(capped.std() / np.sqrt(capped.size)),
                by_10=float((first <= 10).mean()),
                by_20=float((first <= 20).mean()),
                never=int(np.isinf(first).sum()),
                fuel_share=float((reward == self.world.rewards.goal).mean()),
            )
        return out


def hill_experiment(agents=None, *, explore=None, episodes=1000, runs=100, seed=0, checkpoints=HILL_CHECKPOINTS,
                    world=None, n_jobs=1) -> HillExperiment:  # fmt: skip
    """Run fig 6.8's agents (``hill_agents(explore)`` unless ``agents`` is given) on the hill and
    read, after each checkpoint episode, whether each run's greedy choices lead to the fuel. Run
    r's first k episodes do not depend on how many follow, so a checkpoint is a shorter run from
    the same seeds. Checkpoints beyond ``episodes`` are dropped."""
    from ..run import compare, run

    world = hill_world() if world is None else world
    agents = hill_agents(explore) if agents is None else agents
    explore = next(iter(agents.values())).explore
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs)
    checkpoints = np.array([k for k in checkpoints if k <= episodes], dtype=np.int64)
    prefers = {}
    for name, agent in agents.items():
        ok = np.zeros((runs, checkpoints.size), dtype=bool)
        for j, k in enumerate(checkpoints):
            Q = cmp[name].Q if k == episodes else run(world, agent, episodes=int(k), runs=runs, seed=seed).Q
            ok[:, j] = prefers_fuel(world, Q)
        prefers[name] = ok
    return HillExperiment(world, explore, cmp, checkpoints, prefers)


def route_credit(steps_back, *, lam=None, theta=None, gamma=1.0) -> np.ndarray:
    """The credit each pair of a route gets when a reward arrives ``steps_back`` = 0, 1, ... steps
    after it: (gamma lambda)^m for a lambda trace, gamma^m (1 - sum_{p<m} G_hat(p)) for a sigmoidal
    one (``theta`` given)."""
    m = np.arange(steps_back)
    if theta is None:
        return (gamma * lam) ** m
    return gamma**m * sigmoid_credit(lam, theta, steps_back)


@recipe("6.7")
def fig_6_7(world=None, *, sigmoid=((-1.0, 4.0), (-50.0, 4.0)), lams=(0.9, 0.6)):
    """Fig 6.7: the delayed-reward hill with its three drains, and the credit each trace gives the
    five pairs of the fuel route when the fuel's reward arrives."""
    world = hill_world() if world is None else world
    p = hill_points(world)
    mdp = world.to_mdp()
    fig, (left, right) = new_figure(1, 2, figsize=(12, 4.6), width_ratios=(1, 1.3))
    plot.maze(world, ax=left, legend=True, title="S: start on top of the hill")
    routes = {
        "fuel (+10): forward, forward": ("tab:green", [p["start"], p["junction"]], p["forward"]),
        "drain (0): left": ("tab:gray", [p["start"]], p["left"]),
        "crash (-10): forward, down": ("tab:red", [p["start"], p["junction"]], p["down"]),
    }
    for label, (colour, path, last) in routes.items():
        s = path[-1]
        states = list(path)
        s = int(mdp.next_state[s, last, 0])
        while True:
            states.append(s)
            if mdp.terminal[s]:
                break
            s = int(mdp.next_state[s, 0, 0])  # on a slide every action leads on
        rc = world.coords[np.asarray(states)]
        dy = {"tab:green": -0.12, "tab:gray": 0.0, "tab:red": 0.12}[colour]
        left.plot(rc[:, 1] + dy, rc[:, 0] + dy, "-", color=colour, lw=2.4, label=f"{label} ({len(states) - 1} steps)")
    left.legend(loc="upper right", fontsize="x-small", framealpha=0.9)
    m = 5  # the fuel route's five pairs: S-forward, junction-forward, three slides
    labels = ["slide 3\n(m=0)", "slide 2\n(m=1)", "slide 1\n(m=2)", "junction:\nforward (m=3)", "start:\nforward (m=4)"]
    width = 0.8 / (len(sigmoid) + len(lams))
    i = 0
    for lam, theta in sigmoid:
        right.bar(np.arange(m) + (i - 1.5) * width, route_credit(m, lam=lam, theta=theta), width,
                  label=f"SARSA({lam:g}, {theta:g})", color=["tab:green", "darkgreen"][i % 2])  # fmt: skip
        i += 1
    for j, lam in enumerate(lams):
        right.bar(np.arange(m) + (i - 1.5) * width, route_credit(m, lam=lam), width, label=f"SARSA({lam:g})",
                  color=["tab:orange", "peru"][j % 2])  # fmt: skip
        i += 1
    right.set_xticks(range(m), labels, fontsize="small")
    right.set_ylabel("credit for the reward (trace value, gamma = 1)")
    right.set_xlabel("pair of the fuel route, m steps before the reward")
    right.set_title("What the fuel's reward gives each pair of the route", fontsize="medium")
    right.legend(fontsize="small")
    right.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Fig 6.7: the delayed-reward hill: past the crucial step every action slides on")
    return fig


@recipe("6.8")
def fig_6_8(experiment=None, *, smooth=20, **kwargs):
    """Fig 6.8: the sigmoidal learners against SARSA(lambda), Q(lambda) and Q-learning on the hill:
    the share of runs whose greedy choices lead to the fuel, the share of episodes ending there,
    the accumulated reward, and per agent the episode from which it chooses the fuel for good."""
    exp = hill_experiment(**kwargs) if experiment is None else experiment
    names = exp.names
    cols = _hill_colours(names)
    fig, grid = new_figure(2, 2, figsize=(13, 8.4))
    ax = grid[0, 0]
    for name, colour in zip(names, cols):
        share = exp.prefers[name].mean(axis=0)
        ax.step(exp.checkpoints, share, where="post", color=colour, lw=1.5 if name != "Q-learning" else 2.2)
    ax.set_xscale("log")
    ax.set_xlabel("episode (log scale; checked after each of the marked episodes)")
    ax.set_ylabel("share of runs choosing the fuel")
    ax.set_title("Greedy choices lead to the fuel", fontsize="medium")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax = grid[0, 1]
    goal = exp.world.rewards.goal
    episodes = exp.comparison[names[0]].episodes
    shown = min(episodes, 200)
    x = np.arange(1, shown + 1)
    for name, colour in zip(names, cols):
        data = smoothed((exp.comparison[name].reward == goal)[:, :shown], smooth)
        mean, se = data.mean(axis=0), data.std(axis=0) / np.sqrt(data.shape[0])
        ax.plot(x, mean, color=colour, lw=1.2)
        ax.fill_between(x, mean - se, mean + se, color=colour, alpha=0.15, lw=0)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"share of episodes ending in the fuel\n(trailing mean over {smooth} episodes)")
    ax.set_title(f"Behaviour (Max-Boltzmann keeps exploring); first {shown} episodes", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax = grid[1, 0]
    for name, colour in zip(names, cols):
        data = np.cumsum(exp.comparison[name].reward, axis=1)
        mean, se = data.mean(axis=0), data.std(axis=0) / np.sqrt(data.shape[0])
        xs = np.arange(1, data.shape[1] + 1)
        ax.plot(xs, mean, color=colour, lw=1.2)
        ax.fill_between(xs, mean - se, mean + se, color=colour, alpha=0.15, lw=0)
    ax.set_xlabel("episode")
    ax.set_ylabel("accumulated reward (fuel +10, drain 0, crash -10)")
    ax.set_title("Accumulated reward", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax = grid[1, 1]
    summary = exp.summary()
    means = [summary[n]["mean"] for n in names]
    ses = [summary[n]["se"] for n in names]
    ax.barh(range(len(names)), means, xerr=ses, color=cols, alpha=0.85)
    for i, n in enumerate(names):
        ax.text(means[i] + ses[i] + 0.5, i, f"median {summary[n]['median']:g}", va="center", fontsize="x-small")
    ax.set_yticks(range(len(names)), names, fontsize="x-small")
    ax.invert_yaxis()
    last = int(exp.checkpoints[-1])
    ax.set_xlabel(f"episode from which the greedy choices stay on the fuel (mean ±1 SE; never = {last + 1})")
    ax.set_title("Episodes to choose the fuel for good", fontsize="medium")
    ax.grid(True, axis="x", alpha=0.3)
    handles = [grid[1, 0].lines[i] for i in range(len(names))]
    runs = exp.comparison[names[0]].runs
    fig.legend(handles, names, loc="outside lower center", ncol=8, frameon=False, fontsize="small",
               title=f"bands: ±1 standard error of {runs} runs")  # fmt: skip
    fig.suptitle(
        f"Fig 6.8: the delayed-reward hill, theta = {HILL_THETA:g}; {_strategy_text(exp.explore)}, alpha = 0.2, "
        "gamma = 1",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Fig 6.9: three trace rules; fig 6.10: the delta == 0 check
# =============================================================================================
TRACE_RULES = ("accumulating", "replacing", "aggressive")


def trace_rules(world=None, *, lam=0.9, alpha=STANDARD["alpha"], gamma=STANDARD["gamma"], explore=None,
                episodes=200, runs=100, seed=0, n_jobs=-1, max_steps=None):  # fmt: skip
    """SARSA(``lam``) with each trace rule on ``world`` (default "random-15x15"), Max-Boltzmann
    (0.5, 15) unless ``explore`` is given. Returns a Comparison named by the rules."""
    from ..agents.traces import SarsaLambda
    from ..run import compare

    world = problems.load("random-15x15") if world is None else world
    explore = _max_boltzmann() if explore is None else explore
    agents = {rule: SarsaLambda(alpha=alpha, gamma=gamma, lam=lam, trace=rule, explore=explore) for rule in TRACE_RULES}
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, max_steps=max_steps)


@dataclass
class TraceRuleStudy:
    """Fig 6.9's verdicts need two experiments: the three rules at the standard alpha
    (``main``) and a sensitivity run over alpha (``by_alpha``: alpha -> Comparison, episodes cut
    at ``max_steps``), because "stable" is a claim about large steps."""

    main: object
    by_alpha: dict
    max_steps: int

    @property
    def runs(self) -> int:
        return int(self.main[TRACE_RULES[0]].runs)

    @property
    def episodes(self) -> int:
        return int(self.main[TRACE_RULES[0]].episodes)


def trace_rule_study(world=None, *, runs=100, episodes=200, alphas=(0.2, 0.5, 0.8), alpha_runs=10,
                     alpha_episodes=100, max_steps=5000, seed=0, n_jobs=-1) -> TraceRuleStudy:  # fmt: skip
    """:func:`trace_rules` at the standard alpha (``runs`` x ``episodes``), and again for each of
    ``alphas`` at ``alpha_runs`` x ``alpha_episodes`` with episodes cut at ``max_steps``."""
    main = trace_rules(world, runs=runs, episodes=episodes, seed=seed, n_jobs=n_jobs)
    by_alpha = {
        float(a): trace_rules(
            world, alpha=a, runs=alpha_runs, episodes=alpha_episodes, seed=seed, max_steps=max_steps, n_jobs=n_jobs
        )  # fmt: skip
        for a in alphas
    }
    return TraceRuleStudy(main, by_alpha, max_steps)


_RULE_COLOURS = {"accumulating": "tab:red", "replacing": "tab:blue", "aggressive": "tab:green"}


@recipe("6.9")
def fig_6_9(comparison=None, *, smooth=10, **kwargs):
    """Fig 6.9: accumulating, replacing and aggressive replacing traces, SARSA(0.9) on the random
    15x15 maze: steps per episode (log), accumulated steps, active traces per step and
    accumulated value updates."""
    cmp = trace_rules(**kwargs) if comparison is None else comparison
    cmp = cmp.main if isinstance(cmp, TraceRuleStudy) else cmp
    names = list(cmp.names())
    cols = [_RULE_COLOURS.get(n, "black") for n in names]
    curves = {n: cmp[n].curves() for n in names}
    fig = plot.learning_curves(
        curves,
        panels=("steps", "cum_steps", "updates", "cum_updates"),
        spread="sem",
        smooth=smooth,
        colors=cols,
        log=("steps", "updates", "cum_updates"),
        figsize=(11.5, 7.2),
    )
    axes = fig.axes
    ax = axes[2]
    ax.clear()
    for name, colour in zip(names, cols):
        data = smoothed(cmp[name].episode_records["active_traces"], smooth)
        mean, se = data.mean(axis=0), data.std(axis=0) / np.sqrt(data.shape[0])
        x = np.arange(1, data.shape[1] + 1)
        ax.plot(x, mean, color=colour, lw=1.4)
        ax.fill_between(x, mean - se, mean + se, color=colour, alpha=0.2, lw=0)
    ax.set_title("Active traces (pairs updated per step)", fontsize="medium")
    ax.set_xlabel("episode")
    ax.set_ylabel("mean active traces per step")
    ax.grid(True, alpha=0.3)
    runs = cmp[names[0]].runs
    fig.suptitle(
        f"Fig 6.9: three trace rules, SARSA(0.9) on {cmp[names[0]].world}, {runs} runs (bands ±1 SE)",
        fontsize="medium",
    )
    return fig


def delta_check(world=None, *, lam=0.9, alpha=STANDARD["alpha"], gamma=STANDARD["gamma"], explore=None,
                episodes=100, runs=100, seed=0):  # fmt: skip
    """Watkins Q(``lam``) without and with the delta == 0 check (``skip_zero``) on ``world``
    (default "random-10x10", binary reward), epsilon-greedy 0.1 unless ``explore`` is given.
    Returns a Comparison ("every step", "skip delta = 0"): the same episodes, fewer updates."""
    from ..agents.traces import QLambda
    from ..explore import EpsilonGreedy
    from ..run import compare

    world = problems.load("random-10x10") if world is None else world
    explore = EpsilonGreedy(0.1) if explore is None else explore
    common = dict(alpha=alpha, gamma=gamma, lam=lam, explore=explore)
    agents = {"every step": QLambda(**common), "skip delta = 0": QLambda(**common, skip_zero=True)}
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed)


@recipe("6.10")
def fig_6_10(comparison=None, **kwargs):
    """Fig 6.10: Watkins Q(lambda) with and without the delta == 0 check on the random 10x10 maze
    with the binary reward: steps per episode (the same), value updates per episode and
    accumulated (the cost: CPU time in the thesis, the deterministic update count here)."""
    cmp = delta_check(**kwargs) if comparison is None else comparison
    names = list(cmp.names())
    fig = plot.learning_curves(
        {n: cmp[n].curves() for n in names},
        panels=("steps", "updates", "cum_updates"),
        spread="sem",
        colors=["tab:red", "tab:blue"],
        log=("steps", "updates", "cum_updates"),
        ncols=3,
        figsize=(14, 4.4),
        styles={names[1]: {"linestyle": "--"}},
    )
    runs = cmp[names[0]].runs
    fig.suptitle(
        f"Fig 6.10: Watkins Q(lambda) with and without the delta == 0 check on {cmp[names[0]].world}, "
        f"{runs} runs (bands ±1 SE); the steps are identical",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Findings and verdicts (figures/replication.py): the chapter's tables and the replication report
# =============================================================================================
def _comparison_scale(cmp) -> str:
    from .replication import describe_scale

    return describe_scale(cmp[list(cmp.names())[0]])


def _rule_scale(study) -> str:
    from .replication import describe_scale

    some = next(iter(study.by_alpha.values()))
    sens = describe_scale(some[TRACE_RULES[0]])
    return f"{describe_scale(study)}; the alpha sensitivity {sens}, episodes cut at {study.max_steps:,} steps"


@findings("6.1", reading="the six lambdas 0.7, 0.75, ..., 0.95, as printed")
def lambda_cad_findings(_=None) -> list:
    """Fig 6.1, analytic: a larger lambda spreads the credit further back, and the last action
    always gets the most."""
    n = 400
    cads = {lam: credit.lambda_cad(lam, n) for lam in CAD_LAMBDAS}
    first = [float(f[0]) for f in cads.values()]
    delay = [float((np.arange(1, n + 1) * f).sum()) for f in cads.values()]
    flatter = bool(np.all(np.diff(first) < 0) and np.all(np.diff(delay) > 0))
    grid = np.linspace(0.0, 0.99, 100)
    decreasing = all(bool(np.all(np.diff(credit.lambda_cad(lam, 60)) <= 0)) for lam in grid)
    lo, hi = CAD_LAMBDAS[0], CAD_LAMBDAS[-1]
    return [
        Finding(
            "a larger lambda makes the CAD more uniform",
            "fig. 6.1, p. 48",
            f"f(1) falls from {first[0]:.2f} (lambda = {lo:g}) to {first[-1]:.2f} (lambda = {hi:g}); "
            f"the mean delay grows from {delay[0]:.1f} to {delay[-1]:.0f} steps",
            judge(flatter, otherwise=no("not monotone in lambda"), why="analytic"),
        ),
        Finding(
            "whatever lambda, the last action gets the most credit",
            "§6.1, p. 49",
            "f(n) never increases with n, for 100 lambdas from 0 to 0.99: f(1) is always the largest weight",
            judge(decreasing, otherwise=no("some CAD rises"), why="analytic"),
        ),
    ]


@findings("6.4", reading="theta in {0, 3, 6}, each with lambda in {-0.3, -1, -5}; 'TD(.6, 3)' read with its minus sign")
def sigmoid_cad_findings(_=None) -> list:
    """Fig 6.4, analytic: theta moves the drop of the sigmoidal credit, lambda its steepness; and
    whether TD(-0.6, 3)'s trace is TD(0.95)'s (as printed, and with a lost zero)."""
    n = 60
    half, steep = {}, {}
    for theta, lams in SIGMOID_SETTINGS.items():
        for lam in lams:
            c = sigmoid_credit(lam, theta, n)
            half[lam, theta] = float(c.sum())  # how far back the credit reaches, in steps
            steep[lam, theta] = float(-np.diff(c).min())
    thetas = sorted(SIGMOID_SETTINGS)
    lams = sorted(SIGMOID_SETTINGS[thetas[0]], key=abs)
    theta_moves = all(half[lam, a] < half[lam, b] for lam in lams for a, b in zip(thetas, thetas[1:]))
    lam_steepens = all(steep[a, t] < steep[b, t] for t in thetas for a, b in zip(lams, lams[1:]))
    fit = geometric_fit(sigmoid_credit(-0.6, 3.0, 8))
    trace = ", ".join(f"{v:.2f}" for v in sigmoid_credit(-0.6, 3.0, 7))
    zeros = {(-0.06, 3.0): None, (-0.6, 30.0): None}
    for key in zeros:
        zeros[key] = geometric_fit(sigmoid_credit(*key, 8))
    close = [abs(v - 0.95) <= 0.02 for v in zeros.values()]
    half_text = ", ".join(f"theta {t:g}: {half[lams[0], t]:.1f}" for t in thetas)
    return [
        Finding(
            "theta moves where the credit drops, lambda sets how steeply",
            "§6.2, fig. 6.4",
            f"the credit reaches back ({half_text}) steps in all for lambda = {lams[0]:g}, and grows with theta "
            f"for every lambda; "
            f"the steepest drop grows with |lambda| for every theta",
            judge(
                theta_moves and lam_steepens,
                otherwise=partly("only one of the two holds") if theta_moves or lam_steepens else no("neither holds"),
            ),  # fmt: skip
        ),
        Finding(
            '"TD(-.6, 3) is approximately TD(.95)"',
            "§6.2, p. 52",
            f"the trace of TD(-0.6, 3) is {trace}; the closest lambda trace (8 steps) is TD({fit:.2f})",
            judge(abs(fit - 0.95) <= 0.02, otherwise=no("as printed")),
        ),
        Finding(
            "the same with a zero lost from a parameter",
            "-",
            "; ".join(f"TD({lam:g}, {theta:g}) is closest to TD({v:.2f})" for (lam, theta), v in zeros.items()),
            yes("under either reading")
            if all(close)
            else (partly("under one reading") if any(close) else no("under neither reading")),
        ),
    ]


@findings(
    "6.6",
    experiment=lambda_sweep,
    thesis_scale=dict(runs=100, episodes=1000),
    scale=_comparison_scale,
    reading="SARSA(lambda), replacing traces, Max-Boltzmann (0.5, 15) on the library's random 15x15 maze; "
    "'1 runs' read as 100 and the later phase as 1,000 episodes",
)
def lambda_sweep_findings(cmp) -> list:
    """Fig 6.6: lambda = 0.95 learns fastest at first, lambda = 0.8 leads later, and late in
    learning the error grows with lambda."""
    names = list(cmp.names())
    episodes = cmp[names[0]].episodes
    early, late = (episodes // 20, episodes // 10), (7 * episodes // 10, episodes)
    w = window_means(cmp, [*early, late[0], late[1]])
    first = {n: w[n][0][0] for n in names}
    last = {n: w[n][2][0] for n in names}
    lam = {n: float(n.split("=")[1]) for n in names}
    upto = [n for n in names if lam[n] <= 0.95]  # the thesis's lambdas (0.99 is our addition)
    a, b = "lambda = 0.8", "lambda = 0.95"
    best_early = min(upto, key=first.get)
    lead = takes_lead(cmp, a, b)
    late_rising = [n for n in names if lam[n] >= 0.8]
    rising = all(last[x] < last[y] for x, y in zip(late_rising, late_rising[1:]))
    win = f"episodes {early[0] + 1}-{early[1]}"
    fastest = min(names, key=first.get)
    return [
        Finding(
            "lambda = 0.95 converges fastest at first",
            "fig. 6.6, p. 61",
            f"{win}: {first[b]:.1f} steps (0.95) against {first[a]:.1f} (0.8); the fastest is {fastest}",
            yes("of the thesis's lambdas" if fastest != b else "")
            if best_early == b
            else (partly(f"{best_early} is faster still") if first[b] < first[a] else no("0.8 is ahead")),
        ),
        Finding(
            "lambda = 0.8 takes the lead later",
            "fig. 6.6",
            (f"0.8 leads 0.95 (50-episode means) from episode {lead} on" if lead else "0.8 never leads 0.95 for good")
            + f"; episodes {late[0] + 1}-{late[1]}: {last[a]:.1f} steps against {last[b]:.1f} (0.95)",
            judge(
                lead is not None and last[a] < last[b],
                otherwise=no("0.95 stays ahead"),
                why=f"the crossover near episode {lead}" if lead else "",
            ),  # fmt: skip
        ),
        Finding(
            "the larger lambda, the larger the credit error late in learning",
            "fig. 6.6's caption",
            f"steps per episode in episodes {late[0] + 1}-{late[1]}: "
            + ", ".join(f"{last[n]:.1f} ({lam[n]:g})" for n in late_rising),
            judge(rising, otherwise=partly("not monotone from 0.8 on"), why="from lambda = 0.8 on"),
        ),
    ]


@findings("6.7", reading="the hill's map, rewards (+10, 0, -10) and slides are ours, drawn from the text")
def hill_map_findings(_=None) -> list:
    """Fig 6.7: the hill as the thesis describes it: forward twice is best, left an empty drain,
    forward and down a crash; past the crucial step every action slides on."""
    from .ch5 import behaviour_values

    world = hill_world()
    p = hill_points(world)
    mdp = world.to_mdp()
    Q = behaviour_values(world, None, gamma=1.0)
    s, j = p["start"], p["junction"]
    fwd, left, down = Q[s, p["forward"]], Q[s, p["left"]], Q[j, p["down"]]
    order = Q[j, p["forward"]] > max(down, 0.0) and fwd > left and left == 0.0 and down < 0.0
    slides, x = [], int(mdp.next_state[j, p["forward"], 0])
    while not mdp.terminal[x]:
        slides.append(x)
        x = int(mdp.next_state[x, 0, 0])
    slide_on = all(len(set(mdp.next_state[x, :, 0].tolist())) == 1 for x in slides)
    return [
        Finding(
            "forward twice reaches the fuel (best), left an empty drain, forward then down a crash",
            "§6.6, fig. 6.7",
            f"optimal values (gamma = 1): from the start forward {fwd:g}, left {left:g}; "
            f"from the junction forward {Q[j, p['forward']]:g}, down {down:g}",
            judge(order, otherwise=no("the values are ordered otherwise")),
        ),
        Finding(
            "once over an edge the agent slides down whatever it does",
            "§6.6",
            f"on each of the fuel route's {len(slides)} slides all {mdp.n_actions} actions lead to the same cell",
            judge(slide_on, otherwise=no("some action leaves a slide")),
        ),
    ]


@findings(
    "6.8",
    experiment=hill_experiment,
    thesis_scale=dict(runs=100, episodes=1000),
    scale=lambda exp: _comparison_scale(exp.comparison),
    reading="sigmoidal lambda -1, -5, -10, -100 (run as -50), theta = 4; Max-Boltzmann (0.5, 15), alpha 0.2, "
    "gamma 1; 'reaches the fuel' read as the greedy choices at checkpoints up to episode 100",
)
def hill_findings(exp) -> list:
    """Fig 6.8: the sigmoidal learners work on the hill, faster than Q-learning, and (the caption)
    fastest of all when their lambda is steep enough."""
    summary = exp.summary()
    last = int(exp.checkpoints[-1])
    sig = [n for n in exp.names if ", " in n]
    lam_learners = [n for n in exp.names if ", " not in n and n != "Q-learning"]
    q = summary["Q-learning"]
    settled = {n: float(np.isfinite(exp.first_fuel(n)).mean()) for n in sig}
    worst = min(settled.values())
    sig_means = [summary[n]["mean"] for n in sig]
    margin = all(summary[n]["mean"] + 3 * np.hypot(summary[n]["se"], q["se"]) < q["mean"] for n in sig)
    best = min(exp.names, key=lambda n: summary[n]["mean"])
    best_sig = min(sig, key=lambda n: summary[n]["mean"])
    best_lam = min(lam_learners, key=lambda n: summary[n]["mean"])
    bs, bl = summary[best_sig], summary[best_lam]
    sig_meds = [summary[n]["median"] for n in sig]
    if bs["mean"] + 2 * np.hypot(bs["se"], bl["se"]) < bl["mean"]:
        steep = yes(f"{best_sig} is the fastest learner")
    elif best in sig:
        steep = partly(f"a small edge for {best_sig}, within the noise")
    else:
        steep = no(f"{best} is faster")
    trace_medians = [summary[n]["median"] for n in exp.names if n != "Q-learning"]
    return [
        Finding(
            "SARSA(lambda, theta) and Q(lambda, theta) work on the hill",
            "§6.6, p. 62",
            f"every sigmoidal learner chooses the fuel for good by episode {last} in "
            + ("all runs" if worst == 1.0 else f"at least {worst:.0%} of the runs"),
            judge(worst == 1.0, otherwise=partly("in most runs") if worst >= 0.9 else no("in too few runs")),
        ),
        Finding(
            "they converge faster than one-step Q-learning",
            "fig. 6.8",
            f"median {min(sig_meds):g}-{max(sig_meds):g} episodes (mean {min(sig_means):.1f}-{max(sig_means):.1f}) "
            f"against {q['median']:g} (mean {q['mean']:.1f} ± {q['se']:.1f})",
            judge(
                margin,
                otherwise=partly("ahead, not by 3 standard errors each")
                if max(sig_means) < q["mean"]
                else no("not all of them"),
            ),  # fmt: skip
        ),
        Finding(
            "convergence is always fastest for the sigmoidal CAD if its lambda is steep enough",
            "fig. 6.8's caption",
            f"fastest sigmoidal learner {best_sig}: mean {bs['mean']:.1f} ± {bs['se']:.1f} episodes; fastest lambda "
            f"learner {best_lam}: {bl['mean']:.1f} ± {bl['se']:.1f}",
            steep,
        ),
        Finding(
            'Q-learning converges "just very slowly"',
            "fig. 6.8's caption",
            f"median {q['median']:g} episodes against at most {max(trace_medians):g} for every trace learner; "
            f"{q['never']} run(s) never settle",
            judge(
                q["median"] >= 2 * max(trace_medians) and q["never"] == 0,
                otherwise=partly("slower, not by much") if q["median"] > max(trace_medians) else no("not slower"),
            ),  # fmt: skip
        ),
    ]


@findings(
    "6.9",
    experiment=trace_rule_study,
    thesis_scale=dict(runs=100, episodes=200),
    scale=_rule_scale,
    reading="'1 runs of 2 episodes' read as 100 runs of 200; Max-Boltzmann (0.5, 15), alpha 0.2, gamma 0.99; "
    "the alpha sensitivity (10 runs of 100 episodes) is ours",
)
def trace_rule_findings(study) -> list:
    """Fig 6.9: whether both replacing rules are stable and better than accumulating traces, and
    the aggressive one better still."""
    total = {n: float(study.main[n].steps.sum(axis=1).mean()) for n in TRACE_RULES}
    se = {n: float(study.main[n].steps.sum(axis=1).std() / np.sqrt(study.runs)) for n in TRACE_RULES}
    gamma = STANDARD["gamma"]
    bound = 2.0 / (1.0 - gamma)  # |Q| of the standard reward stays below 1 / (1 - gamma)

    def stable(res):
        return bool(np.isfinite(res.Q).all() and np.abs(res.Q).max() <= bound)

    unstable = {a: [n for n in TRACE_RULES if not stable(c[n])] for a, c in study.by_alpha.items()}
    replacing_stable = all("replacing" not in u and "aggressive" not in u for u in unstable.values())
    diverged = [a for a, u in unstable.items() if "accumulating" in u]
    sens_total = {a: {n: float(c[n].steps.sum(axis=1).mean()) for n in TRACE_RULES} for a, c in study.by_alpha.items()}
    better_main = total["replacing"] < total["accumulating"] and total["aggressive"] < total["accumulating"]
    better_at = [a for a, t in sens_total.items() if t["replacing"] < t["accumulating"] > t["aggressive"]]
    aggressive_at = [a for a, t in sens_total.items() if t["aggressive"] < t["replacing"]]
    alphas = ", ".join(f"{a:g}" for a in study.by_alpha)

    def at(values):
        return ("at alpha " + ", ".join(f"{a:g}" for a in values)) if values else "at no alpha"

    if better_main:
        superior = judge(len(better_at) == len(study.by_alpha), otherwise=partly(f"only {at(better_at)}"))
    else:
        superior = no("at the standard alpha" + (f"; ahead only {at(better_at)}" if better_at else ""))
    if total["aggressive"] < total["replacing"]:
        aggressive = judge(len(aggressive_at) == len(study.by_alpha), otherwise=partly("at the standard alpha only"))
    else:
        aggressive = partly(f"only {at(aggressive_at)}") if aggressive_at else no("the slowest or level")
    totals = ", ".join(f"{n} {total[n]:,.0f} ± {se[n]:.0f}" for n in TRACE_RULES)
    return [
        Finding(
            "both replacing rules are stable",
            "fig. 6.9, p. 64",
            f"alpha {alphas}: accumulating traces diverge (|Q| beyond {bound:g}) {at(diverged)}; "
            "replacing and aggressive stay bounded at " + ("every alpha" if replacing_stable else "some alphas only"),
            judge(replacing_stable, otherwise=no("a replacing rule diverges")),
        ),
        Finding(
            "... and superior every time",
            "fig. 6.9",
            f"total steps per run at alpha {STANDARD['alpha']:g}: {totals}; replacing and aggressive both ahead "
            f"{at(better_at)}",
            superior,
        ),
        Finding(
            "the aggressive rule is better still",
            "§6.6, p. 64",
            f"aggressive ahead of replacing {at(aggressive_at)} (and at the standard alpha: "
            f"{'yes' if total['aggressive'] < total['replacing'] else 'no'})",
            aggressive,
        ),
    ]


@findings(
    "6.10",
    experiment=delta_check,
    thesis_scale=dict(runs=100, episodes=100),
    scale=_comparison_scale,
    reading="Watkins Q(0.9), epsilon-greedy 0.1, on the library's random 10x10 maze ('1x1') with the binary reward; "
    "cost counted in value updates, not CPU time",
)
def delta_check_findings(cmp) -> list:
    """Fig 6.10: the delta = 0 check saves most updates early and next to none later, without
    changing what is learnt."""
    plain, skip = cmp["every step"], cmp["skip delta = 0"]
    later = max(1, plain.episodes // 10)

    def saved(cols):
        total = plain.updates[:, cols].sum()
        return 1.0 - skip.updates[:, cols].sum() / total if total else 0.0

    first, rest = saved(slice(0, 1)), saved(slice(later, None))
    same = bool(np.array_equal(plain.steps, skip.steps) and np.array_equal(plain.Q, skip.Q))
    return [
        Finding(
            "the delta = 0 check saves a lot early",
            "fig. 6.10, p. 65",
            f"episode 1: {first:.1%} of the updates saved ({plain.updates[:, 0].mean():,.0f} -> "
            f"{skip.updates[:, 0].mean():,.0f} per run)",
            judge(first > 0.5, otherwise=no("it saves little")),
        ),
        Finding(
            "after the first phase it saves next to nothing",
            "fig. 6.10",
            f"episodes {later + 1}-{plain.episodes}: {rest:.1%} saved",
            judge(
                rest < 0.1, otherwise=partly("still a noticeable share") if rest < 0.25 else no("it still saves much")
            ),
        ),
        Finding(
            "the same learning",
            "-",
            "identical steps and Q tables with and without the check"
            if same
            else "the steps or Q tables differ with the check",
            judge(same, otherwise=no("the check changes what is learnt")),
        ),
    ]


def _equivalence_scale(check) -> str:
    s = check.settings
    return f"{s['episodes']:,} random episodes of 1 to {s['max_T']} steps (seed {s['seed']})"


@findings(
    "6.5",
    experiment=equivalence_check,
    thesis_scale=dict(episodes=200),
    reading="the thesis proves the equality (sec. 6.3) and shows no numbers: these episodes are ours",
    scale=_equivalence_scale,
)
def equivalence_findings(check) -> list:
    """Fig 6.5, numerical: the offline backward view equals the forward view where the algebra
    says so, and how far TD(lambda, theta) is from the sigmoidal return as printed (eq. 6.8)."""
    exact = 1e-12  # a few roundings of numbers of order 1
    worst = dict((name, w) for name, w, _ in check.table())
    median = dict((name, m) for name, _, m in check.table())
    n = {name: len(v) for name, v in check.max_abs.items()}
    acc, rep = "TD(lambda) vs lambda-return", "replacing TD(lambda) vs lambda-return"
    mc, literal = "TD(lambda,theta) vs tail-to-MC return", "TD(lambda,theta) vs eq. 6.8 as printed"
    return [
        Finding(
            "offline TD(lambda) with accumulating traces makes the lambda-return's updates",
            "proved (sec. 6.3, the weight matrix of fig 6.5)",
            f"largest difference {worst[acc]:.1e} over {n[acc]} episodes (lambda in {{0, 1, random}}, "
            "gamma 1 or random, revisits allowed)",
            judge(worst[acc] < exact, otherwise=no("the views differ"), why="to rounding"),
        ),
        Finding(
            "with replacing traces the equality needs episodes without revisits",
            "not stated (our addition)",
            f"on {n[rep]} episodes with a revisit the updates differ by {100 * median[rep]:.1f} % (median)",
            judge(median[rep] > 1e-6, otherwise=no("no difference found"), why="as expected"),
        ),
        Finding(
            "TD(lambda, theta)'s traces (eqs. 6.20-6.25) implement the sigmoidal return",
            "derived (sec. 6.4)",
            f"exact against the return that hands the rest of the credit to the Monte Carlo tail "
            f"(largest difference {worst[mc]:.1e}); {100 * median[literal]:.0f} % (median) from eq. 6.8 as printed, "
            f"a gap that is exactly alpha (1 - W) R^MC per visit (left over: {check.tail_residual:.1e})",
            partly("exact for the tail-to-MC reading, not for eq. 6.8 as printed")
            if worst[mc] < exact and check.tail_residual < exact
            else no("the derivation does not match either return"),
        ),
    ]
