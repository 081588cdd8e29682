"""Chapter 6's live panels: two credit assignment distributions, and the sigmoidal learners on the
delayed-reward hill.

* ``cad_panel``: a TD(lambda) lambda slider and the sigmoidal lambda and theta sliders (figs 6.1
  and 6.4). Left, the two CADs: f(n) = (1 - lambda) lambda^(n-1) and G_hat(n - 1; lambda, theta);
  right, the credit each trace carries m steps after a visit, with the lambda trace closest to the
  sigmoidal one (dotted). ``lambda`` moves the grey curves, the sigmoidal ``lambda`` the steepness
  of the coloured drop, ``theta`` where it drops; the status line gives C_N, the mean delay of each
  CAD and the closest lambda.
* ``hill_panel``: the sigmoidal ``lambda`` and ``theta`` sliders over SARSA(lambda, theta) and
  Q(lambda, theta) on the delayed-reward hill (figs 6.7-6.8). Left, the share of episodes ending
  in the fuel (mean of the runs with its 95 % t interval as a band, none from fewer than 5 runs;
  trailing mean over 10 episodes) against Q-learning,
  SARSA(0.7) and Q(0.6); right, the credit the current trace gives the five pairs of the fuel
  route when the fuel is reached. The three reference learners run once per setting and are kept
  for the session (``_REFERENCES``): a slider move only re-runs the two sigmoidal learners.

Each panel is a ``*_compute`` (the numbers, from ``rlbook.figures``), a ``*_draw`` (with a
``refresh`` that updates the artists in place) and a ``*_panel`` tying them to sliders.
"""

from __future__ import annotations

import numpy as np

from .. import figures
from ..agents import credit
from ..agents.traces import normalised_sigmoid_cad
from ..stats import band_label
from .panel import LivePanel, _fill_band, _mean_band, _slider

__all__ = [
    "cad_compute",
    "cad_draw",
    "cad_status",
    "cad_panel",
    "HILL_REFERENCES",
    "hill_compute",
    "hill_draw",
    "hill_status",
    "hill_panel",
]

WINDOW = 10  # trailing mean of the hill's per-episode curves


# -- figs 6.1 and 6.4: the two CADs ----------------------------------------------------------------
def cad_compute(*, lam=0.9, sig_lam=-0.6, theta=3.0, n=20) -> dict:
    """The lambda CAD and the normalised sigmoidal CAD over n = 1..``n``, the credit their traces
    carry m = 0..n-1 steps after a visit (gamma = 1), C_N, the mean delay sum_n n w(n) of each CAD
    (the sigmoid's over its whole infinite support) and the lambda whose trace is closest to the
    sigmoidal one over its first 8 steps."""
    f = credit.lambda_cad(lam, n)
    G_all = normalised_sigmoid_cad(sig_lam, theta)
    G = np.concatenate([G_all, np.zeros(max(0, n - G_all.size))])[:n]
    sig_credit = figures.sigmoid_credit(sig_lam, theta, n)
    fit = figures.geometric_fit(sig_credit[:8])
    return dict(
        n=n,
        lam=lam,
        sig_lam=sig_lam,
        theta=theta,
        f=f,
        G=G,
        lam_credit=figures.lambda_credit(lam, n),
        sig_credit=sig_credit,
        fit=fit,
        fit_credit=figures.lambda_credit(fit, n),
        C_N=figures.normalisation_constant(sig_lam, theta),
        delay_lambda=1.0 / (1.0 - lam) if lam < 1 else float("inf"),
        delay_sigmoid=float(np.sum(np.arange(1, G_all.size + 1) * G_all)),
    )


def cad_draw(fig, data):
    """Left: the two CADs; right: the two traces and the closest lambda trace. Returns ``refresh``."""
    left, right = fig.subplots(1, 2)
    n = data["n"]
    x = np.arange(1, n + 1)
    m = np.arange(n)
    (f_line,) = left.plot(x, data["f"], "o-", color="gray", ms=3, label="lambda CAD f(n)")
    (g_line,) = left.plot(x, data["G"], "o-", color="tab:orange", ms=3, label="sigmoidal CAD G_hat(n - 1)")
    left.set_xlabel("n (the n-step return)")
    left.set_ylabel("normalised weight")
    left.set_title("credit assignment distributions (each sums to 1)", fontsize="medium")
    left.legend(fontsize="x-small", loc="upper right")
    (l_line,) = right.plot(m, data["lam_credit"], "o-", color="gray", ms=3, label="TD(lambda): lambda^m")
    (s_line,) = right.plot(m, data["sig_credit"], "o-", color="tab:orange", ms=3, label="TD(lambda, theta)")
    (fit_line,) = right.plot(m, data["fit_credit"], ":", color="tab:orange", lw=2, label="closest lambda trace")
    right.set_xlabel("m (steps since the visit)")
    right.set_ylabel("credit the trace carries (gamma = 1)")
    right.set_ylim(-0.03, 1.03)
    right.set_title("the traces", fontsize="medium")
    legend = right.legend(fontsize="x-small", loc="upper right")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)

    def refresh(data):
        f_line.set_ydata(data["f"])
        g_line.set_ydata(data["G"])
        l_line.set_ydata(data["lam_credit"])
        s_line.set_ydata(data["sig_credit"])
        fit_line.set_ydata(data["fit_credit"])
        top = max(float(data["f"].max()), float(data["G"].max()))
        left.set_ylim(-0.02 * top, 1.08 * top)
        l_line.set_label(f"TD({data['lam']:g}): lambda^m")
        s_line.set_label(f"TD({data['sig_lam']:g}, {data['theta']:g})")
        fit_line.set_label(f"closest lambda trace: TD({data['fit']:.2f})")
        for text, line in zip(legend.get_texts(), (l_line, s_line, fit_line)):
            text.set_text(line.get_label())

    refresh(data)
    return refresh


