"""Benchmark the full simulation loop against bare ``mj_step`` on the same model, in one run.

    python tools/bench_sim.py [--seconds 20] [--robots 20,100,1000,5000] [--spacing 0.4]
                              [--physics-hz HZ] [--control-hz HZ] [--upper-hz HZ] [--no-sleep]

Cases, each in its own process (so that its peak memory is its own):

- ``swarms``: sub-swarms of 20 robots, each spawned beside its own target on a 14 m grid,
  with a 5 m radio (the groups never hear each other), converging for ``--seconds``;
- ``one swarm``: one target and as many robots as its ring holds at ``--spacing`` m between
  slots (the ring's length / spacing);
- the paper's Fig. 4 scene end to end, without observers.

For each: the full loop's real-time factor (sensing, upper layer, lower layer, drive,
physics, contact bookkeeping), bare ``mj_step`` replaying the wheel commands the full loop
gave on the same model (in turns with it, a second at a time, on its own ``MjData``, so
that both see the machine's drift alike), their ratio (in wall time, and in this process's
CPU time, which other processes on a shared machine disturb less), the cost per robot-step
(wall time of the full loop over robots x control steps, in microseconds), the share of the
loop spent in the upper layer (the leaders' regenerations, at the upper-layer rate and when
a new leader starts), the peak resident memory of the process, and the process's start-up
(wall s: ``warm_up``, which loads the compiled kernels before the timing: the first
pattern, 1 s of the Fig. 4 scene and 20 s of one sub-swarm).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from ehgrn.scene import Rates, Scene, load_scene, parse_scene
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import preset
from ehgrn.upper.pattern import generate_patterns

ROOT = Path(__file__).resolve().parents[1]
GROUP = 20  # robots per sub-swarm
GRID = 14.0  # m between targets
RADIO = 5.0  # m
SPAWN_OFFSET, SPAWN_RADIUS = 2.8, 1.1  # m: within 3.9 m of its target, > 10 m from the others


def _disc(rng: np.random.Generator, centre: np.ndarray, radius: float, count: int) -> np.ndarray:
    """``count`` points in a disc, at least 0.25 m apart (rejection sampling)."""
    points: list[np.ndarray] = []
    while len(points) < count:
        r, a = radius * np.sqrt(rng.random()), 2 * np.pi * rng.random()
        point = centre + r * np.array([np.cos(a), np.sin(a)])
        if all(np.hypot(*(point - other)) >= 0.25 for other in points):
            points.append(point)
    return np.array(points)


def swarms_scene(count: int, seconds: float) -> Scene:
    """Sub-swarms of 20 around their own targets on a 14 m grid (``count`` a multiple of 20)."""
    rng = np.random.default_rng(1)
    groups = max(1, count // GROUP)
    side = int(np.ceil(np.sqrt(groups)))
    targets = GRID * np.array([[i % side, i // side] for i in range(groups)], dtype=float)
    rows = []
    for target in targets:
        angle = rng.uniform(0, 2 * np.pi)
        centre = target + SPAWN_OFFSET * np.array([np.cos(angle), np.sin(angle)])
        for x, y in _disc(rng, centre, SPAWN_RADIUS, GROUP):
            rows.append(f"[{x:.4f}, {y:.4f}, {rng.uniform(-np.pi, np.pi):.4f}]")
    target_tables = "".join(f"[[targets]]\nposition = [{x}, {y}]\n" for x, y in targets)
    return parse_scene(f"""
