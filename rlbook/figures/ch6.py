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
``trace_rule_study``). Comparisons of settings (lambdas, learners, trace rules) carry their
evidence (``compared``, one value per run) and take their verdict from the rule (``by_rule``);
analytic and exact claims (figs 6.1, 6.4, 6.5, 6.10) carry ``Exact`` numbers; checks of the
course's own readings and drawings (the hill's map of fig 6.7, a lost zero in fig 6.4, replacing
traces in fig 6.5, the delta check's identical learning) are findings of kind "course". The
chapter shows the verdicts judged at the thesis's scale, ``rl.figures.verdicts("6.6")``, from
the store.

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
from .replication import Exact, Finding, by_rule, compared, findings, no, partly, yes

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
    "lesson_lambda_sweep",
    "lesson_hill_experiment",
    "lesson_trace_rule_study",
    "lesson_delta_check",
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


def _band(ax, x, data, colour, *, alpha=0.2):
    """The mean of ``data`` (runs, points) over the runs, with its 95 % interval (``rl.stats.band``)
    as a band, drawn only from at least ``rl.stats.MIN_BAND_RUNS`` runs. Returns the mean."""
    from ..stats import MIN_BAND_RUNS, band

    data = np.asarray(data, dtype=np.float64)
    mean = data.mean(axis=0)
    if data.shape[0] >= MIN_BAND_RUNS:
        _, low, high = band(data)
        ax.fill_between(x, low, high, color=colour, alpha=alpha, lw=0)
    return mean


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
    from ..stats import band_label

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
        mean = _band(ax, x, smoothed(cmp[name].steps, smooth) / base, colour)
        ax.plot(x, mean, color=colour, lw=1.4)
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
        title=f"SARSA(lambda); per-episode panels: trailing mean over {smooth} episodes; {band_label(runs)}",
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
    from ..stats import MIN_BAND_RUNS, band_label, interval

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
        mean = _band(ax, x, smoothed((exp.comparison[name].reward == goal)[:, :shown], smooth), colour, alpha=0.15)
        ax.plot(x, mean, color=colour, lw=1.2)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"share of episodes ending in the fuel\n(trailing mean over {smooth} episodes)")
    ax.set_title(f"Behaviour (Max-Boltzmann keeps exploring); first {shown} episodes", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax = grid[1, 0]
    for name, colour in zip(names, cols):
        data = np.cumsum(exp.comparison[name].reward, axis=1)
        xs = np.arange(1, data.shape[1] + 1)
        mean = _band(ax, xs, data, colour, alpha=0.15)
        ax.plot(xs, mean, color=colour, lw=1.2)
    ax.set_xlabel("episode")
    ax.set_ylabel("accumulated reward (fuel +10, drain 0, crash -10)")
    ax.set_title("Accumulated reward", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax = grid[1, 1]
    summary = exp.summary()
    last = int(exp.checkpoints[-1])
    means = [summary[n]["mean"] for n in names]
    runs = exp.comparison[names[0]].runs
    if runs >= MIN_BAND_RUNS:  # the 95 % interval of each mean, from its runs (never counted as last + 1)
        halves = [interval(np.minimum(exp.first_fuel(n), last + 1)) for n in names]
        halves = [(m - iv.low, iv.high - m) for m, iv in zip(means, halves)]
        xerr = np.array(halves).T
    else:
        halves, xerr = [(0.0, 0.0)] * len(names), None
    ax.barh(range(len(names)), means, xerr=xerr, color=cols, alpha=0.85)
    for i, n in enumerate(names):
        ax.text(means[i] + halves[i][1] + 0.5, i, f"median {summary[n]['median']:g}", va="center", fontsize="x-small")
    ax.set_yticks(range(len(names)), names, fontsize="x-small")
    ax.invert_yaxis()
    shown_as = "mean, 95 % interval" if xerr is not None else f"mean; no interval from {runs} runs"
    ax.set_xlabel(f"first episode on the fuel for good ({shown_as}; never = {last + 1})")
    ax.set_title("Episodes to choose the fuel for good", fontsize="medium")
    ax.grid(True, axis="x", alpha=0.3)
    handles = [grid[1, 0].lines[i] for i in range(len(names))]
    fig.legend(handles, names, loc="outside lower center", ncol=8, frameon=False, fontsize="small",
               title=band_label(runs))  # fmt: skip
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
    from ..stats import band_label

    cmp = trace_rules(**kwargs) if comparison is None else comparison
    cmp = cmp.main if isinstance(cmp, TraceRuleStudy) else cmp
    names = list(cmp.names())
    cols = [_RULE_COLOURS.get(n, "black") for n in names]
    curves = {n: cmp[n].curves() for n in names}
    fig = plot.learning_curves(
        curves,
        panels=("steps", "cum_steps", "updates", "cum_updates"),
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
        x = np.arange(1, data.shape[1] + 1)
        mean = _band(ax, x, data, colour)
        ax.plot(x, mean, color=colour, lw=1.4)
    ax.set_title("Active traces (pairs updated per step)", fontsize="medium")
    ax.set_xlabel("episode")
    ax.set_ylabel("mean active traces per step")
    ax.grid(True, alpha=0.3)
    runs = cmp[names[0]].runs
    fig.suptitle(
        f"Fig 6.9: three trace rules, SARSA(0.9) on {cmp[names[0]].world} ({band_label(runs)})",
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
    from ..stats import band_label

    cmp = delta_check(**kwargs) if comparison is None else comparison
    names = list(cmp.names())
    fig = plot.learning_curves(
        {n: cmp[n].curves() for n in names},
        panels=("steps", "updates", "cum_updates"),
        colors=["tab:red", "tab:blue"],
        log=("steps", "updates", "cum_updates"),
        ncols=3,
        figsize=(14, 4.4),
        styles={names[1]: {"linestyle": "--"}},
    )
    runs = cmp[names[0]].runs
    fig.suptitle(
        f"Fig 6.10: Watkins Q(lambda) with and without the delta == 0 check on {cmp[names[0]].world}, "
        f"{band_label(runs)}; the steps are identical",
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


def _exact_verdict(condition, why, otherwise):
    return yes(why) if condition else otherwise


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
    rises = sum(not bool(np.all(np.diff(credit.lambda_cad(lam, 60)) <= 0)) for lam in grid)
    lo, hi = CAD_LAMBDAS[0], CAD_LAMBDAS[-1]
    return [
        Finding(
            "a larger lambda makes the CAD more uniform",
            "fig. 6.1, p. 48",
            f"f(1) falls from {first[0]:.2f} (lambda = {lo:g}) to {first[-1]:.2f} (lambda = {hi:g}); "
            f"the mean delay grows from {delay[0]:.1f} to {delay[-1]:.0f} steps",
            _exact_verdict(flatter, "analytic", no("not monotone in lambda")),
            evidence=Exact(
                {f"f(1), lambda = {lam:g}": v for lam, v in zip(CAD_LAMBDAS, first)}
                | {f"mean delay, lambda = {lo:g}": delay[0], f"mean delay, lambda = {hi:g}": delay[-1]},
                against="f(n) = (1 - lambda) lambda^(n-1), n up to 400",
            ),  # fmt: skip
        ),
        Finding(
            "whatever lambda, the last action gets the most credit",
            "§6.1, p. 49",
            "f(n) never increases with n, for 100 lambdas from 0 to 0.99: f(1) is always the largest weight",
            _exact_verdict(rises == 0, "analytic", no(f"the CAD rises somewhere for {rises} lambdas")),
            evidence=Exact(
                {"lambdas checked": int(grid.size), "CADs that rise somewhere": int(rises)},
                against="f(n + 1) <= f(n) for n up to 60",
            ),  # fmt: skip
        ),
    ]


@findings("6.4", reading="theta in {0, 3, 6}, each with lambda in {-0.3, -1, -5}; 'TD(.6, 3)' read with its minus sign")
def sigmoid_cad_findings(_=None) -> list:
    """Fig 6.4, analytic: theta moves the drop of the sigmoidal credit, lambda its steepness; and
    whether TD(-0.6, 3)'s trace is TD(0.95)'s (as printed, and, the course's reading, with a lost
    zero)."""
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
    if theta_moves and lam_steepens:
        shape = yes("analytic")
    elif theta_moves or lam_steepens:
        shape = partly("theta moves the drop, but |lambda| does not always steepen it" if theta_moves
                       else "|lambda| steepens the drop, but theta does not always move it")  # fmt: skip
    else:
        shape = no("neither holds")
    if all(close):
        lost = yes("under either reading")
    elif any(close):
        lost = partly("under one of the two readings")
    else:
        lost = no("under neither reading")
    return [
        Finding(
            "theta moves where the credit drops, lambda sets how steeply",
            "§6.2, fig. 6.4",
            f"the credit reaches back ({half_text}) steps in all for lambda = {lams[0]:g}, and grows with theta "
            f"for every lambda; the steepest drop grows with |lambda| for every theta",
            shape,
            evidence=Exact(
                {f"credit summed, lambda {lams[0]:g}, theta {t:g}": half[lams[0], t] for t in thetas}
                | {f"steepest drop, theta {thetas[1]:g}, lambda {lam:g}": steep[lam, thetas[1]] for lam in lams},
                against="the trace 1 - sum G_hat over 60 steps; every other lambda and theta of fig 6.4 the same way",
            ),  # fmt: skip
        ),
        Finding(
            '"TD(-.6, 3) is approximately TD(.95)"',
            "§6.2, p. 52",
            f"the trace of TD(-0.6, 3) is {trace}; the closest lambda trace (8 steps) is TD({fit:.2f})",
            _exact_verdict(abs(fit - 0.95) <= 0.02, "analytic", no(f"as printed it is closest to TD({fit:.2f})")),
            evidence=Exact({"closest lambda": fit}, against="0.95 within 0.02, least squares over 8 steps"),
        ),
        Finding(
            "the same with a zero lost from a parameter",
            "-",
            "; ".join(f"TD({lam:g}, {theta:g}) is closest to TD({v:.2f})" for (lam, theta), v in zeros.items()),
            lost,
            kind="course",
            reading="the course's readings of the printed 'TD(.6, 3)': -0.06 or theta 30",
            evidence=Exact(
                {f"closest lambda to TD({lam:g}, {theta:g})": v for (lam, theta), v in zeros.items()},
                against="0.95 within 0.02",
            ),  # fmt: skip
        ),
    ]


def _where(items, label=None) -> str:
    """Which comparisons ``items`` decided which way, in words: "ahead: ...; behind: ...; not
    decided: ..." (``label(e)`` names one comparison; default: its two sides)."""
    label = label or (lambda e: f"{e.a} against {e.b}")
    words = {"yes": "as the thesis says", "no": "the other way", "not shown": "not decided"}
    levels = {e.level for e in items}
    if len(levels) == 1:
        return {"yes": "", "no": "every comparison goes the other way",
                "not shown": "no comparison is decided at this scale"}[levels.pop()]  # fmt: skip
    parts = []
    for level in ("yes", "no", "not shown"):
        these = list(dict.fromkeys(label(e) for e in items if e.level == level))
        if these:
            parts.append(f"{words[level]}: {', '.join(these)}")
    return "; ".join(parts)


def _rules_why(items, behind) -> str:
    """Fig 6.9's verdicts in words: where the thesis's rule was ahead, ``behind`` (where the other
    rule was), and where the runs do not decide."""
    where = {}
    for e in items:
        where.setdefault(e.level, []).append(e.metric[13:-1])  # "total steps (alpha 0.2, 100 runs)"
    parts = []
    if "yes" in where:
        parts.append("ahead at " + "; ".join(dict.fromkeys(where["yes"])))
    if "no" in where:
        parts.append(f"{behind} at " + "; ".join(dict.fromkeys(where["no"])))
    if "not shown" in where:
        parts.append("not decided at " + "; ".join(dict.fromkeys(where["not shown"])))
    return ", ".join(parts)


def _per_run_mean(res, a, b, record="steps") -> np.ndarray:
    """Each run's mean of ``record`` over episodes a+1 ... b: one number per run."""
    data = res.steps if record == "steps" else np.asarray(getattr(res, record))
    return np.asarray(data[:, a:b], dtype=np.float64).mean(axis=1)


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
    learning the error grows with lambda. Each run's mean steps per episode over a block of
    episodes, compared between lambdas."""
    names = list(cmp.names())
    episodes = cmp[names[0]].episodes
    early, late = (episodes // 20, episodes // 10), (7 * episodes // 10, episodes)
    first = {n: _per_run_mean(cmp[n], *early) for n in names}
    last = {n: _per_run_mean(cmp[n], *late) for n in names}
    lam = {n: float(n.split("=")[1]) for n in names}
    upto = [n for n in names if lam[n] <= 0.95]  # the thesis's lambdas (0.99 is our addition)
    a, b = "lambda = 0.8", "lambda = 0.95"
    win = f"episodes {early[0] + 1}-{early[1]}"
    late_win = f"episodes {late[0] + 1:,}-{late[1]:,}"
    metric = "steps per episode (each run's mean)"
    fastest = min(names, key=lambda n: first[n].mean())
    early_cmp = [compared(b, first[b], n, first[n], expect="lower", metric=metric, episodes=win)
                 for n in upto if n != b]  # fmt: skip
    lead = takes_lead(cmp, a, b)
    late_cmp = compared(a, last[a], b, last[b], expect="lower", metric=metric, episodes=late_win)
    rising = sorted((n for n in names if lam[n] >= 0.8), key=lam.get)
    rise_cmp = [compared(y, last[y], x, last[x], expect="higher", metric=metric, episodes=late_win)
                for x, y in zip(rising, rising[1:])]  # fmt: skip
    ahead = [e.b for e in early_cmp if e.level == "yes"]
    early_why = ""
    if 0 < len(ahead) < len(early_cmp):
        early_why = "ahead of " + ", ".join(x.replace("lambda = ", "") for x in ahead) + " only"
    rise_why = ""
    if 0 < sum(e.level == "yes" for e in rise_cmp) < len(rise_cmp):
        rise_why = "rises at " + ", ".join(f"{e.b.replace('lambda = ', '')} -> {e.a.replace('lambda = ', '')}"
                                           for e in rise_cmp if e.level == "yes") + " only"  # fmt: skip
    return [
        Finding(
            "lambda = 0.95 converges fastest at first",
            "fig. 6.6, p. 61",
            f"{win}: {first[b].mean():.1f} steps (0.95) against "
            + ", ".join(f"{first[n].mean():.1f} ({lam[n]:g})" for n in upto if n != b)
            + f"; the fastest of all is {fastest}",
            by_rule(*early_cmp, why=early_why),
            evidence=tuple(early_cmp),
        ),
        Finding(
            "lambda = 0.8 takes the lead later",
            "fig. 6.6",
            (f"0.8 leads 0.95 (50-episode means) from episode {lead} on" if lead else "0.8 never leads 0.95 for good")
            + f"; {late_win}: {last[a].mean():.1f} steps against {last[b].mean():.1f} (0.95)",
            by_rule(late_cmp, why=f"the crossover near episode {lead}" if lead and late_cmp.level == "yes" else ""),
            evidence=late_cmp,
        ),
        Finding(
            "the larger lambda, the larger the credit error late in learning",
            "fig. 6.6's caption",
            f"steps per episode in {late_win}: " + ", ".join(f"{last[n].mean():.1f} ({lam[n]:g})" for n in rising),
            by_rule(*rise_cmp, why=rise_why),
            reading="from lambda = 0.8 on, each lambda against the next smaller one (0.99 is the course's addition)",
            evidence=tuple(rise_cmp),
        ),
    ]


@findings("6.7", reading="the hill's map, rewards (+10, 0, -10) and slides are ours, drawn from the text")
def hill_map_findings(_=None) -> list:
    """Fig 6.7: the course's drawing of the hill does what the thesis describes: forward twice is
    best, left an empty drain, forward and down a crash; past the crucial step every action slides
    on. Both are checks of the course's own map (kind "course")."""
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
    leaving = sum(len(set(mdp.next_state[x, :, 0].tolist())) != 1 for x in slides)
    return [
        Finding(
            "forward twice reaches the fuel (best), left an empty drain, forward then down a crash",
            "§6.6, fig. 6.7",
            f"optimal values (gamma = 1): from the start forward {fwd:g}, left {left:g}; "
            f"from the junction forward {Q[j, p['forward']]:g}, down {down:g}",
            _exact_verdict(order, "", no("the values are ordered otherwise")),
            kind="course",
            evidence=Exact(
                {
                    "start, forward": float(fwd),
                    "start, left": float(left),
                    "junction, forward": float(Q[j, p["forward"]]),
                    "junction, down": float(down),
                },
                against="Q* of the course's map by dynamic programming",
            ),  # fmt: skip
        ),
        Finding(
            "once over an edge the agent slides down whatever it does",
            "§6.6",
            f"on each of the fuel route's {len(slides)} slides all {mdp.n_actions} actions lead to the same cell",
            _exact_verdict(leaving == 0, "", no(f"on {leaving} slide(s) some action leads elsewhere")),
            kind="course",
            evidence=Exact(
                {"slides": len(slides), "slides some action leaves": int(leaving)},
                against="the course's map's transitions",
            ),  # fmt: skip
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
    fastest of all when their lambda is steep enough. Per run: the episode from which its greedy
    choices stay on the fuel (never: one past the last checkpoint)."""
    summary = exp.summary()
    last = int(exp.checkpoints[-1])
    never = last + 1
    sig = [n for n in exp.names if ", " in n]
    lam_learners = [n for n in exp.names if ", " not in n and n != "Q-learning"]
    first = {n: np.minimum(exp.first_fuel(n), never) for n in exp.names}
    q = summary["Q-learning"]
    settled = {n: int(np.isfinite(exp.first_fuel(n)).sum()) for n in sig}
    runs = int(exp.comparison[exp.names[0]].runs)
    worst = min(settled.values())
    metric = f"episode from which the greedy choices stay on the fuel (never: {never})"
    checked = f"checkpoints to episode {last}"
    vs_q = [compared(n, first[n], "Q-learning", first["Q-learning"], expect="lower", metric=metric, episodes=checked)
            for n in sig]  # fmt: skip
    steepest = max(abs(float(n.split("(")[1].split(",")[0])) for n in sig)
    steep = [n for n in sig if abs(float(n.split("(")[1].split(",")[0])) == steepest]
    # each steep sigmoidal learner against the fastest lambda learner of its own algorithm
    rival = {n: min((m for m in lam_learners if _family(m).split("(")[0] == _family(n).split("(")[0]),
                    key=lambda m: first[m].mean()) for n in steep}  # fmt: skip
    vs_lam = [compared(n, first[n], rival[n], first[rival[n]], expect="lower", metric=metric, episodes=checked)
              for n in steep]  # fmt: skip
    slowest = max((n for n in exp.names if n != "Q-learning"), key=lambda n: first[n].mean())
    slow = compared("Q-learning", first["Q-learning"], slowest, first[slowest], expect="higher", metric=metric,
                    episodes=checked)  # fmt: skip
    sig_means = [first[n].mean() for n in sig]
    sig_meds = [summary[n]["median"] for n in sig]
    trace_medians = [summary[n]["median"] for n in exp.names if n != "Q-learning"]
    if worst == runs:
        works = yes(f"all {runs} runs of every sigmoidal learner")
    elif worst >= 0.9 * runs:
        works = partly(f"at least {worst} of {runs} runs of each")
    else:
        works = no(f"only {worst} of {runs} runs of one of them")
    return [
        Finding(
            "SARSA(lambda, theta) and Q(lambda, theta) work on the hill",
            "§6.6, p. 62",
            f"every sigmoidal learner chooses the fuel for good by episode {last} in "
            + ("all runs" if worst == runs else f"at least {worst} of its {runs} runs"),
            works,
            evidence=Exact(
                settled | {"runs": runs},
                against=f"runs whose greedy choices stay on the fuel at every checkpoint from some episode to {last}",
            ),  # fmt: skip
        ),
        Finding(
            "they converge faster than one-step Q-learning",
            "fig. 6.8",
            f"median {min(sig_meds):g}-{max(sig_meds):g} episodes (mean {min(sig_means):.1f}-{max(sig_means):.1f}) "
            f"against Q-learning's {q['median']:g} (mean {first['Q-learning'].mean():.1f})",
            by_rule(*vs_q),
            evidence=tuple(vs_q),
        ),
        Finding(
            "convergence is always fastest for the sigmoidal CAD if its lambda is steep enough",
            "fig. 6.8's caption",
            "; ".join(
                f"{n}: mean {first[n].mean():.1f} episodes against {rival[n]}'s {first[rival[n]].mean():.1f}"
                for n in steep
            ),  # fmt: skip
            by_rule(*vs_lam, why=_where(vs_lam)),
            reading="'steep enough' read as the steepest lambda run (-50); each against the fastest lambda learner "
            "of its own algorithm (SARSA or Q) on the same runs",
            evidence=tuple(vs_lam),
        ),
        Finding(
            'Q-learning converges "just very slowly"',
            "fig. 6.8's caption",
            f"median {q['median']:g} episodes against at most {max(trace_medians):g} for every trace learner "
            f"(the slowest by mean: {slowest}); {q['never']} run(s) never settle",
            by_rule(slow, why=f"{q['never']} of its runs never settle by episode {last}" if q["never"] else ""),
            evidence=slow,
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
    """Fig 6.9: whether both replacing rules are stable and better than accumulating traces (each
    run's total steps), and the aggressive one better still; at the standard alpha and at each
    alpha of the sensitivity run."""
    gamma = STANDARD["gamma"]
    bound = 2.0 / (1.0 - gamma)  # |Q| of the standard reward stays below 1 / (1 - gamma)

    def biggest(res):
        Q = np.asarray(res.Q)
        return float(np.abs(Q).max()) if np.isfinite(Q).all() else float("inf")

    sizes = {(a, n): biggest(c[n]) for a, c in study.by_alpha.items() for n in TRACE_RULES}
    shown = {k: (round(v, 3) if v <= 1e6 else f"diverged ({v:.1e})") for k, v in sizes.items()}
    unstable = {a: [n for n in TRACE_RULES if sizes[a, n] > bound] for a in study.by_alpha}
    replacing_stable = all("replacing" not in u and "aggressive" not in u for u in unstable.values())
    diverged = [a for a, u in unstable.items() if "accumulating" in u]
    alphas = ", ".join(f"{a:g}" for a in study.by_alpha)
    settings = [(f"alpha {STANDARD['alpha']:g}, {study.runs} runs", study.main, f"episodes 1-{study.episodes}")]
    for a, c in study.by_alpha.items():
        settings.append((f"alpha {a:g}, {c[TRACE_RULES[0]].runs} runs", c, f"episodes 1-{c[TRACE_RULES[0]].episodes}"))
    total = lambda res: res.steps.sum(axis=1)  # noqa: E731
    better, still = [], []
    for label, c, eps in settings:
        for rule in ("replacing", "aggressive"):
            better.append(compared(rule, total(c[rule]), "accumulating", total(c["accumulating"]), expect="lower",
                                   metric=f"total steps ({label})", episodes=eps))  # fmt: skip
        still.append(compared("aggressive", total(c["aggressive"]), "replacing", total(c["replacing"]),
                              expect="lower", metric=f"total steps ({label})", episodes=eps))  # fmt: skip

    def at(values):
        return ("at alpha " + ", ".join(f"{a:g}" for a in values)) if values else "at no alpha"

    def decided(items):
        ok = [e.metric.split("(")[1].rstrip(")") for e in items if e.level == "yes"]
        return "; ".join(ok) if ok else "none"

    main_total = {n: float(total(study.main[n]).mean()) for n in TRACE_RULES}
    totals = ", ".join(f"{n} {main_total[n]:,.0f}" for n in TRACE_RULES)
    return [
        Finding(
            "both replacing rules are stable",
            "fig. 6.9, p. 64",
            f"alpha {alphas}: accumulating traces diverge (|Q| beyond {bound:g}) {at(diverged)}; "
            "replacing and aggressive stay bounded at " + ("every alpha" if replacing_stable else "some alphas only"),
            _exact_verdict(replacing_stable, "", no("a replacing rule diverges")),
            evidence=Exact(
                {f"max |Q|, {n}, alpha {a:g}": v for (a, n), v in shown.items()},
                against=f"the bound {bound:g} (the standard reward at gamma {gamma:g})",
            ),  # fmt: skip
        ),
        Finding(
            "... and superior every time",
            "fig. 6.9",
            f"total steps per run at alpha {STANDARD['alpha']:g}: {totals}; both replacing rules decided ahead of "
            f"accumulating in: {decided(better)}",
            by_rule(*better, why=_rules_why(better, "accumulating traces take fewer steps")),
            evidence=tuple(better),
        ),
        Finding(
            "the aggressive rule is better still",
            "§6.6, p. 64",
            f"aggressive decided ahead of replacing in: {decided(still)}",
            by_rule(*still, why=_rules_why(still, "the replacing rule takes fewer steps")),
            evidence=tuple(still),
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
    changing what is learnt. The runs with and without the check take the same episodes, so the
    savings are exact counts on the same runs, not a comparison of samples."""
    plain, skip = cmp["every step"], cmp["skip delta = 0"]
    later = max(1, plain.episodes // 10)

    def saved(cols):
        total = plain.updates[:, cols].sum()
        return float(1.0 - skip.updates[:, cols].sum() / total) if total else 0.0

    first, rest = saved(slice(0, 1)), saved(slice(later, None))
    same = bool(np.array_equal(plain.steps, skip.steps) and np.array_equal(plain.Q, skip.Q))
    if rest < 0.1:
        late = yes()
    elif rest < 0.25:
        late = partly("it still saves a noticeable share")
    else:
        late = no("it still saves much")
    counts = lambda cols: {"updates without the check": float(plain.updates[:, cols].sum()),  # noqa: E731
                           "updates with it": float(skip.updates[:, cols].sum())}  # fmt: skip
    return [
        Finding(
            "the delta = 0 check saves a lot early",
            "fig. 6.10, p. 65",
            f"episode 1: {first:.1%} of the updates saved ({plain.updates[:, 0].mean():,.0f} -> "
            f"{skip.updates[:, 0].mean():,.0f} per run)",
            _exact_verdict(first > 0.5, "", no("it saves little")),
            reading="'a lot' read as more than half of the first episode's updates",
            evidence=Exact(counts(slice(0, 1)) | {"share saved": first}, against="more than 0.5, the same runs"),
        ),
        Finding(
            "after the first phase it saves next to nothing",
            "fig. 6.10",
            f"episodes {later + 1}-{plain.episodes}: {rest:.1%} saved",
            late,
            reading=f"'next to nothing' read as under 10 % of the updates from episode {later + 1} on",
            evidence=Exact(counts(slice(later, None)) | {"share saved": rest}, against="less than 0.1, the same runs"),
        ),
        Finding(
            "the same learning",
            "-",
            "identical steps and Q tables with and without the check"
            if same
            else "the steps or Q tables differ with the check",
            _exact_verdict(same, "", no("the check changes what is learnt")),
            kind="course",
            evidence=Exact({"identical steps and Q tables": same}, against="the runs without the check"),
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
    if worst[mc] < exact and check.tail_residual < exact:
        sigmoidal = partly("exact for the tail-to-MC reading, not for eq. 6.8 as printed")
    else:
        sigmoidal = no("the derivation does not match either return")
    return [
        Finding(
            "offline TD(lambda) with accumulating traces makes the lambda-return's updates",
            "proved (sec. 6.3, the weight matrix of fig 6.5)",
            f"largest difference {worst[acc]:.1e} over {n[acc]} episodes (lambda in {{0, 1, random}}, "
            "gamma 1 or random, revisits allowed)",
            _exact_verdict(worst[acc] < exact, "to rounding", no("the views differ")),
            evidence=Exact(
                {"largest |backward - forward|": worst[acc], "episodes": n[acc]}, against=f"rounding, {exact:g}"
            ),  # fmt: skip
        ),
        Finding(
            "with replacing traces the equality needs episodes without revisits",
            "not stated (our addition)",
            f"on {n[rep]} episodes with a revisit the updates differ by {100 * median[rep]:.1f} % (median)",
            _exact_verdict(median[rep] > 1e-6, "as expected", no("no difference found")),
            kind="course",
            evidence=Exact({"median relative gap": median[rep], "episodes": n[rep]}, against="more than 1e-6"),
        ),
        Finding(
            "TD(lambda, theta)'s traces (eqs. 6.20-6.25) implement the sigmoidal return",
            "derived (sec. 6.4)",
            f"exact against the return that hands the rest of the credit to the Monte Carlo tail "
            f"(largest difference {worst[mc]:.1e}); {100 * median[literal]:.0f} % (median) from eq. 6.8 as printed, "
            f"a gap that is exactly alpha (1 - W) R^MC per visit (left over: {check.tail_residual:.1e})",
            sigmoidal,
            evidence=Exact(
                {
                    "largest |backward - tail-to-MC|": worst[mc],
                    "median gap to eq. 6.8": median[literal],
                    "left over of alpha (1 - W) R^MC": check.tail_residual,
                },
                against=f"rounding, {exact:g}",
            ),  # fmt: skip
        ),
    ]


# =============================================================================================
# The lesson's scale (chapters/06-traces.ipynb): the experiments above at the sizes the chapter
# runs, which are the library's business (``rlbook.scale.sized``: fewer where only the reference
# backend runs). The figures' own defaults are the thesis's scale; the verdicts are judged there.
# =============================================================================================
def lesson_lambda_sweep():
    """Fig 6.6 as the chapter runs it: :func:`lambda_sweep`, 20 runs of 1,000 episodes, seed 0
    (2 runs of 200 episodes on the reference backend alone)."""
    from ..scale import sized

    return lambda_sweep(episodes=sized(1000, light=200), runs=sized(20, light=2), seed=0)


def lesson_hill_experiment():
    """Fig 6.8 as the chapter runs it: :func:`hill_experiment`, 100 runs of 200 episodes, seed 0
    (10 runs of 100 episodes on the reference backend alone)."""
    from ..scale import sized

    return hill_experiment(episodes=sized(200, light=100), runs=sized(100, light=10), seed=0)


def lesson_trace_rule_study():
    """Fig 6.9 as the chapter runs it: :func:`trace_rule_study`, 50 runs of 200 episodes at the
    standard alpha and 10 runs of 100 episodes for each alpha, seed 0 (3 x 50 and 2 x 20 on the
    reference backend alone)."""
    from ..scale import sized

    return trace_rule_study(
        runs=sized(50, light=3),
        episodes=sized(200, light=50),
        alpha_runs=sized(10, light=2),
        alpha_episodes=sized(100, light=20),
        seed=0,
    )


def lesson_delta_check():
    """Fig 6.10 as the chapter runs it: :func:`delta_check`, 30 runs of 100 episodes, seed 0 (5
    runs on the reference backend alone)."""
    from ..scale import sized

    return delta_check(runs=sized(30, light=5), episodes=100, seed=0)


# -- Sutton & Barto's figs 7.2 and 12.3 (kind "book"): n-step TD and the offline lambda-return ------
WALK_SETTINGS = dict(alphas=tuple(np.round(np.arange(0.05, 1.0001, 0.05), 2)), episodes=10, runs=100)


@dataclass
class WalkSweepExperiment:
    """Per setting (n, or lambda), per alpha: each run's RMS error averaged over its episodes."""

    rms: dict
    settings: tuple
    alphas: tuple
    runs: int
    episodes: int
    label: str


def _walk_sweep(make, settings, label, runs, episodes, seed, alphas):
    from ..predict import predict

    world = problems.load("random-walk-19")
    rms = {}
    for x in settings:
        for alpha in alphas:
            res = predict(world, make(x, alpha), episodes=episodes, runs=runs, seed=seed)
            rms[x, alpha] = res.rms.mean(axis=1)
    return WalkSweepExperiment(rms, tuple(settings), tuple(alphas), runs, episodes, label)


def n_step_td_experiment(runs=None, episodes=None, *, seed=0, ns=(1, 2, 4, 8, 16, 32, 64), alphas=None):
    """Sutton & Barto's fig 7.2: n-step TD on the 19-state random walk, RMS error over the first
    10 episodes against alpha, for several n."""
    from ..agents.prediction import TD

    s = WALK_SETTINGS
    return _walk_sweep(
        lambda n, alpha: TD(alpha=float(alpha), n=int(n)),
        ns,
        "n",
        s["runs"] if runs is None else runs,
        s["episodes"] if episodes is None else episodes,
        seed,
        s["alphas"] if alphas is None else alphas,
    )


def lambda_return_experiment(runs=None, episodes=None, *, seed=0, lams=(0.0, 0.4, 0.8, 0.9, 0.95, 1.0), alphas=None):
    """Sutton & Barto's fig 12.3: the offline lambda-return (their eq. 12.4: each update against the
    current values) on the 19-state random walk, RMS error over the first 10 episodes."""
    from ..agents.prediction import LambdaReturn

    s = WALK_SETTINGS
    return _walk_sweep(
        lambda lam, alpha: LambdaReturn(alpha=float(alpha), lam=float(lam)),
        lams,
        "lambda",
        s["runs"] if runs is None else runs,
        s["episodes"] if episodes is None else episodes,
        seed,
        s["alphas"] if alphas is None else alphas,
    )


def _best(exp, x):
    """The alpha whose mean RMS is lowest for setting ``x``, and that alpha's per-run values."""
    alpha = min(exp.alphas, key=lambda a: exp.rms[x, a].mean())
    return alpha, exp.rms[x, alpha]


def _intermediate_best(exp, claim, source):
    best = {x: _best(exp, x) for x in exp.settings}
    top = min(exp.settings, key=lambda x: best[x][1].mean())
    lo, hi = exp.settings[0], exp.settings[-1]
    evidence = tuple(
        compared(
            f"{exp.label} = {top:g}",
            best[top][1],
            f"{exp.label} = {x:g}",
            best[x][1],
            expect="lower",
            metric="RMS error, mean of episodes 1-10, at its best alpha",
            episodes=f"episodes 1-{exp.episodes}",
        )
        for x in (lo, hi)
        if x != top
    )
    measured = ", ".join(f"{exp.label} {x:g}: {best[x][1].mean():.3f} (alpha {best[x][0]:g})" for x in exp.settings)
    verdict = by_rule(*evidence) if top not in (lo, hi) else no(f"the best is at {exp.label} = {top:g}, an end")
    return Finding(claim, source, "best RMS per setting: " + measured, verdict, kind="book", evidence=evidence)


@findings(
    "S&B 7.2",
    experiment=n_step_td_experiment,
    thesis_scale=dict(runs=WALK_SETTINGS["runs"], episodes=WALK_SETTINGS["episodes"]),
    reading="the book's settings (100 runs of 10 episodes); n up to 64 of its 512",
)
def n_step_td_findings(exp) -> list:
    """Fig 7.2's claim: an intermediate n learns best; one-step TD and long returns do worse."""
    return [
        _intermediate_best(exp, "an intermediate n gives the lowest error, below TD(0)'s and long returns'", "fig. 7.2")
    ]


@findings(
    "S&B 12.3",
    experiment=lambda_return_experiment,
    thesis_scale=dict(runs=WALK_SETTINGS["runs"], episodes=WALK_SETTINGS["episodes"]),
    reading="the book's settings (100 runs of 10 episodes); the lambda-returns from the values at the episode's start",
)
def lambda_return_findings(exp) -> list:
    """Fig 12.3's claims: an intermediate lambda is best, and no alpha up to 1 makes it diverge."""
    worst = max(exp.rms[x, a].mean() for x in exp.settings for a in exp.alphas)
    return [
        _intermediate_best(exp, "an intermediate lambda gives the lowest error, below lambda 0 and 1", "fig. 12.3"),
        Finding(
            "the offline lambda-return stays bounded for every alpha up to 1",
            "fig. 12.3",
            f"the largest mean RMS over every lambda and alpha: {worst:.3f}",
            yes() if np.isfinite(worst) and worst < 1.0 else no(f"{worst:.3g}"),
            kind="book",
            evidence=Exact(values={"largest mean RMS": worst}, against="below 1 (the values start 0.5 RMS away)"),
        ),
    ]