def cad_status(data) -> str:
    return (
        f"C_N = {data['C_N']:.3f}; mean delay of the credit: lambda CAD {data['delay_lambda']:.2f} steps, "
        f"sigmoidal CAD {data['delay_sigmoid']:.2f} steps; the lambda trace closest to "
        f"TD({data['sig_lam']:g}, {data['theta']:g}) over 8 steps is TD({data['fit']:.2f})"
    )


def cad_panel(*, lam=0.9, sig_lam=-0.6, theta=3.0, n=20):
    """Sliders for the lambda CAD's lambda and the sigmoidal CAD's lambda and theta."""
    controls = {
        "lam": _slider("float", lam, 0.0, 0.99, 0.01, "lambda (TD)"),
        "sig_lam": _slider("float", sig_lam, -10.0, -0.01, 0.01, "lambda (sigmoid)"),
        "theta": _slider("float", theta, 0.0, 15.0, 0.5, "theta"),
    }
    return LivePanel(
        controls,
        lambda **v: cad_compute(n=n, **v),
        cad_draw,
        figsize=(10.5, 3.8),
        status=cad_status,
        title="Two credit assignment distributions: TD(lambda) and TD(lambda, theta)",
    )


# -- figs 6.7-6.8: the sigmoidal learners on the hill ------------------------------------------------
HILL_REFERENCES = ("Q-learning", "SARSA(0.7)", "Q(0.6)")
_REFERENCES: dict = {}  # (world, episodes, runs, seed) -> {name: fuel curve (mean, low, high), fuel share}
_COLOURS = {"SARSA(lambda, theta)": "tab:green", "Q(lambda, theta)": "tab:blue", "Q-learning": "black",
            "SARSA(0.7)": "tab:orange", "Q(0.6)": "tab:purple"}  # fmt: skip


def _fuel_curve(world, res):
    fuel = (res.reward == world.rewards.goal).astype(np.float64)
    smooth = figures.smoothed(fuel, WINDOW)
    return dict(
        curve=_mean_band(smooth),
        fuel=fuel,  # per run and episode: 1 where the episode ended in the fuel (what the curve averages)
        early=float(fuel[:, :20].mean()),
        late=float(fuel[:, 20:].mean()) if res.episodes > 20 else float("nan"),
        total=float(res.reward.sum(axis=1).mean()),
    )


def _references(world, episodes, runs, seed):
    """The reference learners' curves, computed once per setting and kept for the session."""
    from ..run import run

    key = (id(world), world.name, episodes, runs, seed)
    if key not in _REFERENCES:
        agents = figures.hill_agents()
        _REFERENCES[key] = {
            name: _fuel_curve(world, run(world, agents[name], episodes=episodes, runs=runs, seed=seed))
            for name in HILL_REFERENCES
        }
    return _REFERENCES[key]


def hill_compute(world=None, *, lam=-10.0, theta=4.0, episodes=100, runs=100, seed=0) -> dict:
    """SARSA(lambda, theta) and Q(lambda, theta) on the hill (Max-Boltzmann 0.5, 15, alpha 0.2,
    gamma 1, the agents of ``figures.hill_agents``) and the cached reference learners. Per learner:
    ``curve`` (mean, low, high: the fuel share, trailing mean over 10 episodes, and its 95 % t
    interval over the runs, None from fewer than 5), ``fuel`` (runs, episodes: 1 where an episode
    ended in the fuel), ``early`` and
    ``late`` (the share of episodes 1-20 and after that ended in the fuel), ``total`` (the mean
    total reward); and ``credit``, what the current trace gives the fuel route's five pairs."""
    from ..run import run

    world = figures.hill_world() if world is None else world
    agents = figures.hill_agents(theta=theta, sigmoid=(lam,), sarsa=(), q=())
    data = {"episodes": episodes, "runs": runs, "lam": lam, "theta": theta}
    for family, agent in zip(("SARSA(lambda, theta)", "Q(lambda, theta)"), list(agents.values())[:2]):
        data[family] = _fuel_curve(world, run(world, agent, episodes=episodes, runs=runs, seed=seed))
    data.update(_references(world, episodes, runs, seed))
    data["credit"] = figures.route_credit(5, lam=lam, theta=theta)
    return data