name = "swarms-{count}"
duration = {seconds}
seed = 1
[swarm]
count = {len(rows)}
positions = [{", ".join(rows)}]
comm_range = {RADIO}
{target_tables}""")


def ring_capacity(spacing: float) -> int:
    """Robots one target's ring holds at ``spacing`` m between slots."""
    field = generate_patterns([[0.0, 0.0]], [], preset("default"), 20)
    return int(sum(p.curve.length for p in field.patterns) // spacing)


def one_swarm_scene(count: int, seconds: float) -> Scene:
    radius = max(1.5, 0.25 * np.sqrt(count) * 1.3)
    return parse_scene(f"""
name = "one-swarm-{count}"
duration = {seconds}
seed = 1
[swarm]
count = {count}
spawn = {{ center = [0.0, -{radius + 4.0}], radius = {radius} }}
sensing_range = {2 * radius + 10.0}
comm_range = {RADIO}
[[targets]]
position = [0.0, 0.0]
""")


def warm_up() -> None:
    """The process's one-off start-up costs, before any timing: the first pattern, one
    second of the Fig. 4 scene, which loads most compiled kernels (numba) of the loop, and
    one sub-swarm converging until it sleeps, which loads the rest (the pattern patched
    where the inputs changed; the physics checks on at most one contact, whose arrays
    numba types as contiguous). Without the last, the first timed run of 100 robots
    loaded two kernels (4 ms each) and its first patterns took 19 ms instead of 8 ms."""
    generate_patterns([[0.0, 0.0]], [], preset("default"), 20)
    Simulation(replace(_case("fig4", 20, 1.0), duration=1.0)).run()
    Simulation(_case("swarms", GROUP, 20.0)).run()


def restart(simulation: Simulation, data: mujoco.MjData | None = None) -> None:
    """Put ``simulation``'s physics (or ``data`` of its model) back at its start poses, for
    a bare replay."""
    data = simulation.data if data is None else data
    mujoco.mj_resetDataKeyframe(simulation.model, data, simulation.arena.spawn_key)
    mujoco.mj_forward(simulation.model, data)


@dataclass
class Work:
    """What MuJoCo computed in a replay, counted (this machine's drift leaves counts alone):
    awake robots summed over physics steps; the same over the steps in which a tree fell
    asleep, which ``mj_sleep`` recomputes from velocities on (``mj_forwardSkip`` after the
    position stage: about two thirds of a step here, by MuJoCo's timers); such steps."""

    robot_steps: int = 0
    recomputed_robot_steps: int = 0
    twice: int = 0

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> None:
        """``mj_step`` ``steps`` times, one at a time (the same physics), counting."""
        forwards = data.timer[mujoco.mjtTimer.mjTIMER_FORWARD]
        for _ in range(steps):
            awake, before = data.ntree_awake, forwards.number
            mujoco.mj_step(model, data)
            extra = forwards.number - before - 1
            self.robot_steps += awake
            self.recomputed_robot_steps += awake * extra
            self.twice += extra


def replay(
    simulation: Simulation,
    commands: list[np.ndarray],
    first: int = 0,
    gate: bool = True,
    work: Work | None = None,
    data: mujoco.MjData | None = None,
    mocaps: list[np.ndarray] | None = None,
) -> None:
    """Bare ``mj_step``: one control period per wheel command of ``commands``, the first
    being control step ``first`` (the arena keeps robots awake as the loop does: the
    commanded ones, and unless ``gate`` is off the others outside the sleep gate's window),
    counted into ``work`` if given; on ``data`` (default the simulation's), with the mocap
    positions ``mocaps`` per period if given."""
    model, data = simulation.model, simulation.data if data is None else data
    substeps = simulation.physics_per_control
    for offset, ctrl in enumerate(commands):
        data.ctrl[:] = ctrl
        if mocaps is not None:
            data.mocap_pos[:] = mocaps[offset]
        if gate:
            simulation.keep_awake(data, first + offset)
        else:
            simulation.arena.keep_commanded_awake(data)
        if work is None:
            mujoco.mj_step(model, data, substeps)
        else:
            work.step(model, data, substeps)


def measure(scene: Scene) -> dict:
    """Full loop and bare replay of one scene, in this process, taken in turns: after each
    second of simulated time the full loop has run, bare ``mj_step`` replays that second's
    wheel commands on its own copy of the physics (the obstacles where the loop had them).
    This machine's speed drifts by up to 1.8x from one minute to the next; in turns, both
    see the same drift, so their ratio holds (the real-time factors still drift). Before
    (docs/model.md, "Loop overhead, sixth pass") bare ran after the whole loop, with warm
    caches and no second ``MjData`` in the peak memory: not quite the same measurement."""
    simulation = Simulation(scene)
    bare_data = mujoco.MjData(simulation.model)
    restart(simulation, bare_data)
    step, regenerate = simulation.control_step, simulation.controller._regenerate
    total = int(round(scene.duration * scene.rates.control))
    chunk = max(1, int(round(scene.rates.control)))  # control steps: one second
    commands, mocaps, upper, bare, cpu_bare = [], [], [0.0], [0.0], [0.0]

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())
        mocaps.append(simulation.data.mocap_pos.copy())
        if len(commands) == chunk or index == total - 1:
            started, cpu_started = time.perf_counter(), time.process_time()
            replay(simulation, commands, index + 1 - len(commands), data=bare_data, mocaps=mocaps)
            bare[0] += time.perf_counter() - started
            cpu_bare[0] += time.process_time() - cpu_started
            commands.clear()
            mocaps.clear()

    def timed_regenerate(leaders) -> None:  # at the upper-layer rate and for new leaders
        started = time.perf_counter()
        regenerate(leaders)
        upper[0] += time.perf_counter() - started

    simulation.control_step = recorded
    simulation.controller._regenerate = timed_regenerate
    cpu_started = time.process_time()
    full = simulation.run().wall_time - bare[0]
    cpu_full = time.process_time() - cpu_started - cpu_bare[0]
    return {
        "robots": scene.robot_count,
        "seconds": simulation.time,
        "full": full,
        "bare": bare[0],
        "cpu_ratio": cpu_full / cpu_bare[0],
        "cpu_full": cpu_full,
        "cpu_bare": cpu_bare[0],
        "upper_share": upper[0] / full,
        "per_robot_step_us": full / (scene.robot_count * total) * 1e6,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def _case(kind: str, count: int, seconds: float) -> Scene:
    if kind == "swarms":
        return swarms_scene(count, seconds)
    if kind == "one":
        return one_swarm_scene(count, seconds)
    return load_scene(ROOT / "scenes" / "fig4_two_targets_moving_obstacle.toml")


def _with_rates(
    scene: Scene, physics: float | None, control: float | None, upper: float | None
) -> Scene:
    """``scene`` with its physics, control and upper-layer rates (Hz) replaced where given."""
    rates = replace(
        scene.rates,
        physics=physics or scene.rates.physics,
        control=control or scene.rates.control,
        upper=upper or scene.rates.upper,
    )
    for slow, fast, _ in rates.PAIRS:
        rates.steps(slow, fast)  # a rate that does not divide the next is refused
    return replace(scene, rates=rates)


def _with_slot_rule(scene: Scene, rule: str | None) -> Scene:
    """``scene`` with its slot rule replaced where given ("claims", "assignment", "nearest")."""
    return replace(scene, slot_rule=rule) if rule else scene


def case_in_process(script: str, *arguments: str) -> dict:
    """Run ``script`` with ``arguments`` in a fresh Python process (one case, its peak
    memory its own) and return the JSON object its output ends with. A failing child's
    error output is passed on before its ``CalledProcessError``."""
    process = subprocess.run([sys.executable, script, *arguments], capture_output=True, text=True)
    if process.returncode:
        sys.stderr.write(process.stderr)
    process.check_returncode()
    return json.loads(process.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="sim seconds per case")
    parser.add_argument("--robots", default="20,100,1000,5000", help="sub-swarm sizes")
    parser.add_argument("--spacing", type=float, default=0.4, help="m between ring slots")
    parser.add_argument("--physics-hz", type=float, help="physics rate of every case")
    parser.add_argument("--control-hz", type=float, help="control rate of every case")
    parser.add_argument("--upper-hz", type=float, help="upper-layer rate of every case")
    parser.add_argument(
        "--slot-rule", choices=("claims", "assignment", "nearest"), help="slot rule of every case"
    )
    parser.add_argument(
        "--no-sleep", action="store_true", help="keep every robot awake ([physics] sleep = false)"
    )
    parser.add_argument("--case", help=argparse.SUPPRESS)  # kind:count:seconds, one process
    arguments = parser.parse_args()
    rates = [
        f"--{name}={value}"
        for name, value in (
            ("physics-hz", arguments.physics_hz),
            ("control-hz", arguments.control_hz),
            ("upper-hz", arguments.upper_hz),
            ("slot-rule", arguments.slot_rule),
        )
        if value
    ] + (["--no-sleep"] if arguments.no_sleep else [])
    if arguments.case:
        kind, count, seconds = arguments.case.split(":")
        started = time.perf_counter()
        warm_up()
        start_up = time.perf_counter() - started
        scene = _case(kind, int(count), float(seconds))
        scene = _with_rates(scene, arguments.physics_hz, arguments.control_hz, arguments.upper_hz)
        scene = _with_slot_rule(scene, arguments.slot_rule)
        if arguments.no_sleep:
            scene = replace(scene, physics=replace(scene.physics, sleep=False))
        print(json.dumps(measure(scene) | {"start_up": start_up}))
        return
    capacity = ring_capacity(arguments.spacing)
    cases = [("swarms", int(n)) for n in arguments.robots.split(",")] + [("one", capacity)]
    print(
        "| case | robots | sim s | RTF full loop | RTF bare mj_step | full / bare | "
        "full / bare, CPU time | us per robot-step | upper layer share | peak memory MB | "
        "start-up s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for kind, count in cases + [("fig4", 20)]:
        result = case_in_process(__file__, "--case", f"{kind}:{count}:{arguments.seconds}", *rates)
        name = {"swarms": "sub-swarms of 20", "one": "one swarm", "fig4": "Fig. 4 scene"}[kind]
        seconds = result["seconds"]
        print(
            f"| {name} | {result['robots']} | {seconds:g} | "
            f"{seconds / result['full']:.2f} | {seconds / result['bare']:.2f} | "
            f"{result['full'] / result['bare']:.2f} | {result['cpu_ratio']:.2f} | "
            f"{result['per_robot_step_us']:.1f} | "
            f"{100 * result['upper_share']:.0f} % | {result['peak_mb']:.0f} | "
            f"{result['start_up']:.2f} |",
            flush=True,
        )
    print(
        f"\none swarm: {capacity} robots, the ring's length over {arguments.spacing} m; "
        "a robot-step is one robot for one control step "
        f"({arguments.control_hz or Rates().control:g} Hz); slot rule: "
        f"{arguments.slot_rule or 'claims (the default)'}; sleeping "
        f"{'off' if arguments.no_sleep else 'on (the default)'}"
    )


if __name__ == "__main__":
    main()
