"""report.png: the panels of the reduced-order paper's Fig. 8 that the recorded variables allow.

Stick-figure frames at 10 Hz (hip, trunk, thigh, shank, foot) with the hip, heel and toe traces and the SLIP
intact leg, forward speed and v_cyc against the intended speed, joint angles with the hip's rough and smooth
references, forces, torques, and controller/human states. A panel is drawn only when its signals were recorded; when no
panel applies, the first recorded signals are plotted over time.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

THIGH, SHANK, TRUNK = 0.42, 0.42, 0.6


def _has(data: dict[str, np.ndarray], *names: str) -> bool:
    return all(name in data and data[name].size > 1 for name in names)


def _stick_figure(ax: plt.Axes, data: dict[str, np.ndarray], rate: float = 10.0, span: float = 4.0) -> None:
    """Frames over the whole run, or, when the hip travels more than ``span`` metres, over a window in the
    middle of the run in which it travels about that far (so the figure keeps its proportions)."""
    time = data["time"]
    x = data["hip_x"]
    first, last = 0, len(time) - 1
    if np.ptp(x) > span:
        middle = len(time) // 2
        first = int(np.searchsorted(x, x[middle] - span / 2)) if np.all(np.diff(x) >= -1e-3) else middle
        last = min(len(time) - 1, int(np.searchsorted(x, x[middle] + span / 2)))
        first = max(0, min(first, last - 1))
    frame_times = np.arange(time[first], time[last] + 1e-9, 1.0 / rate)
    indices = np.unique(np.clip(np.searchsorted(time, frame_times), first, last))
    window = slice(first, last + 1)
    for trace in ("hip", "heel", "ball"):
        if _has(data, f"{trace}_x", f"{trace}_y"):
            ax.plot(data[f"{trace}_x"][window], data[f"{trace}_y"][window], color="0.6", lw=0.6)
    for i in indices:
        hx, hy = data["hip_x"][i], data["hip_y"][i]
        th, tk = data["hip_angle"][i], data["knee_angle"][i]
        tt = data["trunk_angle"][i] if "trunk_angle" in data else 0.0
        knee = (hx + THIGH * math.sin(th), hy - THIGH * math.cos(th))
        shank = th - tk
        ankle = (knee[0] + SHANK * math.sin(shank), knee[1] - SHANK * math.cos(shank))
        top = (hx - TRUNK * math.sin(tt), hy + TRUNK * math.cos(tt))
        xs, ys = [top[0], hx, knee[0], ankle[0]], [top[1], hy, knee[1], ankle[1]]
        color = plt.cm.viridis((i - first) / max(1, last - first))
        ax.plot(xs, ys, "-", color=color, lw=1)
        if _has(data, "slip_foot_x", "slip_force") and data["slip_force"][i] > 0.0:  # the intact leg in stance
            ax.plot([hx, data["slip_foot_x"][i]], [hy, 0.0], ":", color=color, lw=1)
        if _has(data, "heel_x", "heel_y", "ball_x", "ball_y"):
            ax.plot([ankle[0], data["heel_x"][i], data["ball_x"][i], ankle[0]],
                    [ankle[1], data["heel_y"][i], data["ball_y"][i], ankle[1]], "-", color=color, lw=1)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"stick figure, {time[first]:.2f} to {time[last]:.2f} s (colour = time)")


def _speed(data: dict[str, np.ndarray]) -> np.ndarray:
    time, x = data["time"], data["hip_x"]
    window = 0.5
    speed = np.full_like(x, np.nan)
    j = 0
    for i in range(len(time)):
        while time[i] - time[j] > window:
            j += 1
        if time[i] > time[j]:
            speed[i] = (x[i] - x[j]) / (time[i] - time[j])
    return speed


def _lines(ax: plt.Axes, data: dict[str, np.ndarray], names: list[str], scale: float, unit: str, title: str) -> None:
    for name in names:
        ax.plot(data["time"], data[name] * scale, label=name, lw=1)
    ax.set_ylabel(unit)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)


def write_report(path: Path, data: dict[str, np.ndarray], title: str) -> list[str]:
    """Draws the applicable panels into ``path``; returns the panel names."""
    panels: list[tuple[str, object]] = []
    if _has(data, "hip_x", "hip_y", "hip_angle", "knee_angle"):
        panels.append(("stick figure", lambda ax: _stick_figure(ax, data)))
    if _has(data, "hip_x"):
        def speed_panel(ax: plt.Axes) -> None:
            ax.plot(data["time"], _speed(data), label="forward speed (0.5 s mean)", lw=1)
            if "v_cyc" in data:
                ax.step(data["time"], data["v_cyc"], where="post", label="v_cyc (per stride)", lw=1)
            if "speed_cmd" in data:
                ax.plot(data["time"], data["speed_cmd"], "--", label="speed_cmd", lw=1)
            ax.set_ylabel("m/s")
            ax.set_title("speed")
            ax.legend(fontsize=7)
            ax.grid(alpha=0.3)
        panels.append(("speed", speed_panel))
    groups = [
        ("joint angles", ["knee_angle", "hip_angle", "hip_ref_rough", "human.hip_ref", "ankle_angle", "trunk_angle"],
         180.0 / math.pi, "deg"),
        ("forces", ["grf_x", "grf_y", "slip_force_x", "slip_force_y", "tube_force"], 1.0, "N"),
        ("torques", ["knee_torque", "ankle_torque", "damper_torque", "actuator_torque", "tube_moment"], 1.0, "N·m"),
    ]
    for name, signals, scale, unit in groups:
        present = [s for s in signals if _has(data, s)]
        if present:
            panels.append((name, lambda ax, p=present, s=scale, u=unit, n=name: _lines(ax, data, p, s, u, n)))
    states = [n for n in data if n != "time" and (n.endswith(".state") or n == "human_state" or n.endswith("_cmd")
                                                   and "." in n)]
    if states:
        panels.append(("controller", lambda ax: _lines(ax, data, states, 1.0, "", "controller and human states")))
    if not panels:
        others = [n for n in data if n != "time"][:6]
        panels.append(("signals", lambda ax: _lines(ax, data, others, 1.0, "", "recorded signals")))
    rows = len(panels)
    fig, axes = plt.subplots(rows, 1, figsize=(11, 2.6 * rows + 0.6), squeeze=False)
    for ax, (_, draw) in zip(axes[:, 0], panels):
        draw(ax)  # type: ignore[operator]
    for ax, (name, _) in zip(axes[:, 0], panels):
        if name != "stick figure":
            ax.set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [name for name, _ in panels]