_LEARNERS = ("SARSA(lambda, theta)", "Q(lambda, theta)") + HILL_REFERENCES


def hill_draw(fig, data):
    """Left: the fuel share per episode; right: the route credit. Returns ``refresh``."""
    left, right = fig.subplots(1, 2, width_ratios=(1.6, 1))
    x = np.arange(1, data["episodes"] + 1)
    lines, bands = {}, {}
    for name in _LEARNERS:
        mean, low, high = data[name]["curve"]
        live = name in ("SARSA(lambda, theta)", "Q(lambda, theta)")
        (lines[name],) = left.plot(x, mean, color=_COLOURS[name], lw=1.8 if live else 1.1,
                                   ls="-" if live else "--", label=name)  # fmt: skip
        bands[name] = _fill_band(left, x, low, high, color=_COLOURS[name], alpha=0.18)
    left.set_xlabel("episode")
    left.set_ylabel(f"episodes ending in the fuel ({WINDOW}-ep. mean)")
    left.set_ylim(0, 1)
    left.grid(True, alpha=0.3)
    legend = left.legend(
        fontsize="x-small", loc="lower right", ncol=2, title=band_label(data["runs"]), title_fontsize="x-small"
    )
    labels = ["slide 3", "slide 2", "slide 1", "junct.", "start"]
    lam_credit = figures.route_credit(5, lam=0.7)
    right.bar(np.arange(5) + 0.2, lam_credit, 0.4, color="tab:orange", alpha=0.6, label="TD(0.7) trace")
    bars = right.bar(np.arange(5) - 0.2, data["credit"], 0.4, color="tab:green", label="TD(lambda, theta) trace")
    right.set_xticks(range(5), labels, fontsize="x-small")
    right.set_ylabel("credit for the fuel's reward")
    right.set_xlabel("pair of the fuel route (m = 0 ... 4 steps back)")
    right.set_ylim(0, 1.05)
    right.legend(fontsize="x-small", loc="upper right")
    right.grid(True, axis="y", alpha=0.3)

    def refresh(data):
        for name in ("SARSA(lambda, theta)", "Q(lambda, theta)"):
            mean, low, high = data[name]["curve"]
            lines[name].set_ydata(mean)
            bands[name] = _fill_band(left, x, low, high, bands[name], color=_COLOURS[name], alpha=0.18)
        for bar, h in zip(bars, data["credit"]):
            bar.set_height(h)
        legend.get_title().set_text(band_label(data["runs"]))
        right.set_title(f"the trace of TD({data['lam']:g}, {data['theta']:g})", fontsize="medium")
        left.set_title(
            f"SARSA({data['lam']:g}, {data['theta']:g}), Q({data['lam']:g}, {data['theta']:g}); dashed: fixed",
            fontsize="medium",
        )

    refresh(data)
    return refresh


def hill_status(data) -> str:
    parts = []
    for name in _LEARNERS:
        d = data[name]
        label = name.replace("lambda, theta", f"{data['lam']:g}, {data['theta']:g}")
        parts.append(f"<b>{label}</b>: fuel in {d['early']:.0%} of episodes 1-20, {d['late']:.0%} later")
    return "; ".join(parts)


def hill_panel(world=None, *, lam=-10.0, theta=4.0, episodes=100, runs=100, seed=0):
    """The sigmoidal lambda and theta sliders over SARSA(lambda, theta) and Q(lambda, theta) on the
    delayed-reward hill, against Q-learning, SARSA(0.7) and Q(0.6) (computed once)."""
    world = figures.hill_world() if world is None else world
    controls = {
        "lam": _slider("float", lam, -20.0, -0.1, 0.1, "lambda (sigmoid)"),
        "theta": _slider("float", theta, 0.0, 10.0, 0.5, "theta"),
    }
    return LivePanel(
        controls,
        lambda **v: hill_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
        hill_draw,
        figsize=(11, 4.0),
        status=hill_status,
        title=f"The delayed-reward hill: Max-Boltzmann (0.5, 15), alpha 0.2, gamma 1; {episodes} episodes, {runs} runs",
    )


#: What ``make bench`` times (benchmarks/sliders.py): each panel at its defaults, one slider moved.
SLIDER_BENCHMARKS = {
    "ch6 credit assignment distributions (theta slider)": (
        lambda: cad_panel(),
        [{"theta": t} for t in (0.0, 2.0, 5.0, 10.0, 3.0)],
    ),
    "ch6 credit assignment distributions (sigmoid lambda slider)": (
        lambda: cad_panel(),
        [{"sig_lam": v} for v in (-0.2, -1.0, -5.0, -0.6)],
    ),
    "ch6 sigmoidal learners on the hill (theta slider)": (
        lambda: hill_panel(),
        [{"theta": t} for t in (0.0, 1.0, 2.0, 6.0, 4.0)],
    ),
    "ch6 sigmoidal learners on the hill (lambda slider)": (
        lambda: hill_panel(),
        [{"lam": v} for v in (-0.5, -1.0, -5.0, -10.0)],
    ),
}
