"""``physlearn bench sim``: the batched simulator against a plain one-world-per-Space loop.

Both run the same job on one core: 64 worlds of random setups driven by random actions. The
batched side is :class:`~physlearn.world.simulator.BatchedWorlds` (numpy and numba, Box2D's contact solve ported);
the plain side is what one
writes first with pymunk: a Space per world with static walls, forces summed in a Python loop,
one ``space.step`` per world per frame. Variants alternate in rounds and each reports its
median, so a neighbour's load hits both alike.
"""

from __future__ import annotations

import itertools
import statistics
import time

import numpy as np
import pymunk

from physlearn.bench import print_result, print_table
from physlearn.world.constants import (
    ARENA_HEIGHT,
    ARENA_WIDTH,
    DT,
    FREE_DAMPING,
    N_PUCKS,
    PUCK_PUCK_FRICTION,
    PUCK_PUCK_RESTITUTION,
    PUCK_RADIUS,
    PUCK_WALL_FRICTION,
    WALL_HALF_THICKNESS,
)
from physlearn.world.cursor import N_ACTIONS, move_cursors
from physlearn.world.setups import random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start

N_WORLDS = 64
ROUNDS = 3
ACTIONS_PER_CALL = 10


class PlainWorlds:
    """The straightforward port: one pymunk Space per world and Python loops for the forces."""

    def __init__(self, setups, starts):
        self.spaces, self.bodies, self.params = [], [], []
        for setup, start in zip(setups, starts):
            space = pymunk.Space()
            space.damping = (1.0 - DT * FREE_DAMPING) ** (1.0 / DT)
            for a, b in self._wall_segments():
                wall = pymunk.Segment(space.static_body, a, b, WALL_HALF_THICKNESS)
                wall.friction, wall.elasticity = PUCK_WALL_FRICTION, PUCK_PUCK_RESTITUTION
                space.add(wall)
            bodies = []
            for k in range(N_PUCKS):
                mass = float(setup.body_masses[k])
                body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0, PUCK_RADIUS))
                body.position = tuple(start.pos[k])
                body.velocity = tuple(start.vel[k])
                shape = pymunk.Circle(body, PUCK_RADIUS)
                shape.friction, shape.elasticity = PUCK_PUCK_FRICTION**0.5, PUCK_PUCK_RESTITUTION**0.5
                space.add(body, shape)
                bodies.append(body)
            self.spaces.append(space)
            self.bodies.append(bodies)
            self.params.append((setup.strength_matrix, setup.body_masses))
        self.cursor_pos = np.tile((3.0, 2.0), (len(setups), 1))
        self.cursor_vel = np.zeros((len(setups), 2))

    @staticmethod
    def _wall_segments():
        w, h = ARENA_WIDTH, ARENA_HEIGHT
        return [((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))]

    def step_frame(self, actions: np.ndarray) -> None:
        for space, bodies, (strengths, masses) in zip(self.spaces, self.bodies, self.params):
            for i, j in itertools.combinations(range(N_PUCKS), 2):
                if strengths[i, j] == 0:
                    continue
                d = bodies[j].position - bodies[i].position
                r = d.length
                f = d * (strengths[i, j] * masses[i] * masses[j] / (r * r * r))
                bodies[i].apply_force_at_world_point(f, bodies[i].position)
                bodies[j].apply_force_at_world_point(-f, bodies[j].position)
            space.step(DT)
        move_cursors(self.cursor_pos, self.cursor_vel, actions)


def _measure(step, n_worlds: int, seconds: float, rng: np.random.Generator) -> float:
    """Env frames per CPU second of ``step(actions)`` (one frame of every world) over ``seconds``.

    CPU time of this thread, not wall time: on a shared machine a neighbour's load then costs
    neither variant, and the figure is per core by construction.
    """
    frames = 0
    start = time.thread_time()
    while time.thread_time() - start < seconds:
        actions = rng.integers(0, N_ACTIONS, size=n_worlds)
        step(actions)
        frames += n_worlds
    return frames / (time.thread_time() - start)


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 2.0
    rng = np.random.default_rng(args.seed)
    setups = [random_setup(rng) for _ in range(N_WORLDS)]
    starts = [sample_start(rng) for _ in range(N_WORLDS)]
    batched = BatchedWorlds(N_WORLDS)
    batched.reset_worlds(np.arange(N_WORLDS), setups, starts)
    plain = PlainWorlds(setups, starts)
    frame_counter = itertools.count()

    def batched_step(actions):
        batched.step_frame(actions, next(frame_counter) % 5 == 0)

    print(f"bench sim: {N_WORLDS} worlds on one core, {ROUNDS} alternating rounds of {seconds:g} CPU-seconds each")
    batched_runs, plain_runs = [], []
    for _ in range(ROUNDS):
        batched_runs.append(_measure(batched_step, N_WORLDS, seconds, rng))
        plain_runs.append(_measure(plain.step_frame, N_WORLDS, seconds, rng))
    batched_fps, naive_fps = statistics.median(batched_runs), statistics.median(plain_runs)
    print_table(
        ["simulator", "env frames per CPU-second (median)", "rounds"],
        [
            [
                "batched: 64 worlds, numpy + numba (Box2D contact solve)",
                batched_fps,
                ", ".join(f"{v:,.0f}" for v in batched_runs),
            ],
            ["plain: one Space per world, Python force loop", naive_fps, ", ".join(f"{v:,.0f}" for v in plain_runs)],
        ],
    )
    print_result(
        {
            "bench": "sim",
            "batched_fps": round(batched_fps, 1),
            "naive_fps": round(naive_fps, 1),
            "ratio": round(batched_fps / naive_fps, 2),
        }
    )
    return 0
